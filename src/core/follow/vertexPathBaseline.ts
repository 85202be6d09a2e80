/**
 * The baseline feature following is measured against (issue 13): a least-cost path over a mesh's vertices
 * between two of them, as CloudCompare's Compass plugin traces between two clicks — the graph is the mesh's
 * own (vertices and edges), the cost is read at each vertex and normalized over the whole mesh, and
 * Dijkstra's search with a binary heap runs without a corridor. So its resolution is the mesh's, not the
 * texture's: the difference from followPath.ts that the benchmark shows.
 *   - {@link vertexGraph}: vertices welded by position (a UV atlas duplicates them along chart seams), the
 *     triangles' edges as adjacency lists;
 *   - {@link vertexColourGradient}: |∇colour| per vertex from its one-ring (least squares);
 *   - {@link normalizeRobust}: a measure to 0..1 over its 5–95 % range, as featureCost.ts does per corridor;
 *   - {@link vertexLeastCostPath}: the path; edge cost = (mean of its two vertices' cost + floor) × length.
 * Pure: typed arrays in and out. Units: model units.
 */

export interface VertexGraph {
  /** Welded vertices, xyz stride 3. */
  positions: Float64Array;
  /** Vertex v's neighbours are neighbours[offsets[v] … offsets[v + 1]), each once, ascending. */
  offsets: Int32Array;
  neighbours: Int32Array;
  /** Per input vertex, its welded vertex. */
  weldedOf: Int32Array;
}

export interface VertexPath {
  /** Welded vertex ids from `from` to `to`. */
  vertices: Int32Array;
  /** The path's total cost (Σ edge cost). */
  cost: number;
  /** Vertices settled by the search (how much of the mesh it visited). */
  settled: number;
}

/** Added to every vertex's cost so that length counts where the cost is flat: followPath.ts's COST_FLOOR. */
export const VERTEX_COST_FLOOR = 0.05;

/**
 * The mesh's vertex graph. Vertices with bit-identical positions become one (so the graph crosses chart
 * seams); every triangle edge between two different welded vertices is an edge of the graph.
 * @param positions xyz stride 3.
 * @param index three vertex indices per triangle.
 */
export function vertexGraph(
  positions: Float32Array | Float64Array,
  index: Uint32Array | Int32Array | Uint16Array,
): VertexGraph {
  const { weldedOf, count } = weldByPosition(positions);
  const welded = new Float64Array(count * 3);
  for (let v = 0; v < weldedOf.length; v++) {
    const w = weldedOf[v];
    welded[w * 3] = positions[v * 3];
    welded[w * 3 + 1] = positions[v * 3 + 1];
    welded[w * 3 + 2] = positions[v * 3 + 2];
  }
  // Both directions of every triangle edge, bucketed by their first vertex (counting sort), then deduplicated.
  const degree = new Int32Array(count + 1);
  const triangles = Math.floor(index.length / 3);
  const edgeEnd = (t: number, e: number) => weldedOf[index[3 * t + ((e + 1) % 3)]];
  for (let t = 0; t < triangles; t++) {
    for (let e = 0; e < 3; e++) {
      const a = weldedOf[index[3 * t + e]];
      const b = edgeEnd(t, e);
      if (a === b) continue;
      degree[a + 1]++;
      degree[b + 1]++;
    }
  }
  for (let v = 0; v < count; v++) degree[v + 1] += degree[v];
  const fill = degree.slice(0, count);
  const all = new Int32Array(degree[count]);
  for (let t = 0; t < triangles; t++) {
    for (let e = 0; e < 3; e++) {
      const a = weldedOf[index[3 * t + e]];
      const b = edgeEnd(t, e);
      if (a === b) continue;
      all[fill[a]++] = b;
      all[fill[b]++] = a;
    }
  }
  const offsets = new Int32Array(count + 1);
  let o = 0;
  for (let v = 0; v < count; v++) {
    const row = all.subarray(degree[v], degree[v + 1]).sort();
    offsets[v] = o;
    for (let k = 0; k < row.length; k++) if (k === 0 || row[k] !== row[k - 1]) all[o++] = row[k];
  }
  offsets[count] = o;
  return { positions: welded, offsets, neighbours: all.slice(0, o), weldedOf };
}

/** Welded ids 0 … count − 1 in order of first appearance; bit-identical xyz share one (0 and −0 too). */
function weldByPosition(positions: Float32Array | Float64Array): { weldedOf: Int32Array; count: number } {
  const n = Math.floor(positions.length / 3);
  const weldedOf = new Int32Array(n);
  let size = 16;
  while (size < 2 * n) size *= 2;
  const mask = size - 1;
  const table = new Int32Array(size).fill(-1);
  const representative = new Int32Array(n);
  const f = new Float64Array(1);
  const bits = new Int32Array(f.buffer);
  const mix = (x: number, h: number) => {
    f[0] = x === 0 ? 0 : x;
    return Math.imul(h ^ bits[0], 0x9e3779b1) ^ Math.imul(bits[1], 0x85ebca77);
  };
  let count = 0;
  for (let v = 0; v < n; v++) {
    const x = positions[3 * v];
    const y = positions[3 * v + 1];
    const z = positions[3 * v + 2];
    let h = mix(z, mix(y, mix(x, 0x2545f491)));
    h = (h ^ (h >>> 15)) & mask;
    for (;;) {
      const w = table[h];
      if (w < 0) {
        table[h] = count;
        representative[count] = v;
        weldedOf[v] = count++;
        break;
      }
      const u = representative[w];
      if (positions[3 * u] === x && positions[3 * u + 1] === y && positions[3 * u + 2] === z) {
        weldedOf[v] = w;
        break;
      }
      h = (h + 1) & mask;
    }
  }
  return { weldedOf, count };
}

/** The vertex nearest to (x, y, z) (a linear scan: once per click). */
export function nearestVertex(graph: VertexGraph, x: number, y: number, z: number): number {
  const p = graph.positions;
  let best = -1;
  let bestD2 = Infinity;
  for (let v = 0, n = p.length / 3; v < n; v++) {
    const d2 = (p[3 * v] - x) ** 2 + (p[3 * v + 1] - y) ** 2 + (p[3 * v + 2] - z) ** 2;
    if (d2 < bestD2) {
      bestD2 = d2;
      best = v;
    }
  }
  return best;
}

/**
 * |∇colour| per vertex (colour units per model unit): per channel the least-squares gradient over the
 * vertex's one-ring, g minimizing Σ (cⱼ − cᵥ − g · (xⱼ − xᵥ))², exact for a colour linear over a flat ring;
 * the magnitude is √(Σ channels |g|²), as featureCost.ts's. NaN where the vertex or all of its neighbours
 * have no colour.
 * @param colours per welded vertex, stride 3, NaN where none.
 */
export function vertexColourGradient(graph: VertexGraph, colours: Float64Array): Float64Array {
  const { positions: p, offsets, neighbours } = graph;
  const n = p.length / 3;
  const out = new Float64Array(n).fill(Number.NaN);
  for (let v = 0; v < n; v++) {
    if (Number.isNaN(colours[3 * v])) continue;
    // Normal equations M g = b (M = Σ d dᵀ, b = Σ d Δc per channel).
    let xx = 0;
    let xy = 0;
    let xz = 0;
    let yy = 0;
    let yz = 0;
    let zz = 0;
    let b0x = 0;
    let b0y = 0;
    let b0z = 0;
    let b1x = 0;
    let b1y = 0;
    let b1z = 0;
    let b2x = 0;
    let b2y = 0;
    let b2z = 0;
    let used = 0;
    for (let k = offsets[v]; k < offsets[v + 1]; k++) {
      const j = neighbours[k];
      if (Number.isNaN(colours[3 * j])) continue;
      const dx = p[3 * j] - p[3 * v];
      const dy = p[3 * j + 1] - p[3 * v + 1];
      const dz = p[3 * j + 2] - p[3 * v + 2];
      xx += dx * dx;
      xy += dx * dy;
      xz += dx * dz;
      yy += dy * dy;
      yz += dy * dz;
      zz += dz * dz;
      const c0 = colours[3 * j] - colours[3 * v];
      const c1 = colours[3 * j + 1] - colours[3 * v + 1];
      const c2 = colours[3 * j + 2] - colours[3 * v + 2];
      b0x += dx * c0;
      b0y += dy * c0;
      b0z += dz * c0;
      b1x += dx * c1;
      b1y += dy * c1;
      b1z += dz * c1;
      b2x += dx * c2;
      b2y += dy * c2;
      b2z += dz * c2;
      used++;
    }
    if (used < 2) continue;
    // A flat ring gives M no extent along the normal, and b none either: a tiny ridge makes M invertible
    // and leaves that component ~0.
    const ridge = 1e-9 * (xx + yy + zz);
    xx += ridge;
    yy += ridge;
    zz += ridge;
    // Inverse of the symmetric M by cofactors.
    const a00 = yy * zz - yz * yz;
    const a01 = xz * yz - xy * zz;
    const a02 = xy * yz - xz * yy;
    const a11 = xx * zz - xz * xz;
    const a12 = xy * xz - xx * yz;
    const a22 = xx * yy - xy * xy;
    const det = xx * a00 + xy * a01 + xz * a02;
    if (!(Math.abs(det) > 0)) continue;
    const inverse = 1 / det;
    let sum = 0;
    for (let ch = 0; ch < 3; ch++) {
      const bx = ch === 0 ? b0x : ch === 1 ? b1x : b2x;
      const by = ch === 0 ? b0y : ch === 1 ? b1y : b2y;
      const bz = ch === 0 ? b0z : ch === 1 ? b1z : b2z;
      const gx = (a00 * bx + a01 * by + a02 * bz) * inverse;
      const gy = (a01 * bx + a11 * by + a12 * bz) * inverse;
      const gz = (a02 * bx + a12 * by + a22 * bz) * inverse;
      sum += gx * gx + gy * gy + gz * gz;
    }
    out[v] = Math.sqrt(sum);
  }
  return out;
}

/**
 * Maps values in place to 0..1 over their 5–95 % range among the finite ones (outside: clamped; NaN: 0.5,
 * neutral), as featureCost.ts normalizes over a corridor. Returns the raw range.
 */
export function normalizeRobust(values: Float64Array): number {
  let finite = 0;
  for (let k = 0; k < values.length; k++) if (Number.isFinite(values[k])) finite++;
  if (finite === 0) {
    values.fill(0.5);
    return 0;
  }
  const sorted = new Float64Array(finite);
  let s = 0;
  for (let k = 0; k < values.length; k++) if (Number.isFinite(values[k])) sorted[s++] = values[k];
  sorted.sort();
  const lo = sorted[Math.floor(0.05 * (finite - 1))];
  const hi = sorted[Math.ceil(0.95 * (finite - 1))];
  const range = hi - lo;
  const scale = range > 0 ? 1 / range : 0;
  for (let k = 0; k < values.length; k++) {
    const v = values[k];
    values[k] = Number.isFinite(v) ? Math.min(1, Math.max(0, (v - lo) * scale)) : 0.5;
  }
  return range;
}

/**
 * The least-cost path from vertex `from` to vertex `to` (Dijkstra, binary heap with decrease-key; the search
 * stops when `to` is settled). Edge (a, b) costs (½ (cost[a] + cost[b]) + floor) × |ab|.
 * @param cost per welded vertex, ≥ 0; Infinity where the path may not go.
 * @returns null when `to` cannot be reached.
 */
export function vertexLeastCostPath(
  graph: VertexGraph,
  cost: Float64Array,
  from: number,
  to: number,
  floor = VERTEX_COST_FLOOR,
): VertexPath | null {
  const { positions: p, offsets, neighbours } = graph;
  const n = p.length / 3;
  if (!(from >= 0 && from < n && to >= 0 && to < n) || !(cost[from] < Infinity) || !(cost[to] < Infinity)) return null;
  const total = new Float64Array(n).fill(Infinity);
  const previous = new Int32Array(n).fill(-1);
  const heap = new MinHeap(n, total);
  const settled = new Uint8Array(n);
  total[from] = 0;
  heap.push(from);
  let count = 0;
  while (heap.size > 0) {
    const a = heap.pop();
    settled[a] = 1;
    count++;
    if (a === to) break;
    const ca = cost[a];
    for (let k = offsets[a]; k < offsets[a + 1]; k++) {
      const b = neighbours[k];
      const cb = cost[b];
      if (settled[b] || !(cb < Infinity)) continue;
      const length = Math.hypot(p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]);
      const value = total[a] + (0.5 * (ca + cb) + floor) * length;
      if (value < total[b]) {
        total[b] = value;
        previous[b] = a;
        heap.pushOrDecrease(b);
      }
    }
  }
  if (!settled[to]) return null;
  let length = 1;
  for (let v = to; v !== from; v = previous[v]) length++;
  const vertices = new Int32Array(length);
  for (let v = to, k = length - 1; k >= 0; v = previous[v], k--) vertices[k] = v;
  return { vertices, cost: total[to], settled: count };
}

/** A vertex path's points, xyz stride 3. */
export function vertexPathPoints(graph: VertexGraph, vertices: Int32Array): Float64Array {
  const out = new Float64Array(vertices.length * 3);
  for (let k = 0; k < vertices.length; k++)
    out.set(graph.positions.subarray(vertices[k] * 3, vertices[k] * 3 + 3), k * 3);
  return out;
}

/** A binary min-heap of vertex ids keyed by `key[id]`, with each id's slot kept for decrease-key. */
class MinHeap {
  private readonly items: Int32Array;
  private readonly slot: Int32Array;
  size = 0;

  constructor(
    capacity: number,
    private readonly key: Float64Array,
  ) {
    this.items = new Int32Array(capacity);
    this.slot = new Int32Array(capacity).fill(-1);
  }

  push(id: number): void {
    this.items[this.size] = id;
    this.slot[id] = this.size;
    this.up(this.size++);
  }

  /** Inserts `id`, or moves it up after its key decreased. */
  pushOrDecrease(id: number): void {
    const at = this.slot[id];
    if (at < 0) this.push(id);
    else this.up(at);
  }

  pop(): number {
    const top = this.items[0];
    this.slot[top] = -1;
    const last = this.items[--this.size];
    if (this.size > 0) {
      this.items[0] = last;
      this.slot[last] = 0;
      this.down(0);
    }
    return top;
  }

  private up(i: number): void {
    const { items, slot, key } = this;
    const id = items[i];
    const k = key[id];
    while (i > 0) {
      const parent = (i - 1) >> 1;
      const above = items[parent];
      if (key[above] <= k) break;
      items[i] = above;
      slot[above] = i;
      i = parent;
    }
    items[i] = id;
    slot[id] = i;
  }

  private down(i: number): void {
    const { items, slot, key } = this;
    const id = items[i];
    const k = key[id];
    for (;;) {
      const left = 2 * i + 1;
      if (left >= this.size) break;
      const right = left + 1;
      const child = right < this.size && key[items[right]] < key[items[left]] ? right : left;
      if (key[items[child]] >= k) break;
      items[i] = items[child];
      slot[items[i]] = i;
      i = child;
    }
    items[i] = id;
    slot[id] = i;
  }
}
