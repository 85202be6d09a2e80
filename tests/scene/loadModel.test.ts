import { Color, type Mesh, type MeshPhongMaterial, SRGBColorSpace } from 'three';
import { describe, expect, it } from 'vitest';
import { boundsSize } from '../../src/core/model/inspectMesh';
import { type LoadedModel, loadModel, ModelLoadError, type ModelSource } from '../../src/scene/loading/loadModel';
import { bytesOf, CUBE_CORNERS, cubeArrays, cubeObj, cubePlyAscii, cubePlyBinary } from '../helpers/fixtures';
import { buildGlb, buildGltf } from '../helpers/glb';
import { nodeServices } from '../helpers/nodeServices';

const load = (source: ModelSource, fetchImpl?: typeof fetch) => loadModel(source, nodeServices(fetchImpl));
const bytes = (name: string, data: ArrayBuffer | string, companions?: Map<string, Blob>): ModelSource => ({
  kind: 'bytes',
  name,
  bytes: typeof data === 'string' ? bytesOf(data) : data,
  companions,
});

function expectUnitCube(model: LoadedModel, scale = 1) {
  expect(model.meshes).toHaveLength(1);
  expect(model.triangleCount).toBe(12);
  const size = boundsSize(model.bounds);
  for (const s of size) expect(s).toBeCloseTo(scale, 5);
  expect(model.meshes[0].geometry.boundsTree).toBeTruthy();
}

async function expectLoadError(source: ModelSource, pattern: RegExp, fetchImpl?: typeof fetch) {
  const error = await load(source, fetchImpl).then(
    () => null,
    (e: unknown) => e,
  );
  expect(error).toBeInstanceOf(ModelLoadError);
  expect((error as Error).message).toMatch(pattern);
  return error as ModelLoadError;
}

describe('loadModel: each format', () => {
  it('reads GLB, keeping node translations in model space', async () => {
    const { positions, index } = cubeArrays();
    const model = await load(bytes('cube.glb', buildGlb([{ positions, index, translation: [1000, 0, -5] }])));
    expectUnitCube(model);
    expect(model.bounds.min).toEqual([1000, 0, -5]);
    expect(model.units).toBe('m');
    expect(model.format).toBe('glb');
  });

  it('reads glTF JSON with an external .bin given as a companion file', async () => {
    const { positions, index } = cubeArrays();
    const { json, bin } = buildGltf([{ positions, index }]);
    (json.buffers as { uri?: string }[])[0].uri = 'cube.bin';
    const model = await load(
      bytes('cube.gltf', JSON.stringify(json), new Map([['cube.bin', new Blob([bin as Uint8Array<ArrayBuffer>])]])),
    );
    expectUnitCube(model);
    expect(model.format).toBe('gltf');
  });

  it('reads OBJ (triangle soup) and computes normals', async () => {
    const model = await load(bytes('cube.obj', cubeObj({ scale: 2 })));
    expectUnitCube(model, 2);
    expect(model.meshes[0].geometry.getAttribute('normal')).toBeTruthy();
    expect(model.units).toBeNull();
  });

  it('reads OBJ with its MTL companion and applies the material colour', async () => {
    const mtl = 'newmtl rock\nKd 0.8 0.2 0.1\n';
    const model = await load(
      bytes('cube.obj', cubeObj({ mtllib: 'cube.mtl' }), new Map([['cube.mtl', new Blob([mtl])]])),
    );
    expectUnitCube(model);
    const material = model.meshes[0].material as MeshPhongMaterial;
    // MTL colours are sRGB.
    expect(material.color.getHex()).toBe(new Color().setRGB(0.8, 0.2, 0.1, SRGBColorSpace).getHex());
    expect(model.warnings).toEqual([]);
  });

  it('warns, and still loads, when the OBJ names an MTL that was not given', async () => {
    const model = await load(bytes('cube.obj', cubeObj({ mtllib: 'missing.mtl' })));
    expectUnitCube(model);
    expect(model.warnings.join()).toMatch(/missing\.mtl/);
  });

  it('reads ASCII PLY with and without vertex colours', async () => {
    const plain = await load(bytes('cube.ply', cubePlyAscii()));
    expectUnitCube(plain);
    expect(plain.meshes[0].geometry.getAttribute('color')).toBeUndefined();
    const coloured = await load(bytes('cube.ply', cubePlyAscii({ colors: true })));
    expectUnitCube(coloured);
    // The cube has no UVs, so it gets an atlas and its vertices split along chart seams.
    const geometry = coloured.meshes[0].geometry;
    expect(geometry.getAttribute('color').count).toBe(geometry.getAttribute('position').count);
    expect((coloured.meshes[0] as Mesh).material).toHaveProperty('vertexColors', true);
  });

  it('reads binary PLY with colours', async () => {
    const model = await load(bytes('cube.ply', cubePlyBinary()));
    expectUnitCube(model);
    // PLY colours are sRGB; three works in linear sRGB.
    const linear = new Color().setRGB(200 / 255, 100 / 255, 50 / 255, SRGBColorSpace);
    expect(model.meshes[0].geometry.getAttribute('color').getX(0)).toBeCloseTo(linear.r, 2);
  });

  it('sniffs the format of a URL without an extension', async () => {
    const glb = buildGlb([cubeArrays()]);
    const fakeFetch = (async () => new Response(glb, { status: 200 })) as typeof fetch;
    const model = await load({ kind: 'url', url: 'http://example.test/download?id=7' }, fakeFetch);
    expectUnitCube(model);
  });

  it('streams a URL body in chunks, with or without a Content-Length, reporting download progress', async () => {
    const glb = new Uint8Array(buildGlb([cubeArrays()]));
    for (const withLength of [true, false]) {
      const body = new ReadableStream<Uint8Array>({
        start(controller) {
          for (let i = 0; i < glb.length; i += 100) controller.enqueue(glb.slice(i, i + 100));
          controller.close();
        },
      });
      const headers: Record<string, string> = withLength ? { 'content-length': String(glb.length) } : {};
      const fakeFetch = (async () => new Response(body, { status: 200, headers })) as typeof fetch;
      const fractions: number[] = [];
      const model = await loadModel(
        { kind: 'url', url: 'http://example.test/cube.glb' },
        nodeServices(fakeFetch),
        (stage, f) => {
          if (stage === 'download') fractions.push(f);
        },
      );
      expectUnitCube(model);
      expect(fractions.at(-1)).toBe(1);
      if (withLength) expect(fractions.length).toBeGreaterThan(5);
    }
  });

  it('generates the default rock in metres', async () => {
    const model = await load({ kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.1, textureSize: 16 } });
    expect(model.units).toBe('m');
    expect(boundsSize(model.bounds)[0]).toBeGreaterThan(1.9);
  });

  it('loads degenerate triangles with a warning instead of refusing', async () => {
    const model = await load(
      bytes(
        'flat.ply',
        cubePlyAscii({
          faces: [
            [0, 1, 2],
            [0, 0, 1],
            [0, 1, 1],
            [4, 5, 6],
          ],
        }),
      ),
    );
    expect(model.triangleCount).toBe(4);
    expect(model.degenerateTriangleCount).toBe(2);
    expect(model.warnings.join()).toMatch(/2 degenerate \(zero-area\) triangles/);
  });
});

describe('loadModel: bad input names the file and the problem', () => {
  it('unknown format', () => expectLoadError(bytes('notes.txt', 'hello world'), /^notes\.txt: unknown format/));
  it('empty file', () => expectLoadError(bytes('empty.glb', new ArrayBuffer(0)), /empty\.glb: the file is empty/));
  it('truncated GLB', () => {
    const glb = buildGlb([cubeArrays()]);
    return expectLoadError(
      bytes('cut.glb', glb.slice(0, glb.byteLength - 60)),
      /^cut\.glb: could not be read as glTF: the file is truncated or corrupt/,
    );
  });
  it('corrupt GLB', () => {
    const junk = new Uint8Array(256).map((_, i) => (i * 37) & 255);
    return expectLoadError(bytes('junk.glb', junk.buffer), /^junk\.glb: could not be read as glTF/);
  });
  it('truncated binary PLY', () => {
    const ply = cubePlyBinary();
    return expectLoadError(
      bytes('cut.ply', ply.slice(0, ply.byteLength - 40)),
      /^cut\.ply: could not be read as PLY: the file is truncated or corrupt/,
    );
  });
  it('no usable triangles (a PLY point cloud)', () =>
    expectLoadError(
      bytes('cloud.ply', cubePlyAscii({ faces: [] })),
      /cloud\.ply: the file holds no usable triangles \(8 vertices, 0 faces\)/,
    ));
  it('no triangle meshes at all (OBJ with lines only)', () =>
    expectLoadError(bytes('lines.obj', 'v 0 0 0\nv 1 0 0\nl 1 2\n'), /lines\.obj: the file holds no triangle meshes/));
  it('NaN coordinates in PLY', () => {
    const corners: (number | string)[][] = CUBE_CORNERS.map((c) => [...c]);
    corners[3] = ['nan', 0, 0];
    return expectLoadError(
      bytes('nan.ply', cubePlyAscii({ corners })),
      /nan\.ply: 1 vertices have non-finite \(NaN or infinite\) coordinates \(the first is vertex 3\)/,
    );
  });
  it('infinite coordinates in OBJ, with the line number', () =>
    expectLoadError(
      bytes('inf.obj', cubeObj().replace('v 1 1 0', 'v 1e999 1 0')),
      /inf\.obj: line 4: vertex 3 has a non-finite coordinate/,
    ));
  it('indices out of range in PLY', () =>
    expectLoadError(
      bytes(
        'bad-index.ply',
        cubePlyAscii({
          faces: [
            [0, 1, 2],
            [0, 2, 99],
          ],
        }),
      ),
      /bad-index\.ply: 1 triangle indices are out of range \(the first bad triangle is 1; the mesh has 8 vertices\)/,
    ));
  it('indices out of range in OBJ, with the line number', () =>
    expectLoadError(
      bytes('bad-index.obj', cubeObj({ extraLines: ['f 1 2 42'] })),
      /bad-index\.obj: line 22: face refers to vertex 42.*index out of range/,
    ));
  it('indices out of range in GLB', () => {
    const { positions, index } = cubeArrays();
    index[5] = 4000;
    return expectLoadError(
      bytes('bad-index.glb', buildGlb([{ positions, index }])),
      /bad-index\.glb: 1 triangle indices are out of range/,
    );
  });
  it('HTTP 404 for a URL', () =>
    expectLoadError(
      { kind: 'url', url: 'http://example.test/nope.glb' },
      /^http:\/\/example\.test\/nope\.glb: the server answered HTTP 404/,
      (async () => new Response('not here', { status: 404, statusText: 'Not Found' })) as typeof fetch,
    ));
  it('a web page instead of a model', () =>
    expectLoadError(
      { kind: 'url', url: 'http://example.test/viewer' },
      /viewer: the server returned a web page \(HTML\), not a model/,
      (async () =>
        new Response('<!doctype html>', { status: 200, headers: { 'content-type': 'text/html' } })) as typeof fetch,
    ));
  it('network or CORS failure for a URL', () =>
    expectLoadError(
      { kind: 'url', url: 'http://other.test/rock.glb' },
      /rock\.glb: could not be downloaded: .*CORS/,
      (async () => {
        throw new TypeError('Failed to fetch');
      }) as typeof fetch,
    ));
});
