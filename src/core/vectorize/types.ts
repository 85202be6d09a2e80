/**
 * Inputs and outputs of the vectorizer (`vectorizeStroke.ts`). Plain typed arrays so they cross to and from
 * the worker as transferables. Everything is in model space (the model file's coordinates and units).
 */
import type { SurfacePoint } from '../surface/SurfaceQuery';

/** A recorded freehand stroke as the vectorizer needs it. */
export interface StrokeInput {
  /** Surface points xyz, stride 3, in drawing order; at least one point. */
  points: Float64Array;
  /**
   * Unit pointer-ray directions xyz per point (stride 3), or null when none were recorded (a CSV without
   * ray columns): path projection then uses the span's mean surface normal instead.
   */
  rayDirections: Float64Array | null;
  /** Unit surface normals xyz per point (stride 3), or null (then taken from the surface). */
  normals: Float64Array | null;
}

/** Key points: the editable control points of a curve, each on the surface. */
export const KEY_STRIDE = 8;
/** Field offsets within one key point. */
export const K = { x: 0, y: 1, z: 2, nx: 3, ny: 4, nz: 5, mesh: 6, face: 7 } as const;

/** Writes a surface point into key slot `index` of `keys`. */
export function writeKey(keys: Float64Array, index: number, point: SurfacePoint): void {
  const b = index * KEY_STRIDE;
  keys[b + K.x] = point.x;
  keys[b + K.y] = point.y;
  keys[b + K.z] = point.z;
  keys[b + K.nx] = point.nx;
  keys[b + K.ny] = point.ny;
  keys[b + K.nz] = point.nz;
  keys[b + K.mesh] = point.mesh;
  keys[b + K.face] = point.face;
}

/** Reads key slot `index` of `keys` into a surface point (the inverse of {@link writeKey}). */
export function readKey(keys: Float64Array, index: number, out: SurfacePoint): SurfacePoint {
  const b = index * KEY_STRIDE;
  out.x = keys[b + K.x];
  out.y = keys[b + K.y];
  out.z = keys[b + K.z];
  out.nx = keys[b + K.nx];
  out.ny = keys[b + K.ny];
  out.nz = keys[b + K.nz];
  out.mesh = keys[b + K.mesh];
  out.face = keys[b + K.face];
  return out;
}

export interface VectorCurve {
  /** Keys, stride {@link KEY_STRIDE}. A closed curve does not repeat its first key at the end. */
  keys: Float64Array;
  /**
   * The dense on-surface polyline, xyz stride 3, from the first key to the last (closed: back to the
   * first, which is then repeated as the last point). Every vertex lies on the surface.
   */
  curve: Float64Array;
  closed: boolean;
}
