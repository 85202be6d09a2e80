/**
 * What the pure core may ask of a model's surface. The core never sees three.js: the app, the worker and
 * the CLI pass in an adapter (`scene/surface/BvhSurfaceQuery.ts`, three-mesh-bvh), tests may pass
 * closed-form surfaces (plane, sphere). Everything is in model space: the model file's own coordinates and
 * units. Queries write into caller-owned {@link SurfacePoint}s so that loops allocate nothing.
 */

/** A point on the surface with its unit normal and where it lies (mesh index, triangle index in that mesh). */
export interface SurfacePoint {
  x: number;
  y: number;
  z: number;
  nx: number;
  ny: number;
  nz: number;
  /** Index of the mesh in the model's mesh list (0 for single-mesh models and analytic surfaces). */
  mesh: number;
  /** Triangle index within the mesh, in the adapter's (BVH) order; −1 for analytic surfaces. */
  face: number;
}

export function createSurfacePoint(): SurfacePoint {
  return { x: 0, y: 0, z: 0, nx: 0, ny: 0, nz: 1, mesh: 0, face: -1 };
}

export function copySurfacePoint(from: SurfacePoint, to: SurfacePoint): SurfacePoint {
  to.x = from.x;
  to.y = from.y;
  to.z = from.z;
  to.nx = from.nx;
  to.ny = from.ny;
  to.nz = from.nz;
  to.mesh = from.mesh;
  to.face = from.face;
  return to;
}

export interface SurfaceQuery {
  /**
   * The surface point closest to (x, y, z), if one lies within `maxDistance` (model units; Infinity for
   * any). Writes it into `out` and returns true; returns false (out unspecified) otherwise.
   */
  closestPoint(x: number, y: number, z: number, maxDistance: number, out: SurfacePoint): boolean;

  /**
   * The first surface hit of the ray from (ox, oy, oz) along the unit direction (dx, dy, dz) within
   * distance `far`, both faces counted. Writes it into `out` and returns true, or returns false.
   */
  raycast(
    ox: number,
    oy: number,
    oz: number,
    dx: number,
    dy: number,
    dz: number,
    far: number,
    out: SurfacePoint,
  ): boolean;

  /**
   * Lays the straight span a → b onto the surface (the paper's path projection): follows the curve where
   * the plane through a and b with unit normal (nx, ny, nz) (perpendicular to b − a) cuts the surface,
   * from a's triangle to b's triangle, staying within the span's neighbourhood. On success appends the
   * xyz of the intermediate points (where the section crosses triangle edges; a and b excluded) to `out`
   * and returns true. Returns false and leaves `out` untouched when the section does not connect a and b
   * nearby (a hole, a fold, or a and b on different sheets): the caller then falls back to closest points.
   */
  sectionPath(a: SurfacePoint, b: SurfacePoint, nx: number, ny: number, nz: number, out: number[]): boolean;
}
