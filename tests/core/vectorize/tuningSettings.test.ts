import { describe, expect, it } from 'vitest';
import { DEFAULT_SETTINGS } from '../../../src/core/vectorize/options';
import {
  applyTuning,
  DEFAULT_TUNING,
  parseSamplesPerSpan,
  parseTolerancePct,
  TOLERANCE_PCT_MAX,
  TOLERANCE_PCT_MIN,
  tolerancePctAt,
  tolerancePosition,
  tradeoffTolerances,
  vectorizeSettingsOf,
} from '../../../src/core/vectorize/tuningSettings';
import { resolveSettings } from '../../../src/core/vectorize/vectorizeStroke';

describe('the tuning panel’s settings', () => {
  it('default to the vectorizer’s defaults, tolerance in % of D', () => {
    expect(DEFAULT_TUNING.tolerancePct).toBeCloseTo(DEFAULT_SETTINGS.tolerance * 100, 12);
    const settings = resolveSettings(vectorizeSettingsOf(DEFAULT_TUNING));
    expect(settings).toEqual(DEFAULT_SETTINGS);
  });

  it('read a typed tolerance, with a comma too', () => {
    expect(parseTolerancePct(' 0.5 ')).toBe(0.5);
    expect(parseTolerancePct('0,25')).toBe(0.25);
    expect(vectorizeSettingsOf({ ...DEFAULT_TUNING, tolerancePct: 0.5 }).tolerance).toBeCloseTo(0.005, 12);
  });

  it('refuse a tolerance out of range or not a number, saying the range', () => {
    expect(() => parseTolerancePct('7')).toThrow(
      `Tolerance must be between ${TOLERANCE_PCT_MIN} % and ${TOLERANCE_PCT_MAX} % of the model diagonal (got 7 %).`,
    );
    expect(() => parseTolerancePct('0')).toThrow(/between 0.01 % and 5 %/);
    expect(() => parseTolerancePct('-1')).toThrow(/got -1 %/);
    expect(() => parseTolerancePct('abc')).toThrow('Tolerance: "abc" is not a number');
    expect(() => parseTolerancePct('')).toThrow(/is not a number/);
  });

  it('take points per span as a whole number 0..16', () => {
    expect(parseSamplesPerSpan('0')).toBe(0);
    expect(parseSamplesPerSpan('16')).toBe(16);
    for (const bad of ['17', '1.5', '-1', '', 'x'])
      expect(() => parseSamplesPerSpan(bad)).toThrow(/Points per span must be a whole number from 0 to 16/);
  });

  it('check every field of a change and keep the rest', () => {
    const next = applyTuning(DEFAULT_TUNING, { smoothing: 'chaikin', follow: true });
    expect(next).toEqual({ ...DEFAULT_TUNING, smoothing: 'chaikin', follow: true });
    expect(() => applyTuning(DEFAULT_TUNING, { smoothing: 'bezier' as never })).toThrow(/Smoothing must be one of/);
    expect(() => applyTuning(DEFAULT_TUNING, { catmullRomKind: 'x' as never })).toThrow(/Catmull-Rom kind/);
    expect(() => applyTuning(DEFAULT_TUNING, { tolerancePct: Number.NaN })).toThrow(/Tolerance must be between/);
    expect(() => applyTuning(DEFAULT_TUNING, { samplesPerSpan: 2.5 })).toThrow(/Points per span/);
  });
});

describe('the trade-off tolerances', () => {
  it('span 0.05 % to 3 % of D in 10 log-spaced steps by default', () => {
    const t = tradeoffTolerances();
    expect(t).toHaveLength(10);
    expect(t[0]).toBeCloseTo(0.0005, 15);
    expect(t[9]).toBeCloseTo(0.03, 15);
    const ratio = t[1] / t[0];
    for (let i = 1; i < t.length; i++) expect(t[i] / t[i - 1]).toBeCloseTo(ratio, 12);
    expect(ratio).toBeCloseTo(60 ** (1 / 9), 12);
  });

  it('refuses a range that is not one', () => {
    expect(() => tradeoffTolerances(1)).toThrow(/count ≥ 2/);
    expect(() => tradeoffTolerances(10, 1, 0.5)).toThrow(/0 < min < max/);
  });
});

describe('the tolerance slider', () => {
  it('is logarithmic between the limits and inverts', () => {
    expect(tolerancePctAt(0)).toBe(TOLERANCE_PCT_MIN);
    expect(tolerancePctAt(1)).toBe(TOLERANCE_PCT_MAX);
    expect(tolerancePctAt(0.5)).toBeCloseTo(Math.sqrt(TOLERANCE_PCT_MIN * TOLERANCE_PCT_MAX), 2);
    for (const pct of [0.02, 0.28, 1, 4]) expect(tolerancePctAt(tolerancePosition(pct))).toBeCloseTo(pct, 2);
    expect(tolerancePosition(100)).toBe(1);
  });
});
