/**
 * The vectorizer: a recorded freehand stroke → an editable curve on the surface. Stages, each in its own
 * module with its units documented:
 *   (a) joinSamples   — samples → one polyline; drop repeats; detect closed outlines
 *   (b) pathWalk      — merge consecutive segments whose directions agree (the paper's path walking)
 *   (c) simplify      — error-bounded RDP over the path-walking vertices → initial keys
 *       fitKeys       — least-squares key positions for the Catmull-Rom curve, split until within tolerance
 *   (d) smoothing     — Catmull-Rom (centripetal/uniform/chordal, N points per span) or Chaikin, or none
 *   (e) projectPath   — keys and curve points onto the surface, segments laid along the paper's plane sections
 *       strayCheck    — a key added where the laid curve strays from the samples (across creases), then (d)–(e) again
 * Pure: the surface comes in through {@link SurfaceQuery}. Deterministic for the same input.
 */
import { createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import { catmullRomAt, copyPositions, sampleCatmullRom } from './catmullRom';
import { chaikin } from './chaikin';
import { fitKeys } from './fitKeys';
import { type JoinedStroke, joinSamples, polylineArc } from './joinSamples';
import { lowPass } from './lowPass';
import { CATMULL_ROM_KINDS, DEFAULT_SETTINGS, SMOOTHINGS, type VectorizeSettings } from './options';
import { pathWalk } from './pathWalk';
import { chordAt, type ProjectedPath, projectPathWithKnown } from './projectPath';
import { simplify } from './simplify';
import { keyVertices, type Stray, strayedSpans, strayTarget, worstStray } from './strayCheck';
import { KEY_STRIDE, readKey, type StrokeInput, type VectorCurve, writeKey } from './types';

/** Samples within this many tolerances of each other along the tremor-free path are joined into their average. */
const BIN_LENGTH = 0.25;
/** The initial RDP keys' tolerance, in tolerances. */
const INITIAL_TOLERANCE = 1.5;
/** Kernel width of the tremor filter for key selection, in tolerances. */
const TREMOR_SIGMA = 1.5;
/** How far from the surface a fitted key is looked for first, in tolerances (then anywhere). */
const KEY_SEARCH = 4;
/** The final check: laid curve vertices may stand this many tolerances from the samples (see strayCheck.ts). */
const STRAY_BOUND = 1.75;
/** Rounds of the final check at most (each lays the curve again). */
const STRAY_ROUNDS = 2;

export class VectorizeError extends Error {
  override name = 'VectorizeError';
}

/** Settings merged over the defaults and checked; throws a {@link VectorizeError} naming the bad setting. */
export function resolveSettings(settings: Partial<VectorizeSettings>): VectorizeSettings {
  const s = { ...DEFAULT_SETTINGS, ...settings };
  const positive = (name: keyof VectorizeSettings) => {
    const v = s[name] as number;
    if (typeof v !== 'number' || !Number.isFinite(v) || v <= 0)
      throw new VectorizeError(`vectorize: ${name} must be a number > 0 (got ${String(v)})`);
  };
  positive('tolerance');
  positive('closeDistance');
  if (!(s.pathWalkAngleDeg >= 0 && s.pathWalkAngleDeg < 180))
    throw new VectorizeError(`vectorize: pathWalkAngleDeg must be in [0, 180) (got ${s.pathWalkAngleDeg})`);
  if (!SMOOTHINGS.includes(s.smoothing))
    throw new VectorizeError(
      `vectorize: smoothing must be one of ${SMOOTHINGS.join(', ')} (got ${String(s.smoothing)})`,
    );
  if (!CATMULL_ROM_KINDS.includes(s.catmullRomKind))
    throw new VectorizeError(
      `vectorize: catmullRomKind must be one of ${CATMULL_ROM_KINDS.join(', ')} (got ${String(s.catmullRomKind)})`,
    );
  for (const name of ['samplesPerSpan', 'chaikinIterations'] as const) {
    const v = s[name];
    if (!Number.isInteger(v) || v < 0 || v > 64)
      throw new VectorizeError(`vectorize: ${name} must be an integer in 0..64 (got ${String(v)})`);
  }
  return s;
}

/**
 * @param modelDiagonal the model's bounding-box diagonal D (model units): the settings' lengths are fractions of it.
 */
export function vectorizeStroke(
  input: StrokeInput,
  surface: SurfaceQuery,
  settings: Partial<VectorizeSettings>,
  modelDiagonal: number,
): VectorCurve {
  const s = resolveSettings(settings);
  if (!(modelDiagonal > 0) || !Number.isFinite(modelDiagonal))
    throw new VectorizeError(`vectorize: the model diagonal must be a number > 0 (got ${modelDiagonal})`);
  checkInput(input);
  const tolerance = s.tolerance * modelDiagonal;

  // Bins follow the tremor-free path, so a slow hand's thousands of samples become a few hundred.
  const raw = polylineArc(input.points);
  const guide = lowPass(input.points, raw.arc, raw.length, false, TREMOR_SIGMA * tolerance);
  const joined = joinSamples(
    input.points,
    1e-7 * modelDiagonal,
    s.closeDistance * modelDiagonal,
    BIN_LENGTH * tolerance,
    guide,
  );
  const { closed } = joined;
  // Key candidates come from the stroke without its tremor (see lowPass); positions are fitted to the samples.
  const steady = lowPass(joined.points, joined.arcLength, joined.length, closed, TREMOR_SIGMA * tolerance);
  const walked = pathWalk(steady, closed, (s.pathWalkAngleDeg * Math.PI) / 180, tolerance);
  // A looser first cut: splitting adds keys where needed, and fewer survive the merge than from a tight one.
  const initial = simplify(steady, closed, walked, INITIAL_TOLERANCE * tolerance);

  // Catmull-Rom passes through its keys, so their positions are fitted; Chaikin and plain polylines keep
  // the simplified stroke points, as the paper did.
  const fitted =
    s.smoothing === 'catmull-rom'
      ? fitKeys(joined, initial, { kind: s.catmullRomKind, tolerance })
      : { positions: pickPositions(joined.points, initial), strokeIndex: initial };

  const keys = surfaceKeys(fitted.positions, surface, tolerance);
  const curveClosed = closed && keys.length >= 3 * KEY_STRIDE;
  const lay = (k: Float64Array) => layKeys(k, curveClosed, s, input, joined, surface, tolerance);
  const path = lay(keys);
  if (s.smoothing !== 'catmull-rom' || keys.length < 2 * KEY_STRIDE)
    return { keys, curve: path.points, closed: curveClosed };
  // The final check (strayCheck.ts): only Catmull-Rom keys were fitted (the others are stroke points).
  const perKey = s.samplesPerSpan + 1;
  const bound = STRAY_BOUND * tolerance;
  const straysOf = (laid: ProjectedPath, keySample: Int32Array): Stray[] => {
    const keyVertex = keyVertices(laid.vertexOf, perKey, keySample.length);
    return strayedSpans(laid.points, keyVertex, keySample, input.points, curveClosed, bound);
  };
  const checked = addStrayKeys(
    { keys, keySample: sourcesOf(joined.sourceIndex, fitted.strokeIndex), path },
    straysOf,
    (current, strays) => insertKeys(current, strays, input, surface, tolerance),
    lay,
  );
  return { keys: checked.keys, curve: checked.path.points, closed: curveClosed };
}

/** A curve being checked: its keys, the sample each stands for, and the keys laid onto the surface. */
interface CheckedCurve {
  keys: Float64Array;
  keySample: Int32Array;
  path: ProjectedPath;
}

/**
 * Spans whose laid curve strays beyond the bound from the samples get a key where the stroke went, round
 * after round for as long as that brings the curve nearer to the stroke (a crease may allow no nearer).
 */
function addStrayKeys(
  curve: CheckedCurve,
  straysOf: (path: ProjectedPath, keySample: Int32Array) => Stray[],
  insert: (curve: CheckedCurve, strays: readonly Stray[]) => { keys: Float64Array; keySample: Int32Array },
  lay: (keys: Float64Array) => ProjectedPath,
): CheckedCurve {
  let current = curve;
  let strays = straysOf(current.path, current.keySample);
  for (let round = 0; round < STRAY_ROUNDS && strays.length > 0; round++) {
    const more = insert(current, strays);
    const next = { ...more, path: lay(more.keys) };
    const left = straysOf(next.path, next.keySample);
    if (worstStray(left) >= worstStray(strays)) break;
    current = next;
    strays = left;
  }
  return current;
}

/** Fitted key positions onto the surface: the keys, stride {@link KEY_STRIDE}. */
function surfaceKeys(positions: Float64Array, surface: SurfaceQuery, tolerance: number): Float64Array {
  const keyCount = positions.length / 3;
  const keys = new Float64Array(keyCount * KEY_STRIDE);
  const hit = createSurfacePoint();
  for (let k = 0; k < keyCount; k++) {
    onSurface(surface, positions[k * 3], positions[k * 3 + 1], positions[k * 3 + 2], tolerance, hit);
    writeKey(keys, k, hit);
  }
  return keys;
}

/** The surface point nearest to (x, y, z) into `out`; throws when the surface has none. */
function onSurface(surface: SurfaceQuery, x: number, y: number, z: number, tolerance: number, out: SurfacePoint): void {
  // Keys lie within about a tolerance of the surface: a bounded search first prunes most of the BVH.
  if (!surface.closestPoint(x, y, z, KEY_SEARCH * tolerance, out) && !surface.closestPoint(x, y, z, Infinity, out))
    throw new VectorizeError('vectorize: the surface returned no closest point (empty model?)');
}

/** Stages (d) and (e): the keys smoothed, then laid onto the surface. */
function layKeys(
  keys: Float64Array,
  closed: boolean,
  s: VectorizeSettings,
  input: StrokeInput,
  joined: JoinedStroke,
  surface: SurfaceQuery,
  tolerance: number,
): ProjectedPath {
  const keyCount = keys.length / KEY_STRIDE;
  const smoothed = smoothKeys(keys, closed, s);
  const directionAt = strokeDirections(input, joined.sourceIndex, joined.arcLength, joined.length, smoothed);
  const curveAt =
    s.smoothing === 'catmull-rom' && keyCount >= 2
      ? catmullRomAt(keys, KEY_STRIDE, closed, s.catmullRomKind, s.samplesPerSpan)
      : undefined;
  // Catmull-Rom and plain polylines pass through the keys, which are on the surface already.
  const perKey = s.smoothing === 'catmull-rom' ? s.samplesPerSpan + 1 : s.smoothing === 'none' ? 1 : 0;
  const knownAt = (i: number, out: SurfacePoint): boolean => {
    if (perKey === 0 || i % perKey !== 0 || keyCount < 2) return false;
    readKey(keys, (i / perKey) % keyCount, out); // a closed curve's last point is its first key
    return true;
  };
  return projectPathWithKnown(smoothed, surface, directionAt, tolerance, curveAt ?? chordAt(smoothed), knownAt);
}

/** The sample index of each key from its joined-stroke index. */
function sourcesOf(sourceIndex: Int32Array, strokeIndex: Int32Array): Int32Array {
  const out = new Int32Array(strokeIndex.length);
  for (let k = 0; k < strokeIndex.length; k++) out[k] = sourceIndex[strokeIndex[k]];
  return out;
}

/** The keys with a new one after each strayed span's first key, where the stroke went (see {@link strayTarget}). */
function insertKeys(
  { keys, keySample }: CheckedCurve,
  strays: readonly Stray[],
  input: StrokeInput,
  surface: SurfaceQuery,
  tolerance: number,
): { keys: Float64Array; keySample: Int32Array } {
  const count = keys.length / KEY_STRIDE;
  const out = new Float64Array((count + strays.length) * KEY_STRIDE);
  const samples = new Int32Array(count + strays.length);
  const hit = createSurfacePoint();
  const target = new Float64Array(3);
  let o = 0;
  let next = 0;
  for (let k = 0; k < count; k++, o++) {
    out.set(keys.subarray(k * KEY_STRIDE, (k + 1) * KEY_STRIDE), o * KEY_STRIDE);
    samples[o] = keySample[k];
    for (; next < strays.length && strays[next].span === k; next++) {
      const stray = strays[next];
      strayTarget(stray, input, surface, tolerance, target);
      onSurface(surface, target[0], target[1], target[2], tolerance, hit);
      writeKey(out, ++o, hit);
      samples[o] = stray.sample;
    }
  }
  return { keys: out, keySample: samples };
}

/** Stage (d): the smoothed (not yet projected) polyline through the keys. */
export function smoothKeys(keys: Float64Array, closed: boolean, s: VectorizeSettings): Float64Array {
  if (s.smoothing === 'catmull-rom')
    return sampleCatmullRom(keys, KEY_STRIDE, closed, s.catmullRomKind, s.samplesPerSpan);
  const polygon = copyPositions(keys, KEY_STRIDE);
  if (s.smoothing === 'chaikin') return chaikin(polygon, closed, s.chaikinIterations);
  if (!closed) return polygon;
  const loop = new Float64Array(polygon.length + 3);
  loop.set(polygon);
  loop.set(polygon.subarray(0, 3), polygon.length);
  return loop;
}

function checkInput(input: StrokeInput): void {
  const { points, rayDirections, normals } = input;
  if (!(points instanceof Float64Array) || points.length === 0 || points.length % 3 !== 0)
    throw new VectorizeError('vectorize: the stroke needs at least one point (xyz triples)');
  for (const [name, array] of [
    ['points', points],
    ['rayDirections', rayDirections],
    ['normals', normals],
  ] as const) {
    if (array === null) continue;
    if (array.length !== points.length)
      throw new VectorizeError(`vectorize: ${name} has ${array.length / 3} entries for ${points.length / 3} points`);
    const i = firstNonFinite(array);
    if (i >= 0)
      throw new VectorizeError(`vectorize: ${name}[${Math.floor(i / 3)}] is not a finite number (${array[i]})`);
  }
}

/** The index of the first NaN or ±Infinity in `array`, or −1. */
function firstNonFinite(array: Float64Array): number {
  for (let i = 0; i < array.length; i++) {
    const v = array[i];
    if (v - v !== 0) return i; // NaN for NaN and ±Infinity, 0 for every finite number
  }
  return -1;
}

function pickPositions(points: Float64Array, idx: Int32Array): Float64Array {
  const out = new Float64Array(idx.length * 3);
  for (let k = 0; k < idx.length; k++) for (let c = 0; c < 3; c++) out[k * 3 + c] = points[idx[k] * 3 + c];
  return out;
}

/**
 * The recorded ray direction for each smoothed point: the stroke sample at the same fraction of the arc
 * length (smoothing keeps the order and roughly the proportions of the stroke). None without recorded rays.
 */
function strokeDirections(
  input: StrokeInput,
  sourceIndex: Int32Array,
  strokeArc: Float64Array,
  strokeLength: number,
  smoothed: Float64Array,
): (i: number, out: Float64Array) => boolean {
  const rays = input.rayDirections;
  if (rays === null) return () => false;
  const n = smoothed.length / 3;
  const sample = new Int32Array(n);
  let total = 0;
  const arc = new Float64Array(n);
  for (let i = 1; i < n; i++) {
    total += Math.hypot(
      smoothed[i * 3] - smoothed[i * 3 - 3],
      smoothed[i * 3 + 1] - smoothed[i * 3 - 2],
      smoothed[i * 3 + 2] - smoothed[i * 3 - 1],
    );
    arc[i] = total;
  }
  let j = 0;
  for (let i = 0; i < n; i++) {
    const target = total > 0 ? (arc[i] / total) * strokeLength : 0;
    while (j + 1 < strokeArc.length && strokeArc[j + 1] <= target) j++;
    sample[i] = sourceIndex[j];
  }
  return (i, out) => {
    const b = sample[i] * 3;
    out[0] = rays[b];
    out[1] = rays[b + 1];
    out[2] = rays[b + 2];
    return true;
  };
}
