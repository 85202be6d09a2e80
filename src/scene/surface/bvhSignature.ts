import type { BvhSignature } from '../../core/session/sessionFile';

/**
 * The three-mesh-bvh release the app builds its BVHs with. Building reorders each mesh's triangles, so recorded
 * face indices are valid only under the same release and options; a unit test keeps this in step with
 * node_modules/three-mesh-bvh/package.json.
 */
export const BVH_LIBRARY = 'three-mesh-bvh@0.9.18';

/** The surface worker builds with three-mesh-bvh's defaults (CENTER split, 10 triangles per leaf). */
export const BVH_OPTIONS = 'default';

export function bvhSignatureOf(model: { readonly triangleCount: number }): BvhSignature {
  return { library: BVH_LIBRARY, options: BVH_OPTIONS, triangleCount: model.triangleCount };
}
