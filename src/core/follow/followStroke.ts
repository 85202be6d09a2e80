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
import { joinSamples, polylineArc } from '../vectorize/joinSamples';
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
  // One point, a bad diagonal, NaN: the vectorizer's own checks and messages.
  if (input.points.length < 6 || !(modelDiagonal > 0) || !input.points.every(Number.isFinite))
    return { curve: vectorizeStroke(input, surface, settings, modelDiagonal), outcome: NOT_FOLLOWED };
  const tolerance = s.tolerance * modelDiagonal;
  // An outline whose ends meet is followed round as a loop (the guide closed) and stays closed.
  const joined = joinSamples(input.points, 1e-7 * modelDiagonal, s.closeDistance * modelDiagonal);
  const closed = joined.closed;
  const source = closed ? joined : { points: input.points, ...polylineArcOf(input.points) };
  let guide = lowPass(source.points, source.arcLength, source.length, closed, GUIDE_SIGMA * tolerance);
  if (closed) guide = withFirstRepeated(guide);
  const path = followPath(
    { guide, pinned: false, settings: context.settings, halfWidth: context.halfWidth, modelDiagonal },
    surface,
    context.appearance,
  );
  const outcome = outcomeOf(path);
  if (!path.found) return { curve: vectorizeStroke(input, surface, settings, modelDiagonal), outcome };
  const loop = closed && endsMeet(path.points, s.closeDistance * modelDiagonal);
  return { curve: curveAlong(path.points, surface, tolerance, loop), outcome };
}

const NOT_FOLLOWED: FollowOutcome = {
  followed: false,
  reason: 'the stroke is too short to follow',
  contrast: 0,
  measures: [],
  skipped: [],
  spacing: 0,
  nodes: 0,
};

function polylineArcOf(points: Float64Array): { arcLength: Float64Array; length: number } {
  const { arc, length } = polylineArc(points);
  return { arcLength: arc, length };
}

function withFirstRepeated(points: Float64Array): Float64Array {
  const out = new Float64Array(points.length + 3);
  out.set(points);
  out.set(points.subarray(0, 3), points.length);
  return out;
}

function endsMeet(points: Float64Array, distance: number): boolean {
  const n = points.length;
  return Math.hypot(points[0] - points[n - 3], points[1] - points[n - 2], points[2] - points[n - 1]) <= distance;
}

/**
 * Keys along a followed path at `tolerance`, and the path itself (lightly thinned) as the dense curve. A
 * `closed` path (its ends meet) becomes a closed curve: its last point is dropped for the first, repeated.
 */
export function curveAlong(
  points: Float64Array,
  surface: SurfaceQuery,
  tolerance: number,
  closed = false,
): VectorCurve {
  if (closed && points.length >= 12) points = points.subarray(0, points.length - 3);
  else closed = false;
  const n = points.length / 3;
  const all = new Int32Array(n);
  for (let i = 0; i < n; i++) all[i] = i;
  const dense = simplify(points, closed, all, DENSE_TOLERANCE * tolerance);
  const densePoints = new Float64Array((dense.length + (closed ? 1 : 0)) * 3);
  for (let k = 0; k < dense.length; k++) densePoints.set(points.subarray(dense[k] * 3, dense[k] * 3 + 3), k * 3);
  if (closed) densePoints.set(densePoints.subarray(0, 3), dense.length * 3);
  let keyIndices = simplify(points, closed, dense, tolerance);
  // A closed curve needs three keys.
  if (closed && keyIndices.length < 3) keyIndices = evenly(dense, 3);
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
  return { keys, curve: densePoints, closed };
}

/** `count` entries of `indices`, evenly spread. */
function evenly(indices: Int32Array, count: number): Int32Array {
  const out = new Int32Array(count);
  for (let k = 0; k < count; k++) out[k] = indices[Math.floor((k * indices.length) / count)];
  return out;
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
