/**
 * What the vector eraser will leave of each curve, while its stroke is still being drawn: the parts of the
 * curves' dense polylines outside the eraser's swept ball, for display. Incremental: each update measures
 * only the capsules the stroke gained since the last one, so a long eraser stroke costs the same per frame
 * as a short one. The cut the stroke makes when it ends (eraseCurve.ts) is the same set of intervals; the
 * preview's cut ends are on the polyline's chords, the committed ones are projected onto the surface.
 * Units: model units.
 */
import { keptRuns, MIN_PIECE_FRACTION, mergeIntervals, type Run, rawErasedIntervals } from './eraseCurve';
import { curveLength } from './measure';

/** A curve as the preview needs it. */
export interface PreviewCurve {
  id: string;
  /** Dense polyline xyz (closed: the last point repeats the first). */
  points: Float64Array;
  closed: boolean;
}

interface Erased {
  points: Float64Array;
  closed: boolean;
  /** Merged erased intervals of u (flat lo, hi pairs). */
  intervals: number[];
}

export class ErasePreview {
  private readonly erased = new Map<string, Erased>();
  /** Eraser points measured so far: the next update starts with the capsule ending at the first new one. */
  private measured = 0;

  constructor(private readonly radius: number) {}

  /**
   * Measures the eraser's new points against the curves (`eraser`: every point of the stroke so far, xyz).
   * Returns the ids of the curves whose erased part grew.
   */
  update(curves: Iterable<PreviewCurve>, eraser: Float64Array): string[] {
    const m = eraser.length / 3;
    if (m === 0 || m === this.measured) return [];
    // The capsule from the last measured point to the first new one is new too (a lone first point: a ball).
    const firstCapsule = Math.max(0, this.measured - 1);
    this.measured = m;
    const grown: string[] = [];
    for (const curve of curves) {
      const known = this.erased.get(curve.id);
      if (known && known.points !== curve.points) continue; // changed under the stroke: ignore it
      const raw = rawErasedIntervals(curve.points, eraser, this.radius, firstCapsule);
      if (raw.length === 0) continue;
      const intervals = mergeIntervals(known ? [...known.intervals, ...raw] : raw);
      if (intervals.length === 0) continue;
      this.erased.set(curve.id, { points: curve.points, closed: curve.closed, intervals });
      grown.push(curve.id);
    }
    return grown;
  }

  /**
   * The parts of curve `id` the eraser leaves, as polylines (xyz); null when it has not touched it. Slivers
   * the committed cut would drop are left out here too.
   */
  kept(id: string): Float64Array[] | null {
    const e = this.erased.get(id);
    if (!e) return null;
    const nSeg = e.points.length / 3 - 1;
    return keptRuns(e.intervals, nSeg, e.closed)
      .map((run) => runPolyline(e.points, nSeg, run))
      .filter((p) => p.length >= 6 && curveLength(p) >= MIN_PIECE_FRACTION * this.radius);
  }
}

/** A kept run's polyline: its cut ends on the chords, the original points between them. */
function runPolyline(points: Float64Array, nSeg: number, run: Run): Float64Array {
  const first = run.cutStart ? Math.floor(run.u0) + 1 : run.u0;
  const last = run.cutEnd ? Math.ceil(run.u1) - 1 : run.u1;
  const out: number[] = [];
  if (run.cutStart) pushAt(points, nSeg, run.u0, out);
  for (let j = first; j <= last; j++) {
    const p = (j > nSeg ? j - nSeg : j) * 3;
    out.push(points[p], points[p + 1], points[p + 2]);
  }
  if (run.cutEnd) pushAt(points, nSeg, run.u1, out);
  return new Float64Array(out);
}

/** The point at parameter u (closed curves: u may pass the end once). */
function pushAt(points: Float64Array, nSeg: number, u: number, out: number[]): void {
  const wrapped = Math.min(u > nSeg ? u - nSeg : u, nSeg);
  const i = Math.min(Math.floor(wrapped), nSeg - 1);
  const t = wrapped - i;
  const a = i * 3;
  for (let c = 0; c < 3; c++) out.push(points[a + c] + t * (points[a + 3 + c] - points[a + c]));
}
