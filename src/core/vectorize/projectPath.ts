/**
 * Stage (e): path projection. The smoothed polyline floats slightly off the surface between keys (a spline
 * through points on a curved surface cuts the chords); this lays it back onto the surface:
 * 1. every smoothed point goes to its closest surface point;
 * 2. every segment between two consecutive points follows the surface along the paper's plane: the plane
 *    through both points that contains the pointer-ray direction recorded there (the section a viewer sees
 *    as a straight line), or, without recorded rays, the span's mean surface normal;
 * 3. where the section does not connect the two points nearby (holes, folds), the segment is subdivided and
 *    each piece goes to its closest point instead.
 * Every output vertex is a surface point. Units: model units.
 */
import { copySurfacePoint, createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';

export interface ProjectedPath {
  /** On-surface polyline, xyz stride 3. */
  points: Float64Array;
  /** Segments laid by plane sections, and segments that needed the closest-point fallback. */
  sectionSegments: number;
  fallbackSegments: number;
}

/**
 * @param smoothed off-surface polyline, xyz stride 3.
 * @param directionAt the recorded ray direction for smoothed point i (writes a unit vector into out[0..2]
 *   and returns true), or returns false when none was recorded.
 * @param fallbackStep the largest piece length of the closest-point fallback, model units.
 */
export function projectPath(
  smoothed: Float64Array,
  surface: SurfaceQuery,
  directionAt: (i: number, out: Float64Array) => boolean,
  fallbackStep: number,
): ProjectedPath {
  const n = smoothed.length / 3;
  const out: number[] = [];
  let sectionSegments = 0;
  let fallbackSegments = 0;
  const a = createSurfacePoint();
  const b = createSurfacePoint();
  const dir = new Float64Array(3);
  const dirB = new Float64Array(3);
  const piece = createSurfacePoint();
  if (n === 0) return { points: new Float64Array(0), sectionSegments, fallbackSegments };
  projectPoint(surface, smoothed, 0, a);
  out.push(a.x, a.y, a.z);
  for (let i = 1; i < n; i++) {
    projectPoint(surface, smoothed, i, b);
    const ex = b.x - a.x;
    const ey = b.y - a.y;
    const ez = b.z - a.z;
    const length = Math.hypot(ex, ey, ez);
    if (length > 0) {
      // The plane contains the segment and the viewing ray (or the surface normal): its normal is their cross product.
      const hasRay = directionAt(i - 1, dir);
      if (hasRay && directionAt(i, dirB)) {
        dir[0] += dirB[0];
        dir[1] += dirB[1];
        dir[2] += dirB[2];
      }
      const vx = hasRay ? dir[0] : a.nx + b.nx;
      const vy = hasRay ? dir[1] : a.ny + b.ny;
      const vz = hasRay ? dir[2] : a.nz + b.nz;
      let px = ey * vz - ez * vy;
      let py = ez * vx - ex * vz;
      let pz = ex * vy - ey * vx;
      const pl = Math.hypot(px, py, pz);
      const before = out.length;
      let laid = false;
      if (pl > 1e-12 * length) {
        px /= pl;
        py /= pl;
        pz /= pl;
        laid = surface.sectionPath(a, b, px, py, pz, out);
      }
      if (laid) sectionSegments++;
      else {
        out.length = before;
        fallbackSegments++;
        const pieces = Math.ceil(length / fallbackStep);
        for (let k = 1; k < pieces; k++) {
          const t = k / pieces;
          if (surface.closestPoint(a.x + ex * t, a.y + ey * t, a.z + ez * t, Infinity, piece))
            out.push(piece.x, piece.y, piece.z);
        }
      }
      out.push(b.x, b.y, b.z);
    }
    copySurfacePoint(b, a); // the next segment starts where this one ended
  }
  return { points: Float64Array.from(out), sectionSegments, fallbackSegments };
}

function projectPoint(surface: SurfaceQuery, points: Float64Array, i: number, out: SurfacePoint): void {
  const x = points[i * 3];
  const y = points[i * 3 + 1];
  const z = points[i * 3 + 2];
  if (!surface.closestPoint(x, y, z, Infinity, out)) {
    throw new Error('projectPath: the surface returned no closest point (empty model?)');
  }
}
