/**
 * The metrics report: the paper's figures (data size, deviation, smoothness) for a set of strokes paired
 * with their vector curves, as `draw2vector metrics --json` prints them and as the app writes them into
 * `metrics.json` / `metrics.csv`. One builder, so that both always give the same figures.
 *
 * ## Schema `draw2vector-metrics/1` (metrics.json)
 *
 * ```
 * {
 *   "schema": "draw2vector-metrics/1",
 *   "freehandFile": string | null,   // where the freehand rows came from (CLI --freehand), or null
 *   "vectorFile": string | null,     // where the vector rows came from (CLI --vector), or null
 *   "diagonal": {                    // D, the scale of every "% of D"
 *     "value": number,               // model units, > 0
 *     "from": "model" | "points",    // the model's bounding box, or that of all the pairs' points
 *     "model": string | null,        // the model's file name when from "model"
 *     "units": "m" | null            // "m" when the model declares metres (glTF), else null (unknown units)
 *   },
 *   "decimals": number,              // coordinate decimals of the byte counts: coordinateDecimals(D)
 *   "orientationAxes": {             // up and north (the pairs' axes) of every "orientation" below
 *     "up": [x, y, z], "north": [x, y, z]
 *   },
 *   "strokes": StrokeMetrics[],      // one per pair, in the given order (see strokeMetrics.ts), plus
 *                                    //   "deviationOnSurface": DeviationStats when a surface was given, and
 *                                    //   "orientation": ReportOrientation, the curve's best-fit plane
 *   "total": MetricsSummary          // see strokeMetrics.ts, plus "deviationOnSurface":
 *                                    //   {meanOfMeans, meanOfMeansPctD, maxOfMax, maxOfMaxPctD} with a surface
 * }
 *
 * ReportOrientation (orientation/curveOrientation.ts; the same plane as curves.csv, DXF and GLB give):
 * {
 *   "dipDeg": number | null,          // 0–90, null when the curve defines no plane
 *   "dipDirectionDeg": number | null, // 0–360 clockwise from north, null likewise
 *   "planarity": number,              // (λ2 − λ3) / λ1
 *   "linearity": number,              // (λ1 − λ2) / λ1
 *   "strength": number,               // ln(λ2 / λ3)
 *   "pointCount": number,             // curve points fitted (a closed curve's repeated end once)
 *   "undefinedReason": string | null  // why there is no plane (straight, in the face's own plane, …)
 * }
 * ```
 * Lengths are in model units (file space when the pairs are), percentages are of D, angles in degrees.
 * Averages over no values are NaN, which JSON writes as null. Later versions only add fields; a change of
 * meaning gets a new schema name. (`orientationAxes` and `orientation` were added within version 1: nothing
 * that was there changed meaning.)
 */
import { coordinateDecimals } from '../csv/numberFormat';
import type { Vec3 } from '../georef/modelFrame';
import { type CurveOrientation, curveOrientation, meanKeyNormal } from '../orientation/curveOrientation';
import { type OrientationAxes, Y_UP_AXES } from '../orientation/planeFit';
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import { KEY_STRIDE } from '../vectorize/types';
import type { DeviationStats } from './deviation';
import { curveToFreehandOnSurface } from './onSurfaceDeviation';
import { maxOf, meanOf } from './stats';
import { computeStrokeMetrics, type MetricsSummary, type StrokeMetrics, summarizeMetrics } from './strokeMetrics';

/** The schema name written into every report. */
export const METRICS_SCHEMA = 'draw2vector-metrics/1';

/** One stroke's two stages, in one space (model or file space; the report's lengths are in that space). */
export interface MetricsPair {
  /** The stroke's id (the report's `strokeId`). */
  id: string;
  /** Freehand points xyz, stride 3, at least one. */
  freehand: Float64Array;
  /** Unit pointer-ray directions per freehand point, stride 3, or null/absent (used only with a surface). */
  rayDirections?: Float64Array | null;
  vector: {
    /** Keys, stride {@link KEY_STRIDE} (position first; only positions are measured). */
    keys: Float64Array;
    /** Dense curve xyz, stride 3, at least one point (closed: the first point repeated at the end). */
    curve: Float64Array;
    closed: boolean;
  };
}

export interface MetricsReportOptions {
  /** D: the bounding-box diagonal of the model or of the points (model units, finite, > 0). */
  modelDiagonal: number;
  diagonalSource: 'model' | 'points';
  /** The model's file name (with diagonalSource "model"). @default null */
  modelName?: string | null;
  /** "m" when the model declares metres. @default null */
  units?: 'm' | null;
  /** Where the freehand rows were read from, or null. @default null */
  freehandFile?: string | null;
  /** Where the vector rows were read from, or null. @default null */
  vectorFile?: string | null;
  /**
   * The model's surface, in model space: adds each stroke's deviation from its freehand stroke laid on the
   * surface (`deviationOnSurface`).
   */
  surface?: SurfaceQuery;
  /** File space − model space, when the pairs are in file space and the surface in model space. @default [0, 0, 0] */
  surfaceOffset?: Vec3;
  /**
   * Up and north in the pairs' axes for the curves' dip and dip direction (`orientationAxesOf(frame)`).
   * @default up +Y, north −Z (glTF and the generated rock)
   */
  orientationAxes?: OrientationAxes;
}

/** The diagonal D as the report states it. */
export interface MetricsDiagonal {
  value: number;
  from: 'model' | 'points';
  model: string | null;
  units: 'm' | null;
}

/** A curve's best-fit plane as the report states it: every field always there (null where there is no plane). */
export interface ReportOrientation {
  dipDeg: number | null;
  dipDirectionDeg: number | null;
  planarity: number;
  linearity: number;
  strength: number;
  pointCount: number;
  undefinedReason: string | null;
}

/**
 * A stroke's figures in the report: {@link StrokeMetrics}, plus the on-surface deviation when a surface was given,
 * and its curve's orientation.
 */
export type ReportStrokeMetrics = StrokeMetrics & {
  deviationOnSurface?: DeviationStats;
  orientation: ReportOrientation;
};

/** The on-surface deviation over strokes: mean of the means, max of the maxima (model units and % of D). */
export interface OnSurfaceSummary {
  meanOfMeans: number;
  meanOfMeansPctD: number;
  maxOfMax: number;
  maxOfMaxPctD: number;
}

/** A report of schema {@link METRICS_SCHEMA}; see the module comment for the meaning of each field. */
export interface MetricsReport {
  schema: typeof METRICS_SCHEMA;
  freehandFile: string | null;
  vectorFile: string | null;
  diagonal: MetricsDiagonal;
  decimals: number;
  orientationAxes: { up: Vec3; north: Vec3 };
  strokes: ReportStrokeMetrics[];
  total: MetricsSummary & { deviationOnSurface?: OnSurfaceSummary };
}

/** A stroke whose metrics cannot be computed (an empty freehand stroke or curve). The message names the stroke. */
export class MetricsReportError extends Error {
  override name = 'MetricsReportError';
  constructor(
    readonly strokeId: string,
    readonly problem: string,
  ) {
    super(`stroke "${strokeId}": the metrics could not be computed (${problem})`);
  }
}

/**
 * Computes the report of `pairs` (in the given order). The field order of the result is the JSON's.
 * Throws a {@link MetricsReportError} for a pair that cannot be measured, and an Error for a bad D.
 */
export function buildMetricsReport(pairs: readonly MetricsPair[], options: MetricsReportOptions): MetricsReport {
  const D = options.modelDiagonal;
  if (!(D > 0) || !Number.isFinite(D)) throw new Error(`buildMetricsReport: modelDiagonal must be > 0 (got ${D})`);
  const decimals = coordinateDecimals(D);
  const { surface } = options;
  const offset = options.surfaceOffset ?? [0, 0, 0];
  const axes = options.orientationAxes ?? Y_UP_AXES;
  const strokes: ReportStrokeMetrics[] = pairs.map((p) => {
    const { keys, curve, closed } = p.vector;
    try {
      const metrics = computeStrokeMetrics(
        { strokeId: p.id, freehand: p.freehand, keys, curve, closed },
        { modelDiagonal: D, decimals },
      );
      const orientation = reportOrientation(curveOrientation(curve, axes, meanKeyNormal(keys)));
      if (!surface) return { ...metrics, orientation };
      // With the model: also the deviation from the freehand stroke as laid on its surface (no chord sag).
      const freehand = { points: shifted(p.freehand, offset), rayDirections: p.rayDirections ?? null };
      const onSurface = curveToFreehandOnSurface(shifted(curve, offset), freehand, surface, closed, D);
      return { ...metrics, deviationOnSurface: onSurface, orientation };
    } catch (error) {
      throw new MetricsReportError(p.id, error instanceof Error ? error.message : String(error));
    }
  });
  const total = summarizeMetrics(strokes);
  return {
    schema: METRICS_SCHEMA,
    freehandFile: options.freehandFile ?? null,
    vectorFile: options.vectorFile ?? null,
    diagonal: {
      value: D,
      from: options.diagonalSource,
      model: options.modelName ?? null,
      units: options.units ?? null,
    },
    decimals,
    orientationAxes: { up: [axes.up[0], axes.up[1], axes.up[2]], north: [axes.north[0], axes.north[1], axes.north[2]] },
    strokes,
    total: surface ? { ...total, deviationOnSurface: summarizeOnSurface(strokes) } : total,
  };
}

/** The orientation with every field present (JSON and CSV columns do not depend on whether there is a plane). */
export function reportOrientation(o: CurveOrientation): ReportOrientation {
  const defined = o.undefinedReason === undefined;
  return {
    dipDeg: defined ? o.dip : null,
    dipDirectionDeg: defined ? o.dipDirection : null,
    planarity: o.planarity,
    linearity: o.linearity,
    strength: o.strength,
    pointCount: o.pointCount,
    undefinedReason: defined ? null : o.undefinedReason,
  };
}

/** The report's orientation back as a {@link CurveOrientation} (to word it with `formatOrientation`). */
export function curveOrientationOfReport(r: ReportOrientation): CurveOrientation {
  const quality = { planarity: r.planarity, linearity: r.linearity, strength: r.strength, pointCount: r.pointCount };
  if (r.undefinedReason !== null || r.dipDeg === null || r.dipDirectionDeg === null)
    return { undefinedReason: r.undefinedReason ?? 'no plane', ...quality };
  return { dip: r.dipDeg, dipDirection: r.dipDirectionDeg, ...quality };
}

/**
 * The diagonal of the bounding box of every freehand point, key and curve point of `pairs` (their units), or
 * 0 when there are none or they are all at one place: D when no model is at hand.
 */
export function pairsDiagonal(pairs: readonly MetricsPair[]): number {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  const extend = (points: Float64Array, stride: number) => {
    for (let i = 0; i + 2 < points.length; i += stride) {
      for (let k = 0; k < 3; k++) {
        min[k] = Math.min(min[k], points[i + k]);
        max[k] = Math.max(max[k], points[i + k]);
      }
    }
  };
  for (const p of pairs) {
    extend(p.freehand, 3);
    extend(p.vector.keys, KEY_STRIDE);
    extend(p.vector.curve, 3);
  }
  const value = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
  return Number.isFinite(value) && value > 0 ? value : 0;
}

/** Over strokes: mean of the means, max of the maxima (NaN with no strokes, as in summarizeMetrics). */
function summarizeOnSurface(strokes: readonly ReportStrokeMetrics[]): OnSurfaceSummary {
  const all = strokes.map((m) => m.deviationOnSurface!);
  return {
    meanOfMeans: meanOf(all.map((d) => d.mean)),
    meanOfMeansPctD: meanOf(all.map((d) => d.meanPctD)),
    maxOfMax: maxOf(all.map((d) => d.max)),
    maxOfMaxPctD: maxOf(all.map((d) => d.maxPctD)),
  };
}

/** `points` (xyz stride 3) minus `offset`; the same array when the offset is zero. */
function shifted(points: Float64Array, offset: Vec3): Float64Array {
  if (offset[0] === 0 && offset[1] === 0 && offset[2] === 0) return points;
  const out = new Float64Array(points.length);
  for (let i = 0; i < points.length; i++) out[i] = points[i] - offset[i % 3];
  return out;
}

/** The report as the metrics.json file: `JSON.stringify(report, null, 2)` and a final newline (NaN → null). */
export function metricsReportJson(report: MetricsReport): string {
  return `${JSON.stringify(report, null, 2)}\n`;
}

/**
 * The report as the metrics.csv file: a header, one row per stroke and a total row. The first column, `row`,
 * says `stroke` or `total`; the others are the per-stroke fields of {@link ReportStrokeMetrics} flattened with
 * underscores (`deviation_curveToFreehand_maxPctD`, `orientation_dipDeg`), in the JSON's order. The total row
 * holds the aggregate the report's `total` gives for each column: sums of counts and bytes, the overall
 * reduction, the mean of the means and of the standard deviations, the max of the maxima; cells with no
 * aggregate (stroke id, closed, the on-surface std, the orientation) are empty. Numbers are written in full
 * (shortest round-trip form), NaN and null as an empty cell, booleans as true/false; "\n" line endings; a field is quoted only when it holds a comma, quote or line break.
 */
export function metricsReportCsv(report: MetricsReport): string {
  const withSurface = report.total.deviationOnSurface !== undefined;
  const columns = strokeColumns(withSurface);
  const lines = [['row', ...columns].join(',')];
  for (const stroke of report.strokes) {
    const flat = flatten(stroke);
    lines.push(['stroke', ...columns.map((name) => cell(flat.get(name)))].join(','));
  }
  const totals = totalCells(report);
  lines.push(['total', ...columns.map((name) => cell(totals.get(name)))].join(','));
  return `${lines.join('\n')}\n`;
}

type Cell = string | number | boolean | null | undefined;

/**
 * The per-stroke column names, flattened from the metrics of a one-point stroke: the columns follow the
 * schema's fields by construction, and a report without strokes still gets its header.
 */
function strokeColumns(withSurface: boolean): string[] {
  const one = new Float64Array(3);
  const metrics = computeStrokeMetrics(
    { strokeId: '', freehand: one, keys: new Float64Array(KEY_STRIDE), curve: one, closed: false },
    { modelDiagonal: 1 },
  );
  // In the JSON's field order: the on-surface deviation (with a surface), then the orientation.
  const shape: ReportStrokeMetrics = {
    ...metrics,
    ...(withSurface ? { deviationOnSurface: metrics.deviation.curveToFreehand } : {}),
    orientation: reportOrientation(curveOrientation(one, Y_UP_AXES)),
  };
  return [...flatten(shape).keys()];
}

/** Leaves of a plain object, keyed by their path joined with underscores, in field order. */
function flatten(value: object, prefix = '', out = new Map<string, Cell>()): Map<string, Cell> {
  for (const [key, v] of Object.entries(value)) {
    const name = prefix ? `${prefix}_${key}` : key;
    if (v !== null && typeof v === 'object') flatten(v, name, out);
    else out.set(name, v as Cell);
  }
  return out;
}

/** The total row's cells by column: the aggregate of each per-stroke column that has one. */
function totalCells(report: MetricsReport): Map<string, Cell> {
  const { strokes, total } = report;
  const out = new Map<string, Cell>();
  const sum = (pick: (m: ReportStrokeMetrics) => number) => strokes.reduce((a, m) => a + pick(m), 0);
  out.set('modelDiagonal', report.diagonal.value);
  out.set(
    'freehandPointCount',
    sum((m) => m.freehandPointCount),
  );
  out.set(
    'keyCount',
    sum((m) => m.keyCount),
  );
  out.set(
    'curvePointCount',
    sum((m) => m.curvePointCount),
  );
  out.set('dataSize_decimals', report.decimals);
  out.set('dataSize_freehandBytes', total.dataSize.freehandBytes);
  out.set('dataSize_keyBytes', total.dataSize.keyBytes);
  out.set('dataSize_curveBytes', total.dataSize.curveBytes);
  out.set('dataSize_reductionPct', total.dataSize.reductionPct);
  const deviation = (name: string, d: MetricsSummary['deviation']['curveToFreehand'], count: number) => {
    out.set(`${name}_count`, count);
    out.set(`${name}_mean`, d.meanOfMeans);
    out.set(`${name}_max`, d.maxOfMax);
    out.set(`${name}_std`, d.meanOfStds);
    out.set(`${name}_meanPctD`, d.meanOfMeansPctD);
    out.set(`${name}_maxPctD`, d.maxOfMaxPctD);
    out.set(`${name}_stdPctD`, d.meanOfStdsPctD);
  };
  const dev = total.deviation;
  deviation(
    'deviation_curveToFreehand',
    dev.curveToFreehand,
    sum((m) => m.deviation.curveToFreehand.count),
  );
  deviation(
    'deviation_freehandToCurve',
    dev.freehandToCurve,
    sum((m) => m.deviation.freehandToCurve.count),
  );
  out.set('deviation_hausdorff', dev.hausdorffMax);
  out.set('deviation_hausdorffPctD', dev.hausdorffMaxPctD);
  if (strokes.length > 0) out.set('smoothness_resampleStep', strokes[0].smoothness.resampleStep);
  for (const line of ['freehand', 'curve'] as const) {
    for (const kind of ['perVertex', 'resampled'] as const) {
      const name = `smoothness_${line}_${kind}`;
      const a = total.smoothness[line][kind];
      out.set(
        `${name}_count`,
        sum((m) => m.smoothness[line][kind].count),
      );
      out.set(`${name}_meanDeg`, a.meanOfMeansDeg);
      out.set(`${name}_stdDeg`, a.meanOfStdsDeg);
      out.set(`${name}_maxDeg`, a.maxOfMaxDeg);
    }
  }
  const onSurface = total.deviationOnSurface;
  if (onSurface) {
    out.set(
      'deviationOnSurface_count',
      sum((m) => m.deviationOnSurface?.count ?? 0),
    );
    out.set('deviationOnSurface_mean', onSurface.meanOfMeans);
    out.set('deviationOnSurface_max', onSurface.maxOfMax);
    out.set('deviationOnSurface_meanPctD', onSurface.meanOfMeansPctD);
    out.set('deviationOnSurface_maxPctD', onSurface.maxOfMaxPctD);
  }
  return out;
}

function cell(value: Cell): string {
  if (value === undefined || value === null) return '';
  if (typeof value === 'number') return Number.isFinite(value) ? String(value) : '';
  if (typeof value === 'boolean') return String(value);
  return /[",\r\n]/.test(value) ? `"${value.replace(/"/g, '""')}"` : value;
}
