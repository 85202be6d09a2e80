import { DoubleSide, Ray, Raycaster, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { createRandom } from '../../src/core/math/random';
import { loadModel, type ModelLoaderServices, type ModelSource } from '../../src/scene/loading/loadModel';
import { SurfaceHit, SurfacePicker } from '../../src/scene/picking/SurfacePicker';
import { MAX_ATLAS_TRIANGLES, prepareSurfaces } from '../../src/workers/surfaceJob';
import { bytesOf, cubeObj, cubePlyAscii } from '../helpers/fixtures';
import { buildGlb, buildGltf } from '../helpers/glb';
import { icosphere, meshToObj, withDegenerateTriangles } from '../helpers/meshes';
import { nodeServices } from '../helpers/nodeServices';

const bytes = (name: string, text: string): ModelSource => ({ kind: 'bytes', name, bytes: bytesOf(text) });

/** Seeded rays from outside the unit-ish sphere towards points near its centre. */
function rays(seed: number, count: number): Ray[] {
  const random = createRandom(seed);
  return Array.from({ length: count }, () => {
    const origin = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).normalize().multiplyScalar(3);
    const target = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).multiplyScalar(0.5);
    return new Ray(origin, target.sub(origin).normalize());
  });
}

describe('loadModel: meshes without texture coordinates get a UV atlas', () => {
  it('loads an OBJ without UVs with a uv attribute, the same triangles, a valid BVH and a warning', async () => {
    const sphere = icosphere(3);
    const progress: number[] = [];
    const model = await loadModel(bytes('sphere.obj', meshToObj(sphere)), nodeServices(), (stage, f) => {
      if (stage === 'surface') progress.push(f);
    });
    expect(model.triangleCount).toBe(sphere.index.length / 3);
    const mesh = model.meshes[0];
    const geometry = mesh.geometry;
    const uv = geometry.getAttribute('uv');
    expect(uv).toBeTruthy();
    expect(uv.count).toBe(geometry.getAttribute('position').count);
    expect(geometry.getAttribute('normal').count).toBe(uv.count);
    expect(geometry.index!.count).toBe(sphere.index.length);
    for (let i = 0; i < uv.count; i++) {
      expect(uv.getX(i)).toBeGreaterThanOrEqual(0);
      expect(uv.getY(i)).toBeLessThanOrEqual(1);
    }
    expect(model.vertexCount).toBe(geometry.getAttribute('position').count);
    expect(model.warnings.join('\n')).toMatch(
      /sphere\.obj has no texture coordinates: generated a UV atlas \(\d+ charts\) so it can be painted\./,
    );
    expect(progress.at(-1)).toBe(1);
    for (let i = 1; i < progress.length; i++) expect(progress[i]).toBeGreaterThanOrEqual(progress[i - 1]);

    // The BVH was built on the new vertices: the picker agrees with three's brute-force raycast,
    // and every hit has a UV inside the atlas.
    (mesh.material as { side: number }).side = DoubleSide;
    const picker = new SurfacePicker(model.meshes, model.root);
    const hit = new SurfaceHit();
    let hits = 0;
    for (const ray of rays(3, 100)) {
      const expected = new Raycaster(ray.origin.clone(), ray.direction.clone()).intersectObject(mesh, false)[0];
      expect(picker.pick(ray, hit)).toBe(Boolean(expected));
      if (!expected) continue;
      hits++;
      expect(hit.faceIndex).toBe(expected.faceIndex);
      expect(hit.uv.distanceTo(expected.uv!)).toBeLessThan(1e-6);
      expect(hit.uv.x).toBeGreaterThanOrEqual(0);
      expect(hit.uv.x).toBeLessThanOrEqual(1);
      expect(hit.uv.y).toBeGreaterThanOrEqual(0);
      expect(hit.uv.y).toBeLessThanOrEqual(1);
    }
    expect(hits).toBeGreaterThan(80);
  });

  it('remaps every vertex attribute: colours and positions of a PLY follow their vertices', async () => {
    const model = await loadModel(bytes('cube.ply', cubePlyAscii({ colors: true })), nodeServices());
    const g = model.meshes[0].geometry;
    expect(g.getAttribute('uv')).toBeTruthy();
    const position = g.getAttribute('position');
    const color = g.getAttribute('color');
    expect(color.count).toBe(position.count);
    expect(position.count).toBeGreaterThan(8);
    // The fixture's colour of corner i is ((i·30) mod 256, 128, 64), sRGB → linear on loading.
    const reference = await loadModel(bytes('cube.ply', cubePlyAscii({ colors: true })), {
      ...nodeServices(),
      prepareSurfaces: async (meshes, onProgress) =>
        prepareSurfaces(
          meshes.map((m) => ({ ...m, needsUVs: false })),
          onProgress,
        ),
    });
    const rp = reference.meshes[0].geometry.getAttribute('position');
    const rc = reference.meshes[0].geometry.getAttribute('color');
    for (let v = 0; v < position.count; v++) {
      let match = -1;
      for (let r = 0; r < rp.count; r++)
        if (rp.getX(r) === position.getX(v) && rp.getY(r) === position.getY(v) && rp.getZ(r) === position.getZ(v))
          match = r;
      expect(match).toBeGreaterThanOrEqual(0);
      for (let k = 0; k < 3; k++) expect(color.getComponent(v, k)).toBe(rc.getComponent(match, k));
    }
    // Normals computed on the original mesh, not per chart: copies of a vertex share one normal.
    const normal = g.getAttribute('normal');
    for (let v = 0; v < position.count; v++) {
      for (let w = v + 1; w < position.count; w++) {
        if (position.getX(v) !== position.getX(w) || position.getY(v) !== position.getY(w)) continue;
        if (position.getZ(v) !== position.getZ(w)) continue;
        for (let k = 0; k < 3; k++) expect(normal.getComponent(v, k)).toBe(normal.getComponent(w, k));
      }
    }
    expect(reference.meshes[0].geometry.getAttribute('uv')).toBeUndefined();
  });

  it("keeps a GLB's own normals, remapped to the split vertices", async () => {
    const sphere = icosphere(2);
    // Deliberately not the surface normals: they must come through unchanged, not be recomputed.
    const normals = new Float32Array(sphere.positions.length);
    for (let v = 0; v < normals.length / 3; v++) normals.set([Math.sin(v), Math.cos(v), 0], 3 * v);
    const glb = buildGlb([{ positions: sphere.positions, index: sphere.index, normals }]);
    const model = await loadModel({ kind: 'bytes', name: 'sphere.glb', bytes: glb }, nodeServices());
    const g = model.meshes[0].geometry;
    expect(g.getAttribute('uv')).toBeTruthy();
    const position = g.getAttribute('position');
    const normal = g.getAttribute('normal');
    expect(position.count).toBeGreaterThan(sphere.positions.length / 3);
    const original = new Map<string, number>();
    for (let v = 0; v < sphere.positions.length / 3; v++)
      original.set(sphere.positions.subarray(3 * v, 3 * v + 3).join(), v);
    for (let v = 0; v < position.count; v++) {
      const o = original.get([position.getX(v), position.getY(v), position.getZ(v)].join());
      expect(o).toBeDefined();
      for (let k = 0; k < 3; k++) expect(normal.getComponent(v, k)).toBe(normals[3 * o! + k]);
    }
  });

  it('gives a geometry shared by two nodes one atlas', async () => {
    const sphere = icosphere(2);
    const { json, bin } = buildGltf([{ positions: sphere.positions, index: sphere.index }]);
    const nodes = json.nodes as { mesh: number; translation?: number[] }[];
    nodes.push({ mesh: 0, translation: [5, 0, 0] });
    (json.scenes as { nodes: number[] }[])[0].nodes.push(nodes.length - 1);
    (json.buffers as { uri?: string }[])[0].uri = 'shared.bin';
    const companions = new Map([['shared.bin', new Blob([bin as Uint8Array<ArrayBuffer>])]]);
    const model = await loadModel(
      { kind: 'bytes', name: 'shared.gltf', bytes: bytesOf(JSON.stringify(json)), companions },
      nodeServices(),
    );
    expect(model.meshes).toHaveLength(2);
    const [a, b] = model.meshes;
    expect(a.geometry).toBe(b.geometry);
    expect(model.triangleCount).toBe((2 * sphere.index.length) / 3);
    const g = a.geometry;
    expect(g.getAttribute('uv').count).toBe(g.getAttribute('position').count);
    expect(g.index!.count).toBe(sphere.index.length);
    for (const m of model.meshes) (m.material as { side: number }).side = DoubleSide;
    const picker = new SurfacePicker(model.meshes, model.root);
    const hit = new SurfaceHit();
    expect(picker.pick(new Ray(new Vector3(5, 0, 4), new Vector3(0, 0, -1)), hit)).toBe(true);
    expect(hit.meshIndex).toBe(1);
    expect(hit.uv.x).toBeGreaterThan(0);
  });

  it('keeps degenerate triangles and their warning', async () => {
    const mesh = withDegenerateTriangles(icosphere(2), 11);
    const model = await loadModel(bytes('scan.obj', meshToObj(mesh)), nodeServices());
    expect(model.triangleCount).toBe(mesh.index.length / 3);
    expect(model.degenerateTriangleCount).toBe(mesh.degenerate.size);
    expect(model.meshes[0].geometry.getAttribute('uv')).toBeTruthy();
    expect(model.warnings.join('\n')).toMatch(/degenerate/);
    expect(model.warnings.join('\n')).toMatch(/generated a UV atlas/);
  });

  it('leaves meshes that have UVs exactly as they were', async () => {
    const mtl = new Map([['cube.mtl', new Blob(['newmtl rock\nKd 0.8 0.2 0.1\n'])]]);
    const source: ModelSource = {
      kind: 'bytes',
      name: 'cube.obj',
      bytes: bytesOf(cubeObj({ mtllib: 'cube.mtl' })),
      companions: mtl,
    };
    const model = await loadModel(source, nodeServices());
    const uv = model.meshes[0].geometry.getAttribute('uv');
    expect(uv.count).toBe(36);
    expect(model.meshes[0].geometry.getAttribute('position').count).toBe(36);
    expect(model.warnings).toEqual([]);
  });

  it('loads a model without an atlas, with a warning, when none can be made', async () => {
    const services: ModelLoaderServices = {
      ...nodeServices(),
      prepareSurfaces: async (meshes, onProgress) => {
        const prepared = prepareSurfaces(
          meshes.map((m) => ({ ...m, needsUVs: false })),
          onProgress,
        );
        for (const m of prepared.meshes) m.uvAtlasSkipped = 'generating a UV atlas failed (test)';
        return prepared;
      },
    };
    const model = await loadModel(bytes('cube.obj', cubeObj()), services);
    expect(model.triangleCount).toBe(12);
    expect(model.meshes[0].geometry.getAttribute('uv')).toBeUndefined();
    expect(model.warnings.join('\n')).toMatch(
      /cube\.obj has no texture coordinates and no UV atlas could be made: .*test.*cannot be painted/,
    );
  });
});

describe('prepareSurfaces: UV atlas step', () => {
  it(`skips the atlas above ${MAX_ATLAS_TRIANGLES.toLocaleString('en-US')} triangles and still builds the BVH`, () => {
    const n = Math.ceil(Math.sqrt(MAX_ATLAS_TRIANGLES / 2)) + 2;
    const positions = new Float32Array(3 * n * n);
    for (let y = 0; y < n; y++) for (let x = 0; x < n; x++) positions.set([x, y, 0], 3 * (y * n + x));
    const index = new Uint32Array(6 * (n - 1) * (n - 1));
    let c = 0;
    for (let y = 0; y + 1 < n; y++)
      for (let x = 0; x + 1 < n; x++) {
        const v = y * n + x;
        index.set([v, v + 1, v + n + 1, v, v + n + 1, v + n], c);
        c += 6;
      }
    expect(index.length / 3).toBeGreaterThan(MAX_ATLAS_TRIANGLES);
    const result = prepareSurfaces([{ positions, index, groups: [], matrix: identity(), needsUVs: true }]);
    const r = result.meshes[0];
    expect(r.uvAtlas).toBeNull();
    expect(r.uvAtlasSkipped).toMatch(/more than the 250,000/);
    expect(r.bvh).toBeTruthy();
    expect(r.positions).toBe(positions);
  });

  it('builds the BVH on the split vertices and returns the atlas', () => {
    const sphere = icosphere(2);
    const result = prepareSurfaces([
      { positions: sphere.positions, index: sphere.index, groups: [], matrix: identity(), needsUVs: true },
    ]);
    const r = result.meshes[0];
    expect(r.uvAtlas).toBeTruthy();
    const atlas = r.uvAtlas!;
    expect(r.positions.length).toBe(3 * atlas.vertexMap.length);
    expect(atlas.uvs.length).toBe(2 * atlas.vertexMap.length);
    expect(r.bvh!.index!.length).toBe(sphere.index.length);
    let maxIndex = 0;
    for (const v of r.bvh!.index!) maxIndex = Math.max(maxIndex, v);
    expect(maxIndex).toBe(atlas.vertexMap.length - 1);
    for (let v = 0; v < atlas.vertexMap.length; v++)
      for (let k = 0; k < 3; k++) expect(r.positions[3 * v + k]).toBe(sphere.positions[3 * atlas.vertexMap[v] + k]);
    expect(atlas.chartCount).toBeGreaterThan(0);
  });
});

function identity(): number[] {
  return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
}
