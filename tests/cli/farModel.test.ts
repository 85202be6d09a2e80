import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { run } from '../../src/cli/main';
import { coordinateDecimals } from '../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import type { CsvStroke } from '../../src/core/csv/strokesCsvFormat';
import { columnsWithData, writeStrokesCsv } from '../../src/core/csv/writeStrokesCsv';
import type { MetricsReport } from '../../src/core/metrics/report';
import { type Float64Mesh, meshToObj, terrainGrid } from '../helpers/meshes';

/**
 * `draw2vector vectorize` and `metrics --model` on a model at UTM coordinates, which loads with an offset
 * (file space = model space + offset): the CSV's x, y, z are file space and must stay so. The commands run
 * in-process (`run`, what the built CLI calls), on the sources.
 */
const UTM: [number, number, number] = [500_000, 5_000_000, 300];
/** The freehand world columns: file coordinates plus this (a Z-up file, so one translation). */
const WORLD_SHIFT = [0.5, -0.25, 100];
const grid = terrainGrid(UTM);
const dir = mkdtempSync(join(tmpdir(), 'd2v-far-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

async function cli(...args: string[]): Promise<{ status: number; stdout: string; stderr: string }> {
  const out: string[] = [];
  const err: string[] = [];
  const status = await run(args, { out: (t) => out.push(t), err: (t) => err.push(t) });
  return { status, stdout: out.map((t) => `${t}\n`).join(''), stderr: err.map((t) => `${t}\n`).join('') };
}

/** The height of the float64 file mesh at file-space (x, y), by barycentric interpolation in plan view. */
function heightAt(mesh: Float64Mesh, x: number, y: number): number {
  const p = mesh.positions;
  for (let t = 0; t < mesh.index.length; t += 3) {
    const [a, b, c] = [3 * mesh.index[t], 3 * mesh.index[t + 1], 3 * mesh.index[t + 2]];
    // Relative to the first corner, so that UTM magnitudes do not cost precision.
    const [bx, by, cx, cy, px, py] = [
      p[b] - p[a],
      p[b + 1] - p[a + 1],
      p[c] - p[a],
      p[c + 1] - p[a + 1],
      x - p[a],
      y - p[a + 1],
    ];
    const det = bx * cy - by * cx;
    const u = (px * cy - py * cx) / det;
    const v = (bx * py - by * px) / det;
    if (u >= -1e-12 && v >= -1e-12 && u + v <= 1 + 1e-12) {
      return p[a + 2] + u * (p[b + 2] - p[a + 2]) + v * (p[c + 2] - p[a + 2]);
    }
  }
  throw new Error(`(${x}, ${y}) is off the grid`);
}

/** Distance from q to triangle abc (float64, all relative to a). */
function distanceToTriangle(q: number[], a: number[], b: number[], c: number[]): number {
  const sub = (u: number[], v: number[]) => [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
  const dot = (u: number[], v: number[]) => u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  const ab = sub(b, a);
  const ac = sub(c, a);
  const ap = sub(q, a);
  // Closest point by least squares on the plane, clamped to the triangle by checking the edges too.
  const d00 = dot(ab, ab);
  const d01 = dot(ab, ac);
  const d11 = dot(ac, ac);
  const d20 = dot(ap, ab);
  const d21 = dot(ap, ac);
  const den = d00 * d11 - d01 * d01;
  const v = (d11 * d20 - d01 * d21) / den;
  const w = (d00 * d21 - d01 * d20) / den;
  const toSegment = (s: number[], e: number[]) => {
    const se = sub(e, s);
    const t = Math.min(1, Math.max(0, dot(sub(q, s), se) / dot(se, se)));
    return Math.hypot(...sub(q, [s[0] + t * se[0], s[1] + t * se[1], s[2] + t * se[2]]));
  };
  if (v >= 0 && w >= 0 && v + w <= 1) {
    return Math.hypot(...sub(ap, [v * ab[0] + w * ac[0], v * ab[1] + w * ac[1], v * ab[2] + w * ac[2]]));
  }
  return Math.min(toSegment(a, b), toSegment(b, c), toSegment(c, a));
}

/** Distance from a file-space point to the float64 file mesh. */
function distanceToMesh(mesh: Float64Mesh, x: number, y: number, z: number): number {
  const p = mesh.positions;
  const corner = (i: number) => [p[3 * i] - x, p[3 * i + 1] - y, p[3 * i + 2] - z];
  let best = Infinity;
  for (let t = 0; t < mesh.index.length; t += 3) {
    const [a, b, c] = [corner(mesh.index[t]), corner(mesh.index[t + 1]), corner(mesh.index[t + 2])];
    best = Math.min(best, distanceToTriangle([0, 0, 0], a, b, c));
  }
  return best;
}

/** A stroke drawn from above on the grid: `n` points at local plan positions `at(s)`, s in 0..1. */
function strokeOnGrid(id: string, n: number, at: (s: number) => [number, number]): CsvStroke {
  const points = new Float64Array(3 * n);
  const rayOrigins = new Float64Array(3 * n);
  const rayDirections = new Float64Array(3 * n);
  const world = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const [lx, ly] = at(i / (n - 1));
    const x = UTM[0] + lx;
    const y = UTM[1] + ly;
    const z = heightAt(grid, x, y);
    points.set([x, y, z], 3 * i);
    rayOrigins.set([x, y, z + 10], 3 * i);
    rayDirections.set([0, 0, -1], 3 * i);
    world.set([x + WORLD_SHIFT[0], y + WORLD_SHIFT[1], z + WORLD_SHIFT[2]], 3 * i);
  }
  const t = Float64Array.from({ length: n }, (_, i) => i * 16.7);
  return {
    id,
    color: '#00aa55',
    layer: 'Faults',
    radius: 0.05,
    freehand: { points, normals: null, uvs: null, rayOrigins, rayDirections, t, pressure: null, world },
    vector: null,
  };
}

const strokes = [
  strokeOnGrid('trace', 90, (s) => [3 + 14 * s, 10 + 4 * Math.sin(5 * s) + 0.02 * Math.sin(60 * s)]),
  // Ends where it starts, so it is closed.
  strokeOnGrid('loop', 80, (s) => [10 + 4 * Math.cos(2 * Math.PI * s), 9 + 3 * Math.sin(2 * Math.PI * s)]),
];

/** What the loader subtracts from the far grid (its centre rounded to 1000 units). */
const OFFSET = [500_000, 5_000_000, 0];
const minusOffset = (p: Float64Array | null) => (p ? p.map((v, i) => v - OFFSET[i % 3]) : null);
/** The same grid and strokes with the offset taken off by hand: a near model, loaded as it is. */
const nearGrid: Float64Mesh = { positions: minusOffset(grid.positions)!, index: grid.index };
const nearStrokes: CsvStroke[] = strokes.map((s) => {
  const f = s.freehand!;
  return {
    ...s,
    freehand: {
      ...f,
      points: minusOffset(f.points)!,
      rayOrigins: minusOffset(f.rayOrigins),
      world: minusOffset(f.world),
    },
  };
});

interface Run {
  status: number;
  stdout: string;
  stderr: string;
}

/** Writes the model and strokes as `name`.obj / `name`-strokes.csv and vectorizes them into `name`-vector.csv. */
async function vectorizeScene(name: string, mesh: Float64Mesh, drawn: CsvStroke[]) {
  const model = join(dir, `${name}.obj`);
  const input = join(dir, `${name}-strokes.csv`);
  const output = join(dir, `${name}-vector.csv`);
  writeFileSync(model, meshToObj(mesh));
  // At the decimals the CLI writes for this model, so that the freehand rows come back identical.
  const decimals = coordinateDecimals((await loadModelFile(model)).diagonal);
  writeFileSync(input, writeStrokesCsv(drawn, { decimals, columns: columnsWithData(drawn) }));
  const run = await cli('vectorize', '--model', model, '--in', input, '--out', output);
  return { model, input, output, run };
}

describe('draw2vector on a model at UTM coordinates (loaded with an offset)', () => {
  let far: { model: string; input: string; output: string; run: Run };
  let near: { model: string; input: string; output: string; run: Run };

  beforeAll(async () => {
    far = await vectorizeScene('terrain', grid, strokes);
    near = await vectorizeScene('terrain-near', nearGrid, nearStrokes);
  }, 60_000);

  it('the fixture needs it: the far model loads with an offset, the near one without; strokes on the mesh', async () => {
    expect((await loadModelFile(far.model)).model.frame.offset).toEqual(OFFSET);
    expect((await loadModelFile(near.model)).model.frame.offset).toEqual([0, 0, 0]);
    for (const s of strokes) {
      const p = s.freehand!.points;
      for (let i = 0; i < p.length; i += 3) expect(distanceToMesh(grid, p[i], p[i + 1], p[i + 2])).toBeLessThan(1e-6);
    }
  });

  it('vectorize: keys and curve on the surface in file space, freehand rows unchanged', () => {
    expect(far.run.stderr).toBe('');
    expect(far.run.status).toBe(0);
    expect(far.run.stdout).toMatch(/^trace +90 +\d+ +\d+ +no /m);
    expect(far.run.stdout).toMatch(/^loop +80 +\d+ +\d+ +yes /m);
    const written = parseStrokesCsv(readFileSync(far.output, 'utf8'), far.output).strokes;
    const given = parseStrokesCsv(readFileSync(far.input, 'utf8'), far.input).strokes;
    for (const original of strokes) {
      const s = written.get(original.id)!;
      expect(s.freehand).toEqual(given.get(original.id)!.freehand);
      const v = s.vector!;
      expect(v.keys.length).toBeGreaterThanOrEqual(6);
      expect(v.keys.length).toBeLessThan(original.freehand!.points.length);
      for (const points of [v.keys, v.curve]) {
        for (let i = 0; i < points.length; i += 3) {
          const [x, y, z] = [points[i], points[i + 1], points[i + 2]];
          expect(distanceToMesh(grid, x, y, z)).toBeLessThan(1e-3);
          // And by the strokes, not anywhere on the surface.
          expect(Math.hypot(x - UTM[0] - 10, y - UTM[1] - 9.5)).toBeLessThan(8);
        }
      }
      // The world columns follow the keys with the freehand rows' translation.
      for (const [points, world] of [
        [v.keys, v.keyWorld!],
        [v.curve, v.curveWorld!],
      ]) {
        expect(world.length).toBe(points.length);
        for (let i = 0; i < points.length; i++) {
          expect(Math.abs(world[i] - points[i] - WORLD_SHIFT[i % 3])).toBeLessThan(1e-3);
        }
      }
    }
  });

  it('vectorize: the same curves as the same model and strokes near the origin, moved by the offset', () => {
    expect(near.run.status).toBe(0);
    const farStrokes = parseStrokesCsv(readFileSync(far.output, 'utf8'), far.output).strokes;
    const nearOut = parseStrokesCsv(readFileSync(near.output, 'utf8'), near.output).strokes;
    for (const { id } of strokes) {
      const a = farStrokes.get(id)!.vector!;
      const b = nearOut.get(id)!.vector!;
      expect(a.closed).toBe(b.closed);
      for (const [p, q] of [
        [a.keys, b.keys],
        [a.curve, b.curve],
      ]) {
        expect(p.length).toBe(q.length);
        // Both written at the same decimals (1e-5 here): equal but for the last digit.
        for (let i = 0; i < p.length; i++) expect(Math.abs(p[i] - OFFSET[i % 3] - q[i])).toBeLessThan(2e-5);
      }
    }
  });

  it('metrics --model: finite, small deviations on the surface, as near the origin', async () => {
    const metrics = async (scene: typeof far) => {
      const r = await cli(
        'metrics',
        '--freehand',
        scene.input,
        '--vector',
        scene.output,
        '--model',
        scene.model,
        '--json',
      );
      expect(r.stderr).toBe('');
      expect(r.status).toBe(0);
      return JSON.parse(r.stdout) as MetricsReport;
    };
    const report = await metrics(far);
    const nearReport = await metrics(near);
    const D = report.diagonal.value;
    expect(D).toBeCloseTo(nearReport.diagonal.value, 6);
    expect(report.strokes.map((s) => s.strokeId)).toEqual(['trace', 'loop']);
    for (const [n, s] of report.strokes.entries()) {
      const onSurface = s.deviationOnSurface!;
      expect(Number.isFinite(onSurface.mean)).toBe(true);
      expect(Number.isFinite(onSurface.max)).toBe(true);
      // A fraction of a percent of D, like the deviation from the freehand points themselves.
      expect(onSurface.maxPctD).toBeLessThan(1);
      expect(Math.abs(onSurface.max - s.deviation.curveToFreehand.max)).toBeLessThan(0.01);
      const expected = nearReport.strokes[n].deviationOnSurface!;
      expect(Math.abs(onSurface.mean - expected.mean)).toBeLessThan(1e-4);
      expect(Math.abs(onSurface.max - expected.max)).toBeLessThan(1e-4);
    }
    expect(Number.isFinite(report.total.deviationOnSurface!.maxOfMax)).toBe(true);

    const tables = await cli('metrics', '--freehand', far.input, '--vector', far.output, '--model', far.model);
    expect(tables.status).toBe(0);
    expect(tables.stdout).toMatch(/Deviation on the surface \(--model\)/);
    expect(tables.stdout).not.toMatch(/NaN|Infinity/);
  });
});
