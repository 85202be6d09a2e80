import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import type { CliOutput } from '../../src/cli/io';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { metricsCommand } from '../../src/cli/metricsCommand';
import { keyRecordsOf } from '../../src/cli/vectorKeys';
import { formatNumber } from '../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import {
  buildMetricsReport,
  type MetricsPair,
  metricsReportCsv,
  metricsReportJson,
  pairsDiagonal,
} from '../../src/core/metrics/report';
import { orientationAxesOf } from '../../src/core/orientation/curveOrientation';
import { SphereSurface } from '../../src/core/surface/analyticSurfaces';
import { KEY_STRIDE } from '../../src/core/vectorize/types';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { icosphere, meshToObj } from '../helpers/meshes';

/**
 * `draw2vector metrics --json` run in-process prints exactly the report the app writes as metrics.json:
 * `metricsReportJson(buildMetricsReport(…))` on the same strokes.
 */
const dir = mkdtempSync(join(tmpdir(), 'd2v-metrics-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

const D = 2 * Math.sqrt(3);

/** A strokes CSV (freehand rows with rays, vector key and curve rows) of an arc and a ring on the unit sphere. */
function sphereCsv(): string {
  const sphere = new SphereSurface({ center: [0, 0, 0], radius: 1 });
  const f = (v: number) => formatNumber(v, 6);
  const rows = ['stroke_id,stage,kind,point_index,x,y,z,dx,dy,dz,closed'];
  const stroke = (id: string, n: number, at: (t: number) => [number, number, number]) => {
    const points = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      const [x, y, z] = at(i / (n - 1));
      const r = Math.hypot(x, y, z);
      points.set([x / r, y / r, z / r], 3 * i);
      rows.push(`${id},freehand,,${i},${f(x / r)},${f(y / r)},${f(z / r)},${f(-x / r)},${f(-y / r)},${f(-z / r)},`);
    }
    const curve = vectorizeStroke({ points, rayDirections: points.map((v) => -v), normals: null }, sphere, {}, D);
    const closed = curve.closed ? 1 : 0;
    for (let i = 0; i < curve.keys.length / KEY_STRIDE; i++) {
      const k = curve.keys.subarray(i * KEY_STRIDE, i * KEY_STRIDE + 3);
      rows.push(`${id},vector,key,${i},${f(k[0])},${f(k[1])},${f(k[2])},,,,${closed}`);
    }
    for (let i = 0; i < curve.curve.length / 3; i++) {
      const c = curve.curve;
      rows.push(`${id},vector,curve,${i},${f(c[3 * i])},${f(c[3 * i + 1])},${f(c[3 * i + 2])},,,,${closed}`);
    }
  };
  stroke('arc', 60, (t) => [Math.sin(-1 + 2 * t), 0.01 * Math.sin(40 * t), Math.cos(-1 + 2 * t)]);
  stroke('ring', 80, (t) => [0.95 * Math.cos(2 * Math.PI * t), 0.95 * Math.sin(2 * Math.PI * t), 0.3]);
  return `${rows.join('\n')}\n`;
}

/** The pairs read straight from the CSV, independently of the command. */
function pairsOf(csvPath: string, text: string): MetricsPair[] {
  return [...parseStrokesCsv(text, csvPath).strokes.values()].map((s) => ({
    id: s.id,
    freehand: s.freehand!.points,
    rayDirections: s.freehand!.rayDirections,
    vector: { keys: keyRecordsOf(s.vector!), curve: s.vector!.curve, closed: s.vector!.closed },
  }));
}

async function runMetrics(args: { freehand: string; vector: string; model: string | null; json: boolean }) {
  let stdout = '';
  let stderr = '';
  const io: CliOutput = {
    out: (text) => {
      stdout += `${text}\n`;
    },
    err: (text) => {
      stderr += `${text}\n`;
    },
  };
  await metricsCommand(args, io);
  return { stdout, stderr };
}

describe('draw2vector metrics --json and the metrics report', () => {
  const text = sphereCsv();
  const csv = join(dir, 'strokes.csv');
  writeFileSync(csv, text);

  it('prints metricsReportJson(buildMetricsReport(…)) with the diagonal of the points', async () => {
    const { stdout, stderr } = await runMetrics({ freehand: csv, vector: csv, model: null, json: true });
    expect(stderr).toBe('');
    const pairs = pairsOf(csv, text);
    expect(pairs.map((p) => p.id)).toEqual(['arc', 'ring']);
    expect(pairs[1].vector.closed).toBe(true);
    const report = buildMetricsReport(pairs, {
      modelDiagonal: pairsDiagonal(pairs),
      diagonalSource: 'points',
      freehandFile: csv,
      vectorFile: csv,
    });
    expect(stdout).toBe(metricsReportJson(report));
    expect(JSON.parse(stdout).schema).toBe('draw2vector-metrics/1');
    // The CSV form has the same figures.
    const rows = metricsReportCsv(report).trimEnd().split('\n');
    expect(rows.length).toBe(4);
    expect(rows[1].startsWith('stroke,arc,false,')).toBe(true);
  });

  it('prints the same report as the core with the model and its surface', async () => {
    const model = join(dir, 'sphere.obj');
    writeFileSync(model, meshToObj(icosphere(4, 1, 0)));
    const { stdout } = await runMetrics({ freehand: csv, vector: csv, model, json: true });
    const loaded = await loadModelFile(model);
    const report = buildMetricsReport(pairsOf(csv, text), {
      modelDiagonal: loaded.diagonal,
      diagonalSource: 'model',
      modelName: model,
      units: loaded.model.units,
      freehandFile: csv,
      vectorFile: csv,
      surface: BvhSurfaceQuery.fromModel(loaded.model),
      // An OBJ is Z-up: dip and dip direction in its own up and north.
      orientationAxes: orientationAxesOf(loaded.model.frame),
    });
    expect(report.strokes[0].deviationOnSurface).toBeDefined();
    expect(report.orientationAxes).toEqual({ up: [0, 0, 1], north: [0, 1, 0] });
    expect(stdout).toBe(metricsReportJson(report));
  });

  it("prints each curve's orientation in the model's axes, or glTF's without a model", async () => {
    const model = join(dir, 'sphere-axes.obj');
    writeFileSync(model, meshToObj(icosphere(4, 1, 0)));
    const withModel = await runMetrics({ freehand: csv, vector: csv, model, json: false });
    expect(withModel.stdout).toMatch(
      /^Orientation: best-fit plane of each curve, dip → dip direction clockwise from north \(up \+Z, north \+Y\)$/m,
    );
    expect(withModel.stdout).toMatch(/^stroke +points +planarity +linearity +strength +orientation$/m);
    // The ring at z = 0.3 is level in the OBJ's Z-up axes; the arc over the pole stands in the plane y = 0.
    expect(withModel.stdout).toMatch(/^ring +\d+ +[\d.]+ +[\d.]+ +[\d.]+ +dip 0° \(horizontal\)$/m);
    expect(withModel.stdout).toMatch(/^arc +\d+ +[\d.]+ +[\d.]+ +[\d.]+ +dip 90° → (000|180)°$/m);
    const without = await runMetrics({ freehand: csv, vector: csv, model: null, json: false });
    expect(without.stdout).toMatch(/\(up \+Y, north −Z, as in glTF: no --model given\)$/m);
    expect(without.stdout).toMatch(/^ring +\d+ +[\d.]+ +[\d.]+ +[\d.]+ +dip 90° → (000|180)°$/m);
  });
});
