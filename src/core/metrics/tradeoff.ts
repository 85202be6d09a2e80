/**
 * The live-tuning trade-off curve: for a range of tolerances, how much smaller the curves of some strokes are
 * than their freehand samples (data size, the paper's first metric) against how far they stray from them
 * (deviation of each curve vertex from the stroke laid on the surface, mean and max, % of D). The same
 * functions as `draw2vector metrics`: the vectorizer, the data size's minimal rows (`strokeDataSize`), the
 * on-surface deviation.
 */
import { minimalRowsBytes } from '../csv/minimalRows';
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import type { VectorizeSettings } from '../vectorize/options';
import { KEY_STRIDE, type StrokeInput } from '../vectorize/types';
import { vectorizeStroke } from '../vectorize/vectorizeStroke';
import { reductionPct } from './dataSize';
import { freehandOnSurface } from './onSurfaceDeviation';
import { curvePointDistances } from './pointDeviation';

export interface TradeoffStroke {
  /** Written into the data-size rows, as the metrics do (their byte count depends on it). */
  id: string;
  input: StrokeInput;
}

/** One tolerance of the trade-off curve, over every stroke together. */
export interface TradeoffPoint {
  /** Fraction of D. */
  tolerance: number;
  /** (1 − key bytes / freehand bytes) × 100 over all strokes. */
  reductionPct: number;
  /** Mean and largest distance of every curve vertex from its stroke on the surface, % of D. */
  meanPctD: number;
  maxPctD: number;
  /** Keys of all curves. */
  keyCount: number;
}

/** The stroke laid on the surface, for a curve that came out closed or open (cacheable by the caller). */
export type LaidFreehand = (index: number, closed: boolean) => Float64Array;

/**
 * The trade-off over `tolerances` (fractions of D) with the other `settings` as given. `laid` gives each
 * stroke on the surface (by default computed here, once per stroke and closedness).
 * @param decimals coordinate decimals of the byte counts (coordinateDecimals(D), as the metrics).
 */
export function tradeoffCurve(
  strokes: readonly TradeoffStroke[],
  surface: SurfaceQuery,
  settings: Partial<VectorizeSettings>,
  tolerances: readonly number[],
  modelDiagonal: number,
  decimals: number,
  laid: LaidFreehand = laidOnce(strokes, surface, modelDiagonal),
): TradeoffPoint[] {
  let totalFreehand = 0;
  for (const s of strokes) totalFreehand += minimalRowsBytes(s.id, 'freehand', '', s.input.points, 3, decimals);
  return tolerances.map((tolerance) => {
    let keyBytes = 0;
    let keyCount = 0;
    let sum = 0;
    let count = 0;
    let max = 0;
    strokes.forEach((stroke, i) => {
      const curve = vectorizeStroke(stroke.input, surface, { ...settings, tolerance }, modelDiagonal);
      // The key rows, as strokeDataSize counts them (the freehand side is the same at every tolerance).
      keyBytes += minimalRowsBytes(stroke.id, 'vector', 'key', curve.keys, KEY_STRIDE, decimals);
      keyCount += curve.keys.length / KEY_STRIDE;
      const distances = curvePointDistances(curve.curve, laid(i, curve.closed));
      for (let k = 0; k < distances.length; k++) {
        sum += distances[k];
        if (distances[k] > max) max = distances[k];
      }
      count += distances.length;
    });
    const pct = 100 / modelDiagonal;
    return {
      tolerance,
      reductionPct: reductionPct(totalFreehand, keyBytes),
      meanPctD: count > 0 ? (sum / count) * pct : 0,
      maxPctD: max * pct,
      keyCount,
    };
  });
}

/** Each stroke laid on the surface on first use, kept for the call. */
function laidOnce(strokes: readonly TradeoffStroke[], surface: SurfaceQuery, modelDiagonal: number): LaidFreehand {
  const cache = new Map<string, Float64Array>();
  return (index, closed) => {
    const key = `${index}:${closed}`;
    let laid = cache.get(key);
    if (!laid) {
      laid = freehandOnSurface(strokes[index].input, surface, closed, modelDiagonal);
      cache.set(key, laid);
    }
    return laid;
  };
}
