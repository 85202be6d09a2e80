import { describe, expect, it } from 'vitest';
import { coordinateDecimals } from '../../../src/core/csv/numberFormat';
import { reductionPct, strokeDataSize } from '../../../src/core/metrics/dataSize';
import { curveDeviation, deviationStats } from '../../../src/core/metrics/deviation';
import {
  angleStats,
  DEFAULT_RESAMPLE_STEP_FRACTION,
  resamplePolyline,
  turningAnglesDeg,
} from '../../../src/core/metrics/smoothness';
import { computeStrokeMetrics, summarizeMetrics } from '../../../src/core/metrics/strokeMetrics';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';

const xyz = (...points: [number, number, number][]) => new Float64Array(points.flat());

/** A line along x from 0 to `length` with `n` vertices, at height y. */
function line(n: number, length: number, y = 0): Float64Array {
  const out = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    out[3 * i] = (length * i) / (n - 1);
    out[3 * i + 1] = y;
  }
  return out;
}

/** A regular n-gon of radius r in the xy plane; `repeatFirst` appends the first vertex again. */
function polygon(n: number, r: number, repeatFirst = false): Float64Array {
  const m = repeatFirst ? n + 1 : n;
  const out = new Float64Array(3 * m);
  for (let i = 0; i < m; i++) {
    out[3 * i] = r * Math.cos((2 * Math.PI * i) / n);
    out[3 * i + 1] = r * Math.sin((2 * Math.PI * i) / n);
  }
  return out;
}

/** Keys (stride 8) at the given positions, normal +z, mesh 0, face −1. */
function keysAt(points: Float64Array): Float64Array {
  const n = points.length / 3;
  const out = new Float64Array(n * KEY_STRIDE);
  for (let i = 0; i < n; i++) {
    out.set([points[3 * i], points[3 * i + 1], points[3 * i + 2], 0, 0, 1, 0, -1], i * KEY_STRIDE);
  }
  return out;
}

describe('deviation', () => {
  it('measures a parallel offset line exactly, in model units and % of D', () => {
    const s = deviationStats(line(11, 10, 0.1), line(5, 10), 20);
    expect(s.count).toBe(11);
    expect(s.mean).toBeCloseTo(0.1, 15);
    expect(s.max).toBeCloseTo(0.1, 15);
    expect(s.std).toBeCloseTo(0, 15);
    expect(s.meanPctD).toBeCloseTo(0.5, 13);
    expect(s.maxPctD).toBeCloseTo(0.5, 13);
  });

  it('uses segment distance, not vertex distance (zig-zag against its centre line)', () => {
    const zigzag = new Float64Array(3 * 11);
    for (let i = 0; i <= 10; i++) zigzag.set([i, i % 2, 0], 3 * i);
    const centre = line(11, 10, 0.5);
    const d = curveDeviation(zigzag, centre, false, 10);
    // Every centre vertex (i, ½) lies ½/√2 from the slanted segments; zig-zag vertices lie ½ from the line.
    expect(d.curveToFreehand.mean).toBeCloseTo(0.5 / Math.SQRT2, 14);
    expect(d.curveToFreehand.std).toBeCloseTo(0, 14);
    expect(d.freehandToCurve.mean).toBeCloseTo(0.5, 14);
    expect(d.hausdorff).toBeCloseTo(0.5, 14);
    expect(d.hausdorffPctD).toBeCloseTo(5, 12);
  });

  it('sees a truncated curve only in the reverse direction', () => {
    const freehand = line(11, 10);
    const curve = new Float64Array([2, 0, 0, 5, 0, 0, 8, 0, 0]);
    const d = curveDeviation(freehand, curve, false, 10);
    expect(d.curveToFreehand.max).toBe(0);
    // Freehand points at x = 0, 1, 9, 10 lie 2, 1, 1, 2 beyond the curve's ends.
    expect(d.freehandToCurve.max).toBe(2);
    expect(d.freehandToCurve.mean).toBeCloseTo(6 / 11, 14);
    const mean = 6 / 11;
    const std = Math.sqrt((2 * (2 - mean) ** 2 + 2 * (1 - mean) ** 2 + 7 * mean ** 2) / 11);
    expect(d.freehandToCurve.std).toBeCloseTo(std, 14);
    expect(d.hausdorff).toBe(2);
  });

  it('closes both polylines of a closed stroke', () => {
    // An open square freehand (its closing side not drawn) against the closed curve.
    const freehand = xyz([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0.5, 0]);
    const curve = xyz([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]);
    expect(curveDeviation(freehand, curve, true, 1).hausdorff).toBe(0);
    expect(curveDeviation(freehand, curve, false, 1).hausdorff).toBe(0);
    const gap = xyz([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]);
    expect(curveDeviation(gap, curve, true, 1).hausdorff).toBe(0);
    expect(curveDeviation(gap, curve, false, 1).curveToFreehand.max).toBe(0);
    const outside = xyz([-0.5, 0.5, 0]);
    expect(deviationStats(outside, gap, 1, false).max).toBeCloseTo(Math.SQRT1_2, 14);
    expect(deviationStats(outside, gap, 1, true).max).toBe(0.5);
  });
});

describe('smoothness', () => {
  it('turns 360°/n at every vertex of a regular n-gon, closed or repeated-first', () => {
    for (const n of [6, 12, 100]) {
      for (const p of [polygon(n, 3), polygon(n, 3, true)]) {
        const a = angleStats(p, true);
        expect(a.count).toBe(n);
        expect(a.meanDeg).toBeCloseTo(360 / n, 10);
        expect(a.stdDeg).toBeCloseTo(0, 10);
        expect(a.maxDeg).toBeCloseTo(360 / n, 10);
      }
      // Open: the interior vertices only.
      expect(angleStats(polygon(n, 3), false).count).toBe(n - 2);
      expect(angleStats(polygon(n, 3), false).meanDeg).toBeCloseTo(360 / n, 10);
    }
  });

  it('gives 0 on a straight line, 90 at a right angle, skips repeated points and keeps tiny angles', () => {
    expect(Array.from(turningAnglesDeg(line(5, 4), false))).toEqual([0, 0, 0]);
    const corner = xyz([0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 2, 0], [1, 2, 0]);
    expect(Array.from(turningAnglesDeg(corner, false))).toEqual([90]);
    const tiny = turningAnglesDeg(xyz([0, 0, 0], [1, 0, 0], [2, 1e-9, 0]), false);
    expect(tiny[0]).toBeCloseTo((1e-9 * 180) / Math.PI, 20);
    expect(angleStats(xyz([0, 0, 0], [1, 0, 0]), false)).toEqual({ count: 0, meanDeg: 0, stdDeg: 0, maxDeg: 0 });
    const square = xyz([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]);
    expect(angleStats(square, true)).toEqual({ count: 4, meanDeg: 90, stdDeg: 0, maxDeg: 90 });
    expect(angleStats(square, false)).toEqual({ count: 2, meanDeg: 90, stdDeg: 0, maxDeg: 90 });
  });

  it('resamples a known polyline at equal arc length', () => {
    const ell = xyz([0, 0, 0], [2, 0, 0], [2, 1, 0]);
    const half = resamplePolyline(ell, 0.5, false);
    expect(Array.from(half)).toEqual([0, 0, 0, 0.5, 0, 0, 1, 0, 0, 1.5, 0, 0, 2, 0, 0, 2, 0.5, 0, 2, 1, 0]);
    // L = 3, step 0.7 → round(4.29) = 4 intervals of 0.75.
    const coarse = resamplePolyline(ell, 0.7, false);
    expect(Array.from(coarse)).toEqual([0, 0, 0, 0.75, 0, 0, 1.5, 0, 0, 2, 0.25, 0, 2, 1, 0]);
    // A closed unit square at 0.5: 8 points, the first not repeated.
    const square = resamplePolyline(xyz([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]), 0.5, true);
    expect(Array.from(square)).toEqual([
      0, 0, 0, 0.5, 0, 0, 1, 0, 0, 1, 0.5, 0, 1, 1, 0, 0.5, 1, 0, 0, 1, 0, 0, 0.5, 0,
    ]);
    // A repeated first point at the end (a closed vector curve) changes nothing.
    const repeated = resamplePolyline(xyz([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]), 0.5, true);
    expect(Array.from(repeated)).toEqual(Array.from(square));
    expect(Array.from(resamplePolyline(xyz([1, 2, 3], [1, 2, 3]), 0.5, false))).toEqual([1, 2, 3]);
    expect(() => resamplePolyline(ell, 0, false)).toThrow();
  });

  it('makes per-vertex-dense and sparse samplings of one circle comparable', () => {
    const r = 1;
    const step = (2 * Math.PI * r) / 90;
    for (const n of [36, 720]) {
      const resampled = resamplePolyline(polygon(n, r), step, true);
      const a = angleStats(resampled, true);
      expect(a.count).toBe(90);
      // Chords of a 36-gon are not on the circle, so only approximately 4°.
      expect(a.meanDeg).toBeCloseTo(4, n === 720 ? 6 : 1);
    }
  });
});

describe('data size', () => {
  it('counts the minimal rows with the given decimals', () => {
    const freehand = xyz([0, 0, 0], [1.5, 0, 0], [2.25, -1, 0.125]);
    const keys = keysAt(xyz([0, 0, 0], [2.25, -1, 0.125]));
    const curve = xyz([0, 0, 0], [1, -0.5, 0], [2.25, -1, 0.125]);
    const size = strokeDataSize('s1', freehand, keys, curve, 2);
    const rows = (lines: string[]) => lines.reduce((n, l) => n + l.length + 1, 0);
    const freehandBytes = rows(['s1,freehand,,0,0,0,0', 's1,freehand,,1,1.5,0,0', 's1,freehand,,2,2.25,-1,0.13']);
    const keyBytes = rows(['s1,vector,key,0,0,0,0', 's1,vector,key,1,2.25,-1,0.13']);
    const curveBytes = rows([
      's1,vector,curve,0,0,0,0',
      's1,vector,curve,1,1,-0.5,0',
      's1,vector,curve,2,2.25,-1,0.13',
    ]);
    expect(size).toEqual({
      decimals: 2,
      freehandBytes,
      keyBytes,
      curveBytes,
      reductionPct: (1 - keyBytes / freehandBytes) * 100,
    });
  });

  it('computes the reduction of known byte counts', () => {
    expect(reductionPct(1000, 132)).toBeCloseTo(86.8, 12);
    expect(reductionPct(200, 200)).toBe(0);
    expect(reductionPct(100, 150)).toBe(-50);
    expect(reductionPct(0, 10)).toBe(0);
  });
});

describe('computeStrokeMetrics and summarizeMetrics', () => {
  const D = 2.36;
  const zigzag = new Float64Array(3 * 101);
  for (let i = 0; i <= 100; i++) zigzag.set([i * 0.01, (i % 2) * 0.002, 0], 3 * i);
  const open = {
    strokeId: 'a',
    freehand: zigzag,
    keys: keysAt(xyz([0, 0.001, 0], [1, 0.001, 0])),
    curve: line(11, 1, 0.001),
    closed: false,
  };
  const loop = polygon(200, 0.2);
  const closed = {
    strokeId: 'b',
    freehand: loop,
    keys: keysAt(polygon(8, 0.2)),
    curve: polygon(400, 0.2, true),
    closed: true,
  };

  it('returns one JSON-able object with every metric', () => {
    const m = computeStrokeMetrics(open, { modelDiagonal: D });
    expect(JSON.parse(JSON.stringify(m))).toEqual(m);
    expect(m.strokeId).toBe('a');
    expect([m.freehandPointCount, m.keyCount, m.curvePointCount]).toEqual([101, 2, 11]);
    expect(m.dataSize.decimals).toBe(coordinateDecimals(D));
    expect(m.dataSize.reductionPct).toBeGreaterThan(90);
    // Curve vertices at y = 0.001 lie on the zig-zag's slanted segments or 0.001 from its vertices.
    expect(m.deviation.freehandToCurve.max).toBeCloseTo(0.001, 12);
    expect(m.deviation.curveToFreehand.max).toBeLessThanOrEqual(0.001 + 1e-12);
    expect(m.smoothness.resampleStep).toBeCloseTo(DEFAULT_RESAMPLE_STEP_FRACTION * D, 15);
    expect(m.smoothness.curve.perVertex.meanDeg).toBe(0);
    expect(m.smoothness.freehand.perVertex.meanDeg).toBeCloseTo((2 * Math.atan(0.2) * 180) / Math.PI, 10);
    // Resampling at 1.18 cm spans more than one zig: smaller angles than per vertex.
    expect(m.smoothness.freehand.resampled.meanDeg).toBeLessThan(m.smoothness.freehand.perVertex.meanDeg);
  });

  it('honours decimals and resampleStep and closes closed strokes', () => {
    const m = computeStrokeMetrics(closed, { modelDiagonal: D, decimals: 3, resampleStep: (2 * Math.PI * 0.2) / 60 });
    expect(m.dataSize.decimals).toBe(3);
    expect(m.smoothness.freehand.perVertex.meanDeg).toBeCloseTo(360 / 200, 10);
    expect(m.smoothness.curve.perVertex.meanDeg).toBeCloseTo(360 / 400, 10);
    expect(m.smoothness.curve.perVertex.count).toBe(400);
    expect(m.smoothness.freehand.resampled.count).toBe(60);
    expect(m.smoothness.freehand.resampled.meanDeg).toBeCloseTo(6, 3);
    expect(m.smoothness.curve.resampled.meanDeg).toBeCloseTo(6, 3);
    // The 400-gon's vertices lie on the 200-gon's circle, at most its sagitta inside its chords.
    const sagitta = 0.2 * (1 - Math.cos(Math.PI / 200));
    expect(m.deviation.curveToFreehand.max).toBeCloseTo(sagitta, 12);
  });

  it('aggregates means of means, max of max and byte totals', () => {
    const a = computeStrokeMetrics(open, { modelDiagonal: D });
    const b = computeStrokeMetrics(closed, { modelDiagonal: D });
    const s = summarizeMetrics([a, b]);
    expect(JSON.parse(JSON.stringify(s))).toEqual(s);
    expect(s.strokeCount).toBe(2);
    expect(s.dataSize.freehandBytes).toBe(a.dataSize.freehandBytes + b.dataSize.freehandBytes);
    expect(s.dataSize.keyBytes).toBe(a.dataSize.keyBytes + b.dataSize.keyBytes);
    expect(s.dataSize.reductionPct).toBeCloseTo((1 - s.dataSize.keyBytes / s.dataSize.freehandBytes) * 100, 12);
    expect(s.dataSize.meanReductionPct).toBeCloseTo((a.dataSize.reductionPct + b.dataSize.reductionPct) / 2, 12);
    const c2f = s.deviation.curveToFreehand;
    expect(c2f.meanOfMeans).toBeCloseTo((a.deviation.curveToFreehand.mean + b.deviation.curveToFreehand.mean) / 2, 15);
    expect(c2f.maxOfMax).toBe(Math.max(a.deviation.curveToFreehand.max, b.deviation.curveToFreehand.max));
    expect(s.deviation.hausdorffMax).toBe(Math.max(a.deviation.hausdorff, b.deviation.hausdorff));
    // The open curve contributes its 9 zero angles, the 400-gon 0.9°.
    expect(s.smoothness.curve.perVertex.meanOfMeansDeg).toBeCloseTo(360 / 400 / 2, 12);
    expect(s.smoothness.freehand.perVertex.maxOfMaxDeg).toBe(
      Math.max(a.smoothness.freehand.perVertex.maxDeg, b.smoothness.freehand.perVertex.maxDeg),
    );
    const empty = summarizeMetrics([]);
    expect(empty.strokeCount).toBe(0);
    expect(empty.dataSize.freehandBytes).toBe(0);
    expect(Number.isNaN(empty.deviation.curveToFreehand.meanOfMeans)).toBe(true);
  });

  it('rejects a missing diagonal or empty polylines', () => {
    expect(() => computeStrokeMetrics(open, { modelDiagonal: 0 })).toThrow();
    expect(() => computeStrokeMetrics({ ...open, curve: new Float64Array(0) }, { modelDiagonal: D })).toThrow();
  });
});
