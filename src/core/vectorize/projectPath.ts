/**
 * Stage (e): path projection. The smoothed polyline floats slightly off the surface between keys (a spline
 * through points on a curved surface cuts the chords); this lays it back onto the surface:
 * 1. every smoothed point goes to its closest surface point (the keys, on the surface already, are passed
 *    in by {@link projectPathWithKnown});
 * 2. every segment between two consecutive points follows the surface along the paper's plane: the plane
 *    through both points that contains the pointer-ray direction recorded there (the section a viewer sees
 *    as a straight line), or, without recorded rays, the span's mean surface normal;
 * 3. where the section strays from the chord by more than the tolerance (the surface folds between the two
 *    points) or does not connect them nearby (holes), the segment is halved at its midpoint's closest
 *    surface point and both halves are laid again (up to 4 times); a segment that still cannot be laid is
 *    cut into pieces that each go to their closest point.
 * Every output vertex is a surface point. Units: model units.
 */
import { copySurfacePoint, createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';

export interface ProjectedPath {
  /** On-surface polyline, xyz stride 3. */
  points: Float64Array;
  /** For each smoothed point, the index of its vertex in `points` (a smoothed segment i spans vertices
   * vertexOf[i]..vertexOf[i + 1]). */
  vertexOf: Int32Array;
  /** Segments laid by plane sections, and segments that needed the closest-point fallback. */
  sectionSegments: number;
  fallbackSegments: number;
}

/**
 * @param smoothed off-surface polyline, xyz stride 3.
 * @param directionAt the recorded ray direction for smoothed point i (writes a unit vector into out[0..2]
 *   and returns true), or returns false when none was recorded.
 * @param fallbackStep the largest piece length of the closest-point fallback, model units; also the scale of
 *   how far from the surface smoothed points may be (a few of these).
 * @param curveAt the smooth curve between smoothed points i and i+1 at fraction t (for subdividing where the
 *   surface folds); by default the chord.
 */
export function projectPath(
  smoothed: Float64Array,
  surface: SurfaceQuery,
  directionAt: (i: number, out: Float64Array) => boolean,
  fallbackStep: number,
  curveAt: CurveAt = chordAt(smoothed),
): ProjectedPath {
  return projectPathWithKnown(smoothed, surface, directionAt, fallbackStep, curveAt, () => false);
}

/**
 * {@link projectPath} where some smoothed points are surface points already (the keys, which the spline
 * passes through): `knownAt(i, out)` writes smoothed point i's surface point into `out` and returns true,
 * or returns false for a point to project. Saves a closest-point query per key.
 */
export function projectPathWithKnown(
  smoothed: Float64Array,
  surface: SurfaceQuery,
  directionAt: (i: number, out: Float64Array) => boolean,
  fallbackStep: number,
  curveAt: CurveAt,
  knownAt: (i: number, out: SurfacePoint) => boolean,
): ProjectedPath {
  const n = smoothed.length / 3;
  const layer = new SegmentLayer(surface, fallbackStep, curveAt);
  const vertexOf = new Int32Array(n);
  if (n === 0) return { points: new Float64Array(0), vertexOf, sectionSegments: 0, fallbackSegments: 0 };
  const a = createSurfacePoint();
  const b = createSurfacePoint();
  const dir = new Float64Array(3);
  const dirB = new Float64Array(3);
  if (!knownAt(0, a)) projectPoint(surface, smoothed, 0, NEAR_SEARCH * fallbackStep, a);
  layer.out.push(a.x, a.y, a.z);
  for (let i = 1; i < n; i++) {
    if (!knownAt(i, b)) projectPoint(surface, smoothed, i, NEAR_SEARCH * fallbackStep, b);
    // The plane contains the segment and the viewing ray (or, without one, the surface normal).
    const hasRay = directionAt(i - 1, dir);
    if (hasRay && directionAt(i, dirB)) {
      dir[0] += dirB[0];
      dir[1] += dirB[1];
      dir[2] += dirB[2];
    }
    layer.lay(a, b, hasRay ? dir : null, i - 1, 0, 1, 0);
    vertexOf[i] = layer.out.length / 3 - 1;
    copySurfacePoint(b, a); // the next segment starts where this one ended
  }
  return {
    points: Float64Array.from(layer.out),
    vertexOf,
    sectionSegments: layer.sections,
    fallbackSegments: layer.fallbacks,
  };
}

/** Writes the smooth curve's point between smoothed points i and i+1 at fraction t ∈ [0, 1] into out[0..2]. */
export type CurveAt = (i: number, t: number, out: Float64Array) => void;

/** The straight chords of a polyline, as a {@link CurveAt}. */
export function chordAt(points: Float64Array): CurveAt {
  return (i, t, out) => {
    for (let c = 0; c < 3; c++) out[c] = points[i * 3 + c] + t * (points[i * 3 + 3 + c] - points[i * 3 + c]);
  };
}

/** Subdivisions of one segment where the surface bends away from it (folds, drapery). */
const MAX_DEPTH = 4;

/** Lays segments onto the surface, appending to `out`. */
class SegmentLayer {
  readonly out: number[] = [];
  sections = 0;
  fallbacks = 0;
  private readonly mids: SurfacePoint[] = Array.from({ length: MAX_DEPTH + 1 }, createSurfacePoint);
  private readonly onCurve = new Float64Array(3);

  constructor(
    private readonly surface: SurfaceQuery,
    private readonly tolerance: number,
    private readonly curveAt: CurveAt,
  ) {}

  /**
   * Appends the on-surface path from a (already in `out`) to b, b included: the part of smoothed segment
   * `segment` between fractions t0 and t1. Where the section strays from the chord by more than the
   * tolerance, the surface bends between a and b: the smooth curve's midpoint goes onto the surface and
   * both halves are laid again, so the curve keeps to the stroke's side of a fold.
   */
  lay(
    a: SurfacePoint,
    b: SurfacePoint,
    rayDirection: Float64Array | null,
    segment: number,
    t0: number,
    t1: number,
    depth: number,
  ): void {
    const { out, surface } = this;
    const ex = b.x - a.x;
    const ey = b.y - a.y;
    const ez = b.z - a.z;
    const length = Math.sqrt(ex * ex + ey * ey + ez * ez);
    if (length === 0) return;
    const vx = rayDirection ? rayDirection[0] : a.nx + b.nx;
    const vy = rayDirection ? rayDirection[1] : a.ny + b.ny;
    const vz = rayDirection ? rayDirection[2] : a.nz + b.nz;
    let px = ey * vz - ez * vy;
    let py = ez * vx - ex * vz;
    let pz = ex * vy - ey * vx;
    const pl = Math.sqrt(px * px + py * py + pz * pz);
    const before = out.length;
    let laid = false;
    if (pl > 1e-12 * length) {
      px /= pl;
      py /= pl;
      pz /= pl;
      laid = surface.sectionPath(a, b, px, py, pz, out);
    }
    const bends = laid && depth < MAX_DEPTH && maxChordDistance(out, before, a, ex, ey, ez, length) > this.tolerance;
    if (!laid || bends) {
      out.length = before;
      const mid = this.mids[depth];
      const tm = (t0 + t1) / 2;
      const m = this.onCurve;
      this.curveAt(segment, tm, m);
      if (depth < MAX_DEPTH && surface.closestPoint(m[0], m[1], m[2], NEAR_SEARCH * length, mid)) {
        this.lay(a, mid, rayDirection, segment, t0, tm, depth + 1);
        this.lay(mid, b, rayDirection, segment, tm, t1, depth + 1);
        return;
      }
      if (!laid) {
        // No section and no more subdividing: straight pieces, each put onto the surface.
        this.fallbacks++;
        const pieces = Math.ceil(length / this.tolerance);
        for (let k = 1; k < pieces; k++) {
          const t = k / pieces;
          if (surface.closestPoint(a.x + ex * t, a.y + ey * t, a.z + ez * t, NEAR_SEARCH * length, mid))
            out.push(mid.x, mid.y, mid.z);
        }
        out.push(b.x, b.y, b.z);
        return;
      }
      surface.sectionPath(a, b, px, py, pz, out);
    }
    this.sections++;
    out.push(b.x, b.y, b.z);
  }
}

/** The largest distance of the points out[from..] from the chord a + t·e, t ∈ [0, 1]. */
function maxChordDistance(
  out: number[],
  from: number,
  a: SurfacePoint,
  ex: number,
  ey: number,
  ez: number,
  length: number,
): number {
  let worst = 0;
  const len2 = length * length;
  for (let i = from; i < out.length; i += 3) {
    const qx = out[i] - a.x;
    const qy = out[i + 1] - a.y;
    const qz = out[i + 2] - a.z;
    let t = (qx * ex + qy * ey + qz * ez) / len2;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const dx = qx - t * ex;
    const dy = qy - t * ey;
    const dz = qz - t * ez;
    const d = Math.sqrt(dx * dx + dy * dy + dz * dz);
    if (d > worst) worst = d;
  }
  return worst;
}

/** Smoothed points lie within a few tolerances of the surface: a bounded search prunes most of the BVH. */
const NEAR_SEARCH = 4;

function projectPoint(surface: SurfaceQuery, points: Float64Array, i: number, near: number, out: SurfacePoint): void {
  const x = points[i * 3];
  const y = points[i * 3 + 1];
  const z = points[i * 3 + 2];
  if (!surface.closestPoint(x, y, z, near, out) && !surface.closestPoint(x, y, z, Infinity, out)) {
    throw new Error('projectPath: the surface returned no closest point (empty model?)');
  }
}
