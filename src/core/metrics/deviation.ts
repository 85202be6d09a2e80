/**
 * Curve accuracy (the paper's deviation metric): how far each vertex of one polyline lies from the other
 * polyline, as exact point-to-segment distances. Reported both ways, since a vector curve that stops short
 * of the freehand stroke's ends only shows in the freehand → curve direction, and as the symmetric
 * (discrete) Hausdorff distance, the larger of the two maxima.
 */
import { distancesToPolyline } from './polylineDistance';
import { sampleStats } from './stats';

/** Distances of one polyline's vertices to another polyline: model units and % of the model diagonal D. */
export interface DeviationStats {
  /** Number of vertices measured. */
  count: number;
  /** Mean distance (model units). */
  mean: number;
  /** Largest distance (model units). */
  max: number;
  /** Population standard deviation of the distances (model units). */
  std: number;
  /** mean / D × 100. */
  meanPctD: number;
  /** max / D × 100. */
  maxPctD: number;
  /** std / D × 100. */
  stdPctD: number;
}

/** Both directions of the deviation between a vector curve and its freehand stroke. */
export interface CurveDeviation {
  /** Each curve vertex → the freehand polyline (the paper's measure). */
  curveToFreehand: DeviationStats;
  /** Each freehand point → the curve polyline (catches truncated or missing parts). */
  freehandToCurve: DeviationStats;
  /** Symmetric Hausdorff distance between the vertex sets and the polylines (model units). */
  hausdorff: number;
  /** hausdorff / D × 100. */
  hausdorffPctD: number;
}

/**
 * Distances of every vertex of `from` (xyz stride 3) to the polyline `to` (xyz stride 3, closed adds its
 * closing segment), summarized in model units and as % of `modelDiagonal` (D, model units, > 0).
 */
export function deviationStats(
  from: Float64Array,
  to: Float64Array,
  modelDiagonal: number,
  toClosed = false,
): DeviationStats {
  const s = sampleStats(distancesToPolyline(from, to, toClosed));
  const pct = 100 / modelDiagonal;
  return {
    count: s.count,
    mean: s.mean,
    max: s.max,
    std: s.std,
    meanPctD: s.mean * pct,
    maxPctD: s.max * pct,
    stdPctD: s.std * pct,
  };
}

/**
 * Deviation between a freehand stroke and its vector curve, both xyz stride 3 with at least one point. For
 * a closed stroke both polylines are taken as closed loops: the curve repeats its first point anyway, and
 * the freehand stroke's small closing gap is the part the user meant to be closed.
 */
export function curveDeviation(
  freehand: Float64Array,
  curve: Float64Array,
  closed: boolean,
  modelDiagonal: number,
): CurveDeviation {
  const curveToFreehand = deviationStats(curve, freehand, modelDiagonal, closed);
  const freehandToCurve = deviationStats(freehand, curve, modelDiagonal, closed);
  const hausdorff = Math.max(curveToFreehand.max, freehandToCurve.max);
  return { curveToFreehand, freehandToCurve, hausdorff, hausdorffPctD: (hausdorff * 100) / modelDiagonal };
}
