import { isLeaf, leafCount, leafOffset, leftChild, type PackedBvhSource, packedNodesOf, rightChild } from './bvhNodes';

/*
 * UV-bounds groups of a BVH: the UV rectangle of each subtree of about GROUP_TRIANGLES triangles, so that the paint's
 * stamp pass finds the triangles under a stamp in UV space (scene/painting/NearbyTriangles.ts). Computed in the
 * surface worker with the BVH, and on the main thread for meshes prepared there. Pure: typed arrays only.
 */

/** Triangles per UV-bounds group, about: the UV rectangle is kept per subtree of this size, not per vertex. */
const GROUP_TRIANGLES = 64;

/** One root's UV-bounds groups. */
export interface UVGroups {
  /** Nodes (uint32 offsets, ascending) whose subtree UV bounds are kept, and the bounds (u0 v0 u1 v1 each). */
  groupNodes: Uint32Array;
  groupBounds: Float32Array;
}

/** The BVH as read here: three-mesh-bvh's MeshBVH, whose indirect mode keeps triangles in a separate order. */
export interface UvGroupsBvh extends PackedBvhSource {
  readonly indirect: boolean;
  resolveTriangleIndex(i: number): number;
}

/** A UV attribute as three has it (BufferAttribute or InterleavedBufferAttribute), read by vertex. */
export interface UvAttribute {
  readonly array: ArrayLike<number>;
  readonly itemSize: number;
  readonly normalized: boolean;
  readonly isInterleavedBufferAttribute?: boolean;
  getX(index: number): number;
  getY(index: number): number;
}

/** Plain float UVs are read straight from their array; others (normalized, interleaved) through the attribute. */
function plainUVs(uv: UvAttribute): ArrayLike<number> | null {
  const plain = !uv.isInterleavedBufferAttribute && !uv.normalized && uv.itemSize === 2;
  return plain ? uv.array : null;
}

/** The depth of the UV-bounds groups: subtrees of about {@link GROUP_TRIANGLES} triangles. */
export function groupDepthFor(triangles: number): number {
  return Math.max(0, Math.round(Math.log2(triangles / GROUP_TRIANGLES)));
}

/**
 * The UV-bounds groups of every root of `bvh`: the nodes at the group depth, and leaves above it, in
 * node order, with the UV bounds of each one's triangles (a subtree's triangles are one run). `uv` is
 * the attribute, or plain u, v pairs (what the surface worker has). Runs in workers too: no DOM, no GL.
 */
export function uvGroupsOf(bvh: UvGroupsBvh, source: ArrayLike<number>, uv: UvAttribute | Float32Array): UVGroups[] {
  const uvArray = uv instanceof Float32Array ? uv : plainUVs(uv);
  const attribute = uv instanceof Float32Array ? null : uv;
  const groupDepth = groupDepthFor(source.length / 3);
  return packedNodesOf(bvh).map((root) => {
    const nodes: number[] = [];
    const bounds: number[] = [];
    const stack: number[] = [0, 0];
    while (stack.length > 0) {
      const depth = stack.pop()!;
      const n32 = stack.pop()!;
      if (depth < groupDepth && !isLeaf(root, n32)) {
        stack.push(rightChild(root, n32), depth + 1, leftChild(n32), depth + 1);
        continue;
      }
      let first = n32;
      while (!isLeaf(root, first)) first = leftChild(first);
      let last = n32;
      while (!isLeaf(root, last)) last = rightChild(root, last);
      nodes.push(n32);
      const to = leafOffset(root, last) + leafCount(root, last);
      uvBounds(bvh, source, attribute, uvArray, leafOffset(root, first), to, bounds);
    }
    return { groupNodes: Uint32Array.from(nodes), groupBounds: Float32Array.from(bounds) };
  });
}

/** Appends the UV bounds (u0 v0 u1 v1) of triangles [from, to) in BVH order. */
function uvBounds(
  bvh: UvGroupsBvh,
  source: ArrayLike<number>,
  uv: UvAttribute | null,
  uvArray: ArrayLike<number> | null,
  from: number,
  to: number,
  out: number[],
): void {
  const indirect = bvh.indirect;
  let u0 = Infinity;
  let v0 = Infinity;
  let u1 = -Infinity;
  let v1 = -Infinity;
  for (let i = from; i < to; i++) {
    const tri = indirect ? bvh.resolveTriangleIndex(i) : i;
    for (let k = 0; k < 3; k++) {
      const vertex = source[3 * tri + k];
      const u = uvArray ? uvArray[2 * vertex] : uv!.getX(vertex);
      const v = uvArray ? uvArray[2 * vertex + 1] : uv!.getY(vertex);
      if (u < u0) u0 = u;
      if (v < v0) v0 = v;
      if (u > u1) u1 = u;
      if (v > v1) v1 = v;
    }
  }
  // Float32 storage: rounded outwards by a hair, so the bounds still contain every UV.
  out.push(u0 - 1e-6, v0 - 1e-6, u1 + 1e-6, v1 + 1e-6);
}
