/**
 * All of the paper's quantitative metrics for one stroke (data size, deviation, smoothness), as one plain
 * JSON-able object, and their aggregate over a study or a benchmark corpus.
 */
import { coordinateDecimals } from '../csv/numberFormat';
import { KEY_STRIDE } from '../vectorize/types';
import { type DataSize, reductionPct, strokeDataSize } from './dataSize';
import { type CurveDeviation, curveDeviation } from './deviation';
import { type AngleStats, angleStats, DEFAULT_RESAMPLE_STEP_FRACTION, resamplePolyline } from './smoothness';
import { maxOf, meanOf } from './stats';

/** One stroke's two stages, model units. */
export interface StrokeMetricsInput {
  strokeId: string;
  /** Freehand points xyz, stride 3, at least one. */
  freehand: Float64Array;
  /** Vector keys, stride {@link KEY_STRIDE} (position first). */
  keys: Float64Array;
  /** Dense vector curve xyz, stride 3, at least one point (closed: first point repeated at the end). */
  curve: Float64Array;
  closed: boolean;
}

export interface StrokeMetricsOptions {
  /** The model's bounding-box diagonal D (model units, > 0); the scale of every "% of D". */
  modelDiagonal: number;
  /** Coordinate decimals of the byte counts. @default coordinateDecimals(modelDiagonal) */
  decimals?: number;
  /** Arc-length step of the resampled smoothness (model units). @default DEFAULT_RESAMPLE_STEP_FRACTION × D */
  resampleStep?: number;
}

/** Turning angles of one polyline, at its own vertices and after resampling. */
export interface PolylineSmoothness {
  perVertex: AngleStats;
  resampled: AngleStats;
}

export interface StrokeMetrics {
  strokeId: string;
  closed: boolean;
  /** D (model units). */
  modelDiagonal: number;
  freehandPointCount: number;
  keyCount: number;
  curvePointCount: number;
  dataSize: DataSize;
  deviation: CurveDeviation;
  smoothness: {
    /** The arc-length step used for `resampled` (model units). */
    resampleStep: number;
    freehand: PolylineSmoothness;
    curve: PolylineSmoothness;
  };
}

/** Computes every metric of one stroke; see {@link StrokeMetrics}. */
export function computeStrokeMetrics(input: StrokeMetricsInput, options: StrokeMetricsOptions): StrokeMetrics {
  const { strokeId, freehand, keys, curve, closed } = input;
  const D = options.modelDiagonal;
  if (!(D > 0) || !Number.isFinite(D)) throw new Error('computeStrokeMetrics: modelDiagonal must be > 0');
  if (freehand.length < 3 || curve.length < 3) throw new Error('computeStrokeMetrics: empty freehand or curve');
  const decimals = options.decimals ?? coordinateDecimals(D);
  const step = options.resampleStep ?? DEFAULT_RESAMPLE_STEP_FRACTION * D;
  const smoothness = (points: Float64Array): PolylineSmoothness => ({
    perVertex: angleStats(points, closed),
    resampled: angleStats(resamplePolyline(points, step, closed), closed),
  });
  return {
    strokeId,
    closed,
    modelDiagonal: D,
    freehandPointCount: freehand.length / 3,
    keyCount: keys.length / KEY_STRIDE,
    curvePointCount: curve.length / 3,
    dataSize: strokeDataSize(strokeId, freehand, keys, curve, decimals),
    deviation: curveDeviation(freehand, curve, closed, D),
    smoothness: { resampleStep: step, freehand: smoothness(freehand), curve: smoothness(curve) },
  };
}

/** Aggregate of one direction of deviation over strokes. Percentages average the per-stroke % of D. */
export interface DeviationSummary {
  /** Mean over strokes of the per-stroke mean distance (model units). */
  meanOfMeans: number;
  meanOfMeansPctD: number;
  /** Largest distance of any stroke (model units). */
  maxOfMax: number;
  maxOfMaxPctD: number;
  /** Mean over strokes of the per-stroke standard deviation (model units). */
  meanOfStds: number;
  meanOfStdsPctD: number;
}

/** Aggregate of turning angles over strokes (strokes without angles are left out). */
export interface AngleSummary {
  meanOfMeansDeg: number;
  meanOfStdsDeg: number;
  maxOfMaxDeg: number;
}

export interface MetricsSummary {
  strokeCount: number;
  dataSize: {
    freehandBytes: number;
    keyBytes: number;
    curveBytes: number;
    /** Reduction of the totals: (1 − Σ keyBytes / Σ freehandBytes) × 100. */
    reductionPct: number;
    /** Mean of the per-stroke reductions (the paper's "average reduction"). */
    meanReductionPct: number;
  };
  deviation: {
    curveToFreehand: DeviationSummary;
    freehandToCurve: DeviationSummary;
    hausdorffMean: number;
    hausdorffMeanPctD: number;
    hausdorffMax: number;
    hausdorffMaxPctD: number;
  };
  smoothness: {
    freehand: { perVertex: AngleSummary; resampled: AngleSummary };
    curve: { perVertex: AngleSummary; resampled: AngleSummary };
  };
}

/**
 * Aggregates {@link computeStrokeMetrics} results: means of the per-stroke means and standard deviations,
 * maxima of the maxima, byte totals and the overall reduction. With no strokes the averages are NaN
 * (null once JSON-serialized) and the totals 0.
 */
export function summarizeMetrics(list: readonly StrokeMetrics[]): MetricsSummary {
  const freehandBytes = sum(list.map((m) => m.dataSize.freehandBytes));
  const keyBytes = sum(list.map((m) => m.dataSize.keyBytes));
  const deviation = (pick: (m: StrokeMetrics) => CurveDeviation['curveToFreehand']): DeviationSummary => {
    const d = list.map(pick);
    return {
      meanOfMeans: meanOf(d.map((s) => s.mean)),
      meanOfMeansPctD: meanOf(d.map((s) => s.meanPctD)),
      maxOfMax: maxOf(d.map((s) => s.max)),
      maxOfMaxPctD: maxOf(d.map((s) => s.maxPctD)),
      meanOfStds: meanOf(d.map((s) => s.std)),
      meanOfStdsPctD: meanOf(d.map((s) => s.stdPctD)),
    };
  };
  const angles = (pick: (m: StrokeMetrics) => AngleStats): AngleSummary => {
    const a = list.map(pick).filter((s) => s.count > 0);
    return {
      meanOfMeansDeg: meanOf(a.map((s) => s.meanDeg)),
      meanOfStdsDeg: meanOf(a.map((s) => s.stdDeg)),
      maxOfMaxDeg: maxOf(a.map((s) => s.maxDeg)),
    };
  };
  return {
    strokeCount: list.length,
    dataSize: {
      freehandBytes,
      keyBytes,
      curveBytes: sum(list.map((m) => m.dataSize.curveBytes)),
      reductionPct: list.length > 0 ? reductionPct(freehandBytes, keyBytes) : Number.NaN,
      meanReductionPct: meanOf(list.map((m) => m.dataSize.reductionPct)),
    },
    deviation: {
      curveToFreehand: deviation((m) => m.deviation.curveToFreehand),
      freehandToCurve: deviation((m) => m.deviation.freehandToCurve),
      hausdorffMean: meanOf(list.map((m) => m.deviation.hausdorff)),
      hausdorffMeanPctD: meanOf(list.map((m) => m.deviation.hausdorffPctD)),
      hausdorffMax: maxOf(list.map((m) => m.deviation.hausdorff)),
      hausdorffMaxPctD: maxOf(list.map((m) => m.deviation.hausdorffPctD)),
    },
    smoothness: {
      freehand: {
        perVertex: angles((m) => m.smoothness.freehand.perVertex),
        resampled: angles((m) => m.smoothness.freehand.resampled),
      },
      curve: {
        perVertex: angles((m) => m.smoothness.curve.perVertex),
        resampled: angles((m) => m.smoothness.curve.resampled),
      },
    },
  };
}

function sum(values: readonly number[]): number {
  let s = 0;
  for (const v of values) s += v;
  return s;
}
