import { type BufferAttribute, DoubleSide, type InterleavedBufferAttribute, Ray, Vector3 } from 'three';
import type { HitPointInfo, MeshBVH } from 'three-mesh-bvh';
import {
  isLeaf,
  leafCount,
  leafOffset,
  leftChild,
  type PackedNodes,
  packedNodesOf,
  rightChild,
  splitAxis,
} from '../../core/surface/bvhNodes';

/*
 * Queries over three-mesh-bvh's packed node buffers that allocate nothing per call.
 *
 * Why: three-mesh-bvh 0.9's raycastFirst and closestPointToPoint allocate per query (result
 * objects, callbacks, typed-array views per traversal: 1.5–8 KB per freehand frame), garbage on the
 * per-frame pointer → surface → paint path. The traversals here repeat three-mesh-bvh's own — the
 * same nodes in the same order, the same float arithmetic (three's Ray.intersectTriangle and
 * Triangle.closestPointToPoint) — so they return the same points, faces and distances.
 *
 * The node layout is core/surface/bvhNodes.ts.
 */

/*
 * Queries and results are objects passed by reference, not numbers: V8 boxes a fractional number
 * passed to (or returned from) a call it does not inline, an allocation per query.
 */

/** A closest-point query, in the BVH's (mesh-local) frame. Reused between queries. */
export class ClosestPointQuery {
  readonly point = new Vector3();
  /** Only points at most this far count (local units). */
  maxDistance = Infinity;
}

/** A first-hit ray query, in the BVH's frame: hits with near ≤ distance from the origin ≤ far count. */
export class RayQuery {
  readonly ray = new Ray();
  near = 0;
  far = Infinity;
}

/** A query result, in the BVH's frame. Reused between queries. */
export class BvhHit {
  /** Triangle index in the geometry's (BVH-ordered) index, as three-mesh-bvh reports it. */
  faceIndex = -1;
  /** From the query point, or from the ray origin. */
  distance = Infinity;
  readonly point = new Vector3();
}

/** Per-depth slots of {@link PackedBvh.castNode}'s subtree results: distance, x, y, z, face. */
const SLOT = 5;

// Fallback scratch (three-mesh-bvh's own queries, for geometries read through accessors).
const _fallbackInfo: HitPointInfo = { point: new Vector3(), distance: 0, faceIndex: 0 };

/**
 * First ray hit (both faces) and closest point of one MeshBVH, without allocating: see the module
 * comment. Built once per BVH (it keeps views of the node buffers; a rebuilt BVH needs a new one).
 * Vertex positions are read straight from the attribute's array; when they cannot be (interleaved
 * or normalized positions), queries go through three-mesh-bvh instead (same results, allocating).
 * Not re-entrant: a query's state lives in the instance.
 */
export class PackedBvh {
  /** True when queries run here; false when they fall back to three-mesh-bvh. */
  readonly direct: boolean;
  private readonly roots: PackedNodes[];
  private readonly indirectBuffer: Uint32Array | null;
  private readonly index: BufferAttribute | null;
  private readonly position: BufferAttribute | InterleavedBufferAttribute;
  /** Numbers per vertex in the position array. */
  private readonly stride: number;

  // The query, copied to fields for the traversal's helpers (see ClosestPointQuery on why not arguments).
  private qx = 0;
  private qy = 0;
  private qz = 0;
  /** The ray's direction, and its corners relative to the origin in the triangle test (a, b, c × xyz). */
  private readonly direction = new Float64Array(3);
  private readonly corners = new Float64Array(9);
  private invDx = 0;
  private invDy = 0;
  private invDz = 0;
  private near = 0;
  private far = Infinity;
  /** The last triangle test's result: ray parameter, or closest point. */
  private t = 0;
  private cx = 0;
  private cy = 0;
  private cz = 0;

  // closestPoint: the best so far and the traversal stack (nodes and their box distances²).
  private maxSq = Infinity;
  private bestSq = Infinity;
  private bestFace = -1;
  private bestX = 0;
  private bestY = 0;
  private bestZ = 0;
  private nodeStack = new Int32Array(64);
  private scoreStack = new Float64Array(64);

  /** raycastFirst: the best hit of the subtree being searched at each depth (see {@link SLOT}). */
  private slots = new Float64Array(SLOT * 64);

  constructor(readonly bvh: MeshBVH) {
    const geometry = bvh.geometry;
    this.roots = packedNodesOf(bvh);
    this.indirectBuffer = bvh.indirect
      ? ((bvh as unknown as { _indirectBuffer: Uint32Array })._indirectBuffer ?? null)
      : null;
    this.index = geometry.index;
    this.position = geometry.getAttribute('position');
    const plain = !(this.position as InterleavedBufferAttribute).isInterleavedBufferAttribute;
    this.direct = plain && !this.position.normalized && this.position.itemSize >= 3;
    this.stride = this.position.itemSize;
  }

  /**
   * The surface point closest to `query.point` within `query.maxDistance` into `out`; false when
   * none is that close. Equals three-mesh-bvh's `closestPointToPoint(point, target, 0, maxDistance)`
   * whenever that result is within `maxDistance` (which it does not guarantee).
   */
  closestPoint(query: ClosestPointQuery, out: BvhHit): boolean {
    this.qx = query.point.x;
    this.qy = query.point.y;
    this.qz = query.point.z;
    const max = query.maxDistance;
    if (!(max >= 0)) return false;
    this.maxSq = max * max;
    return this.direct ? this.closestOfQuery(out) : this.closestByThreeMeshBvh(query, out);
  }

  /**
   * The ray's first hit, front or back face, with `near ≤ distance ≤ far` into `out`; false on a
   * miss. Equals three-mesh-bvh's `raycastFirst(ray, DoubleSide, near, far)`.
   */
  raycastFirst(query: RayQuery, out: BvhHit): boolean {
    this.near = query.near;
    this.far = query.far;
    return this.direct ? this.castOfQuery(query.ray, out) : this.castByThreeMeshBvh(query.ray, out);
  }

  // ── closest point ────────────────────────────────────────────────────────────────────────────

  private closestOfQuery(out: BvhHit): boolean {
    this.bestSq = Infinity;
    this.bestFace = -1;
    // One search over every root: a later root is pruned by the best of the earlier ones.
    for (let r = 0; r < this.roots.length; r++) this.closestInRoot(this.roots[r]);
    if (this.bestFace < 0) return false;
    out.faceIndex = this.bestFace;
    out.distance = Math.sqrt(this.bestSq);
    out.point.set(this.bestX, this.bestY, this.bestZ);
    return true;
  }

  /**
   * Depth first, nearer child box first (the left on a tie), a box skipped when it is no nearer
   * than the best triangle so far or than the limit: three-mesh-bvh's shapecast order, which does
   * not test a root's own box (hence its score −1).
   */
  private closestInRoot(nodes: PackedNodes): void {
    let top = 0;
    this.nodeStack[top] = 0;
    this.scoreStack[top++] = -1;
    while (top > 0) {
      top--;
      const n32 = this.nodeStack[top];
      const score = this.scoreStack[top];
      if (!(score < this.bestSq && score < this.maxSq)) continue;
      if (isLeaf(nodes, n32)) {
        this.closestInLeaf(leafOffset(nodes, n32), leafCount(nodes, n32));
        continue;
      }
      if (top + 2 > this.nodeStack.length) this.growClosestStack();
      // Both children with their box distances; the left on top (searched first) unless the
      // right one is strictly nearer.
      const right = rightChild(nodes, n32);
      const left = leftChild(n32);
      this.pushScored(nodes.f32, right, top);
      this.pushScored(nodes.f32, left, top + 1);
      if (this.scoreStack[top] < this.scoreStack[top + 1]) this.swapStackEntries(top);
      top += 2;
    }
  }

  /**
   * Puts node n32 and its squared distance to the query point (0 inside its box) at stack entry
   * `slot`. (Written to the stack, not returned: V8 boxes a fractional number a call returns when
   * it does not inline the call.)
   */
  private pushScored(f32: Float32Array, n32: number, slot: number): void {
    const ex = Math.max(f32[n32], Math.min(f32[n32 + 3], this.qx)) - this.qx;
    const ey = Math.max(f32[n32 + 1], Math.min(f32[n32 + 4], this.qy)) - this.qy;
    const ez = Math.max(f32[n32 + 2], Math.min(f32[n32 + 5], this.qz)) - this.qz;
    this.nodeStack[slot] = n32;
    this.scoreStack[slot] = ex * ex + ey * ey + ez * ez;
  }

  private swapStackEntries(slot: number): void {
    const nodes = this.nodeStack;
    const scores = this.scoreStack;
    const node = nodes[slot];
    const score = scores[slot];
    nodes[slot] = nodes[slot + 1];
    scores[slot] = scores[slot + 1];
    nodes[slot + 1] = node;
    scores[slot + 1] = score;
  }

  private growClosestStack(): void {
    const nodes = new Int32Array(2 * this.nodeStack.length);
    nodes.set(this.nodeStack);
    this.nodeStack = nodes;
    const scores = new Float64Array(2 * this.scoreStack.length);
    scores.set(this.scoreStack);
    this.scoreStack = scores;
  }

  /** Keeps the nearest point of triangles [offset, offset + count), the first one on a tie. */
  private closestInLeaf(offset: number, count: number): void {
    const indirect = this.indirectBuffer;
    for (let i = offset, end = offset + count; i < end; i++) {
      const face = indirect ? indirect[i] : i;
      this.closestOnTriangle(face);
      const ex = this.qx - this.cx;
      const ey = this.qy - this.cy;
      const ez = this.qz - this.cz;
      const distSq = ex * ex + ey * ey + ez * ez;
      if (distSq < this.bestSq && distSq <= this.maxSq) {
        this.bestSq = distSq;
        this.bestFace = face;
        this.bestX = this.cx;
        this.bestY = this.cy;
        this.bestZ = this.cz;
      }
    }
  }

  /**
   * The point of triangle `face` closest to the query point into (cx, cy, cz): three's
   * Triangle.closestPointToPoint (Ericson's Voronoi regions), the same operations in the same order
   * (its dot products computed up front here, which changes no value).
   */
  private closestOnTriangle(face: number): void {
    const pos = this.position.array;
    const a = this.vertexOffset(face, 0);
    const b = this.vertexOffset(face, 1);
    const c = this.vertexOffset(face, 2);
    const ax = pos[a];
    const ay = pos[a + 1];
    const az = pos[a + 2];
    const bx = pos[b];
    const by = pos[b + 1];
    const bz = pos[b + 2];
    const cx = pos[c];
    const cy = pos[c + 1];
    const cz = pos[c + 2];
    const abx = bx - ax;
    const aby = by - ay;
    const abz = bz - az;
    const acx = cx - ax;
    const acy = cy - ay;
    const acz = cz - az;
    const px = this.qx;
    const py = this.qy;
    const pz = this.qz;
    const apx = px - ax;
    const apy = py - ay;
    const apz = pz - az;
    const bpx = px - bx;
    const bpy = py - by;
    const bpz = pz - bz;
    const cpx = px - cx;
    const cpy = py - cy;
    const cpz = pz - cz;
    const d1 = abx * apx + aby * apy + abz * apz;
    const d2 = acx * apx + acy * apy + acz * apz;
    const d3 = abx * bpx + aby * bpy + abz * bpz;
    const d4 = acx * bpx + acy * bpy + acz * bpz;
    const d5 = abx * cpx + aby * cpy + abz * cpz;
    const d6 = acx * cpx + acy * cpy + acz * cpz;
    const vc = d1 * d4 - d3 * d2;
    const vb = d5 * d2 - d1 * d6;
    const va = d3 * d6 - d5 * d4;
    if (d1 <= 0 && d2 <= 0) {
      this.cx = ax; // vertex a
      this.cy = ay;
      this.cz = az;
    } else if (d3 >= 0 && d4 <= d3) {
      this.cx = bx; // vertex b
      this.cy = by;
      this.cz = bz;
    } else if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
      const v = d1 / (d1 - d3); // edge ab (skipped when a = b)
      this.cx = ax + abx * v;
      this.cy = ay + aby * v;
      this.cz = az + abz * v;
    } else if (d6 >= 0 && d5 <= d6) {
      this.cx = cx; // vertex c
      this.cy = cy;
      this.cz = cz;
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      const w = d2 / (d2 - d6); // edge ac
      this.cx = ax + acx * w;
      this.cy = ay + acy * w;
      this.cz = az + acz * w;
    } else if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
      const w = (d4 - d3) / (d4 - d3 + (d5 - d6)); // edge bc
      this.cx = bx + (cx - bx) * w;
      this.cy = by + (cy - by) * w;
      this.cz = bz + (cz - bz) * w;
    } else {
      const denom = 1 / (va + vb + vc); // inside
      const v = vb * denom;
      const w = vc * denom;
      this.cx = ax + abx * v + acx * w;
      this.cy = ay + aby * v + acy * w;
      this.cz = az + abz * v + acz * w;
    }
  }

  private closestByThreeMeshBvh(query: ClosestPointQuery, out: BvhHit): boolean {
    const info = this.bvh.closestPointToPoint(query.point, _fallbackInfo, 0, query.maxDistance);
    if (!info || !(info.point.distanceToSquared(query.point) <= this.maxSq)) return false;
    out.faceIndex = info.faceIndex;
    out.distance = info.distance;
    out.point.copy(info.point);
    return true;
  }

  // ── first ray hit ────────────────────────────────────────────────────────────────────────────

  private castOfQuery(ray: Ray, out: BvhHit): boolean {
    this.qx = ray.origin.x;
    this.qy = ray.origin.y;
    this.qz = ray.origin.z;
    const d = this.direction;
    d[0] = ray.direction.x;
    d[1] = ray.direction.y;
    d[2] = ray.direction.z;
    this.invDx = 1 / d[0];
    this.invDy = 1 / d[1];
    this.invDz = 1 / d[2];
    let found = false;
    for (let r = 0; r < this.roots.length; r++) {
      const nodes = this.roots[r];
      if (!this.rayMeetsBox(nodes.f32, 0) || !this.castNode(nodes, 0, 0)) continue;
      // Slot 0 holds this root's hit; a later root wins only when strictly nearer.
      const s = this.slots;
      if (found && !(s[0] < out.distance)) continue;
      found = true;
      out.distance = s[0];
      out.point.set(s[1], s[2], s[3]);
      out.faceIndex = s[4];
    }
    return found;
  }

  /**
   * The first hit in node n32's subtree into slot `depth`; false if none. three-mesh-bvh's
   * recursion: the child on the side the ray comes from first, the other one skipped when the first
   * one's hit lies before it along the split axis, and the first child's hit kept on a tie.
   */
  private castNode(nodes: PackedNodes, n32: number, depth: number): boolean {
    if (isLeaf(nodes, n32)) return this.castLeaf(leafOffset(nodes, n32), leafCount(nodes, n32), depth);
    if (SLOT * (depth + 2) > this.slots.length) this.growSlots();
    const axis = splitAxis(nodes, n32);
    const forward = this.direction[axis] >= 0;
    const first = forward ? leftChild(n32) : rightChild(nodes, n32);
    const second = forward ? rightChild(nodes, n32) : leftChild(n32);
    const f32 = nodes.f32;
    const here = SLOT * depth;
    const below = here + SLOT;
    const foundFirst = this.rayMeetsBox(f32, first) && this.castNode(nodes, first, depth + 1);
    if (foundFirst) {
      this.copySlot(below, here);
      const along = this.slots[here + 1 + axis];
      if (forward ? along <= f32[second + axis] : along >= f32[second + axis + 3]) return true;
    }
    const foundSecond = this.rayMeetsBox(f32, second) && this.castNode(nodes, second, depth + 1);
    if (foundSecond && (!foundFirst || this.slots[below] < this.slots[here])) this.copySlot(below, here);
    return foundFirst || foundSecond;
  }

  private copySlot(from: number, to: number): void {
    const s = this.slots;
    for (let k = 0; k < SLOT; k++) s[to + k] = s[from + k];
  }

  private growSlots(): void {
    const grown = new Float64Array(2 * this.slots.length);
    grown.set(this.slots);
    this.slots = grown;
  }

  /** The nearest hit among triangles [offset, offset + count) into slot `depth` (the first on a tie). */
  private castLeaf(offset: number, count: number, depth: number): boolean {
    const s = this.slots;
    const o = SLOT * depth;
    const indirect = this.indirectBuffer;
    let found = false;
    for (let i = offset, end = offset + count; i < end; i++) {
      const face = indirect ? indirect[i] : i;
      if (!this.rayMeetsTriangle(face)) continue;
      const t = this.t;
      const d = this.direction;
      const px = this.qx + d[0] * t;
      const py = this.qy + d[1] * t;
      const pz = this.qz + d[2] * t;
      const ex = this.qx - px;
      const ey = this.qy - py;
      const ez = this.qz - pz;
      const distance = Math.sqrt(ex * ex + ey * ey + ez * ez);
      if (distance < this.near || distance > this.far) continue;
      if (found && !(distance < s[o])) continue;
      found = true;
      s[o] = distance;
      s[o + 1] = px;
      s[o + 2] = py;
      s[o + 3] = pz;
      s[o + 4] = face;
    }
    return found;
  }

  /**
   * Whether the ray meets node n32's box within [near, far] of its parameter: three-mesh-bvh's
   * intersectsNodeBounds (slab test; NaN from 0 · ∞ on axis-parallel rays handled as it does).
   */
  private rayMeetsBox(f32: Float32Array, n32: number): boolean {
    const ox = this.qx;
    const oy = this.qy;
    const oz = this.qz;
    const ix = this.invDx;
    const iy = this.invDy;
    const iz = this.invDz;
    let tmin = ((ix >= 0 ? f32[n32] : f32[n32 + 3]) - ox) * ix;
    let tmax = ((ix >= 0 ? f32[n32 + 3] : f32[n32]) - ox) * ix;
    const tymin = ((iy >= 0 ? f32[n32 + 1] : f32[n32 + 4]) - oy) * iy;
    const tymax = ((iy >= 0 ? f32[n32 + 4] : f32[n32 + 1]) - oy) * iy;
    if (tmin > tymax || tymin > tmax) return false;
    if (tymin > tmin || Number.isNaN(tmin)) tmin = tymin;
    if (tymax < tmax || Number.isNaN(tmax)) tmax = tymax;
    const tzmin = ((iz >= 0 ? f32[n32 + 2] : f32[n32 + 5]) - oz) * iz;
    const tzmax = ((iz >= 0 ? f32[n32 + 5] : f32[n32 + 2]) - oz) * iz;
    if (tmin > tzmax || tzmin > tmax) return false;
    if (tzmin > tmin || Number.isNaN(tmin)) tmin = tzmin;
    if (tzmax < tmax || Number.isNaN(tmax)) tmax = tzmax;
    return tmin <= this.far && tmax >= this.near;
  }

  /**
   * Whether the ray hits triangle `face` (either side), its parameter into `t`: three's
   * Ray.intersectTriangle without backface culling (watertight; Woop, Benthin & Wald 2013),
   * operation for operation.
   */
  private rayMeetsTriangle(face: number): boolean {
    const pos = this.position.array;
    const a = this.vertexOffset(face, 0);
    const b = this.vertexOffset(face, 1);
    const c = this.vertexOffset(face, 2);
    const rel = this.corners;
    for (let k = 0; k < 3; k++) {
      const o = k === 0 ? this.qx : k === 1 ? this.qy : this.qz;
      rel[k] = pos[a + k] - o;
      rel[3 + k] = pos[b + k] - o;
      rel[6 + k] = pos[c + k] - o;
    }
    const d = this.direction;
    const adx = Math.abs(d[0]);
    const ady = Math.abs(d[1]);
    const adz = Math.abs(d[2]);
    // kz: the direction's largest axis; kx, ky: the other two in cyclic order, swapped when the
    // direction is negative along kz (which keeps the winding).
    const kz = adx >= ady && adx >= adz ? 0 : ady >= adz ? 1 : 2;
    const next = kz === 2 ? 0 : kz + 1;
    const last = next === 2 ? 0 : next + 1;
    const kx = d[kz] >= 0 ? next : last;
    const ky = d[kz] >= 0 ? last : next;
    const dkz = d[kz];
    if (dkz === 0) return false;
    // Shear so the ray runs along +kz.
    const sx = d[kx] / dkz;
    const sy = d[ky] / dkz;
    const sz = 1 / dkz;
    const akz = rel[kz];
    const bkz = rel[3 + kz];
    const ckz = rel[6 + kz];
    const ax = rel[kx] - sx * akz;
    const ay = rel[ky] - sy * akz;
    const bx = rel[3 + kx] - sx * bkz;
    const by = rel[3 + ky] - sy * bkz;
    const cx = rel[6 + kx] - sx * ckz;
    const cy = rel[6 + ky] - sy * ckz;
    // Scaled barycentrics (signed edge functions): all of one sign inside, either winding.
    const u = cx * by - cy * bx;
    const v = ax * cy - ay * cx;
    const w = bx * ay - by * ax;
    if ((u < 0 || v < 0 || w < 0) && (u > 0 || v > 0 || w > 0)) return false;
    const det = u + v + w;
    if (det === 0) return false;
    const tScaled = sz * (u * akz + v * bkz + w * ckz);
    if (det > 0 ? tScaled < 0 : tScaled > 0) return false;
    this.t = tScaled / det;
    return true;
  }

  private castByThreeMeshBvh(ray: Ray, out: BvhHit): boolean {
    const hit = this.bvh.raycastFirst(ray, DoubleSide, this.near, this.far);
    if (!hit || hit.faceIndex == null) return false;
    out.faceIndex = hit.faceIndex;
    out.distance = hit.distance;
    out.point.copy(hit.point);
    return true;
  }

  // ── vertices ─────────────────────────────────────────────────────────────────────────────────

  /** Where corner k (0–2) of triangle `face` starts in the position array. */
  private vertexOffset(face: number, k: number): number {
    const corner = 3 * face + k;
    return (this.index ? this.index.array[corner] : corner) * this.stride;
  }
}
