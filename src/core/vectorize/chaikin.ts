/**
 * Chaikin's corner cutting (Chaikin 1974): each round replaces every edge by its ¼ and ¾ points, converging
 * to a quadratic B-spline. The paper's first choice; it pulls the curve inside the key polygon (it does
 * not pass through the keys), which is why Catmull-Rom is the default. Input: the key polygon, xyz (closed:
 * without repeating the first point). Open curves keep their end points; closed output repeats its first point.
 */
export function chaikin(points: Float64Array, closed: boolean, iterations: number): Float64Array {
  let current = points;
  for (let round = 0; round < iterations; round++) {
    const n = current.length / 3;
    if (n < 3) break;
    const edges = closed ? n : n - 1;
    const next = new Float64Array(edges * 2 * 3);
    let o = 0;
    if (!closed) {
      next[o++] = current[0];
      next[o++] = current[1];
      next[o++] = current[2];
    }
    for (let e = 0; e < edges; e++) {
      const a = e * 3;
      const b = ((e + 1) % n) * 3;
      const firstOpen = !closed && e === 0;
      const lastOpen = !closed && e === edges - 1;
      if (!firstOpen) for (let c = 0; c < 3; c++) next[o++] = 0.75 * current[a + c] + 0.25 * current[b + c];
      if (!lastOpen) for (let c = 0; c < 3; c++) next[o++] = 0.25 * current[a + c] + 0.75 * current[b + c];
    }
    if (!closed) for (let c = 0; c < 3; c++) next[o++] = current[(n - 1) * 3 + c];
    current = next;
  }
  if (!closed) return current;
  // Closed polylines repeat their first point at the end, like every curve the vectorizer returns.
  const out = new Float64Array(current.length + 3);
  out.set(current);
  out.set(current.subarray(0, 3), current.length);
  return out;
}
