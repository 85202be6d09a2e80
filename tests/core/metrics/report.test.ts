import Papa from 'papaparse';
import { describe, expect, it } from 'vitest';
import { formatNumber } from '../../../src/core/csv/numberFormat';
import type { CurveId, LayerId, StrokeId } from '../../../src/core/document/ids';
import type { CurveRecord, StrokeRecord } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { metricsPairsOfDocument } from '../../../src/core/metrics/documentPairs';
import {
  buildMetricsReport,
  METRICS_SCHEMA,
  type MetricsPair,
  MetricsReportError,
  metricsReportCsv,
  metricsReportJson,
  pairsDiagonal,
  reportOrientation,
} from '../../../src/core/metrics/report';
import { computeStrokeMetrics, summarizeMetrics } from '../../../src/core/metrics/strokeMetrics';
import { curveOrientation, meanKeyNormal } from '../../../src/core/orientation/curveOrientation';
import { Y_UP_AXES, Z_UP_AXES } from '../../../src/core/orientation/planeFit';
import { SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import { vectorizeStroke } from '../../../src/core/vectorize/vectorizeStroke';

const sphere = new SphereSurface({ center: [0, 0, 0], radius: 1 });
const D = 2 * Math.sqrt(3);

/** A wobbly stroke on the unit sphere, rays towards the centre, and its vector curve. */
function sphereStroke(id: string, n: number, at: (t: number) => [number, number, number]): MetricsPair {
  const freehand = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const [x, y, z] = at(i / (n - 1));
    const r = Math.hypot(x, y, z);
    freehand.set([x / r, y / r, z / r], 3 * i);
  }
  const rayDirections = freehand.map((v) => -v);
  const curve = vectorizeStroke({ points: freehand, rayDirections, normals: null }, sphere, {}, D);
  return { id, freehand, rayDirections, vector: { keys: curve.keys, curve: curve.curve, closed: curve.closed } };
}

const arc = () =>
  sphereStroke('arc', 60, (t) => {
    const a = -1 + 2 * t;
    return [Math.sin(a), 0.01 * Math.sin(40 * t), Math.cos(a)];
  });
const ring = () =>
  sphereStroke('ring, "quoted"', 80, (t) => [0.95 * Math.cos(2 * Math.PI * t), 0.95 * Math.sin(2 * Math.PI * t), 0.3]);

/** The same pair moved by `offset`. */
function moved(pair: MetricsPair, offset: [number, number, number]): MetricsPair {
  const shift = (a: Float64Array, stride: number) => {
    const out = a.slice();
    for (let i = 0; i < a.length; i += stride) for (let k = 0; k < 3; k++) out[i + k] += offset[k];
    return out;
  };
  return {
    ...pair,
    freehand: shift(pair.freehand, 3),
    vector: { ...pair.vector, keys: shift(pair.vector.keys, 8), curve: shift(pair.vector.curve, 3) },
  };
}

describe('buildMetricsReport', () => {
  it('gives the per-stroke metrics and their summary under the schema, in the JSON field order', () => {
    const pairs = [arc(), ring()];
    const report = buildMetricsReport(pairs, {
      modelDiagonal: D,
      diagonalSource: 'model',
      modelName: 'sphere.glb',
      units: 'm',
    });
    expect(Object.keys(report)).toEqual([
      'schema',
      'freehandFile',
      'vectorFile',
      'diagonal',
      'decimals',
      'orientationAxes',
      'strokes',
      'total',
    ]);
    // Without axes: glTF's.
    expect(report.orientationAxes).toEqual({ up: [0, 1, 0], north: [0, 0, -1] });
    expect(report.schema).toBe(METRICS_SCHEMA);
    expect(report.diagonal).toEqual({ value: D, from: 'model', model: 'sphere.glb', units: 'm' });
    expect(report.freehandFile).toBeNull();
    expect(report.decimals).toBe(6);
    const expected = pairs.map((p) =>
      computeStrokeMetrics(
        { strokeId: p.id, freehand: p.freehand, keys: p.vector.keys, curve: p.vector.curve, closed: p.vector.closed },
        { modelDiagonal: D, decimals: 6 },
      ),
    );
    expect(report.strokes).toEqual(
      expected.map((m, i) => ({
        ...m,
        orientation: reportOrientation(
          curveOrientation(pairs[i].vector.curve, Y_UP_AXES, meanKeyNormal(pairs[i].vector.keys)),
        ),
      })),
    );
    expect(report.total).toEqual(summarizeMetrics(expected));
    expect(report.strokes[1].closed).toBe(true);
    expect(report.strokes[0].deviationOnSurface).toBeUndefined();
  });

  it('adds the deviation from the freehand stroke laid on the surface, and its summary', () => {
    const report = buildMetricsReport([arc(), ring()], { modelDiagonal: D, diagonalSource: 'model', surface: sphere });
    const on = report.strokes.map((s) => s.deviationOnSurface!);
    for (const [i, s] of report.strokes.entries()) {
      expect(on[i].count).toBe(s.curvePointCount);
      // The curve is on the sphere, so the chords' sag no longer counts.
      expect(on[i].max).toBeLessThanOrEqual(s.deviation.curveToFreehand.max + 1e-12);
    }
    expect(report.total.deviationOnSurface).toEqual({
      meanOfMeans: (on[0].mean + on[1].mean) / 2,
      meanOfMeansPctD: (on[0].meanPctD + on[1].meanPctD) / 2,
      maxOfMax: Math.max(on[0].max, on[1].max),
      maxOfMaxPctD: Math.max(on[0].maxPctD, on[1].maxPctD),
    });
  });

  it('measures file-space pairs on a model-space surface with surfaceOffset', () => {
    const offset: [number, number, number] = [500_000, 5_000_000, 300];
    const here = buildMetricsReport([arc()], { modelDiagonal: D, diagonalSource: 'model', surface: sphere });
    const far = buildMetricsReport([moved(arc(), offset)], {
      modelDiagonal: D,
      diagonalSource: 'model',
      surface: sphere,
      surfaceOffset: offset,
    });
    const a = here.strokes[0];
    const b = far.strokes[0];
    expect(b.deviationOnSurface!.max).toBeCloseTo(a.deviationOnSurface!.max, 8);
    expect(b.deviation.hausdorff).toBeCloseTo(a.deviation.hausdorff, 8);
    // The bytes are those of the far coordinates, as the CSV holds them.
    expect(b.dataSize.freehandBytes).toBeGreaterThan(a.dataSize.freehandBytes);
    // Without the offset, the far curve is nowhere near the unit sphere.
    const wrong = buildMetricsReport([moved(arc(), offset)], {
      modelDiagonal: D,
      diagonalSource: 'model',
      surface: sphere,
    });
    expect(wrong.strokes[0].deviationOnSurface!.max).toBeGreaterThan(1);
  });

  it("gives each curve's dip and dip direction in the given axes, or why there is none", () => {
    // The ring at z = 0.3 on the unit sphere is level in Z-up axes: dip 0. The arc runs over the pole in the
    // plane y = 0 (with a wobble of 1 % of the radius): in Z-up axes a vertical plane facing north-south.
    const zUp = buildMetricsReport([arc(), ring()], {
      modelDiagonal: D,
      diagonalSource: 'model',
      orientationAxes: Z_UP_AXES,
    });
    expect(zUp.orientationAxes).toEqual({ up: [0, 0, 1], north: [0, 1, 0] });
    const [a, r] = zUp.strokes.map((s) => s.orientation);
    expect(r.undefinedReason).toBeNull();
    expect(r.dipDeg!).toBeLessThan(0.05); // the vectorized ring, within its tolerance of level
    expect(r.pointCount).toBe(zUp.strokes[1].curvePointCount - 1); // the loop's repeated end once
    expect(a.undefinedReason).toBeNull();
    expect(a.dipDeg!).toBeGreaterThan(85);
    expect(
      Math.min(
        Math.abs(a.dipDirectionDeg! - 0),
        Math.abs(a.dipDirectionDeg! - 180),
        Math.abs(a.dipDirectionDeg! - 360),
      ),
    ).toBeLessThan(5);
    // In glTF axes the ring is a vertical plane (its normal +Z is horizontal there, north–south).
    const yUp = buildMetricsReport([ring()], { modelDiagonal: D, diagonalSource: 'model' });
    expect(Math.abs(yUp.strokes[0].orientation.dipDeg! - 90)).toBeLessThan(0.05);
    // A straight curve says why it has none.
    const line = new Float64Array([0, 0, 0, 0.5, 0.1, 0, 1, 0.2, 0]);
    const straight: MetricsPair = {
      id: 'line',
      freehand: line,
      vector: { keys: new Float64Array(2 * 8), curve: line, closed: false },
    };
    const [s] = buildMetricsReport([straight], { modelDiagonal: D, diagonalSource: 'points' }).strokes;
    expect(s.orientation).toMatchObject({ dipDeg: null, dipDirectionDeg: null, pointCount: 3 });
    expect(s.orientation.undefinedReason).toMatch(/nearly straight/);
  });

  it('names the stroke that cannot be measured, and refuses a bad diagonal', () => {
    const empty: MetricsPair = { id: 's7', freehand: new Float64Array(0), vector: { ...arc().vector } };
    expect(() => buildMetricsReport([arc(), empty], { modelDiagonal: D, diagonalSource: 'model' })).toThrow(
      new MetricsReportError('s7', 'computeStrokeMetrics: empty freehand or curve'),
    );
    expect(() => buildMetricsReport([arc(), empty], { modelDiagonal: D, diagonalSource: 'model' })).toThrow(
      'stroke "s7": the metrics could not be computed (computeStrokeMetrics: empty freehand or curve)',
    );
    for (const bad of [0, -1, Number.NaN, Number.POSITIVE_INFINITY]) {
      expect(() => buildMetricsReport([arc()], { modelDiagonal: bad, diagonalSource: 'points' })).toThrow(
        /modelDiagonal must be > 0/,
      );
    }
  });

  it('finds the diagonal of all the points', () => {
    const pair: MetricsPair = {
      id: 'a',
      freehand: new Float64Array([0, 0, 0, 1, 0, 0]),
      vector: { keys: new Float64Array([0, 2, 0, 0, 0, 1, 0, -1]), curve: new Float64Array([0, 0, 2]), closed: false },
    };
    expect(pairsDiagonal([pair])).toBeCloseTo(3, 12);
    expect(pairsDiagonal([])).toBe(0);
  });
});

describe('metricsReportJson and metricsReportCsv', () => {
  const report = buildMetricsReport([arc(), ring()], {
    modelDiagonal: D,
    diagonalSource: 'points',
    freehandFile: 'strokes.csv',
    vectorFile: 'strokes.csv',
    surface: sphere,
  });

  it('writes the JSON with two-space indents and a final newline; NaN becomes null', () => {
    const json = metricsReportJson(report);
    expect(json).toBe(`${JSON.stringify(report, null, 2)}\n`);
    expect(JSON.parse(json).schema).toBe('draw2vector-metrics/1');
    const none = JSON.parse(metricsReportJson(buildMetricsReport([], { modelDiagonal: 1, diagonalSource: 'points' })));
    expect(none.total.strokeCount).toBe(0);
    expect(none.total.deviation.curveToFreehand.meanOfMeans).toBeNull();
  });

  it('writes one CSV row per stroke and a total row, with the JSON fields flattened', () => {
    const csv = metricsReportCsv(report);
    expect(csv.endsWith('\n')).toBe(true);
    const parsed = Papa.parse<string[]>(csv.trimEnd(), { header: false });
    expect(parsed.errors).toEqual([]);
    const [header, ...rows] = parsed.data;
    expect(rows.length).toBe(3);
    expect(header.slice(0, 8)).toEqual([
      'row',
      'strokeId',
      'closed',
      'modelDiagonal',
      'freehandPointCount',
      'keyCount',
      'curvePointCount',
      'dataSize_decimals',
    ]);
    expect(header).toContain('deviation_curveToFreehand_maxPctD');
    expect(header).toContain('smoothness_curve_resampled_maxDeg');
    // The orientation's columns come last, as in the JSON.
    expect(header.slice(-7)).toEqual([
      'orientation_dipDeg',
      'orientation_dipDirectionDeg',
      'orientation_planarity',
      'orientation_linearity',
      'orientation_strength',
      'orientation_pointCount',
      'orientation_undefinedReason',
    ]);
    expect(header.at(-8)).toBe('deviationOnSurface_stdPctD');
    for (const row of rows) expect(row.length).toBe(header.length);
    const col = (name: string) => header.indexOf(name);
    const [a, r, total] = rows;
    expect(a[col('row')]).toBe('stroke');
    expect(a[col('strokeId')]).toBe('arc');
    expect(r[col('strokeId')]).toBe('ring, "quoted"');
    expect(r[col('closed')]).toBe('true');
    // Full precision: the cells read back as the JSON's numbers.
    const s = report.strokes[1];
    expect(Number(r[col('deviation_curveToFreehand_maxPctD')])).toBe(s.deviation.curveToFreehand.maxPctD);
    expect(Number(r[col('smoothness_freehand_resampled_stdDeg')])).toBe(s.smoothness.freehand.resampled.stdDeg);
    expect(Number(r[col('deviationOnSurface_mean')])).toBe(s.deviationOnSurface!.mean);
    // The total row: sums, the overall reduction, means of means, maxima of maxima.
    const t = report.total;
    expect(total[col('row')]).toBe('total');
    expect(total[col('strokeId')]).toBe('');
    expect(total[col('closed')]).toBe('');
    expect(Number(total[col('freehandPointCount')])).toBe(140);
    expect(Number(total[col('dataSize_keyBytes')])).toBe(t.dataSize.keyBytes);
    expect(Number(total[col('dataSize_reductionPct')])).toBe(t.dataSize.reductionPct);
    expect(Number(total[col('deviation_curveToFreehand_mean')])).toBe(t.deviation.curveToFreehand.meanOfMeans);
    expect(Number(total[col('deviation_freehandToCurve_max')])).toBe(t.deviation.freehandToCurve.maxOfMax);
    expect(Number(total[col('deviation_hausdorffPctD')])).toBe(t.deviation.hausdorffMaxPctD);
    expect(Number(total[col('smoothness_curve_perVertex_maxDeg')])).toBe(t.smoothness.curve.perVertex.maxOfMaxDeg);
    expect(Number(total[col('deviationOnSurface_maxPctD')])).toBe(t.deviationOnSurface!.maxOfMaxPctD);
    expect(total[col('deviationOnSurface_std')]).toBe('');
    expect(Number(r[col('orientation_dipDirectionDeg')])).toBe(s.orientation.dipDirectionDeg);
    expect(r[col('orientation_undefinedReason')]).toBe('');
    expect(total[col('orientation_dipDeg')]).toBe('');
  });

  it('has no on-surface columns without a surface, and a header even with no strokes', () => {
    const plain = metricsReportCsv(buildMetricsReport([arc()], { modelDiagonal: D, diagonalSource: 'points' }));
    expect(plain).not.toContain('deviationOnSurface');
    const none = metricsReportCsv(buildMetricsReport([], { modelDiagonal: D, diagonalSource: 'points' }));
    const lines = none.trimEnd().split('\n');
    expect(lines.length).toBe(2);
    expect(lines[0].split(',').length).toBe(plain.split('\n')[0].split(',').length);
    expect(lines[1]).toMatch(/^total,,,3\.46\d+,0,0,0,6,0,0,0,,/);
  });
});

describe('metricsPairsOfDocument', () => {
  const layerId = 'layer:1' as LayerId;
  function stroke(id: string, points: number[][], extra: Partial<StrokeRecord> = {}): StrokeRecord {
    const samples = new Float64Array(points.length * SAMPLE_STRIDE);
    points.forEach((p, i) => {
      samples.set(p, i * SAMPLE_STRIDE + S.px);
      samples.set([0, 0, -1], i * SAMPLE_STRIDE + S.dx);
    });
    return {
      typeName: 'stroke',
      id: id as StrokeId,
      layerId,
      color: [1, 0, 0],
      radius: 0.01,
      projection: 'spraycan',
      device: 'mouse',
      samples,
      createdAt: 1,
      erase: false,
      visible: true,
      ...extra,
    };
  }
  function curve(id: string, source: string | null, createdAt: number, x: number): CurveRecord {
    return {
      typeName: 'curve',
      id: id as CurveId,
      layerId,
      color: [1, 0, 0],
      width: 2,
      visible: true,
      closed: false,
      smoothing: 'catmull-rom',
      follow: null,
      spline: null,
      keys: new Float64Array([x, 0, 0, 0, 0, 1, 0, 5, x + 1, 0, 0, 0, 0, 1, 0, 6]),
      points: new Float64Array([x, 0, 0, x + 0.5, 0, 0, x + 1, 0, 0]),
      keyIndex: new Int32Array([0, 2]),
      sourceStrokeId: source as StrokeId | null,
      createdAt,
    };
  }

  it('pairs each stroke with its only curve, as the strokes CSV does; erasers and strokes with none or two left out', () => {
    const strokes = [
      stroke('stroke:a', [
        [0, 0, 0],
        [1, 0, 0],
      ]),
      stroke('stroke:b', [[0, 1, 0]]),
      stroke('stroke:c', [[0, 3, 0]]),
      stroke('stroke:e', [[0, 2, 0]], { erase: true }),
    ];
    const curves = [
      curve('curve:a', 'stroke:a', 2, 20),
      // Two curves of one stroke: the CSV gives each its own id, so `draw2vector metrics` pairs neither.
      curve('curve:c1', 'stroke:c', 1, 10),
      curve('curve:c2', 'stroke:c', 3, 11),
      curve('curve:e', 'stroke:e', 3, 30),
      curve('curve:free', null, 4, 40),
    ];
    const pairs = metricsPairsOfDocument(strokes, curves);
    expect(pairs.map((p) => p.id)).toEqual(['stroke:a']);
    expect([...pairs[0].freehand]).toEqual([0, 0, 0, 1, 0, 0]);
    expect([...pairs[0].rayDirections!]).toEqual([0, 0, -1, 0, 0, -1]);
    expect(pairs[0].vector.curve[0]).toBe(20);
    // Key records keep their normal, mesh and face.
    expect([...pairs[0].vector.keys.subarray(0, 8)]).toEqual([20, 0, 0, 0, 0, 1, 0, 5]);
  });

  it('moves to file space and rounds as the strokes CSV does', () => {
    const s = stroke('stroke:a', [[0.1234567, 2.0000004, -1]]);
    const [pair] = metricsPairsOfDocument([s], [curve('curve:1', 'stroke:a', 1, 0.3333333)], {
      offset: [500_000, 5_000_000, 0],
      decimals: 6,
    });
    expect([...pair.freehand]).toEqual([500_000.123457, 5_000_002, -1]);
    expect(pair.vector.keys[0]).toBe(Number(formatNumber(500_000.3333333, 6)));
    expect(pair.vector.keys[3]).toBe(0);
    expect(pair.vector.curve[3]).toBe(500_000.833333);
    // The records are not touched.
    expect(s.samples[0]).toBe(0.1234567);
  });
});
