/**
 * Pure edits of a curve's key points (stride {@link KEY_STRIDE}), each returning a new array so that the
 * document and its undo history can keep the old one, and the picking queries the editor needs: which
 * key is nearest to a click, and where on the dense polyline (in which key span) a click falls.
 * Units: model units.
 */
import type { SurfacePoint } from '../surface/SurfaceQuery';
import { K, KEY_STRIDE, writeKey } from '../vectorize/types';

export { writeKey };

/** The number of keys in a key array. */
export function keyCount(keys: Float64Array): number {
  return keys.length / KEY_STRIDE;
}

/** Keys with `point` inserted before key `atIndex` (0 … count; count appends). */
export function insertKey(keys: Float64Array, atIndex: number, point: SurfacePoint): Float64Array {
  const count = keyCount(keys);
  checkIndex(atIndex, count + 1, 'insertKey');
  const out = new Float64Array(keys.length + KEY_STRIDE);
  out.set(keys.subarray(0, atIndex * KEY_STRIDE), 0);
  writeKey(out, atIndex, point);
  out.set(keys.subarray(atIndex * KEY_STRIDE), (atIndex + 1) * KEY_STRIDE);
  return out;
}

/** Keys without key `index`. */
export function removeKey(keys: Float64Array, index: number): Float64Array {
  checkIndex(index, keyCount(keys), 'removeKey');
  const out = new Float64Array(keys.length - KEY_STRIDE);
  out.set(keys.subarray(0, index * KEY_STRIDE), 0);
  out.set(keys.subarray((index + 1) * KEY_STRIDE), index * KEY_STRIDE);
  return out;
}

/** Keys with key `index` replaced by `point`. */
export function replaceKey(keys: Float64Array, index: number, point: SurfacePoint): Float64Array {
  checkIndex(index, keyCount(keys), 'replaceKey');
  const out = keys.slice();
  writeKey(out, index, point);
  return out;
}

function checkIndex(index: number, limit: number, name: string): void {
  if (!Number.isInteger(index) || index < 0 || index >= limit)
    throw new RangeError(`${name}: index ${index} is outside 0 … ${limit - 1}`);
}

export interface NearestKey {
  /** The key's index, −1 when there are no keys. */
  index: number;
  /** Its distance from the query point (Infinity when there are no keys). */
  distance: number;
}

/** The key nearest to (x, y, z) (straight-line distance). */
export function nearestKey(keys: Float64Array, x: number, y: number, z: number): NearestKey {
  let best = -1;
  let bestD2 = Number.POSITIVE_INFINITY;
  for (let k = 0, n = keyCount(keys); k < n; k++) {
    const b = k * KEY_STRIDE;
    const dx = keys[b + K.x] - x;
    const dy = keys[b + K.y] - y;
    const dz = keys[b + K.z] - z;
    const d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < bestD2) {
      bestD2 = d2;
      best = k;
    }
  }
  return { index: best, distance: Math.sqrt(bestD2) };
}

export interface NearestOnCurve {
  /**
   * The key span the point lies in: between key `span` and key `span + 1` (closed: the last span runs from
   * the last key back to key 0). Inserting a key there means inserting it at index `span + 1`. −1 when the
   * polyline is empty.
   */
  span: number;
  /** The polyline segment: from point `pointIndex` to `pointIndex + 1` (a one-point polyline: 0). */
  pointIndex: number;
  /** Fraction along that segment, 0 … 1. */
  t: number;
  distance: number;
  /** The nearest point of the polyline. */
  x: number;
  y: number;
  z: number;
}

/**
 * The point of the dense polyline `points` (xyz stride 3) nearest to (x, y, z), and the key span it lies
 * in. `keyIndex` gives each key's point index (as from `buildCurve`); `closed` says the polyline ends
 * back at its first point. Brute force over the segments: curves have hundreds to a few thousand points.
 */
export function nearestOnCurve(
  points: Float64Array,
  keyIndex: Int32Array,
  closed: boolean,
  x: number,
  y: number,
  z: number,
): NearestOnCurve {
  const n = points.length / 3;
  const result: NearestOnCurve = { span: -1, pointIndex: 0, t: 0, distance: Number.POSITIVE_INFINITY, x, y, z };
  if (n === 0) return result;
  let bestD2 = Number.POSITIVE_INFINITY;
  if (n === 1) {
    bestD2 = (points[0] - x) ** 2 + (points[1] - y) ** 2 + (points[2] - z) ** 2;
    result.x = points[0];
    result.y = points[1];
    result.z = points[2];
  }
  for (let i = 0; i + 1 < n; i++) {
    const ax = points[i * 3];
    const ay = points[i * 3 + 1];
    const az = points[i * 3 + 2];
    const ex = points[i * 3 + 3] - ax;
    const ey = points[i * 3 + 4] - ay;
    const ez = points[i * 3 + 5] - az;
    const len2 = ex * ex + ey * ey + ez * ez;
    let t = len2 > 0 ? ((x - ax) * ex + (y - ay) * ey + (z - az) * ez) / len2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const qx = ax + t * ex;
    const qy = ay + t * ey;
    const qz = az + t * ez;
    const d2 = (qx - x) ** 2 + (qy - y) ** 2 + (qz - z) ** 2;
    if (d2 < bestD2) {
      bestD2 = d2;
      result.pointIndex = i;
      result.t = t;
      result.x = qx;
      result.y = qy;
      result.z = qz;
    }
  }
  result.distance = Math.sqrt(bestD2);
  result.span = spanOfSegment(keyIndex, closed, result.pointIndex);
  return result;
}

/**
 * The key span holding polyline segment `segment` (from point `segment` to `segment + 1`): the last key
 * at or before its start. Open curves have one span fewer than keys, so a segment at the last key belongs
 * to the span before it.
 */
export function spanOfSegment(keyIndex: Int32Array, closed: boolean, segment: number): number {
  const keys = keyIndex.length;
  if (keys === 0) return -1;
  const spans = keys < 2 ? 0 : closed ? keys : keys - 1;
  if (spans === 0) return 0;
  // Binary search: keyIndex is increasing.
  let lo = 0;
  let hi = keys - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (keyIndex[mid] <= segment) lo = mid;
    else hi = mid - 1;
  }
  return lo < spans ? lo : spans - 1;
}
