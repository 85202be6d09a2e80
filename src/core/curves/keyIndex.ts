import { KEY_STRIDE } from '../vectorize/types';

/**
 * For each key, the index of its point in the dense polyline `points` (xyz stride 3), for curves whose
 * polyline passes through its keys (the vectorizer's Catmull-Rom and plain output): walking forward, the
 * first point within `epsilon` (model units) of the key, else the nearest point from there on. Non-decreasing;
 * a closed curve's first key is point 0 (its repeat at the end is not a key).
 */
export function keyIndexOf(keys: Float64Array, points: Float64Array, epsilon: number): Int32Array {
  const keyCount = keys.length / KEY_STRIDE;
  const pointCount = points.length / 3;
  const index = new Int32Array(keyCount);
  const eps2 = epsilon * epsilon;
  let from = 0;
  for (let k = 0; k < keyCount; k++) {
    const x = keys[k * KEY_STRIDE];
    const y = keys[k * KEY_STRIDE + 1];
    const z = keys[k * KEY_STRIDE + 2];
    // The last key of an open curve is the last point; searching to the end also finds it there.
    let best = from;
    let bestD2 = Number.POSITIVE_INFINITY;
    for (let i = from; i < pointCount; i++) {
      const d2 = (points[i * 3] - x) ** 2 + (points[i * 3 + 1] - y) ** 2 + (points[i * 3 + 2] - z) ** 2;
      if (d2 < bestD2) {
        bestD2 = d2;
        best = i;
        if (d2 <= eps2) break;
      }
    }
    index[k] = best;
    from = best;
  }
  return index;
}
