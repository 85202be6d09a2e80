/**
 * Curve smoothness (the paper's angle difference): the angle θ between consecutive tangent vectors,
 * cos θ = T1·T2 / (|T1| |T2|), with T the segment directions P[i+1] − P[i]. Per-vertex angles grow with
 * the vertex spacing (a circle of n vertices turns 360°/n at each), so the angles are also reported after
 * {@link resamplePolyline} at one arc-length step common to the freehand stroke and the curve.
 */
import { sampleStats } from './stats';

/** Default resampling step of the smoothness metric, as a fraction of the model diagonal D (0.5% of D). */
export const DEFAULT_RESAMPLE_STEP_FRACTION = 0.005;

/** Turning angles in degrees. */
export interface AngleStats {
  /** Number of angles (vertices with a segment on either side). */
  count: number;
  /** Mean angle (degrees; 0 when count is 0). */
  meanDeg: number;
  /** Population standard deviation (degrees). */
  stdDeg: number;
  /** Largest angle (degrees). */
  maxDeg: number;
}

const DEG = 180 / Math.PI;

/** Segments shorter than this fraction of the polyline's extent are treated as repeated points. */
const DEGENERATE_SEGMENT_FRACTION = 1e-9;

/**
 * The turning angle (degrees, 0…180) at each vertex of `points` (xyz stride 3) between the incoming and the
 * outgoing segment. Zero-length segments (repeated points, to 1e-9 of the polyline's extent) have no
 * direction and are skipped. Open: one angle per interior vertex. Closed: one per vertex, the loop's
 * closing segment included (a repeated first point at the end is ignored).
 */
export function turningAnglesDeg(points: Float64Array, closed: boolean): Float64Array {
  const dirs = segmentDirections(points, closed);
  const m = dirs.length / 3;
  const count = closed ? (m >= 2 ? m : 0) : Math.max(0, m - 1);
  const out = new Float64Array(count);
  for (let i = 0; i < count; i++) {
    const a = 3 * i;
    const b = 3 * ((i + 1) % m);
    const ax = dirs[a];
    const ay = dirs[a + 1];
    const az = dirs[a + 2];
    const bx = dirs[b];
    const by = dirs[b + 1];
    const bz = dirs[b + 2];
    // atan2(|T1×T2|, T1·T2) is the same θ as acos of the cosine, without acos's loss near 0°.
    const cx = ay * bz - az * by;
    const cy = az * bx - ax * bz;
    const cz = ax * by - ay * bx;
    out[i] = Math.atan2(Math.hypot(cx, cy, cz), ax * bx + ay * by + az * bz) * DEG;
  }
  return out;
}

/** Mean, std and max of {@link turningAnglesDeg}. */
export function angleStats(points: Float64Array, closed: boolean): AngleStats {
  const s = sampleStats(turningAnglesDeg(points, closed));
  return { count: s.count, meanDeg: s.mean, stdDeg: s.std, maxDeg: s.max };
}

/**
 * Resamples `points` (xyz stride 3) at equal arc-length spacing along the polyline. The spacing is the
 * polyline's length L divided by n = max(1, round(L / step)) intervals (n ≥ 3 for a closed loop), so it is
 * within a half step of `step` (model units, > 0) spread over the whole polyline, and no short last
 * interval is left to produce a spurious angle. Open: n + 1 points from the first vertex to the last, ends
 * kept. Closed: n points around the loop (closing segment included, the first point not repeated).
 * A polyline of zero length returns its first point.
 */
export function resamplePolyline(points: Float64Array, step: number, closed: boolean): Float64Array {
  if (!(step > 0)) throw new Error('resamplePolyline: step must be > 0');
  const n = Math.floor(points.length / 3);
  if (n === 0) return new Float64Array(0);
  const vertexCount = closed ? n + 1 : n;
  const at = (i: number, k: number) => points[3 * (i % n) + k];
  // Cumulative arc length at each vertex (closed: the first vertex again at the end).
  const cum = new Float64Array(vertexCount);
  for (let i = 1; i < vertexCount; i++) {
    cum[i] = cum[i - 1] + Math.hypot(at(i, 0) - at(i - 1, 0), at(i, 1) - at(i - 1, 1), at(i, 2) - at(i - 1, 2));
  }
  const length = cum[vertexCount - 1];
  if (!(length > 0)) return points.slice(0, 3);
  const intervals = Math.max(closed ? 3 : 1, Math.round(length / step));
  const count = closed ? intervals : intervals + 1;
  const out = new Float64Array(3 * count);
  let seg = 0;
  for (let j = 0; j < count; j++) {
    const s = (length * j) / intervals;
    while (seg < vertexCount - 2 && cum[seg + 1] < s) seg++;
    const span = cum[seg + 1] - cum[seg];
    const t = span > 0 ? Math.min(1, Math.max(0, (s - cum[seg]) / span)) : 0;
    for (let k = 0; k < 3; k++) out[3 * j + k] = at(seg, k) + t * (at(seg + 1, k) - at(seg, k));
  }
  // The open end exactly, not its rounded interpolation.
  if (!closed) for (let k = 0; k < 3; k++) out[3 * (count - 1) + k] = points[3 * (n - 1) + k];
  return out;
}

/**
 * Segment vectors (not normalized) of the non-degenerate segments, stride 3. Segments shorter than
 * {@link DEGENERATE_SEGMENT_FRACTION} of the polyline's bounding-box diagonal count as repeated points:
 * their direction is rounding noise (a closed curve's last point recomputed as its first, say).
 */
function segmentDirections(points: Float64Array, closed: boolean): Float64Array {
  const n = Math.floor(points.length / 3);
  const segs = closed ? n : n - 1;
  const out = new Float64Array(3 * Math.max(0, segs));
  const minLength = DEGENERATE_SEGMENT_FRACTION * boxDiagonal(points);
  let m = 0;
  for (let s = 0; s < segs; s++) {
    const i = 3 * s;
    const j = 3 * ((s + 1) % n);
    const dx = points[j] - points[i];
    const dy = points[j + 1] - points[i + 1];
    const dz = points[j + 2] - points[i + 2];
    if (!(Math.hypot(dx, dy, dz) > minLength)) continue;
    out[3 * m] = dx;
    out[3 * m + 1] = dy;
    out[3 * m + 2] = dz;
    m++;
  }
  return out.subarray(0, 3 * m);
}

function boxDiagonal(points: Float64Array): number {
  const lo = [Number.POSITIVE_INFINITY, Number.POSITIVE_INFINITY, Number.POSITIVE_INFINITY];
  const hi = [Number.NEGATIVE_INFINITY, Number.NEGATIVE_INFINITY, Number.NEGATIVE_INFINITY];
  for (let i = 0; i + 2 < points.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      if (points[i + k] < lo[k]) lo[k] = points[i + k];
      if (points[i + k] > hi[k]) hi[k] = points[i + k];
    }
  }
  return points.length >= 3 ? Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) : 0;
}
