import type { SurfacePoint } from './SurfaceQuery';

/**
 * What the pure core may ask of a model's look: the colour at a surface point, and how fine its detail is
 * there. The feature-following vectorizer (`core/follow/`) reads it; adapters build it from a mesh's texture
 * and UVs, or its vertex colours (`core/surface/meshAppearance.ts`), tests from closed-form patterns.
 */
export interface SurfaceAppearance {
  /**
   * The surface's colour at `p` (its mesh and face as a {@link SurfaceQuery} returned them), sRGB 0..1, into
   * out[0..2]. Returns false where that mesh has no colour (then `out` is unspecified).
   */
  colourAt(p: SurfacePoint, out: Float64Array): boolean;
  /**
   * The size of the finest colour detail at `p`, model units: a texel's edge on the surface there, or the
   * triangle's size for vertex colours. NaN where the mesh has no colour.
   */
  detailAt(p: SurfacePoint): number;
}
