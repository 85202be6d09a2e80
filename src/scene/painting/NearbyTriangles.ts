import type { BufferAttribute, InterleavedBufferAttribute } from 'three';
import type { MeshBVH } from 'three-mesh-bvh';
import {
  isLeaf,
  leafCount,
  leafOffset,
  leftChild,
  type PackedNodes,
  packedNodesOf,
  rightChild,
} from '../../core/surface/bvhNodes';
import { groupDepthFor, type UVGroups, uvGroupsOf } from '../../core/surface/uvGroups';

/** One root's node views (see core/surface/bvhNodes.ts for the layout), with its UV-bounds groups. */
interface PackedRoot extends PackedNodes, UVGroups {}

/**
 * The triangles of one mesh near a box, as an index buffer to rasterize: the stamp pass draws
 * only these, so its cost follows the brush, not the mesh.
 *
 * Conservative on purpose: every triangle of every BVH leaf whose bounds overlap the box is taken
 * (leaves hold ~10 triangles, so few extra), with no per-triangle test; the stamp shader does the
 * exact capsule test per fragment. The traversal walks three-mesh-bvh's packed node buffers
 * directly with a typed stack: no callbacks, no triangle objects, no allocation per query.
 *
 * The result comes two ways: as runs of consecutive triangles of the geometry's own index
 * (`ranges`: a BVH that is not indirect keeps each subtree's triangles contiguous, so a query
 * yields a few runs, which can be drawn straight from the mesh's index buffer with no upload),
 * and, when `collectIndices` is set, as a copy of their vertex indices (`index`).
 *
 * The UV rectangle of a result comes from UV bounds computed once per subtree of about
 * 64 triangles (core/surface/uvGroups.ts) (slightly larger than exact; it only bounds what gets
 * recomposited): reading every collected vertex's UV was the most expensive part of a query on
 * big meshes, as those reads miss the cache.
 */
export class NearbyTriangles {
  /** Vertex indices of the collected triangles, three per triangle (with collectIndices); grows (rarely) when full. */
  index: Uint32Array;
  /** Triangles collected by the last query. */
  count = 0;
  /**
   * Runs of collected triangles as (first, count) pairs, in triangles of the geometry's index
   * order (for an indirect BVH, of its indirect order: not drawable from the index then).
   */
  ranges = new Uint32Array(256);
  rangeCount = 0;
  /** UV rectangle of the collected triangles (u0, v0, u1, v1). */
  readonly uvRect = new Float64Array(4);
  /** The box of the last query (min xyz, max xyz); a query inside it reuses its triangles. */
  private readonly box = new Float64Array(6);
  private hasBox = false;
  private readonly roots: PackedRoot[];
  private stack = new Int32Array(128);
  private depths = new Int32Array(128);
  /** The depth of the UV-bounds groups (a leaf above it is a group of its own). */
  private readonly groupDepth: number;

  constructor(
    private readonly bvh: MeshBVH,
    /** The geometry's index (which the BVH has reordered so each leaf's triangles are contiguous). */
    private readonly source: ArrayLike<number>,
    uv: BufferAttribute | InterleavedBufferAttribute,
    capacityTriangles = 4096,
    /** Also copy the triangles' vertex indices into `index` (needed to draw an indirect BVH's triangles). */
    readonly collectIndices = true,
    /**
     * The UV-bounds groups of every root, made elsewhere by {@link uvGroupsOf} from the same BVH, index and
     * UVs (the surface worker makes them while a model loads: ~0.1 s of main thread at 1M triangles).
     */
    groups?: readonly UVGroups[],
  ) {
    this.index = new Uint32Array(collectIndices ? 3 * capacityTriangles : 0);
    this.groupDepth = groupDepthFor(source.length / 3);
    const made = groups ?? uvGroupsOf(bvh, source, uv);
    this.roots = packedNodesOf(bvh).map((nodes, i) => ({ ...nodes, ...made[i] }));
  }

  /**
   * Collects the triangles near the box (mesh-local units). Returns false, and keeps the previous
   * result, when the box lies inside the previous query's box: those triangles already cover it.
   */
  query(minX: number, minY: number, minZ: number, maxX: number, maxY: number, maxZ: number): boolean {
    const b = this.box;
    if (this.hasBox && minX >= b[0] && minY >= b[1] && minZ >= b[2] && maxX <= b[3] && maxY <= b[4] && maxZ <= b[5])
      return false;
    b[0] = minX;
    b[1] = minY;
    b[2] = minZ;
    b[3] = maxX;
    b[4] = maxY;
    b[5] = maxZ;
    this.hasBox = true;
    this.count = 0;
    this.rangeCount = 0;
    const r = this.uvRect;
    r[0] = r[1] = Infinity;
    r[2] = r[3] = -Infinity;
    // (Leaf offsets are triangle indices into the whole index, whichever root holds them.)
    for (let i = 0; i < this.roots.length; i++) this.traverse(this.roots[i], minX, minY, minZ, maxX, maxY, maxZ);
    return true;
  }

  /** Forgets the last query box, so the next query traverses again. */
  invalidate(): void {
    this.hasBox = false;
  }

  private traverse(
    root: PackedRoot,
    minX: number,
    minY: number,
    minZ: number,
    maxX: number,
    maxY: number,
    maxZ: number,
  ): void {
    const f32 = root.f32;
    const groupDepth = this.groupDepth;
    let stack = this.stack;
    let depths = this.depths;
    let top = 0;
    depths[top] = 0;
    stack[top++] = 0;
    while (top > 0) {
      const n32 = stack[--top];
      const depth = depths[top];
      if (
        f32[n32] > maxX ||
        f32[n32 + 1] > maxY ||
        f32[n32 + 2] > maxZ ||
        f32[n32 + 3] < minX ||
        f32[n32 + 4] < minY ||
        f32[n32 + 5] < minZ
      )
        continue;
      const leaf = isLeaf(root, n32);
      if (depth === groupDepth || (leaf && depth < groupDepth)) this.addGroupBounds(root, n32);
      if (leaf) {
        this.addLeaf(leafOffset(root, n32), leafCount(root, n32));
        continue;
      }
      if (top + 2 > stack.length) {
        const grown = new Int32Array(stack.length * 2);
        grown.set(stack);
        this.stack = stack = grown;
        const grownDepths = new Int32Array(depths.length * 2);
        grownDepths.set(depths);
        this.depths = depths = grownDepths;
      }
      // Right child, then left: the left is visited first.
      depths[top] = depth + 1;
      stack[top++] = rightChild(root, n32);
      depths[top] = depth + 1;
      stack[top++] = leftChild(n32);
    }
  }

  /** Grows the UV rectangle by a group's bounds (found by binary search: groups are in node order). */
  private addGroupBounds(root: PackedRoot, n32: number): void {
    const nodes = root.groupNodes;
    let lo = 0;
    let hi = nodes.length - 1;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (nodes[mid] < n32) lo = mid + 1;
      else hi = mid;
    }
    const b = root.groupBounds;
    const r = this.uvRect;
    const o = 4 * lo;
    if (b[o] < r[0]) r[0] = b[o];
    if (b[o + 1] < r[1]) r[1] = b[o + 1];
    if (b[o + 2] > r[2]) r[2] = b[o + 2];
    if (b[o + 3] > r[3]) r[3] = b[o + 3];
  }

  private addLeaf(offset: number, triangles: number): void {
    this.addRange(offset, triangles);
    if (this.collectIndices) {
      if (3 * (this.count + triangles) > this.index.length) {
        const grown = new Uint32Array(Math.max(2 * this.index.length, 3 * (this.count + triangles)));
        grown.set(this.index);
        this.index = grown;
      }
      const bvh = this.bvh;
      const indirect = bvh.indirect;
      const source = this.source;
      const index = this.index;
      let o = 3 * this.count;
      for (let i = offset, end = offset + triangles; i < end; i++) {
        const t = 3 * (indirect ? bvh.resolveTriangleIndex(i) : i);
        index[o++] = source[t];
        index[o++] = source[t + 1];
        index[o++] = source[t + 2];
      }
    }
    this.count += triangles;
  }

  /** Appends a run of triangles, merged into the last run when it continues it. */
  private addRange(first: number, count: number): void {
    let ranges = this.ranges;
    const n = this.rangeCount;
    if (n > 0 && ranges[2 * n - 2] + ranges[2 * n - 1] === first) {
      ranges[2 * n - 1] += count;
      return;
    }
    if (2 * n + 2 > ranges.length) {
      const grown = new Uint32Array(2 * ranges.length);
      grown.set(ranges);
      this.ranges = ranges = grown;
    }
    ranges[2 * n] = first;
    ranges[2 * n + 1] = count;
    this.rangeCount = n + 1;
  }
}
