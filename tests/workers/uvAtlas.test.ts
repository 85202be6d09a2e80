import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { parseMeshFile } from '../../src/scene/loading/parseMeshFile';
import { generateUVAtlas, type UVAtlasResult } from '../../src/workers/uvAtlas';
import { type IndexedMesh, icosphere, withDegenerateTriangles } from '../helpers/meshes';
import { requireSharedModel } from '../helpers/sharedModels';

/** Every triangle keeps its place and its corners: the new vertices map back to the same input vertices. */
function expectSameTriangles(positions: Float32Array, index: ArrayLike<number> | null, atlas: UVAtlasResult) {
  const cornerCount = index ? index.length : positions.length / 3;
  expect(atlas.index.length).toBe(cornerCount);
  let mismatches = 0;
  for (let c = 0; c < cornerCount; c++) {
    const original = index ? index[c] : c;
    const mapped = atlas.vertexMap[atlas.index[c]];
    if (mapped !== original) mismatches++;
    for (let i = 0; i < 3; i++) if (positions[3 * mapped + i] !== positions[3 * original + i]) mismatches++;
  }
  expect(mismatches).toBe(0);
  expect(atlas.uvs.length).toBe(2 * atlas.vertexMap.length);
  let maxIndex = 0;
  for (const v of atlas.index) maxIndex = Math.max(maxIndex, v);
  expect(maxIndex).toBeLessThan(atlas.vertexMap.length);
}

function expectUVsInUnitSquare(atlas: UVAtlasResult) {
  let outside = 0;
  for (const x of atlas.uvs) if (!(x >= 0 && x <= 1)) outside++;
  expect(outside).toBe(0);
}

function area3(p: Float32Array, a: number, b: number, c: number): number {
  const e1 = [0, 1, 2].map((i) => p[3 * b + i] - p[3 * a + i]);
  const e2 = [0, 1, 2].map((i) => p[3 * c + i] - p[3 * a + i]);
  return Math.hypot(e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]) / 2;
}

function areaUV(uv: Float32Array, a: number, b: number, c: number): number {
  return (
    Math.abs(
      (uv[2 * b] - uv[2 * a]) * (uv[2 * c + 1] - uv[2 * a + 1]) -
        (uv[2 * c] - uv[2 * a]) * (uv[2 * b + 1] - uv[2 * a + 1]),
    ) / 2
  );
}

/**
 * Chart of each triangle, found independently of the wrapper: triangles sharing a corner that
 * has the same position and the same UV are in one chart.
 */
function chartsOf(positions: Float32Array, atlas: UVAtlasResult): Int32Array {
  const triangleCount = atlas.index.length / 3;
  const parent = Int32Array.from({ length: triangleCount }, (_, i) => i);
  const find = (x: number): number => {
    while (parent[x] !== x) x = parent[x];
    return x;
  };
  const owner = new Map<string, number>();
  for (let t = 0; t < triangleCount; t++) {
    for (let k = 0; k < 3; k++) {
      const o = atlas.index[3 * t + k];
      const v = atlas.vertexMap[o];
      const key = `${positions[3 * v]},${positions[3 * v + 1]},${positions[3 * v + 2]}|${atlas.uvs[2 * o]},${atlas.uvs[2 * o + 1]}`;
      const other = owner.get(key);
      if (other === undefined) owner.set(key, t);
      else parent[find(t)] = find(other);
    }
  }
  return Int32Array.from({ length: triangleCount }, (_, t) => find(t));
}

/** Rasterizes the UV triangles (texel centres) and counts texels covered by two different charts. */
function overlapFraction(
  positions: Float32Array,
  atlas: UVAtlasResult,
  size: number,
): { overlap: number; covered: number } {
  const chart = chartsOf(positions, atlas);
  const owner = new Int32Array(size * size).fill(-1);
  let covered = 0;
  let overlapping = 0;
  const uv = atlas.uvs;
  for (let t = 0; t < chart.length; t++) {
    const [a, b, c] = atlas.index.subarray(3 * t, 3 * t + 3);
    const ax = uv[2 * a] * size;
    const ay = uv[2 * a + 1] * size;
    const bx = uv[2 * b] * size;
    const by = uv[2 * b + 1] * size;
    const cx = uv[2 * c] * size;
    const cy = uv[2 * c + 1] * size;
    const d = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    if (d === 0) continue;
    const x0 = Math.max(0, Math.floor(Math.min(ax, bx, cx)));
    const x1 = Math.min(size - 1, Math.ceil(Math.max(ax, bx, cx)));
    const y0 = Math.max(0, Math.floor(Math.min(ay, by, cy)));
    const y1 = Math.min(size - 1, Math.ceil(Math.max(ay, by, cy)));
    for (let y = y0; y <= y1; y++) {
      for (let x = x0; x <= x1; x++) {
        const px = x + 0.5;
        const py = y + 0.5;
        const w0 = ((bx - px) * (cy - py) - (cx - px) * (by - py)) / d;
        const w1 = ((cx - px) * (ay - py) - (ax - px) * (cy - py)) / d;
        const w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const i = y * size + x;
        if (owner[i] < 0) {
          owner[i] = chart[t];
          covered++;
        } else if (owner[i] !== chart[t]) overlapping++;
      }
    }
  }
  return { overlap: overlapping / Math.max(1, covered), covered: covered / (size * size) };
}

/** UV area ÷ 3D area per non-degenerate triangle, normalized by the whole mesh's ratio: 5th and 95th percentiles. */
function areaRatioPercentiles(positions: Float32Array, index: ArrayLike<number> | null, atlas: UVAtlasResult) {
  const ratios: number[] = [];
  let total3 = 0;
  let totalUV = 0;
  for (let t = 0; t < atlas.index.length / 3; t++) {
    const corner = (k: number) => (index ? index[3 * t + k] : 3 * t + k);
    const a3 = area3(positions, corner(0), corner(1), corner(2));
    if (!(a3 > 0)) continue;
    const auv = areaUV(atlas.uvs, atlas.index[3 * t], atlas.index[3 * t + 1], atlas.index[3 * t + 2]);
    ratios.push(auv / a3);
    total3 += a3;
    totalUV += auv;
  }
  const mean = totalUV / total3;
  ratios.sort((a, b) => a - b);
  const at = (q: number) => ratios[Math.floor(q * (ratios.length - 1))] / mean;
  return { p5: at(0.05), p95: at(0.95) };
}

function expectGoodAtlas(mesh: { positions: Float32Array; index: ArrayLike<number> | null }, atlas: UVAtlasResult) {
  expectSameTriangles(mesh.positions, mesh.index, atlas);
  expectUVsInUnitSquare(atlas);
  const { overlap, covered } = overlapFraction(mesh.positions, atlas, 512);
  expect(overlap).toBeLessThan(1e-3);
  // A usable atlas fills a fair share of the square.
  expect(covered).toBeGreaterThan(0.3);
  const { p5, p95 } = areaRatioPercentiles(mesh.positions, mesh.index, atlas);
  expect(p95 / p5).toBeLessThan(4);
  expect(atlas.fallbackTriangleCount).toBe(0);
  return { overlap, covered, p5, p95 };
}

describe('generateUVAtlas', () => {
  it('charts a sphere: triangles kept in order, UVs in [0, 1], no overlaps, near-uniform texel density', () => {
    const sphere = icosphere(4);
    const progress: number[] = [];
    const atlas = generateUVAtlas(sphere.positions, sphere.index, { onProgress: (f) => progress.push(f) });
    const quality = expectGoodAtlas(sphere, atlas);
    expect(atlas.chartCount).toBeGreaterThan(1);
    expect(atlas.atlasWidth).toBe(2048);
    expect(atlas.atlasHeight).toBe(2048);
    // Seams split vertices, but not wildly.
    const inputVertices = sphere.positions.length / 3;
    expect(atlas.vertexMap.length).toBeGreaterThanOrEqual(inputVertices);
    expect(atlas.vertexMap.length).toBeLessThan(1.5 * inputVertices);
    expect(progress.length).toBeGreaterThan(1);
    expect(progress.at(-1)).toBe(1);
    console.info(
      `sphere ${sphere.index.length / 3} triangles: ${atlas.chartCount} charts, ${atlas.vertexMap.length} vertices (from ${inputVertices}), ` +
        `covered ${(quality.covered * 100).toFixed(0)} %, area ratio p5 ${quality.p5.toFixed(2)} p95 ${quality.p95.toFixed(2)}`,
    );
  });

  it('charts a triangle soup (as OBJ arrives) the same way, one output vertex per corner at most', () => {
    const sphere = icosphere(3);
    const soup = new Float32Array(sphere.index.length * 3);
    sphere.index.forEach((v, c) => {
      soup.set(sphere.positions.subarray(3 * v, 3 * v + 3), 3 * c);
    });
    const atlas = generateUVAtlas(soup, null);
    expectGoodAtlas({ positions: soup, index: null }, atlas);
    // Welding lets charts span many triangles instead of one triangle each.
    expect(atlas.chartCount).toBeLessThan(sphere.index.length / 3 / 20);
    expect(atlas.vertexMap.length).toBe(sphere.index.length);
  });

  it('survives degenerate triangles: they keep their place and get zero-area UVs', () => {
    const mesh = withDegenerateTriangles(icosphere(3));
    expect(mesh.degenerate.size).toBeGreaterThan(20);
    const atlas = generateUVAtlas(mesh.positions, mesh.index);
    expect(atlas.degenerateTriangleCount).toBe(mesh.degenerate.size);
    expectGoodAtlas(mesh, atlas);
    for (const t of mesh.degenerate) {
      expect(areaUV(atlas.uvs, atlas.index[3 * t], atlas.index[3 * t + 1], atlas.index[3 * t + 2])).toBe(0);
    }
  });

  it('accepts 16-bit indices, and indices past 65,535 (xatlas-web itself reads 16-bit ones)', () => {
    const sphere = icosphere(3);
    const atlas16 = generateUVAtlas(sphere.positions, Uint16Array.from(sphere.index));
    expectSameTriangles(sphere.positions, sphere.index, atlas16);
    // 70,000 unused vertices first: every index the triangles use is above 65,535.
    const offset = 70_000;
    const positions = new Float32Array(3 * offset + sphere.positions.length).fill(5);
    positions.set(sphere.positions, 3 * offset);
    const far = { positions, index: sphere.index.map((v) => v + offset) };
    const atlas = generateUVAtlas(far.positions, far.index);
    expectGoodAtlas(far, atlas);
    // Unused input vertices are not part of the output.
    expect(atlas.vertexMap.length).toBeLessThan(1.5 * (sphere.positions.length / 3));
  });

  it('charts the Stanford bunny (69,451 triangles) from the shared scans', async (ctx) => {
    const path = requireSharedModel(ctx, 'stanford-bunny/stanford-bunny.obj');
    const bytes = readFileSync(path);
    const parsed = parseMeshFile('obj', bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength));
    const mesh: IndexedMesh | { positions: Float32Array; index: null } = {
      positions: parsed.meshes[0].positions,
      index: null,
    };
    const started = performance.now();
    const atlas = generateUVAtlas(mesh.positions, mesh.index);
    const ms = performance.now() - started;
    expect(atlas.index.length / 3).toBe(69451);
    const quality = expectGoodAtlas(mesh, atlas);
    console.info(
      `bunny 69,451 triangles: atlas in ${ms.toFixed(0)} ms, ${atlas.chartCount} charts, ${atlas.vertexMap.length} vertices, ` +
        `covered ${(quality.covered * 100).toFixed(0)} %, area ratio p5 ${quality.p5.toFixed(2)} p95 ${quality.p95.toFixed(2)}`,
    );
  }, 120_000);
});
