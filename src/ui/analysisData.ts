/**
 * What the Analysis panel shows, derived from a metrics report (core/metrics/report.ts) without computing any
 * figure anew: each stroke's figures with its curve, the whole drawing's, and the charts' series. Pure (no DOM,
 * no Chart.js), so it is unit-tested; field names are the report's.
 */
import type { RecordPair } from '../core/metrics/documentPairs';
import type { MetricsReport, ReportStrokeMetrics } from '../core/metrics/report';
import { meanOf } from '../core/metrics/stats';

/** A stroke's figures, as the report gives them, with the curve they were measured on. */
export type AnalysisStroke = ReportStrokeMetrics & { curveId: string | null };

/** The drawing's figures: the report's `total`, point counts summed, and the on-surface SDs averaged. */
export type AnalysisTotal = MetricsReport['total'] & {
  freehandPointCount: number;
  keyCount: number;
  curvePointCount: number;
  /** Mean over strokes of the on-surface standard deviation (model units and % of D); NaN with no strokes. */
  deviationOnSurfaceMeanOfStds: number;
  deviationOnSurfaceMeanOfStdsPctD: number;
};

/** The charts whose bars stand for strokes (click one to select its curve). */
export type BarChartName = 'dataSize' | 'deviation' | 'smoothness';

/** One series of a bar chart: `name` is the report field it plots (a path into {@link ReportStrokeMetrics}). */
export interface ChartSeries {
  name: string;
  label: string;
  values: number[];
}

export interface BarChartData {
  chart: BarChartName;
  title: string;
  /** The value axis' title. */
  axis: string;
  /** One category per stroke, in the report's order: "#1", "#2", … */
  labels: string[];
  strokeIds: string[];
  series: ChartSeries[];
}

/** One point of a sorted distribution: `x` the % of strokes at or below `y`, `strokeId` the stroke it is. */
export interface DistributionPoint {
  x: number;
  y: number;
  strokeId: string;
}

export interface SpreadData {
  /** The strokes' on-surface max deviation (% of D), sorted. */
  maxDeviationPctD: DistributionPoint[];
  /** The curves' mean turning angle after resampling (degrees), sorted. */
  curveAngleDeg: DistributionPoint[];
  /** The freehand strokes' mean turning angle after resampling (degrees), sorted. */
  freehandAngleDeg: DistributionPoint[];
}

/**
 * The curve each stroke was measured with: the pairs the report was computed from (`metricsPairing`, the
 * export's rule), so a bar or row of a stroke selects exactly the curve its figures are of.
 */
export function curveOfStroke(pairs: readonly RecordPair[]): Map<string, string> {
  return new Map(pairs.map(({ stroke, curve }) => [stroke.id, curve.id]));
}

/** Each stroke of the report with its curve id (null when the drawing no longer has it). */
export function analysisStrokes(report: MetricsReport, curveIds: ReadonlyMap<string, string>): AnalysisStroke[] {
  return report.strokes.map((m) => ({ ...m, curveId: curveIds.get(m.strokeId) ?? null }));
}

export function analysisTotal(report: MetricsReport): AnalysisTotal {
  const sum = (pick: (m: ReportStrokeMetrics) => number) => report.strokes.reduce((a, m) => a + pick(m), 0);
  const onSurface = report.strokes.flatMap((m) => (m.deviationOnSurface ? [m.deviationOnSurface] : []));
  return {
    ...report.total,
    freehandPointCount: sum((m) => m.freehandPointCount),
    keyCount: sum((m) => m.keyCount),
    curvePointCount: sum((m) => m.curvePointCount),
    deviationOnSurfaceMeanOfStds: meanOf(onSurface.map((d) => d.std)),
    deviationOnSurfaceMeanOfStdsPctD: meanOf(onSurface.map((d) => d.stdPctD)),
  };
}

/** The category label of the stroke at `index` in the report (the table's first column says the same). */
export function strokeLabel(index: number): string {
  return `#${index + 1}`;
}

/**
 * The bar charts, like the paper's figures: data size before and after (freehand against key bytes), the
 * deviation per stroke (on-surface mean and max, % of D), and smoothness before and after (mean turning angle
 * after resampling, freehand against curve).
 */
export function barCharts(report: MetricsReport): BarChartData[] {
  const strokes = report.strokes;
  const labels = strokes.map((_, i) => strokeLabel(i));
  const strokeIds = strokes.map((m) => m.strokeId);
  // Without a surface (never in the app: the worker has one) the chord figures stand in.
  const onSurface = (m: ReportStrokeMetrics) => m.deviationOnSurface ?? m.deviation.curveToFreehand;
  const series = (name: string, label: string, pick: (m: ReportStrokeMetrics) => number): ChartSeries => ({
    name,
    label,
    values: strokes.map(pick),
  });
  return [
    {
      chart: 'dataSize',
      title: 'Data size: freehand against vector (bytes)',
      axis: 'bytes',
      labels,
      strokeIds,
      series: [
        series('dataSize.freehandBytes', 'Freehand', (m) => m.dataSize.freehandBytes),
        series('dataSize.keyBytes', 'Vector keys', (m) => m.dataSize.keyBytes),
      ],
    },
    {
      chart: 'deviation',
      title: 'Deviation from the freehand stroke (% of D)',
      axis: '% of D',
      labels,
      strokeIds,
      series: [
        series('deviationOnSurface.meanPctD', 'Mean', (m) => onSurface(m).meanPctD),
        series('deviationOnSurface.maxPctD', 'Max (on surface)', (m) => onSurface(m).maxPctD),
      ],
    },
    {
      chart: 'smoothness',
      title: 'Smoothness: mean turning angle, resampled (°)',
      axis: 'degrees',
      labels,
      strokeIds,
      series: [
        series('smoothness.freehand.resampled.meanDeg', 'Freehand', (m) => m.smoothness.freehand.resampled.meanDeg),
        series('smoothness.curve.resampled.meanDeg', 'Curve', (m) => m.smoothness.curve.resampled.meanDeg),
      ],
    },
  ];
}

/**
 * A sorted distribution (an empirical CDF drawn as a line): the values in ascending order, each at the % of
 * strokes at or below it. NaN values (a stroke with no angles) are left out.
 */
export function sortedDistribution(values: readonly number[], strokeIds: readonly string[]): DistributionPoint[] {
  const points = values
    .map((y, i) => ({ y, strokeId: strokeIds[i] }))
    .filter((p) => Number.isFinite(p.y))
    .sort((a, b) => a.y - b.y);
  return points.map((p, i) => ({ x: ((i + 1) / points.length) * 100, y: p.y, strokeId: p.strokeId }));
}

/** The spread over the drawing: per-stroke max deviation and smoothness, each sorted. */
export function spreadData(report: MetricsReport): SpreadData {
  const ids = report.strokes.map((m) => m.strokeId);
  const pick = (f: (m: ReportStrokeMetrics) => number) => sortedDistribution(report.strokes.map(f), ids);
  return {
    maxDeviationPctD: pick((m) => (m.deviationOnSurface ?? m.deviation.curveToFreehand).maxPctD),
    curveAngleDeg: pick((m) => m.smoothness.curve.resampled.meanDeg),
    freehandAngleDeg: pick((m) => m.smoothness.freehand.resampled.meanDeg),
  };
}

/** A number for the panel: `digits` decimals, "—" when there is none (NaN, an average over nothing). */
export function formatFigure(value: number, digits: number): string {
  return Number.isFinite(value) ? value.toFixed(digits) : '—';
}

/** A byte count with thousands separators ("12,345"). */
export function formatBytes(bytes: number): string {
  return Number.isFinite(bytes) ? Math.round(bytes).toLocaleString('en-US') : '—';
}
