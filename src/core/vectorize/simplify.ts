/**
 * Stage (c), first half: error-bounded simplification (Ramer–Douglas–Peucker, 1972/73) of a polyline
 * restricted to candidate vertices: keeps the fewest candidates such that every polyline point lies within
 * `tolerance` (model units) of the simplified polyline. `fitKeys` then moves the keys so that the smooth
 * curve through them fits the stroke.
 *
 * @param candidates sorted polyline indices that may become keys (the path-walking vertices); for an open
 *   polyline they include the first and last point.
 * @returns the kept polyline indices, sorted.
 */
import { pointSegmentDistanceSq } from '../metrics/polylineDistance';

export function simplify(points: Float64Array, closed: boolean, candidates: Int32Array, tolerance: number): Int32Array {
  const n = points.length / 3;
  if (n <= 2 || candidates.length <= 2) return candidates.slice();
  const keep = new Uint8Array(n);
  const isCandidate = new Uint8Array(n);
  for (const c of candidates) isCandidate[c] = 1;
  const tol2 = tolerance * tolerance;
  // Closed loops: split at the first candidate and the candidate farthest from it, then simplify both halves.
  const first = candidates[0];
  const last = candidates[candidates.length - 1];
  // Pairs (a, b) of kept indices still to check; closed loops index past n to wrap around.
  const stack: number[] = [];
  if (closed) {
    let far = first;
    let farDist = -1;
    for (const c of candidates) {
      const d = dist2(points, c, first);
      if (d > farDist) {
        farDist = d;
        far = c;
      }
    }
    keep[first] = 1;
    keep[far] = 1;
    stack.push(first, far, far, first + n);
  } else {
    keep[first] = 1;
    keep[last] = 1;
    stack.push(first, last);
  }
  while (stack.length > 0) {
    const b = stack.pop() as number;
    const a = stack.pop() as number;
    let worst = -1;
    let worstDist = tol2;
    let worstAny = -1;
    let worstAnyDist = tol2;
    for (let i = a + 1; i < b; i++) {
      const d = segmentDist2(points, i % n, a % n, b % n);
      if (d > worstAnyDist) {
        worstAnyDist = d;
        worstAny = i;
      }
      if (isCandidate[i % n] && d > worstDist) {
        worstDist = d;
        worst = i;
      }
    }
    // A point beyond tolerance needs a key near it: the worst candidate, or (none qualifying) the point itself.
    if (worstAny < 0) continue;
    const split = worst >= 0 ? worst : worstAny;
    keep[split % n] = 1;
    stack.push(a, split, split, b);
  }
  const out: number[] = [];
  for (let i = 0; i < n; i++) if (keep[i]) out.push(i);
  return Int32Array.from(out);
}

function dist2(p: Float64Array, a: number, b: number): number {
  const dx = p[a * 3] - p[b * 3];
  const dy = p[a * 3 + 1] - p[b * 3 + 1];
  const dz = p[a * 3 + 2] - p[b * 3 + 2];
  return dx * dx + dy * dy + dz * dz;
}

/** Squared distance of point i to the segment a–b (points of one xyz array). */
export function segmentDist2(p: Float64Array, i: number, a: number, b: number): number {
  return pointSegmentDistanceSq(
    p[i * 3],
    p[i * 3 + 1],
    p[i * 3 + 2],
    p[a * 3],
    p[a * 3 + 1],
    p[a * 3 + 2],
    p[b * 3],
    p[b * 3 + 1],
    p[b * 3 + 2],
  );
}
