/**
 * The vectorizer's quality targets (issue 4), asserted on seeded corpora of simulated hand-drawn strokes
 * (src/core/corpus) over the generated rock and the shared scans, with the default settings. These are
 * quality thresholds, not timings; speed is measured by `npm run bench -- --only=vectorize`.
 *
 * Lucy is scored but not held to the deviation targets: its 100k facets are coarse for its folds, and
 * the freehand polyline's chords between samples pass up to ~0.6% of D off the surface, so every curve
 * that stays on the surface is that far from the chords somewhere (see README, "Vectorizer quality").
 */
import { beforeAll, describe, expect, it } from 'vitest';
import { evaluateVectorizer, type VectorizerScore } from '../../../src/core/corpus/evaluateVectorizer';
import { loadQualityCorpus, STROKES_PER_MODEL } from '../../helpers/qualityCorpus';
import type { TestSurface } from '../../helpers/surfaces';

interface Scored {
  surface: TestSurface;
  score: VectorizerScore;
}

describe('vectorizer quality on simulated hand-drawn strokes (default settings)', () => {
  const scored: Scored[] = [];
  beforeAll(async () => {
    for (const { surface, corpus } of await loadQualityCorpus())
      scored.push({ surface, score: evaluateVectorizer(corpus, surface.surface, surface.diagonal) });
  }, 600_000);

  const pooled = () => {
    const strokes = scored.flatMap((s) => s.score.perStroke);
    const freehandBytes = strokes.reduce((a, m) => a + m.dataSize.freehandBytes, 0);
    const keyBytes = strokes.reduce((a, m) => a + m.dataSize.keyBytes, 0);
    return {
      strokes,
      reductionPct: (1 - keyBytes / freehandBytes) * 100,
      meanDeviationPctD: strokes.reduce((a, m) => a + m.deviation.curveToFreehand.meanPctD, 0) / strokes.length,
      maxDeviationPctD: Math.max(...strokes.map((m) => m.deviation.curveToFreehand.maxPctD)),
      onSurfaceMaxPctD: Math.max(...scored.map((s) => s.score.curveToFreehandOnSurfaceMaxPctD)),
    };
  };

  // The target: ≥ 92% with a mean ≤ 0.1% and a max ≤ 0.5% of D. Measured at the default tolerance
  // (0.28% of D) on this corpus: 92.3%, 0.098%, 0.541% (README, "Vectorizer quality"). The max cannot be
  // met on this corpus by any curve on the surface: at one Nefertiti stroke the freehand chords jump a
  // ridge, and every surface path from the stroke's start to its end passes ≥ 0.53% of D from them (a
  // minimax path search over the mesh). Its bound holds today's result so that no change makes it worse.
  it('reduces the data by ≥ 92% with a mean deviation ≤ 0.1% of D and a max ≤ 0.55% (target max: 0.5%)', () => {
    const p = pooled();
    if (process.env.D2V_PRINT_QUALITY)
      console.log(
        JSON.stringify({
          pooled: { ...p, strokes: p.strokes.length },
          models: scored.map((x) => ({
            name: x.surface.name,
            reduction: x.score.summary.dataSize.reductionPct,
            mean: x.score.summary.deviation.curveToFreehand.meanOfMeansPctD,
            max: x.score.summary.deviation.curveToFreehand.maxOfMaxPctD,
            toIntended: [x.score.curveToIntendedPctD, x.score.freehandToIntendedPctD],
            angle: [x.score.curveResampledAngleDeg, x.score.intendedResampledAngleDeg],
            reverseMax: x.score.summary.deviation.freehandToCurve.maxOfMaxPctD,
            off: x.score.offSurfaceMaxPctD,
            onSurfaceMax: x.score.curveToFreehandOnSurfaceMaxPctD,
          })),
        }),
      );
    expect(p.strokes.length).toBeGreaterThanOrEqual(STROKES_PER_MODEL);
    expect(p.reductionPct).toBeGreaterThanOrEqual(92);
    expect(p.meanDeviationPctD).toBeLessThanOrEqual(0.1);
    expect(p.maxDeviationPctD).toBeLessThanOrEqual(0.55);
  });

  // The same max against the freehand stroke as laid on the surface (each chord between samples laid by
  // the path projection, metrics/onSurfaceDeviation.ts), which a curve on the surface can meet.
  it('keeps every curve vertex within 0.5% of D of the freehand stroke laid on the surface', () => {
    expect(pooled().onSurfaceMaxPctD).toBeLessThanOrEqual(0.5);
  });

  it('is closer to the intended path than the raw freehand stroke, on every model', () => {
    for (const { surface, score: s } of scored) {
      expect(s.curveToIntendedPctD, surface.name).toBeLessThan(s.freehandToIntendedPctD);
    }
  });

  it('keeps every curve vertex on the surface (≤ 0.01% of D)', () => {
    for (const { surface, score: s } of scored) expect(s.offSurfaceMaxPctD, surface.name).toBeLessThanOrEqual(0.01);
  });

  it('does not truncate: the freehand stroke stays near the curve, its ends on the curve', () => {
    for (const { surface, score: s } of scored) {
      // Tremor peaks stand off a curve that runs through the tremor's middle: bounded by twice the tolerance.
      expect(s.summary.deviation.freehandToCurve.maxOfMaxPctD, surface.name).toBeLessThanOrEqual(0.75);
      expect(s.summary.deviation.freehandToCurve.meanOfMeansPctD, surface.name).toBeLessThanOrEqual(0.15);
    }
  });

  it('is no rougher than the intended path after resampling both at one step', () => {
    for (const { surface, score: s } of scored) {
      expect(s.curveResampledAngleDeg, surface.name).toBeLessThanOrEqual(s.intendedResampledAngleDeg);
    }
  });

  it('closes the outlines that were drawn closed and no others', () => {
    for (const { surface, score: s } of scored) expect(s.closureAgreement, surface.name).toBe(1);
  });
});
