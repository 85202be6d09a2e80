/**
 * Key points → the dense on-surface polyline an editable curve is drawn with, as the vectorizer lays it
 * (smoothing `smoothKeys`, then path projection `projectPath`), but without recorded pointer rays: segments
 * follow the plane through the span's mean surface normal. Used live while a key point is dragged, so the
 * curve is laid span by span (key to key): that gives each key's exact place in the output, and lets
 * {@link rebuildAround} re-lay only the spans a moved key influences. Laying span by span gives the same
 * polyline as one `projectPath` call over the whole smoothed polyline (each span starts by projecting the
 * point the previous one ended on, and projection is deterministic).
 * Units: model units; tolerances are fractions of the model's bounding-box diagonal D.
 */
import type { CurveSpline } from '../document/records';
import { followPath } from '../follow/followPath';
import type { FollowContext } from '../follow/followStroke';
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import { catmullRomAt } from '../vectorize/catmullRom';
import type { CatmullRomKind, CurveSmoothing, VectorizeSettings } from '../vectorize/options';
import { type CurveAt, projectPath } from '../vectorize/projectPath';
import { KEY_STRIDE } from '../vectorize/types';
import { resolveSettings, smoothKeys } from '../vectorize/vectorizeStroke';

export interface BuildCurveOptions {
  /** @default 'centripetal' */
  catmullRomKind?: CatmullRomKind;
  /** Smoothed points inserted per key span (Catmull-Rom). @default DEFAULT_SETTINGS.samplesPerSpan */
  samplesPerSpan?: number;
  /** Chaikin rounds. @default DEFAULT_SETTINGS.chaikinIterations */
  chaikinIterations?: number;
  /** Path projection tolerance, a fraction of D. @default DEFAULT_SETTINGS.tolerance */
  tolerance?: number;
  /**
   * Smoothing `follow`: each span is the least-cost path between its two keys (core/follow/). Without it a
   * `follow` span is laid as a straight surface line (as 'none'), the curve's keys unchanged.
   */
  follow?: FollowContext | null;
}

/** buildCurve's options for a curve's own Catmull-Rom settings (none: the defaults). */
export function splineOptions(
  spline: CurveSpline | null,
): Pick<BuildCurveOptions, 'catmullRomKind' | 'samplesPerSpan'> {
  return spline ? { catmullRomKind: spline.catmullRomKind, samplesPerSpan: spline.samplesPerSpan } : {};
}

export interface BuiltCurve {
  /** On-surface polyline xyz, stride 3; closed: the last point repeats the first. */
  points: Float64Array;
  /**
   * For each key, the index of its point in `points`; increasing. Key span s runs from point keyIndex[s]
   * to keyIndex[s + 1] (closed: the last span ends at the last point, the repeated first). Catmull-Rom and
   * 'none' pass through their keys, so that point is the key projected onto the surface (the key itself
   * when it lies on the surface). Chaikin cuts the corners and never passes through interior keys: there it
   * is the curve vertex nearest to the key's cut corner.
   */
  keyIndex: Int32Array;
  /** Whether the curve was laid closed: a closed curve needs 3 keys or more; fewer are laid open. */
  closed: boolean;
}

/**
 * @param keys key points, stride {@link KEY_STRIDE} (closed: the first is not repeated at the end).
 * @param modelDiagonal the model's bounding-box diagonal D (model units).
 */
export function buildCurve(
  keys: Float64Array,
  closed: boolean,
  smoothing: CurveSmoothing,
  surface: SurfaceQuery,
  modelDiagonal: number,
  options: BuildCurveOptions = {},
): BuiltCurve {
  const plan = planCurve(keys, closed, smoothing, modelDiagonal, options);
  // A single key is a one-point "span".
  const spans = Math.max(1, plan.anchors.length - 1);
  const laid: Float64Array[] = new Array(spans);
  for (let s = 0; s < spans; s++) laid[s] = laySpan(plan, s, surface);
  return assemble(plan, laid);
}

/**
 * {@link buildCurve} after key `changedKey` of `keys` moved, re-laying only the spans that key shapes
 * (Catmull-Rom: two on each side; 'none': one on each side) and keeping the rest of `previous`, which must
 * have been built from the same keys, except for that one, with the same settings. Falls back to a full
 * rebuild when it cannot be local: another key count, Chaikin (its corner cutting is global in the indices).
 */
export function rebuildAround(
  previous: BuiltCurve,
  keys: Float64Array,
  changedKey: number,
  closed: boolean,
  smoothing: CurveSmoothing,
  surface: SurfaceQuery,
  modelDiagonal: number,
  options: BuildCurveOptions = {},
): BuiltCurve {
  const count = keys.length / KEY_STRIDE;
  const plan = planCurve(keys, closed, smoothing, modelDiagonal, options);
  const spans = plan.anchors.length - 1;
  const reach = smoothing === 'catmull-rom' ? 2 : smoothing === 'none' || smoothing === 'follow' ? 1 : -1;
  if (
    reach < 0 ||
    previous.keyIndex.length !== count ||
    previous.closed !== plan.closed ||
    !(changedKey >= 0 && changedKey < count) ||
    spans < 1
  )
    return buildCurve(keys, closed, smoothing, surface, modelDiagonal, options);
  // Span s runs from key s to key s + 1: key j shapes spans j − reach … j + reach − 1 (wrapping when closed).
  const dirty = new Uint8Array(spans);
  for (let d = -reach; d < reach; d++) {
    const s = changedKey + d;
    if (plan.closed) dirty[((s % spans) + spans) % spans] = 1;
    else if (s >= 0 && s < spans) dirty[s] = 1;
  }
  const last = previous.points.length / 3 - 1;
  const laid: Float64Array[] = new Array(spans);
  for (let s = 0; s < spans; s++) {
    if (dirty[s]) {
      laid[s] = laySpan(plan, s, surface);
      continue;
    }
    const from = previous.keyIndex[s];
    const to = s + 1 < count ? previous.keyIndex[s + 1] : last;
    laid[s] = previous.points.subarray(from * 3, to * 3 + 3);
  }
  return assemble(plan, laid);
}

/** What laying a curve needs: the smoothed polyline, where each key sits in it, and the settings. */
interface CurvePlan {
  smoothed: Float64Array;
  /** Smoothed point index of each key, then of the curve's end (closed: the repeated first point). */
  anchors: Int32Array;
  closed: boolean;
  tolerance: number;
  /** The smooth curve between smoothed points, or null for straight chords. */
  curveAt: CurveAt | null;
  /** Smoothing `follow` with its context: spans are followed between their keys. */
  follow: FollowContext | null;
  modelDiagonal: number;
}

function planCurve(
  keys: Float64Array,
  closed: boolean,
  smoothing: CurveSmoothing,
  modelDiagonal: number,
  options: BuildCurveOptions,
): CurvePlan {
  // A followed curve's keys are joined like a plain polyline's; its spans are then followed (laySpan).
  const settings: VectorizeSettings = resolveSettings({
    smoothing: smoothing === 'follow' ? 'none' : smoothing,
    ...definedOnly(options),
  });
  if (!(modelDiagonal > 0) || !Number.isFinite(modelDiagonal))
    throw new RangeError(`buildCurve: the model diagonal must be a number > 0 (got ${modelDiagonal})`);
  if (keys.length === 0 || keys.length % KEY_STRIDE !== 0)
    throw new RangeError(`buildCurve: keys must hold at least one key of ${KEY_STRIDE} numbers`);
  const count = keys.length / KEY_STRIDE;
  const isClosed = closed && count >= 3;
  const tolerance = settings.tolerance * modelDiagonal;
  let smoothed = smoothKeys(keys, isClosed, settings);
  let anchors: Int32Array;
  let curveAt: CurveAt | null = null;
  if (smoothing === 'chaikin') {
    ({ smoothed, anchors } = chaikinAnchors(keys, count, isClosed, settings.chaikinIterations, smoothed));
  } else {
    // Catmull-Rom and plain polylines put key k at smoothed point k · (points per span).
    const steps = smoothing === 'catmull-rom' ? settings.samplesPerSpan + 1 : 1;
    const spans = count < 2 ? 0 : isClosed ? count : count - 1;
    anchors = new Int32Array(spans + 1);
    for (let s = 0; s <= spans; s++) anchors[s] = s * steps;
    if (smoothing === 'catmull-rom' && count >= 2)
      curveAt = catmullRomAt(keys, KEY_STRIDE, isClosed, settings.catmullRomKind, settings.samplesPerSpan);
  }
  const follow = smoothing === 'follow' ? (options.follow ?? null) : null;
  return { smoothed, anchors, closed: isClosed, tolerance, curveAt, follow, modelDiagonal };
}

/** The options without undefined entries, so they do not override the defaults. */
function definedOnly(options: BuildCurveOptions): Partial<VectorizeSettings> {
  const out: Partial<VectorizeSettings> = {};
  if (options.catmullRomKind !== undefined) out.catmullRomKind = options.catmullRomKind;
  if (options.samplesPerSpan !== undefined) out.samplesPerSpan = options.samplesPerSpan;
  if (options.chaikinIterations !== undefined) out.chaikinIterations = options.chaikinIterations;
  if (options.tolerance !== undefined) out.tolerance = options.tolerance;
  return out;
}

/** No recorded pointer rays: every segment's plane contains its mean surface normal. */
const noRay = (): boolean => false;

/** Lays key span s (a single point when the curve has one key) onto the surface, both ends included. */
function laySpan(plan: CurvePlan, s: number, surface: SurfaceQuery): Float64Array {
  const { smoothed, anchors } = plan;
  if (anchors.length === 1) return projectPath(smoothed.subarray(0, 3), surface, noRay, plan.tolerance).points;
  const from = anchors[s];
  const to = anchors[s + 1];
  const part = smoothed.subarray(from * 3, to * 3 + 3);
  const whole = plan.curveAt;
  // projectPath numbers the segments of the part from 0; the smooth curve numbers them over the whole.
  const curveAt: CurveAt | undefined = whole ? (i, t, out) => whole(i + from, t, out) : undefined;
  const line = projectPath(part, surface, noRay, plan.tolerance, curveAt).points;
  const follow = plan.follow;
  if (!follow || line.length < 6) return line;
  // The surface line between the two keys is the guide; the followed span starts and ends on the keys.
  const followed = followPath(
    {
      guide: line,
      pinned: true,
      settings: follow.settings,
      halfWidth: follow.halfWidth,
      modelDiagonal: plan.modelDiagonal,
    },
    surface,
    follow.appearance,
  );
  if (!followed.found) return line;
  const points = followed.points;
  // Exactly on the keys at both ends, so spans join without a gap.
  points.set(line.subarray(0, 3), 0);
  points.set(line.subarray(line.length - 3), points.length - 3);
  return points;
}

/** Joins laid spans (each starting where the previous one ended) into one polyline with its key indices. */
function assemble(plan: CurvePlan, laid: Float64Array[]): BuiltCurve {
  const spans = plan.anchors.length - 1;
  if (spans === 0) return { points: laid[0], keyIndex: new Int32Array(1), closed: false };
  let total = 1;
  for (let s = 0; s < spans; s++) total += laid[s].length / 3 - 1;
  const points = new Float64Array(total * 3);
  const keyCount = plan.closed ? spans : spans + 1;
  const keyIndex = new Int32Array(keyCount);
  let o = 0;
  for (let s = 0; s < spans; s++) {
    keyIndex[s] = o / 3;
    const span = laid[s];
    // Every span but the last leaves its end point to the next span's start.
    const n = s === spans - 1 ? span.length : span.length - 3;
    points.set(span.subarray(0, n), o);
    o += n;
  }
  if (!plan.closed) keyIndex[spans] = total - 1;
  return { points, keyIndex, closed: plan.closed };
}

/**
 * Where each key sits in a Chaikin polyline. Each round replaces edge e by its ¼ and ¾ points, so the
 * corner at key k becomes the edge between vertices 2k − 1 and 2k; later rounds double that index, and the
 * limit curve passes through the middle of the edge i = 2^(r−1)(2k − 1) → i + 1 after r rounds. The key's
 * point is the vertex nearest to the key around there (within the 2^r vertices between neighbouring corners). Open curves keep their end keys. A closed loop is
 * rotated to start at key 0's point, so that the spans are contiguous.
 */
function chaikinAnchors(
  keys: Float64Array,
  count: number,
  closed: boolean,
  iterations: number,
  smoothed: Float64Array,
): { smoothed: Float64Array; anchors: Int32Array } {
  const spans = count < 2 ? 0 : closed ? count : count - 1;
  const anchors = new Int32Array(spans + 1);
  const cut = count >= 3 && iterations > 0;
  if (!cut) {
    for (let s = 0; s <= spans; s++) anchors[s] = s;
    return { smoothed, anchors };
  }
  // Distinct vertices (closed loops repeat the first at the end).
  const m = smoothed.length / 3 - (closed ? 1 : 0);
  const half = 2 ** (iterations - 1);
  // Corners are 2·half vertices apart: searching half on either side keeps the anchors in order.
  const nearest = (k: number): number => {
    const centre = half * (2 * k - 1);
    let best = 0;
    let bestD2 = Number.POSITIVE_INFINITY;
    for (let j = centre - half + 1; j <= centre + half; j++) {
      const i = ((j % m) + m) % m;
      const d2 = distance2(smoothed, i, keys, k);
      if (d2 < bestD2) {
        bestD2 = d2;
        best = i;
      }
    }
    return best;
  };
  if (!closed) {
    anchors[0] = 0;
    for (let k = 1; k < count - 1; k++) anchors[k] = nearest(k);
    anchors[count - 1] = m - 1;
    return { smoothed, anchors };
  }
  const start = nearest(0);
  for (let k = 1; k < count; k++) anchors[k] = (nearest(k) - start + m) % m;
  anchors[count] = m;
  const rotated = new Float64Array(smoothed.length);
  rotated.set(smoothed.subarray(start * 3, m * 3), 0);
  rotated.set(smoothed.subarray(0, start * 3), (m - start) * 3);
  rotated.set(rotated.subarray(0, 3), m * 3);
  return { smoothed: rotated, anchors };
}

function distance2(points: Float64Array, i: number, keys: Float64Array, k: number): number {
  const dx = points[i * 3] - keys[k * KEY_STRIDE];
  const dy = points[i * 3 + 1] - keys[k * KEY_STRIDE + 1];
  const dz = points[i * 3 + 2] - keys[k * KEY_STRIDE + 2];
  return dx * dx + dy * dy + dz * dz;
}
