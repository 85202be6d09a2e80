/**
 * Deviation per curve vertex, for the live-tuning heat map: each vertex's distance (model units) to the
 * freehand stroke as laid on the surface ({@link freehandOnSurface}), the same measure as the headline
 * `deviationOnSurface` of the metrics, kept per vertex instead of summarized.
 */
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import { type FreehandSamples, freehandOnSurface } from './onSurfaceDeviation';
import { distancesToPolyline } from './polylineDistance';

/** Smallest, largest and mean of a set of distances (model units); all 0 for an empty set. */
export interface DistanceRange {
  min: number;
  max: number;
  mean: number;
}

/**
 * Each vertex of `curve` (xyz stride 3) → its distance to `laidFreehand`, the freehand stroke already laid on
 * the surface (which closes a loop itself, so the polyline is taken as open).
 */
export function curvePointDistances(curve: Float64Array, laidFreehand: Float64Array): Float64Array {
  return distancesToPolyline(curve, laidFreehand, false);
}

/**
 * Each curve vertex's distance to the freehand stroke as laid on the surface: the stroke is laid first
 * (`closed` for an outline), as the on-surface deviation metric does.
 */
export function distancesToFreehandOnSurface(
  curve: Float64Array,
  freehand: FreehandSamples,
  surface: SurfaceQuery,
  closed: boolean,
  modelDiagonal: number,
): Float64Array {
  return curvePointDistances(curve, freehandOnSurface(freehand, surface, closed, modelDiagonal));
}

/** Min, max and mean of `distances` (one pass, no allocation). */
export function distanceRange(distances: ArrayLike<number>): DistanceRange {
  const n = distances.length;
  if (n === 0) return { min: 0, max: 0, mean: 0 };
  let min = Number.POSITIVE_INFINITY;
  let max = 0;
  let sum = 0;
  for (let i = 0; i < n; i++) {
    const d = distances[i];
    if (d < min) min = d;
    if (d > max) max = d;
    sum += d;
  }
  return { min, max, mean: sum / n };
}
