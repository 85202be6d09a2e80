import type { BufferAttribute, InterleavedBufferAttribute } from 'three';
import type { MeshBVH } from 'three-mesh-bvh';

/** three-mesh-bvh's packed node layout (core/Constants.js, core/utils/nodeBufferUtils.js). */
const UINT32_PER_NODE = 8;
const LEAF_FLAG = 0xffff;

interface PackedRoot {
  f32: Float32Array;
  u32: Uint32Array;
  u16: Uint16Array;
}

/**
 * The triangles of one mesh near a box, as an index buffer to rasterize: the stamp pass draws
 * only these, so its cost follows the brush, not the mesh.
 *
 * Conservative on purpose: every triangle of every BVH leaf whose bounds overlap the box is taken
 * (leaves hold ~10 triangles, so few extra), with no per-triangle test; the stamp shader does the
 * exact capsule test per fragment. The traversal walks three-mesh-bvh's packed node buffers
 * directly with a typed stack: no callbacks, no triangle objects, no allocation per query.
 */
export class NearbyTriangles {
  /** Vertex indices of the collected triangles, three per triangle; grows (rarely) when full. */
  index: Uint32Array;
  /** Triangles collected by the last query. */
  count = 0;
  /** UV rectangle of the collected triangles (u0, v0, u1, v1). */
  readonly uvRect = new Float64Array(4);
  /** The box of the last query (min xyz, max xyz); a query inside it reuses its triangles. */
  private readonly box = new Float64Array(6);
  private hasBox = false;
  private readonly roots: PackedRoot[];
  private stack = new Int32Array(128);

  constructor(
    private readonly bvh: MeshBVH,
    /** The geometry's index (which the BVH has reordered so each leaf's triangles are contiguous). */
    private readonly source: ArrayLike<number>,
    private readonly uv: BufferAttribute | InterleavedBufferAttribute,
    capacityTriangles = 4096,
  ) {
    this.index = new Uint32Array(3 * capacityTriangles);
    const roots = (bvh as unknown as { _roots: ArrayBuffer[] })._roots;
    this.roots = roots.map((buffer) => ({
      f32: new Float32Array(buffer),
      u32: new Uint32Array(buffer),
      u16: new Uint16Array(buffer),
    }));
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
    const r = this.uvRect;
    r[0] = r[1] = Infinity;
    r[2] = r[3] = -Infinity;
    for (const root of this.roots) this.traverse(root, minX, minY, minZ, maxX, maxY, maxZ);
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
    const { f32, u32, u16 } = root;
    let stack = this.stack;
    let top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const n32 = stack[--top];
      if (
        f32[n32] > maxX ||
        f32[n32 + 1] > maxY ||
        f32[n32 + 2] > maxZ ||
        f32[n32 + 3] < minX ||
        f32[n32 + 4] < minY ||
        f32[n32 + 5] < minZ
      )
        continue;
      const n16 = 2 * n32;
      if (u16[n16 + 15] === LEAF_FLAG) {
        this.addLeaf(u32[n32 + 6], u16[n16 + 14]);
        continue;
      }
      if (top + 2 > stack.length) {
        const grown = new Int32Array(stack.length * 2);
        grown.set(stack);
        this.stack = stack = grown;
      }
      // Right child (stored relative to the parent), then left: the left is visited first.
      stack[top++] = n32 + u32[n32 + 6] * UINT32_PER_NODE;
      stack[top++] = n32 + UINT32_PER_NODE;
    }
  }

  private addLeaf(offset: number, triangles: number): void {
    if (3 * (this.count + triangles) > this.index.length) {
      const grown = new Uint32Array(Math.max(2 * this.index.length, 3 * (this.count + triangles)));
      grown.set(this.index);
      this.index = grown;
    }
    const bvh = this.bvh;
    const indirect = bvh.indirect;
    const source = this.source;
    const uv = this.uv;
    const index = this.index;
    const r = this.uvRect;
    let o = 3 * this.count;
    for (let i = offset, end = offset + triangles; i < end; i++) {
      const tri = indirect ? bvh.resolveTriangleIndex(i) : i;
      for (let k = 0; k < 3; k++) {
        const vertex = source[3 * tri + k];
        index[o++] = vertex;
        const u = uv.getX(vertex);
        const v = uv.getY(vertex);
        if (u < r[0]) r[0] = u;
        if (v < r[1]) r[1] = v;
        if (u > r[2]) r[2] = u;
        if (v > r[3]) r[3] = v;
      }
    }
    this.count += triangles;
  }
}
