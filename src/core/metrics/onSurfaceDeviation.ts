/**
 * Deviation from the freehand stroke as laid on the surface: each chord between two consecutive samples
 * follows the surface (the vectorizer's path projection, `projectPath`), instead of cutting straight
 * through the model or across a hollow. The paper's measure ({@link deviationStats} to the straight chords)
 * charges a curve that stays on the surface with the sag of such chords: where a fast stroke jumps a crease
 * or a thin feature, its chords pass up to ~0.5% of D off the surface, and no curve on the surface comes
 * nearer to them than that. This measure does not. It needs the surface, so it is not part of
 * `computeStrokeMetrics`. Units: model units; percentages of the model diagonal D.
 */
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import { DEFAULT_SETTINGS } from '../vectorize/options';
import { projectPath } from '../vectorize/projectPath';
import { type DeviationStats, deviationStats } from './deviation';

/** A recorded freehand stroke: samples on the surface and, when recorded, the pointer rays (xyz stride 3). */
export interface FreehandSamples {
  points: Float64Array;
  rayDirections: Float64Array | null;
}

/**
 * The freehand stroke laid onto the surface, xyz stride 3: every sample, with the surface path between each
 * two consecutive ones (closed: back to the first). Chords are laid as the vectorizer lays its curve's
 * segments, in the plane of the chord and the recorded rays, halved where the surface folds away.
 * @param step the projection's tolerance (model units); by default the vectorizer's default tolerance × D.
 */
export function freehandOnSurface(
  freehand: FreehandSamples,
  surface: SurfaceQuery,
  closed: boolean,
  modelDiagonal: number,
  step = DEFAULT_SETTINGS.tolerance * modelDiagonal,
): Float64Array {
  const { points, rayDirections: rays } = freehand;
  const n = points.length / 3;
  const loop = closed && n > 2;
  const path = loop ? new Float64Array(points.length + 3) : points;
  if (loop) {
    path.set(points);
    path.set(points.subarray(0, 3), points.length);
  }
  const directionAt = (i: number, out: Float64Array): boolean => {
    if (rays === null) return false;
    const b = (i % n) * 3;
    out[0] = rays[b];
    out[1] = rays[b + 1];
    out[2] = rays[b + 2];
    return true;
  };
  return projectPath(path, surface, directionAt, step).points;
}

/**
 * Each curve vertex's distance to the freehand stroke as laid on the surface ({@link freehandOnSurface}):
 * the paper's curve → freehand deviation without the chords' sag.
 */
export function curveToFreehandOnSurface(
  curve: Float64Array,
  freehand: FreehandSamples,
  surface: SurfaceQuery,
  closed: boolean,
  modelDiagonal: number,
): DeviationStats {
  return deviationStats(curve, freehandOnSurface(freehand, surface, closed, modelDiagonal), modelDiagonal);
}
