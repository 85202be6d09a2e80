/**
 * The study's tasks (after the paper's user study): a training task (ten numbered dots on the rock, joined in
 * one continuous stroke within a time limit), Task 1 (replicate a reference fault line) and Task 2 (replicate a
 * reference outline of one stratum section). The built-in rock provides the references from its ground truth
 * (rockSlabTruth.ts); any curve of the drawing can be made the reference instead.
 *
 * Pure: polylines xyz stride 3 in model space; no three.js, no DOM.
 */
import type { Bounds3 } from '../model/inspectMesh';
import type { SurfacePoint, SurfaceQuery } from '../surface/SurfaceQuery';

export type StudyTaskId = 'training' | 'task1' | 'task2';
export const STUDY_TASKS: readonly StudyTaskId[] = ['training', 'task1', 'task2'];
export const STUDY_TASK_LABELS: Record<StudyTaskId, string> = {
  training: 'Training',
  task1: 'Task 1: fault line',
  task2: 'Task 2: outline',
};

/** How the participant draws an attempt (the paper's freehand and vectorized stages, Follow, and Tapline). */
export type StudyMethod = 'freehand' | 'freehand-vectorize' | 'freehand-follow' | 'tapline';
export const STUDY_METHODS: readonly StudyMethod[] = ['freehand', 'freehand-vectorize', 'freehand-follow', 'tapline'];
export const STUDY_METHOD_LABELS: Record<StudyMethod, string> = {
  freehand: 'Freehand',
  'freehand-vectorize': 'Freehand, then vectorize',
  'freehand-follow': 'Freehand with Follow',
  tapline: 'Tapline',
};

/** The training task's dots, as in the paper. */
export const TRAINING_DOT_COUNT = 10;

/** What a reference is: the rock's fault line, its stratum outline, the training dots' path, or a drawn curve. */
export type ReferenceKind = 'fault' | 'outline' | 'dots' | 'curve';

export interface StudyReference {
  kind: ReferenceKind;
  /** On-surface polyline, xyz stride 3; a closed one does not repeat its first point. */
  points: Float64Array;
  closed: boolean;
  /** The curve it was taken from (kind `curve`), else null. */
  curveId: string | null;
}

/** The built-in references of a model: one per task (the training's is its dots). */
export interface StudyLayout {
  fault: StudyReference;
  outline: StudyReference;
  /** TRAINING_DOT_COUNT dots, xyz stride 3, in their order. */
  dots: Float64Array;
}

/** A ground-truth trace as rockSlabTruth gives it (only what the layout reads). */
export interface TraceInput {
  kind: 'fault' | 'contact';
  band?: number;
  wall?: 'footwall' | 'hangingWall';
  closed: boolean;
  points: Float64Array;
}

/**
 * Whether a point lies on the face the desktop view looks at first (+z, the generator's front): near the box's
 * +z side and away from its rounded edges, where a mouse can draw without turning the model.
 */
export function frontFaceTest(bounds: Bounds3): (x: number, y: number, z: number) => boolean {
  const [x0, y0, z0] = bounds.min;
  const [x1, y1, z1] = bounds.max;
  const mx = 0.08 * (x1 - x0);
  const my = 0.04 * (y1 - y0);
  const zMin = z1 - 0.3 * (z1 - z0);
  return (x, y, z) => z >= zMin && x >= x0 + mx && x <= x1 - mx && y >= y0 + my && y <= y1 - my;
}

/**
 * The longest run of consecutive points that pass `keep` (for a closed polyline the run may wrap round its
 * end); empty when none passes. A closed polyline's repeated last point is taken as its first.
 */
export function longestRun(
  points: Float64Array,
  closed: boolean,
  keep: (x: number, y: number, z: number) => boolean,
): Float64Array {
  let n = points.length / 3;
  if (
    closed &&
    n > 1 &&
    points[0] === points[3 * n - 3] &&
    points[1] === points[3 * n - 2] &&
    points[2] === points[3 * n - 1]
  )
    n--;
  const ok = new Uint8Array(n);
  let all = true;
  for (let i = 0; i < n; i++) {
    ok[i] = keep(points[3 * i], points[3 * i + 1], points[3 * i + 2]) ? 1 : 0;
    if (!ok[i]) all = false;
  }
  if (all) return points.slice(0, 3 * n);
  // Start scanning after a rejected point, so that a closed run wrapping round the end is one run.
  const start = closed ? ok.indexOf(0) + 1 : 0;
  let best = 0;
  let bestFrom = 0;
  let runFrom = 0;
  let run = 0;
  for (let k = 0; k < n; k++) {
    const i = (start + k) % n;
    if (ok[i]) {
      if (run === 0) runFrom = k;
      run++;
      if (run > best) {
        best = run;
        bestFrom = runFrom;
      }
    } else run = 0;
  }
  const out = new Float64Array(3 * best);
  for (let k = 0; k < best; k++)
    out.set(points.subarray(3 * ((start + bestFrom + k) % n), 3 * ((start + bestFrom + k) % n) + 3), 3 * k);
  return out;
}

/** Length of a polyline (open). */
export function polylineLength(points: Float64Array): number {
  let length = 0;
  for (let i = 3; i < points.length; i += 3)
    length += Math.hypot(points[i] - points[i - 3], points[i + 1] - points[i - 2], points[i + 2] - points[i - 1]);
  return length;
}

/** The point at arc-length fraction `f` (0..1) along an open polyline, written to `out` at `offset`. */
export function pointAlong(points: Float64Array, f: number, out: Float64Array, offset = 0): void {
  const total = polylineLength(points);
  let target = Math.min(1, Math.max(0, f)) * total;
  for (let i = 3; i < points.length; i += 3) {
    const step = Math.hypot(points[i] - points[i - 3], points[i + 1] - points[i - 2], points[i + 2] - points[i - 1]);
    if (target <= step && step > 0) {
      const t = target / step;
      for (let a = 0; a < 3; a++) out[offset + a] = points[i - 3 + a] + t * (points[i + a] - points[i - 3 + a]);
      return;
    }
    target -= step;
  }
  out.set(points.subarray(points.length - 3), offset);
}

/** The polyline reversed (point order). */
export function reversePolyline(points: Float64Array): Float64Array {
  const n = points.length / 3;
  const out = new Float64Array(points.length);
  for (let i = 0; i < n; i++) out.set(points.subarray(3 * (n - 1 - i), 3 * (n - i)), 3 * i);
  return out;
}

/** `b`, reversed when that puts its start nearer `a`'s start (both then run the same way). */
function alignedWith(a: Float64Array, b: Float64Array): Float64Array {
  const n = b.length;
  const d = (i: number, j: number) => Math.hypot(a[i] - b[j], a[i + 1] - b[j + 1], a[i + 2] - b[j + 2]);
  return d(0, 0) + d(a.length - 3, n - 3) <= d(0, n - 3) + d(a.length - 3, 0) ? b : reversePolyline(b);
}

/**
 * `count` dots alternating between two polylines (dot 1 on `a`, dot 2 on `b`, …), evenly spaced by arc length
 * from fraction `from` to `to` of each: a zigzag to join in one stroke. Points on the polylines are on the surface
 * when the polylines are.
 */
export function zigzagDots(
  a: Float64Array,
  b: Float64Array,
  count = TRAINING_DOT_COUNT,
  from = 0.08,
  to = 0.92,
): Float64Array {
  const bb = alignedWith(a, b);
  const dots = new Float64Array(3 * count);
  for (let i = 0; i < count; i++)
    pointAlong(i % 2 === 0 ? a : bb, from + ((to - from) * i) / Math.max(1, count - 1), dots, 3 * i);
  return dots;
}

/** Dots evenly spaced along one polyline (a drawn curve made the reference on a model without built-ins). */
export function dotsAlong(points: Float64Array, count = TRAINING_DOT_COUNT): Float64Array {
  const dots = new Float64Array(3 * count);
  for (let i = 0; i < count; i++) pointAlong(points, count > 1 ? i / (count - 1) : 0, dots, 3 * i);
  return dots;
}

/** Straight points from a to b (exclusive of both), at most `spacing` apart. */
function bridge(a: Float64Array, ai: number, b: Float64Array, bi: number, spacing: number, out: number[]): void {
  const dx = b[bi] - a[ai];
  const dy = b[bi + 1] - a[ai + 1];
  const dz = b[bi + 2] - a[ai + 2];
  const steps = Math.max(1, Math.ceil(Math.hypot(dx, dy, dz) / spacing));
  for (let k = 1; k < steps; k++)
    out.push(a[ai] + (k / steps) * dx, a[ai + 1] + (k / steps) * dy, a[ai + 2] + (k / steps) * dz);
}

/**
 * The closed outline of the band between two contacts: `lower` as it runs, across to `upper`'s near end, `upper`
 * backwards, and across back to the start. The crossings are straight (lay them on the surface with
 * {@link projectOntoSurface}); the first point is not repeated.
 */
export function bandOutline(lower: Float64Array, upper: Float64Array, spacing: number): Float64Array {
  const up = reversePolyline(alignedWith(lower, upper));
  const out: number[] = [...lower];
  bridge(lower, lower.length - 3, up, 0, spacing, out);
  out.push(...up);
  bridge(up, up.length - 3, lower, 0, spacing, out);
  return Float64Array.from(out);
}

/** Mean y of a polyline's points (the up axis of the generated rock). */
function meanY(points: Float64Array): number {
  let sum = 0;
  for (let i = 1; i < points.length; i += 3) sum += points[i];
  return sum / Math.max(1, points.length / 3);
}

/**
 * The built-in references of the generated rock, from its ground-truth traces and the model's bounds, all on
 * the front face: Task 1 the fault trace there (an open line); Task 2 the outline of the footwall band between
 * two adjacent contacts nearest the face's middle; the training dots zigzag between the footwall contacts a
 * quarter and three quarters up the face. Null when the traces do not give them (another model).
 */
export function rockStudyLayout(traces: readonly TraceInput[], bounds: Bounds3, spacing: number): StudyLayout | null {
  const front = frontFaceTest(bounds);
  const width = bounds.max[0] - bounds.min[0];
  const faultTrace = traces.find((t) => t.kind === 'fault');
  if (!faultTrace) return null;
  const fault = longestRun(faultTrace.points, faultTrace.closed, front);
  if (fault.length < 6) return null;
  const contacts = traces
    .filter((t) => t.kind === 'contact' && t.wall === 'footwall' && t.band !== undefined)
    .map((t) => ({ band: t.band as number, points: longestRun(t.points, t.closed, front) }))
    .filter((c) => c.points.length >= 6 && polylineLength(c.points) >= 0.3 * width)
    .sort((a, b) => meanY(a.points) - meanY(b.points));
  if (contacts.length < 2) return null;
  const middle = (bounds.min[1] + bounds.max[1]) / 2;
  let pair = -1;
  let pairDistance = Infinity;
  for (let i = 0; i + 1 < contacts.length; i++) {
    if (contacts[i + 1].band !== contacts[i].band + 1) continue;
    const d = Math.abs((meanY(contacts[i].points) + meanY(contacts[i + 1].points)) / 2 - middle);
    if (d < pairDistance) {
      pairDistance = d;
      pair = i;
    }
  }
  if (pair < 0) return null;
  const outline = bandOutline(contacts[pair].points, contacts[pair + 1].points, spacing);
  const low = contacts[Math.floor(contacts.length / 4)].points;
  const high = contacts[Math.min(contacts.length - 1, Math.floor((3 * contacts.length) / 4))].points;
  return {
    fault: { kind: 'fault', points: fault, closed: false, curveId: null },
    outline: { kind: 'outline', points: outline, closed: true, curveId: null },
    dots: zigzagDots(low, high),
  };
}

/**
 * Each point moved to the closest point of `surface` within `maxDistance` (left where it is when none is that
 * near): the truth lies on the analytic rock, the mesh a little off it, and the outline's crossings are chords.
 */
export function projectOntoSurface(points: Float64Array, surface: SurfaceQuery, maxDistance: number): Float64Array {
  const out = points.slice();
  const p: SurfacePoint = { x: 0, y: 0, z: 0, nx: 0, ny: 0, nz: 1, mesh: 0, face: -1 };
  for (let i = 0; i < out.length; i += 3) {
    if (!surface.closestPoint(out[i], out[i + 1], out[i + 2], maxDistance, p)) continue;
    out[i] = p.x;
    out[i + 1] = p.y;
    out[i + 2] = p.z;
  }
  return out;
}
