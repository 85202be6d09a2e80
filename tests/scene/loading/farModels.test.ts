import { createHash } from 'node:crypto';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { type Mesh, Vector3 } from 'three';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { describe, expect, it } from 'vitest';
import { loadModelFile } from '../../../src/cli/loadModelFile';
import { chooseOffset, modelToFile, type Vec3 } from '../../../src/core/georef/modelFrame';
import { type LoadedModel, loadModel, type ModelSource } from '../../../src/scene/loading/loadModel';
import { bytesOf, cubeArrays, cubeObj, cubePlyAscii } from '../../helpers/fixtures';
import { buildGltf } from '../../helpers/glb';
import { type Float64Mesh, meshToObj, meshToPlyAscii, meshToPlyBinaryDouble, terrainGrid } from '../../helpers/meshes';
import { nodeServices } from '../../helpers/nodeServices';

const UTM: [number, number, number] = [500_000, 5_000_000, 300];
const load = (source: ModelSource) => loadModel(source, nodeServices());
const bytes = (name: string, data: ArrayBuffer | string, companions?: Map<string, Blob>): ModelSource => ({
  kind: 'bytes',
  name,
  bytes: typeof data === 'string' ? bytesOf(data) : data,
  companions,
});

/** Every vertex of the model in model space, float64 (mesh matrices applied in float64). */
function modelVertices(model: LoadedModel): number[][] {
  const out: number[][] = [];
  const v = new Vector3();
  model.root.updateMatrixWorld(true);
  for (const mesh of model.meshes) {
    const position = mesh.geometry.getAttribute('position');
    for (let i = 0; i < position.count; i++) {
      v.fromBufferAttribute(position, i).applyMatrix4(mesh.matrixWorld);
      out.push([v.x, v.y, v.z]);
    }
  }
  return out;
}

/**
 * The largest distance from a model vertex, taken to file space with the frame, to the nearest vertex of
 * the file; and whether every file vertex was reached.
 */
function fileSpaceError(model: LoadedModel, file: Float64Mesh): { maxError: number; allReached: boolean } {
  const reached = new Set<number>();
  let maxError = 0;
  const p = [0, 0, 0];
  for (const [x, y, z] of modelVertices(model)) {
    modelToFile(model.frame, x, y, z, p);
    let best = Infinity;
    let bestIndex = -1;
    for (let k = 0; k < file.positions.length; k += 3) {
      const d = Math.hypot(p[0] - file.positions[k], p[1] - file.positions[k + 1], p[2] - file.positions[k + 2]);
      if (d < best) {
        best = d;
        bestIndex = k / 3;
      }
    }
    maxError = Math.max(maxError, best);
    reached.add(bestIndex);
  }
  return { maxError, allReached: reached.size === file.positions.length / 3 };
}

function expectedOffset(mesh: Float64Mesh): Vec3 {
  const min = [0, 1, 2].map((a) => Math.min(...mesh.positions.filter((_, i) => i % 3 === a)));
  const max = [0, 1, 2].map((a) => Math.max(...mesh.positions.filter((_, i) => i % 3 === a)));
  return chooseOffset(min as unknown as Vec3, max as unknown as Vec3);
}

describe('OBJ and PLY at UTM coordinates keep millimetres', () => {
  const grid = terrainGrid(UTM);

  it('the fixture needs it: through float32, its coordinates move by decimetres', () => {
    expect(grid.index.length / 3).toBe(288);
    let loss = 0;
    for (const c of grid.positions) loss = Math.max(loss, Math.abs(Math.fround(c) - c));
    expect(loss).toBeGreaterThan(0.1);
    // three's OBJLoader alone (the float32 path this replaces) loses as much. It un-indexes: output
    // vertex k is the file's vertex index[k].
    const plain = new OBJLoader().parse(meshToObj(grid)).children[0] as Mesh;
    const stored = plain.geometry.getAttribute('position').array;
    let objLoss = 0;
    for (let k = 0; k < grid.index.length; k++) {
      for (const a of [0, 1, 2]) {
        objLoss = Math.max(objLoss, Math.abs(stored[3 * k + a] - grid.positions[3 * grid.index[k] + a]));
      }
    }
    expect(objLoss).toBeGreaterThan(0.1);
  });

  const cases: [string, () => ModelSource][] = [
    ['OBJ', () => bytes('utm.obj', meshToObj(grid))],
    ['ASCII PLY (property float)', () => bytes('utm.ply', meshToPlyAscii(grid, 'float'))],
    ['ASCII PLY (property double)', () => bytes('utm.ply', meshToPlyAscii(grid, 'double'))],
    ['binary PLY (property double)', () => bytes('utm.ply', meshToPlyBinaryDouble(grid))],
  ];
  for (const [kind, source] of cases) {
    it(`${kind}: subtracts a rounded offset and keeps every vertex within 1 mm of the file`, async () => {
      const model = await load(source());
      expect(model.frame.offset).toEqual([500_000, 5_000_000, 0]);
      expect(model.frame.offset).toEqual(expectedOffset(grid));
      expect(model.frame.up).toBe('z');
      expect(model.frame.georeference).toBeNull();
      // Model space is near the origin, where float32 holds sub-millimetre steps.
      for (const axis of [0, 1, 2]) {
        expect(Math.abs(model.bounds.min[axis])).toBeLessThan(1000);
        expect(Math.abs(model.bounds.max[axis])).toBeLessThan(1000);
      }
      const { maxError, allReached } = fileSpaceError(model, grid);
      expect(allReached).toBe(true);
      expect(maxError).toBeLessThan(1e-3);
    });
  }

  it('the command line loads the same way (Node services, a file on disk)', async () => {
    const folder = mkdtempSync(join(tmpdir(), 'd2v-far-'));
    try {
      const path = join(folder, 'utm.ply');
      writeFileSync(path, meshToPlyAscii(grid, 'float'));
      const { model } = await loadModelFile(path);
      expect(model.frame.offset).toEqual([500_000, 5_000_000, 0]);
      expect(fileSpaceError(model, grid).maxError).toBeLessThan(1e-3);
    } finally {
      rmSync(folder, { recursive: true, force: true });
    }
  });

  it('models near the origin keep a zero offset and their own coordinates', async () => {
    for (const source of [bytes('cube.obj', cubeObj({ scale: 2 })), bytes('cube.ply', cubePlyAscii())]) {
      const model = await load(source);
      expect(model.frame).toEqual({ offset: [0, 0, 0], up: 'z', georeference: null });
      expect(model.bounds.min).toEqual([0, 0, 0]);
    }
    // 99 km from the origin is still within the threshold: loaded as it is.
    const near = terrainGrid([99_000, -99_000, 0]);
    const model = await load(bytes('near.obj', meshToObj(near)));
    expect(model.frame.offset).toEqual([0, 0, 0]);
  });

  it('gives the generated rock a Y-up frame without an offset', async () => {
    const model = await load({ kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.1, textureSize: 0 } });
    expect(model.frame).toEqual({ offset: [0, 0, 0], up: 'y', georeference: null });
  });
});

describe('glTF placed far away by its nodes', () => {
  it('re-centres the scene so model space stays near the origin, and keeps the offset', async () => {
    const { positions, index } = cubeArrays();
    // Y-up: east 500 km, up 300 m, north 5,000 km (−z), plus a sub-metre part float32 would round away.
    const translation: [number, number, number] = [500_000.1234, 300.5, -5_000_000.4321];
    const { json, bin } = buildGltf([{ positions, index, translation }]);
    (json.buffers as { uri?: string }[])[0].uri = 'far.bin';
    const model = await load(
      bytes('far.gltf', JSON.stringify(json), new Map([['far.bin', new Blob([bin as Uint8Array<ArrayBuffer>])]])),
    );
    expect(model.frame.up).toBe('y');
    expect(model.frame.offset).toEqual([500_000, 0, -5_000_000]);
    for (const axis of [0, 1, 2]) expect(Math.abs(model.bounds.min[axis])).toBeLessThan(1000);
    // File space = model space + offset, to well under a millimetre.
    const p = [0, 0, 0];
    modelToFile(model.frame, model.bounds.min[0], model.bounds.min[1], model.bounds.min[2], p);
    for (const axis of [0, 1, 2]) expect(Math.abs(p[axis] - translation[axis])).toBeLessThan(1e-6);
    // What that buys: model-space coordinates survive the float32 of the paint engine and the GPU.
    const [x, , z] = modelVertices(model)[0];
    expect(Math.abs(Math.fround(x) - x)).toBeLessThan(1e-6);
    expect(Math.abs(Math.fround(z) - z)).toBeLessThan(1e-6);
    expect(Math.abs(Math.fround(translation[2]) - translation[2])).toBeGreaterThan(0.05);
  });
});

describe('contentHash', () => {
  const sha256 = (data: ArrayBuffer | string) =>
    createHash('sha256')
      .update(typeof data === 'string' ? data : new Uint8Array(data))
      .digest('hex');

  it('is the SHA-256 of the main file bytes, for every format', async () => {
    const obj = cubeObj();
    expect((await load(bytes('cube.obj', obj))).contentHash).toBe(sha256(obj));
    const ply = meshToPlyBinaryDouble(terrainGrid(UTM));
    expect((await load(bytes('utm.ply', ply))).contentHash).toBe(sha256(ply));
    const { json, bin } = buildGltf([cubeArrays()]);
    (json.buffers as { uri?: string }[])[0].uri = 'cube.bin';
    const text = JSON.stringify(json);
    const model = await load(
      bytes('cube.gltf', text, new Map([['cube.bin', new Blob([bin as Uint8Array<ArrayBuffer>])]])),
    );
    // The main file only: companion buffers are not part of it.
    expect(model.contentHash).toBe(sha256(text));
    expect(model.contentHash).toMatch(/^[0-9a-f]{64}$/);
  });

  it('names the generated rock by its options', async () => {
    const rock = (options: Record<string, number | undefined>) =>
      load({ kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.1, textureSize: 0, ...options } }).then(
        (m) => m.contentHash,
      );
    const a = await rock({ seed: 3 });
    expect(a).toMatch(/^[0-9a-f]{64}$/);
    expect(await rock({ seed: 3, widthM: undefined })).toBe(a);
    expect(await rock({ seed: 4 })).not.toBe(a);
  });
});
