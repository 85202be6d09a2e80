/**
 * Scores the vectorizer on a simulated corpus against the product's quality targets: the paper's metrics
 * (data-size reduction, deviation, smoothness) plus what only a known ground truth can tell: whether the
 * curve is closer to the intended path than the raw stroke, and whether every vertex is on the surface.
 * Shared by the seeded quality test and the benchmark's trade-off curve.
 */
import { computeStrokeMetrics, type MetricsSummary, type StrokeMetrics, summarizeMetrics } from '../metrics';
import { deviationStats } from '../metrics/deviation';
import { curveToFreehandOnSurface } from '../metrics/onSurfaceDeviation';
import { angleStats, DEFAULT_RESAMPLE_STEP_FRACTION, resamplePolyline } from '../metrics/smoothness';
import { createSurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import type { VectorizeSettings } from '../vectorize/options';
import type { StrokeInput, VectorCurve } from '../vectorize/types';
import { vectorizeStroke } from '../vectorize/vectorizeStroke';
import type { SimulatedStroke } from './generateCorpus';

export interface VectorizerScore {
  strokeCount: number;
  summary: MetricsSummary;
  /** Mean over strokes of the mean distance to the intended path, % of D: the curve's and the raw stroke's. */
  curveToIntendedPctD: number;
  freehandToIntendedPctD: number;
  /** Largest distance of any curve vertex from the surface, % of D. */
  offSurfaceMaxPctD: number;
  /**
   * Curve → freehand with the freehand's chords laid onto the surface (metrics/onSurfaceDeviation.ts): the
   * largest over strokes of the per-stroke max, and the mean of the per-stroke means, % of D.
   */
  curveToFreehandOnSurfaceMaxPctD: number;
  curveToFreehandOnSurfaceMeanPctD: number;
  /** Mean over strokes of the mean turning angle after resampling at one step: curve and intended path, degrees. */
  curveResampledAngleDeg: number;
  intendedResampledAngleDeg: number;
  /** Strokes detected closed that were drawn closed, and drawn open that stayed open. */
  closureAgreement: number;
  /** Total vectorize time, ms (wall clock of this thread). */
  milliseconds: number;
  freehandPointCount: number;
  perStroke: StrokeMetrics[];
}

/** Scores our vectorizer with `settings` on the corpus; see {@link evaluateCurves}. */
export function evaluateVectorizer(
  corpus: readonly SimulatedStroke[],
  surface: SurfaceQuery,
  modelDiagonal: number,
  settings: Partial<VectorizeSettings> = {},
): VectorizerScore {
  return evaluateCurves(corpus, surface, modelDiagonal, (input) =>
    vectorizeStroke(input, surface, settings, modelDiagonal),
  );
}

/** Scores any vectorizer (ours, a baseline) on the corpus, with the same metrics. */
export function evaluateCurves(
  corpus: readonly SimulatedStroke[],
  surface: SurfaceQuery,
  modelDiagonal: number,
  vectorize: (input: StrokeInput) => VectorCurve,
): VectorizerScore {
  const perStroke: StrokeMetrics[] = [];
  let curveToIntended = 0;
  let freehandToIntended = 0;
  let offSurface = 0;
  let onSurfaceMax = 0;
  let onSurfaceMean = 0;
  let curveAngle = 0;
  let intendedAngle = 0;
  let agree = 0;
  let milliseconds = 0;
  let freehandPointCount = 0;
  const onSurface = createSurfacePoint();
  const step = DEFAULT_RESAMPLE_STEP_FRACTION * modelDiagonal;
  for (const stroke of corpus) {
    const started = performance.now();
    const curve = vectorize(stroke.freehand);
    milliseconds += performance.now() - started;
    freehandPointCount += stroke.freehand.points.length / 3;
    perStroke.push(
      computeStrokeMetrics(
        {
          strokeId: stroke.id,
          freehand: stroke.freehand.points,
          keys: curve.keys,
          curve: curve.curve,
          closed: curve.closed,
        },
        { modelDiagonal },
      ),
    );
    curveToIntended += deviationStats(curve.curve, stroke.intended, modelDiagonal, stroke.closed).meanPctD;
    freehandToIntended += deviationStats(
      stroke.freehand.points,
      stroke.intended,
      modelDiagonal,
      stroke.closed,
    ).meanPctD;
    const onSurfaceDeviation = curveToFreehandOnSurface(
      curve.curve,
      stroke.freehand,
      surface,
      curve.closed,
      modelDiagonal,
    );
    onSurfaceMax = Math.max(onSurfaceMax, onSurfaceDeviation.maxPctD);
    onSurfaceMean += onSurfaceDeviation.meanPctD;
    for (let i = 0; i < curve.curve.length; i += 3) {
      const [x, y, z] = [curve.curve[i], curve.curve[i + 1], curve.curve[i + 2]];
      surface.closestPoint(x, y, z, Infinity, onSurface);
      offSurface = Math.max(offSurface, Math.hypot(x - onSurface.x, y - onSurface.y, z - onSurface.z));
    }
    curveAngle += angleStats(resamplePolyline(curve.curve, step, curve.closed), curve.closed).meanDeg;
    intendedAngle += angleStats(resamplePolyline(stroke.intended, step, stroke.closed), stroke.closed).meanDeg;
    if (curve.closed === stroke.closed) agree++;
  }
  const n = corpus.length;
  return {
    strokeCount: n,
    summary: summarizeMetrics(perStroke),
    curveToIntendedPctD: curveToIntended / n,
    freehandToIntendedPctD: freehandToIntended / n,
    offSurfaceMaxPctD: (offSurface / modelDiagonal) * 100,
    curveToFreehandOnSurfaceMaxPctD: onSurfaceMax,
    curveToFreehandOnSurfaceMeanPctD: onSurfaceMean / n,
    curveResampledAngleDeg: curveAngle / n,
    intendedResampledAngleDeg: intendedAngle / n,
    closureAgreement: agree / n,
    milliseconds,
    freehandPointCount,
    perStroke,
  };
}
