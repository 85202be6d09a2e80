/**
 * Vectorize with Follow: a freehand stroke → a curve on the feature it was drawn along. The stroke, freed of
 * its tremor, is the guide of a feature-following search (followPath.ts); keys go along the followed path at
 * the vectorizer's tolerance (RDP), and each span between two keys is that stretch of the path, so the
 * curve is an ordinary editable one with smoothing `follow`. Where the corridor holds no feature, the result
 * is the ordinary vectorized curve and the outcome says why. Units: model units; settings' lengths are
 * fractions of the model diagonal D.
 */
import type { SurfaceAppearance } from '../surface/SurfaceAppearance';
import { createSurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import { polylineArc } from '../vectorize/joinSamples';
import { lowPass } from '../vectorize/lowPass';
import type { VectorizeSettings } from '../vectorize/options';
import { simplify } from '../vectorize/simplify';
import { KEY_STRIDE, type StrokeInput, type VectorCurve, writeKey } from '../vectorize/types';
import { resolveSettings, vectorizeStroke } from '../vectorize/vectorizeStroke';
import { type FollowedPath, followPath } from './followPath';
import type { FollowMeasure, FollowSettings } from './followSettings';

/** How a Follow went, for the panel and the QA handle. */
export interface FollowOutcome {
  /** True when the curve is on the feature; false when it is the ordinary vectorized curve. */
  followed: boolean;
  /** Why not, in words; null when followed. */
  reason: string | null;
  contrast: number;
  measures: FollowMeasure[];
  skipped: { measure: FollowMeasure; reason: string }[];
  /** The search grid: spacing (model units) and size. */
  spacing: number;
  nodes: number;
}

export interface FollowContext {
  settings: FollowSettings;
  appearance: SurfaceAppearance | null;
  /** The corridor's half-width, model units. */
  halfWidth: number;
}

/** The followed curve keeps points this many tolerances apart from the followed path's line at most. */
const DENSE_TOLERANCE = 0.1;
/** The guide: the stroke low-passed with this kernel (in tolerances), as the vectorizer's key selection. */
const GUIDE_SIGMA = 1.5;

export function followStroke(
  input: StrokeInput,
  surface: SurfaceQuery,
  settings: Partial<VectorizeSettings>,
  modelDiagonal: number,
  context: FollowContext,
): { curve: VectorCurve; outcome: FollowOutcome } {
  const s = resolveSettings(settings);
  const tolerance = s.tolerance * modelDiagonal;
  const arc = polylineArc(input.points);
  const guide = lowPass(input.points, arc.arc, arc.length, false, GUIDE_SIGMA * tolerance);
  const path = followPath(
    { guide, pinned: false, settings: context.settings, halfWidth: context.halfWidth, modelDiagonal },
    surface,
    context.appearance,
  );
  const outcome = outcomeOf(path);
  if (!path.found) return { curve: vectorizeStroke(input, surface, settings, modelDiagonal), outcome };
  return { curve: curveAlong(path.points, surface, tolerance), outcome };
}

/** Keys along a followed path at `tolerance`, and the path itself (lightly thinned) as the dense curve. */
export function curveAlong(points: Float64Array, surface: SurfaceQuery, tolerance: number): VectorCurve {
  const n = points.length / 3;
  const all = new Int32Array(n);
  for (let i = 0; i < n; i++) all[i] = i;
  const dense = simplify(points, false, all, DENSE_TOLERANCE * tolerance);
  const densePoints = new Float64Array(dense.length * 3);
  for (let k = 0; k < dense.length; k++) densePoints.set(points.subarray(dense[k] * 3, dense[k] * 3 + 3), k * 3);
  const keyIndices = simplify(points, false, dense, tolerance);
  const keys = new Float64Array(keyIndices.length * KEY_STRIDE);
  const hit = createSurfacePoint();
  for (let k = 0; k < keyIndices.length; k++) {
    const b = keyIndices[k] * 3;
    if (!surface.closestPoint(points[b], points[b + 1], points[b + 2], tolerance, hit))
      surface.closestPoint(points[b], points[b + 1], points[b + 2], Infinity, hit);
    // The key is the path's own point (on the surface to rounding), so it stays a vertex of the curve.
    hit.x = points[b];
    hit.y = points[b + 1];
    hit.z = points[b + 2];
    writeKey(keys, k, hit);
  }
  return { keys, curve: densePoints, closed: false };
}

export function outcomeOf(path: FollowedPath): FollowOutcome {
  return {
    followed: path.found,
    reason: path.reason,
    contrast: path.contrast,
    measures: path.measures,
    skipped: path.skipped,
    spacing: path.spacing,
    nodes: path.stations * path.lanes,
  };
}
