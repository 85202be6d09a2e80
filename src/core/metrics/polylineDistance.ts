/**
 * Exact Euclidean distance from points to a polyline (the nearest point on any of its segments), for the
 * deviation metric. A bounding-volume hierarchy over the segments keeps 10k × 10k queries at about
 * n·log m instead of n·m. Polylines are xyz stride-3 Float64Arrays in model units.
 */

/** Segments per BVH leaf: small enough to prune well, large enough to keep the tree shallow. */
const LEAF_SIZE = 4;

/** Squared distance from p to the segment a–b (a degenerate segment is its point). */
export function pointSegmentDistanceSq(
  px: number,
  py: number,
  pz: number,
  ax: number,
  ay: number,
  az: number,
  bx: number,
  by: number,
  bz: number,
): number {
  const ux = bx - ax;
  const uy = by - ay;
  const uz = bz - az;
  const wx = px - ax;
  const wy = py - ay;
  const wz = pz - az;
  const len2 = ux * ux + uy * uy + uz * uz;
  let t = len2 > 0 ? (wx * ux + wy * uy + wz * uz) / len2 : 0;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  const dx = wx - t * ux;
  const dy = wy - t * uy;
  const dz = wz - t * uz;
  return dx * dx + dy * dy + dz * dz;
}

/**
 * A polyline prepared for nearest-distance queries. A single vertex counts as one zero-length segment;
 * `closed` adds the segment from the last vertex back to the first (skipped when they coincide).
 */
export class PolylineDistanceIndex {
  /** Number of segments indexed. */
  readonly segmentCount: number;
  /** Segment endpoints in leaf order, 6 numbers (a then b) per segment. */
  private readonly seg: Float64Array;
  /** Per node: AABB (min xyz, max xyz). */
  private readonly box: Float64Array;
  /** Per node: first child (inner) or first segment (leaf). */
  private readonly first: Int32Array;
  /** Per node: segment count for leaves, −1 for inner nodes (children are first and first + 1). */
  private readonly count: Int32Array;
  private readonly stack: Int32Array;
  /** The segment nearest to the previous query: its distance bounds the next, nearby query. */
  private lastSegment = 0;

  constructor(points: Float64Array, closed = false) {
    const n = Math.floor(points.length / 3);
    if (n === 0) throw new Error('PolylineDistanceIndex: empty polyline');
    const wrap =
      closed &&
      n > 2 &&
      (points[0] !== points[3 * n - 3] || points[1] !== points[3 * n - 2] || points[2] !== points[3 * n - 1]);
    const m = n === 1 ? 1 : n - 1 + (wrap ? 1 : 0);
    this.segmentCount = m;

    // Endpoints in input order and centroids for the splits.
    const raw = new Float64Array(6 * m);
    const centre = new Float64Array(3 * m);
    for (let s = 0; s < m; s++) {
      const i = n === 1 ? 0 : s;
      const j = n === 1 ? 0 : (s + 1) % n;
      for (let k = 0; k < 3; k++) {
        raw[6 * s + k] = points[3 * i + k];
        raw[6 * s + 3 + k] = points[3 * j + k];
        centre[3 * s + k] = 0.5 * (points[3 * i + k] + points[3 * j + k]);
      }
    }

    const order = new Int32Array(m);
    for (let s = 0; s < m; s++) order[s] = s;
    // Leaves hold at least 2 segments (a node splits only above LEAF_SIZE), so 2m + 1 nodes always suffice.
    const maxNodes = 2 * m + 1;
    this.box = new Float64Array(6 * maxNodes);
    this.first = new Int32Array(maxNodes);
    this.count = new Int32Array(maxNodes);

    // Top-down median split on the longest centroid axis; children of node i are allocated as a pair.
    let nodes = 1;
    let maxDepth = 0;
    const work: Array<[node: number, start: number, end: number, depth: number]> = [[0, 0, m, 0]];
    while (work.length > 0) {
      const [node, start, end, depth] = work.pop()!;
      if (depth > maxDepth) maxDepth = depth;
      this.fitBox(node, raw, order, start, end);
      if (end - start <= LEAF_SIZE) {
        this.first[node] = start;
        this.count[node] = end - start;
        continue;
      }
      let axis = 0;
      let best = -1;
      for (let k = 0; k < 3; k++) {
        let lo = Number.POSITIVE_INFINITY;
        let hi = Number.NEGATIVE_INFINITY;
        for (let s = start; s < end; s++) {
          const c = centre[3 * order[s] + k];
          if (c < lo) lo = c;
          if (c > hi) hi = c;
        }
        if (hi - lo > best) {
          best = hi - lo;
          axis = k;
        }
      }
      // Ties broken by index so that the tree (and so nothing observable, but timings) is deterministic.
      order.subarray(start, end).sort((p, q) => centre[3 * p + axis] - centre[3 * q + axis] || p - q);
      const mid = (start + end) >> 1;
      const left = nodes;
      nodes += 2;
      this.first[node] = left;
      this.count[node] = -1;
      work.push([left, start, mid, depth + 1], [left + 1, mid, end, depth + 1]);
    }

    this.seg = new Float64Array(6 * m);
    for (let s = 0; s < m; s++) this.seg.set(raw.subarray(6 * order[s], 6 * order[s] + 6), 6 * s);
    this.stack = new Int32Array(2 * (maxDepth + 2));
  }

  /** Distance (model units) from (x, y, z) to the nearest point of the polyline. */
  distance(x: number, y: number, z: number): number {
    return Math.sqrt(this.distanceSq(x, y, z));
  }

  /** Squared distance from (x, y, z) to the polyline. */
  distanceSq(x: number, y: number, z: number): number {
    const seg = this.seg;
    const box = this.box;
    const stack = this.stack;
    let best = this.segmentDistanceSq(this.lastSegment, x, y, z);
    let bestSegment = this.lastSegment;
    let top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const node = stack[--top];
      if (boxDistanceSq(box, node, x, y, z) >= best) continue;
      const count = this.count[node];
      const first = this.first[node];
      if (count >= 0) {
        for (let s = first; s < first + count; s++) {
          const b = 6 * s;
          const d = pointSegmentDistanceSq(x, y, z, seg[b], seg[b + 1], seg[b + 2], seg[b + 3], seg[b + 4], seg[b + 5]);
          if (d < best) {
            best = d;
            bestSegment = s;
          }
        }
        continue;
      }
      // Visit the nearer child first (pushed last) so that the farther one is usually pruned.
      const dl = boxDistanceSq(box, first, x, y, z);
      const dr = boxDistanceSq(box, first + 1, x, y, z);
      if (dl <= dr) {
        if (dr < best) stack[top++] = first + 1;
        if (dl < best) stack[top++] = first;
      } else {
        if (dl < best) stack[top++] = first;
        if (dr < best) stack[top++] = first + 1;
      }
    }
    this.lastSegment = bestSegment;
    return best;
  }

  private segmentDistanceSq(s: number, x: number, y: number, z: number): number {
    const seg = this.seg;
    const b = 6 * s;
    return pointSegmentDistanceSq(x, y, z, seg[b], seg[b + 1], seg[b + 2], seg[b + 3], seg[b + 4], seg[b + 5]);
  }

  private fitBox(node: number, raw: Float64Array, order: Int32Array, start: number, end: number): void {
    const o = 6 * node;
    for (let k = 0; k < 3; k++) {
      this.box[o + k] = Number.POSITIVE_INFINITY;
      this.box[o + 3 + k] = Number.NEGATIVE_INFINITY;
    }
    for (let s = start; s < end; s++) {
      const b = 6 * order[s];
      for (let k = 0; k < 3; k++) {
        const lo = Math.min(raw[b + k], raw[b + 3 + k]);
        const hi = Math.max(raw[b + k], raw[b + 3 + k]);
        if (lo < this.box[o + k]) this.box[o + k] = lo;
        if (hi > this.box[o + 3 + k]) this.box[o + 3 + k] = hi;
      }
    }
  }
}

function boxDistanceSq(box: Float64Array, node: number, x: number, y: number, z: number): number {
  const o = 6 * node;
  const dx = x < box[o] ? box[o] - x : x > box[o + 3] ? x - box[o + 3] : 0;
  const dy = y < box[o + 1] ? box[o + 1] - y : y > box[o + 4] ? y - box[o + 4] : 0;
  const dz = z < box[o + 2] ? box[o + 2] - z : z > box[o + 5] ? z - box[o + 5] : 0;
  return dx * dx + dy * dy + dz * dz;
}

/**
 * The distance (model units) from each point of `queries` (xyz stride 3) to the polyline `polyline`
 * (xyz stride 3; `closed` adds the closing segment). One entry per query point.
 */
export function distancesToPolyline(queries: Float64Array, polyline: Float64Array, closed = false): Float64Array {
  const index = new PolylineDistanceIndex(polyline, closed);
  const n = Math.floor(queries.length / 3);
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) out[i] = index.distance(queries[3 * i], queries[3 * i + 1], queries[3 * i + 2]);
  return out;
}
