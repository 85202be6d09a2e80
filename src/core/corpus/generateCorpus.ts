/**
 * A corpus of simulated hand-drawn strokes over a surface: the vectorizer's quality benchmark, where the
 * curve the user meant (ground truth) is known. Per stroke: a truth curve on the surface (an open fault
 * line or a closed outline, see `truthCurves.ts`), drawn by the simulated hand of `handModel.ts` at 60 Hz
 * with a minimum-jerk speed profile, perturbed by drift, tremor and white noise, each hand point projected
 * onto the surface by closestPoint. Deterministic for a seed. Model units throughout; D is the model's
 * bounding-box diagonal.
 */
import { createRandom, type Random } from '../math/random';
import type { Bounds3 } from '../model/inspectMesh';
import { createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import {
  HAND_MEAN_SPEED_MAX_M_PER_S,
  HAND_MEAN_SPEED_MIN_M_PER_S,
  HandPerturbation,
  minimumJerkProgress,
  SAMPLE_RATE_HZ,
  STUDY_MODEL_DIAGONAL_M,
  uniform,
} from './handModel';
import { closedOutline, findSurfaceStart, TRUTH_STEP_FRACTION, walkFaultLine } from './truthCurves';

/** Share of closed outlines among the strokes (the rest are open fault lines). */
export const CLOSED_FRACTION = 0.4;
/** Truth length range (open: arc length; closed: perimeter), as fractions of D. */
export const TRUTH_LENGTH_MIN_FRACTION = 0.15;
export const TRUTH_LENGTH_MAX_FRACTION = 0.6;
/**
 * A hand point whose projection lands farther than this (fraction of D) from the truth point went to
 * another sheet of the surface (the far side of a thin part): the stroke is redrawn.
 */
export const MAX_HAND_OFFSET_FRACTION = 0.05;
/** Attempts (truth curve and hand) per stroke before the generator gives up on the surface. */
export const MAX_STROKE_ATTEMPTS = 500;

export interface CorpusOptions {
  /** 32-bit seed; the same seed, surface and options give the same corpus bit for bit. */
  seed: number;
  surface: SurfaceQuery;
  /** The model's axis-aligned bounds (model units): start points are raycast from outside them. */
  bounds: Bounds3;
  /** The model's bounding-box diagonal D (model units, > 0): the scale of every amplitude. */
  modelDiagonal: number;
  /** Number of strokes. */
  count: number;
  /** Probability of a closed outline. @default CLOSED_FRACTION (0.4) */
  closedFraction?: number;
  /** Stroke ids are this prefix and the zero-padded index. @default 'sim-' */
  idPrefix?: string;
  /**
   * Multiplies the hand's speed: below 1 draws slower, so with more samples (benchmarks use it for
   * 10,000-point strokes). @default 1
   */
  speedScale?: number;
}

/**
 * The freehand stroke as the app would record it; assignable to the vectorizer's `StrokeInput`. One entry
 * (xyz, stride 3) per sample.
 */
export interface SimulatedFreehand {
  /** The noisy hand points projected onto the surface (closestPoint). */
  points: Float64Array;
  /** Unit surface normals at `points`. */
  normals: Float64Array;
  /**
   * Unit pointer-ray directions: the negated surface normal at the truth point, i.e. a user facing the
   * surface where they mean to draw (a ray from the intended spot's outside towards the surface).
   */
  rayDirections: Float64Array;
}

export interface SimulatedStroke {
  id: string;
  closed: boolean;
  /**
   * Ground truth on the surface (xyz stride 3), at the hand's position along the curve at each sample.
   * Closed: the last sample is back at the first point.
   */
  truth: Float64Array;
  /** What the hand aimed at: truth + drift, projected onto the surface (xyz stride 3, per sample). */
  intended: Float64Array;
  freehand: SimulatedFreehand;
  /** Sample times (ms from the stroke's first sample), exactly 1000 / {@link SAMPLE_RATE_HZ} apart. */
  timesMs: Float64Array;
}

/** Generates `options.count` strokes; stroke i depends only on the seed, i and the surface. */
export function generateCorpus(options: CorpusOptions): SimulatedStroke[] {
  const strokes: SimulatedStroke[] = [];
  for (let i = 0; i < options.count; i++) strokes.push(generateStroke(options, i));
  return strokes;
}

/**
 * Stroke number `index` of the corpus described by `options` (its own random stream, seeded from the seed
 * and the index). Throws when {@link MAX_STROKE_ATTEMPTS} attempts all fail to fit the surface.
 */
export function generateStroke(options: CorpusOptions, index: number): SimulatedStroke {
  const D = options.modelDiagonal;
  if (!(D > 0) || !Number.isFinite(D)) throw new Error('generateStroke: modelDiagonal must be > 0');
  const random = createRandom(mixSeed(options.seed, index));
  // Decided once, so that retries keep the open/closed split.
  const closed = random() < (options.closedFraction ?? CLOSED_FRACTION);
  const id = `${options.idPrefix ?? 'sim-'}${String(index).padStart(4, '0')}`;
  for (let attempt = 0; attempt < MAX_STROKE_ATTEMPTS; attempt++) {
    const truthCurve = drawTruth(random, options, closed);
    if (!truthCurve) continue;
    const stroke = drawByHand(random, options.surface, truthCurve, closed, D, options.speedScale ?? 1);
    if (stroke) return { id, closed, ...stroke };
  }
  throw new Error(`generateStroke: could not fit stroke ${index} on the surface`);
}

function drawTruth(random: Random, options: CorpusOptions, closed: boolean): Float64Array | null {
  const D = options.modelDiagonal;
  const start = createSurfacePoint();
  if (!findSurfaceStart(random, options.surface, options.bounds, start)) return null;
  const length = D * uniform(random, TRUTH_LENGTH_MIN_FRACTION, TRUTH_LENGTH_MAX_FRACTION);
  const step = TRUTH_STEP_FRACTION * D;
  if (!closed) return walkFaultLine(random, options.surface, start, length, step, D);
  const loop = closedOutline(random, options.surface, start, length, step);
  if (!loop) return null;
  // Projection shortens or lengthens the loop a little; keep it within the promised range.
  const perimeter = polylineLength(loop, true);
  return perimeter >= TRUTH_LENGTH_MIN_FRACTION * D && perimeter <= TRUTH_LENGTH_MAX_FRACTION * D ? loop : null;
}

/** Samples the hand along the truth curve and perturbs it; null when a projection jumps to another sheet. */
export function drawByHand(
  random: Random,
  surface: SurfaceQuery,
  truthCurve: Float64Array,
  closed: boolean,
  D: number,
  speedScale: number,
): Omit<SimulatedStroke, 'id' | 'closed'> | null {
  // Closed: walk the loop back to its first point.
  const path = closed ? appendFirst(truthCurve) : truthCurve;
  const cumulative = cumulativeLengths(path);
  const length = cumulative[cumulative.length - 1];
  const meanSpeed =
    (speedScale * uniform(random, HAND_MEAN_SPEED_MIN_M_PER_S, HAND_MEAN_SPEED_MAX_M_PER_S) * D) /
    STUDY_MODEL_DIAGONAL_M;
  const duration = length / meanSpeed;
  const intervals = Math.max(2, Math.round(duration * SAMPLE_RATE_HZ));
  const n = intervals + 1;
  const hand = new HandPerturbation(random, D);

  const truth = new Float64Array(3 * n);
  const intended = new Float64Array(3 * n);
  const points = new Float64Array(3 * n);
  const normals = new Float64Array(3 * n);
  const rayDirections = new Float64Array(3 * n);
  const timesMs = new Float64Array(n);
  const sp = createSurfacePoint();
  const onPath = new Float64Array(3);
  const drift = new Float64Array(3);
  const tremor = new Float64Array(3);
  const noise = new Float64Array(3);
  const maxOffset = MAX_HAND_OFFSET_FRACTION * D;
  let segment = 0;
  for (let i = 0; i < n; i++) {
    const t = i / SAMPLE_RATE_HZ;
    timesMs[i] = (i * 1000) / SAMPLE_RATE_HZ;
    const s = length * minimumJerkProgress(i / intervals);
    while (segment < cumulative.length - 2 && cumulative[segment + 1] < s) segment++;
    const span = cumulative[segment + 1] - cumulative[segment];
    const f = span > 0 ? Math.min(1, Math.max(0, (s - cumulative[segment]) / span)) : 0;
    for (let k = 0; k < 3; k++)
      onPath[k] = path[3 * segment + k] + f * (path[3 * segment + 3 + k] - path[3 * segment + k]);
    // Chords cut the surface's curvature by a hair: re-project, and take the normal there.
    if (!surface.closestPoint(onPath[0], onPath[1], onPath[2], maxOffset, sp)) return null;
    const [tx, ty, tz] = [sp.x, sp.y, sp.z];
    truth.set([tx, ty, tz], 3 * i);
    rayDirections.set([-sp.nx, -sp.ny, -sp.nz], 3 * i);

    hand.driftAt(t, drift);
    hand.tremorAt(t, tremor);
    hand.noise(random, noise);
    if (!projectNear(surface, tx + drift[0], ty + drift[1], tz + drift[2], tx, ty, tz, maxOffset, sp)) return null;
    intended.set([sp.x, sp.y, sp.z], 3 * i);
    const hx = tx + drift[0] + tremor[0] + noise[0];
    const hy = ty + drift[1] + tremor[1] + noise[1];
    const hz = tz + drift[2] + tremor[2] + noise[2];
    if (!projectNear(surface, hx, hy, hz, tx, ty, tz, maxOffset, sp)) return null;
    points.set([sp.x, sp.y, sp.z], 3 * i);
    normals.set([sp.nx, sp.ny, sp.nz], 3 * i);
  }
  return { truth, intended, freehand: { points, normals, rayDirections }, timesMs };
}

/** closestPoint of (x, y, z), accepted only when it lands within `maxOffset` of the truth point (tx, ty, tz). */
function projectNear(
  surface: SurfaceQuery,
  x: number,
  y: number,
  z: number,
  tx: number,
  ty: number,
  tz: number,
  maxOffset: number,
  out: SurfacePoint,
): boolean {
  if (!surface.closestPoint(x, y, z, maxOffset, out)) return false;
  return Math.hypot(out.x - tx, out.y - ty, out.z - tz) <= maxOffset;
}

/** Length of an xyz polyline (stride 3), with the closing segment when `closed`. */
export function polylineLength(points: Float64Array, closed: boolean): number {
  const n = points.length / 3;
  let length = 0;
  for (let i = 1; i < n; i++) {
    length += Math.hypot(
      points[3 * i] - points[3 * i - 3],
      points[3 * i + 1] - points[3 * i - 2],
      points[3 * i + 2] - points[3 * i - 1],
    );
  }
  if (closed && n > 1) {
    const l = 3 * (n - 1);
    length += Math.hypot(points[l] - points[0], points[l + 1] - points[1], points[l + 2] - points[2]);
  }
  return length;
}

function cumulativeLengths(points: Float64Array): Float64Array {
  const n = points.length / 3;
  const out = new Float64Array(n);
  for (let i = 1; i < n; i++) {
    out[i] =
      out[i - 1] +
      Math.hypot(
        points[3 * i] - points[3 * i - 3],
        points[3 * i + 1] - points[3 * i - 2],
        points[3 * i + 2] - points[3 * i - 1],
      );
  }
  return out;
}

function appendFirst(points: Float64Array): Float64Array {
  const out = new Float64Array(points.length + 3);
  out.set(points);
  out.set(points.subarray(0, 3), points.length);
  return out;
}

/** A well-mixed 32-bit seed for stroke `index` (murmur3's finalizer over seed and index). */
function mixSeed(seed: number, index: number): number {
  let h = (seed ^ Math.imul(index + 1, 0x9e3779b9)) >>> 0;
  h = Math.imul(h ^ (h >>> 16), 0x85ebca6b);
  h = Math.imul(h ^ (h >>> 13), 0xc2b2ae35);
  return (h ^ (h >>> 16)) >>> 0;
}
