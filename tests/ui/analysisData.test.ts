import { describe, expect, it } from 'vitest';
import type { RecordPair } from '../../src/core/metrics/documentPairs';
import { buildMetricsReport, type MetricsPair } from '../../src/core/metrics/report';
import { PlaneSurface } from '../../src/core/surface/analyticSurfaces';
import { KEY_STRIDE } from '../../src/core/vectorize/types';
import {
  analysisStrokes,
  analysisTotal,
  barCharts,
  curveOfStroke,
  formatBytes,
  formatFigure,
  sortedDistribution,
  spreadData,
} from '../../src/ui/analysisData';

/** A zig-zag freehand stroke on z = 0 and a straight two-key curve through it. */
function pair(id: string, n: number, amplitude: number): MetricsPair {
  const freehand = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) freehand.set([i / (n - 1), i % 2 ? amplitude : -amplitude, 0], 3 * i);
  const keys = new Float64Array(2 * KEY_STRIDE);
  keys.set([0, 0, 0], 0);
  keys.set([1, 0, 0], KEY_STRIDE);
  const curve = new Float64Array([0, 0, 0, 0.5, 0, 0, 1, 0, 0]);
  return { id, freehand, rayDirections: null, vector: { keys, curve, closed: false } };
}

const plane = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });
const report = buildMetricsReport([pair('a', 21, 0.02), pair('b', 41, 0.01), pair('c', 11, 0.05)], {
  modelDiagonal: 2,
  diagonalSource: 'model',
  surface: plane,
});

const pairOf = (strokeId: string, curveId: string) =>
  ({ stroke: { id: strokeId }, curve: { id: curveId } }) as unknown as RecordPair;

describe('the Analysis panel data', () => {
  it('maps each stroke to the curve it was measured with: the pairs of the report, nothing else', () => {
    const map = curveOfStroke([pairOf('a', 'c2'), pairOf('b', 'c4')]);
    expect([...map]).toEqual([
      ['a', 'c2'],
      ['b', 'c4'],
    ]);
    const strokes = analysisStrokes(report, map);
    expect(strokes.map((s) => [s.strokeId, s.curveId])).toEqual([
      ['a', 'c2'],
      ['b', 'c4'],
      ['c', null],
    ]);
    // The report's figures unchanged.
    expect(strokes[1].dataSize).toEqual(report.strokes[1].dataSize);
  });

  it('plots the report fields its series name, one category per stroke in order', () => {
    const [size, deviation, smoothness] = barCharts(report);
    expect(size.chart).toBe('dataSize');
    expect(size.labels).toEqual(['#1', '#2', '#3']);
    expect(size.strokeIds).toEqual(['a', 'b', 'c']);
    expect(size.series.map((s) => s.name)).toEqual(['dataSize.freehandBytes', 'dataSize.keyBytes']);
    expect(size.series[0].values).toEqual(report.strokes.map((m) => m.dataSize.freehandBytes));
    expect(size.series[1].values).toEqual(report.strokes.map((m) => m.dataSize.keyBytes));
    // More freehand points, more freehand bytes; the same two keys each.
    expect(size.series[0].values[1]).toBeGreaterThan(size.series[0].values[0]);
    expect(new Set(size.series[1].values).size).toBe(1);
    expect(deviation.series.map((s) => s.name)).toEqual(['deviationOnSurface.meanPctD', 'deviationOnSurface.maxPctD']);
    // The widest zig-zag lies farthest from its straight curve.
    expect(deviation.series[1].values[2]).toBeGreaterThan(deviation.series[1].values[0]);
    expect(deviation.series[1].values).toEqual(report.strokes.map((m) => m.deviationOnSurface!.maxPctD));
    expect(smoothness.series[1].values).toEqual(report.strokes.map((m) => m.smoothness.curve.resampled.meanDeg));
  });

  it('sorts a distribution, each value at the share of strokes at or below it, without NaN', () => {
    expect(sortedDistribution([3, Number.NaN, 1, 2], ['x', 'y', 'z', 'w'])).toEqual([
      { x: (1 / 3) * 100, y: 1, strokeId: 'z' },
      { x: (2 / 3) * 100, y: 2, strokeId: 'w' },
      { x: 100, y: 3, strokeId: 'x' },
    ]);
    expect(sortedDistribution([], [])).toEqual([]);
    const spread = spreadData(report);
    expect(spread.maxDeviationPctD.map((p) => p.strokeId)).toEqual(['b', 'a', 'c']);
    expect(spread.maxDeviationPctD.at(-1)?.y).toBe(report.strokes[2].deviationOnSurface!.maxPctD);
  });

  it('totals: the report total, summed point counts, and the mean of the on-surface SDs', () => {
    const total = analysisTotal(report);
    expect(total.dataSize).toEqual(report.total.dataSize);
    expect(total.deviationOnSurface).toEqual(report.total.deviationOnSurface);
    expect(total.freehandPointCount).toBe(21 + 41 + 11);
    expect(total.keyCount).toBe(6);
    expect(total.curvePointCount).toBe(9);
    const stds = report.strokes.map((m) => m.deviationOnSurface!.std);
    expect(total.deviationOnSurfaceMeanOfStds).toBeCloseTo((stds[0] + stds[1] + stds[2]) / 3, 12);
    expect(total.deviationOnSurfaceMeanOfStdsPctD).toBeCloseTo((total.deviationOnSurfaceMeanOfStds / 2) * 100, 9);
  });

  it('formats a missing figure as a dash and bytes with separators', () => {
    expect(formatFigure(Number.NaN, 2)).toBe('—');
    expect(formatFigure(1.23456, 2)).toBe('1.23');
    expect(formatBytes(1234567)).toBe('1,234,567');
  });
});
