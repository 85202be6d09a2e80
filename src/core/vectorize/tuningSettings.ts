/**
 * The live-tuning panel's settings in the units it shows (tolerance in % of the model diagonal D), their
 * limits and checks with messages a user can act on, and the tolerances the trade-off curve samples.
 * Pure: the panel (src/ui/TuningPanel.ts) and the tests share it.
 */
import {
  CATMULL_ROM_KINDS,
  type CatmullRomKind,
  DEFAULT_SETTINGS,
  SMOOTHINGS,
  type Smoothing,
  type VectorizeSettings,
} from './options';

export interface TuningSettings {
  /** Largest allowed distance of the curve from its stroke, % of D. */
  tolerancePct: number;
  smoothing: Smoothing;
  catmullRomKind: CatmullRomKind;
  /** Points inserted per span by Catmull-Rom. */
  samplesPerSpan: number;
  /** Follow the visible feature near the stroke, with the Vectors panel's Follow settings. */
  follow: boolean;
}

/**
 * Tolerances the panel accepts, % of D: below 0.01 % (0.24 mm on the 2.36 m rock) a curve keeps nearly every
 * sample and live tuning stalls; above 5 % it no longer resembles its stroke.
 */
export const TOLERANCE_PCT_MIN = 0.01;
export const TOLERANCE_PCT_MAX = 5;
/** Points per span the panel offers: beyond 16 the curve is denser than any screen shows it. */
export const SAMPLES_PER_SPAN_MAX = 16;

export const DEFAULT_TUNING: Readonly<TuningSettings> = Object.freeze({
  tolerancePct: percentOf(DEFAULT_SETTINGS.tolerance),
  smoothing: DEFAULT_SETTINGS.smoothing,
  catmullRomKind: DEFAULT_SETTINGS.catmullRomKind,
  samplesPerSpan: DEFAULT_SETTINGS.samplesPerSpan,
  follow: false,
});

/**
 * % of D ↔ fraction of D, rounded to 12 significant digits so that the default's round trip is exact (0.28 %
 * is 0.0028, not 0.0027999999999999995: the same setting gives the same curve as Vectorize).
 */
export function fractionOf(pct: number): number {
  return Number((pct / 100).toPrecision(12));
}

export function percentOf(fraction: number): number {
  return Number((fraction * 100).toPrecision(12));
}

export class TuningError extends Error {
  override name = 'TuningError';
}

/** A tolerance typed in the panel (% of D, "0.3" or "0,3"), checked against the limits. */
export function parseTolerancePct(text: string): number {
  const trimmed = text.trim().replace(',', '.');
  const value = trimmed === '' ? Number.NaN : Number(trimmed);
  if (!Number.isFinite(value))
    throw new TuningError(`Tolerance: "${text.trim()}" is not a number; give a % of the model diagonal.`);
  checkTolerancePct(value);
  return value;
}

function checkTolerancePct(value: number): void {
  if (!(value >= TOLERANCE_PCT_MIN && value <= TOLERANCE_PCT_MAX))
    throw new TuningError(
      `Tolerance must be between ${TOLERANCE_PCT_MIN} % and ${TOLERANCE_PCT_MAX} % of the model diagonal (got ${value} %).`,
    );
}

/** Points per span typed in the panel: a whole number 0..{@link SAMPLES_PER_SPAN_MAX}. */
export function parseSamplesPerSpan(text: string): number {
  const value = Number(text.trim());
  if (!Number.isInteger(value) || value < 0 || value > SAMPLES_PER_SPAN_MAX || text.trim() === '')
    throw new TuningError(
      `Points per span must be a whole number from 0 to ${SAMPLES_PER_SPAN_MAX} (got "${text.trim()}").`,
    );
  return value;
}

/** `changes` over `current`, every field checked; throws a {@link TuningError} naming the bad one. */
export function applyTuning(current: TuningSettings, changes: Partial<TuningSettings>): TuningSettings {
  const next = { ...current, ...changes };
  if (typeof next.tolerancePct !== 'number') throw new TuningError('Tolerance must be a number.');
  checkTolerancePct(next.tolerancePct);
  if (!SMOOTHINGS.includes(next.smoothing))
    throw new TuningError(`Smoothing must be one of ${SMOOTHINGS.join(', ')} (got ${String(next.smoothing)}).`);
  if (!CATMULL_ROM_KINDS.includes(next.catmullRomKind))
    throw new TuningError(
      `Catmull-Rom kind must be one of ${CATMULL_ROM_KINDS.join(', ')} (got ${String(next.catmullRomKind)}).`,
    );
  if (!Number.isInteger(next.samplesPerSpan) || next.samplesPerSpan < 0 || next.samplesPerSpan > SAMPLES_PER_SPAN_MAX)
    throw new TuningError(
      `Points per span must be a whole number from 0 to ${SAMPLES_PER_SPAN_MAX} (got ${String(next.samplesPerSpan)}).`,
    );
  if (typeof next.follow !== 'boolean') throw new TuningError('Follow must be on or off.');
  return next;
}

/** The vectorizer's settings for `tuning` (tolerance as a fraction of D; the rest at their defaults). */
export function vectorizeSettingsOf(tuning: TuningSettings): Partial<VectorizeSettings> {
  return {
    tolerance: fractionOf(tuning.tolerancePct),
    smoothing: tuning.smoothing,
    catmullRomKind: tuning.catmullRomKind,
    samplesPerSpan: tuning.samplesPerSpan,
  };
}

/**
 * `count` tolerances (fractions of D) spaced evenly on a log scale from `minPct` to `maxPct` % of D, both
 * included: the trade-off curve's samples (the paper's range of useful tolerances is about two decades).
 */
export function tradeoffTolerances(count = 10, minPct = 0.05, maxPct = 3): number[] {
  if (!(Number.isInteger(count) && count >= 2) || !(minPct > 0) || !(maxPct > minPct))
    throw new TuningError(`trade-off: need count ≥ 2 and 0 < min < max (got ${count}, ${minPct}, ${maxPct}).`);
  const lo = Math.log(minPct / 100);
  const hi = Math.log(maxPct / 100);
  return Array.from({ length: count }, (_, i) => Math.exp(lo + ((hi - lo) * i) / (count - 1)));
}

/** A position 0..1 on the tolerance slider (log scale between the limits) → tolerance, % of D, 3 digits. */
export function tolerancePctAt(position: number): number {
  const p = Math.min(1, Math.max(0, position));
  const lo = Math.log(TOLERANCE_PCT_MIN);
  const hi = Math.log(TOLERANCE_PCT_MAX);
  return Number(Math.exp(lo + (hi - lo) * p).toPrecision(3));
}

/** The slider position 0..1 of a tolerance in % of D (the inverse of {@link tolerancePctAt}). */
export function tolerancePosition(pct: number): number {
  const lo = Math.log(TOLERANCE_PCT_MIN);
  const hi = Math.log(TOLERANCE_PCT_MAX);
  return Math.min(1, Math.max(0, (Math.log(pct) - lo) / (hi - lo)));
}
