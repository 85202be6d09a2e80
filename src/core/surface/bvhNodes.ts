/**
 * three-mesh-bvh's packed node buffers, read as typed arrays: the layout every traversal of ours walks (the scene's
 * allocation-free queries, the surface worker's UV-bounds groups). Pure: typed arrays only, no three.js objects.
 *
 * Layout (three-mesh-bvh 0.9: core/Constants.js, core/utils/nodeBufferUtils.js). A BVH has one root
 * per geometry group (`_roots`), each an ArrayBuffer of 32-byte nodes in depth-first order:
 * - words 0–5: the node's bounds as float32, min xyz then max xyz;
 * - a leaf has 0xFFFF in half-word 15, its first triangle in word 6 (uint32) and its triangle count
 *   in half-word 14 (uint16). Triangles are positions in the BVH-ordered index, whichever root holds
 *   them; for an indirect BVH, positions in `_indirectBuffer`, which holds the triangle indices;
 * - an internal node's left child is the next node; word 6 holds the right child's offset from the
 *   node, in nodes, and word 7 the axis it was split along.
 */

export const UINT32_PER_NODE = 8;
const LEAF_FLAG = 0xffff;

/** Views of one root's node buffer (word offsets `n32` index `f32`/`u32`; `u16` takes 2 · n32). */
export interface PackedNodes {
  f32: Float32Array;
  u32: Uint32Array;
  u16: Uint16Array;
}

/** A three-mesh-bvh MeshBVH (its private `_roots`, the one field read here). */
export type PackedBvhSource = object;

export function packedNodesOf(bvh: PackedBvhSource): PackedNodes[] {
  const roots = (bvh as { _roots: ArrayBuffer[] })._roots;
  return roots.map((buffer) => ({
    f32: new Float32Array(buffer),
    u32: new Uint32Array(buffer),
    u16: new Uint16Array(buffer),
  }));
}

export function isLeaf(nodes: PackedNodes, n32: number): boolean {
  return nodes.u16[2 * n32 + 15] === LEAF_FLAG;
}

/** A leaf's first triangle (BVH order). */
export function leafOffset(nodes: PackedNodes, n32: number): number {
  return nodes.u32[n32 + 6];
}

export function leafCount(nodes: PackedNodes, n32: number): number {
  return nodes.u16[2 * n32 + 14];
}

export function leftChild(n32: number): number {
  return n32 + UINT32_PER_NODE;
}

export function rightChild(nodes: PackedNodes, n32: number): number {
  return n32 + nodes.u32[n32 + 6] * UINT32_PER_NODE;
}

/** 0, 1, 2 for x, y, z. */
export function splitAxis(nodes: PackedNodes, n32: number): number {
  return nodes.u32[n32 + 7];
}
