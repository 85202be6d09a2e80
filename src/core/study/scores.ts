/**
 * The study mode's scores (issue 14, after the paper's user study): how well an attempt — a freehand stroke or
 * its curve — replicates a reference trace, and whether a training stroke joined the numbered dots in time.
 * Pure: polylines in model units (xyz stride 3), lengths reported as fractions of the model diagonal D.
 */
import { distancesToPolyline, PolylineDistanceIndex } from '../metrics/polylineDistance';
import { type AngleStats, angleStats } from '../metrics/smoothness';
import { sampleStats } from '../metrics/stats';

/** δ: a reference point counts as covered within this fraction of D of the attempt (the default). */
export const DEFAULT_COVERAGE_DELTA = 0.005;
/** The training task's time limit, as in the paper. */
export const DEFAULT_TRAINING_LIMIT_MS = 20_000;

export interface AttemptScore {
  /** Distance of the attempt's points from the reference, % of D. */
  meanPctD: number;
  maxPctD: number;
  /** Fraction (0..1) of the reference's length within δ of the attempt. */
  coverage: number;
  /** Turning angles of the attempt's polyline, degrees. */
  smoothness: AngleStats;
  /** Points of the attempt (its data size, before any byte count). */
  pointCount: number;
}

export interface ScoreOptions {
  /** δ as a fraction of D. @default DEFAULT_COVERAGE_DELTA */
  delta?: number;
  referenceClosed?: boolean;
  attemptClosed?: boolean;
}

/** Scores an attempt against a reference on a model of diagonal `modelDiagonal`. */
export function scoreAttempt(
  attempt: Float64Array,
  reference: Float64Array,
  modelDiagonal: number,
  options: ScoreOptions = {},
): AttemptScore {
  if (!(modelDiagonal > 0)) throw new RangeError(`scoreAttempt: the model diagonal must be > 0 (got ${modelDiagonal})`);
  if (attempt.length < 3 || reference.length < 3) throw new RangeError('scoreAttempt: an empty attempt or reference');
  const delta = (options.delta ?? DEFAULT_COVERAGE_DELTA) * modelDiagonal;
  const away = sampleStats(distancesToPolyline(attempt, reference, options.referenceClosed ?? false));
  return {
    meanPctD: (100 * away.mean) / modelDiagonal,
    maxPctD: (100 * away.max) / modelDiagonal,
    coverage: coverage(reference, attempt, delta, options),
    smoothness: angleStats(attempt, options.attemptClosed ?? false),
    pointCount: attempt.length / 3,
  };
}

/**
 * The fraction of the reference's length that lies within `delta` (model units) of the attempt: each
 * reference segment is cut into pieces of at most δ/4, and a piece counts when its midpoint is within δ.
 */
export function coverage(
  reference: Float64Array,
  attempt: Float64Array,
  delta: number,
  options: Pick<ScoreOptions, 'referenceClosed' | 'attemptClosed'> = {},
): number {
  const index = new PolylineDistanceIndex(attempt, options.attemptClosed ?? false);
  const n = reference.length / 3;
  const segments = options.referenceClosed ? n : n - 1;
  const step = delta / 4;
  let total = 0;
  let covered = 0;
  for (let s = 0; s < segments; s++) {
    const a = s * 3;
    const b = ((s + 1) % n) * 3;
    const dx = reference[b] - reference[a];
    const dy = reference[b + 1] - reference[a + 1];
    const dz = reference[b + 2] - reference[a + 2];
    const length = Math.hypot(dx, dy, dz);
    if (length === 0) continue;
    const pieces = Math.max(1, Math.ceil(length / step));
    for (let k = 0; k < pieces; k++) {
      const t = (k + 0.5) / pieces;
      const d = index.distance(reference[a] + t * dx, reference[a + 1] + t * dy, reference[a + 2] + t * dz);
      if (d <= delta) covered += length / pieces;
    }
    total += length;
  }
  return total > 0 ? covered / total : 0;
}

export interface TrainingResult {
  /** The stroke passed within δ of every dot, in order, within the time limit. */
  done: boolean;
  /** How many dots it reached in order (0..dot count). */
  reached: number;
  /** From the stroke's first to its last sample, ms (its own timestamps). */
  durationMs: number;
  /** Why it is not done, in words; null when done. */
  reason: string | null;
}

/**
 * The training task: one continuous stroke (points xyz stride 3 with a timestamp each, ms) must pass within
 * `delta` (model units) of `dots` (xyz stride 3) in their order — dot k counts once the stroke, after
 * reaching dot k − 1, passes within δ of it — and take at most `limitMs`.
 */
export function trainingResult(
  points: Float64Array,
  timesMs: Float64Array,
  dots: Float64Array,
  delta: number,
  limitMs = DEFAULT_TRAINING_LIMIT_MS,
): TrainingResult {
  const n = points.length / 3;
  const dotCount = dots.length / 3;
  if (n === 0 || timesMs.length !== n) throw new RangeError('trainingResult: one timestamp per point is needed');
  const durationMs = timesMs[n - 1] - timesMs[0];
  let reached = 0;
  for (let i = 0; i < n && reached < dotCount; i++) {
    // Between samples too: the segment from the previous sample, so a fast stroke cannot skip a dot.
    const p = i * 3;
    const q = i > 0 ? p - 3 : p;
    while (reached < dotCount && segmentNear(points, q, p, dots, reached * 3, delta)) reached++;
  }
  if (reached < dotCount)
    return { done: false, reached, durationMs, reason: `dot ${reached + 1} of ${dotCount} was not reached in order` };
  if (durationMs > limitMs)
    return {
      done: false,
      reached,
      durationMs,
      reason: `it took ${(durationMs / 1000).toFixed(1)} s, over the ${(limitMs / 1000).toFixed(1)} s limit`,
    };
  return { done: true, reached, durationMs, reason: null };
}

/** Whether the segment from point q to point p of `points` passes within `delta` of dot `d` of `dots`. */
function segmentNear(
  points: Float64Array,
  q: number,
  p: number,
  dots: Float64Array,
  d: number,
  delta: number,
): boolean {
  const ux = points[p] - points[q];
  const uy = points[p + 1] - points[q + 1];
  const uz = points[p + 2] - points[q + 2];
  const wx = dots[d] - points[q];
  const wy = dots[d + 1] - points[q + 1];
  const wz = dots[d + 2] - points[q + 2];
  const len2 = ux * ux + uy * uy + uz * uz;
  const t = len2 > 0 ? Math.min(1, Math.max(0, (wx * ux + wy * uy + wz * uz) / len2)) : 0;
  return Math.hypot(wx - t * ux, wy - t * uy, wz - t * uz) <= delta;
}
