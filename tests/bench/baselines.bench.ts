/**
 * Node bench (a quality sweep, not a timing): our vectorizer against the two baselines the issue asks for,
 * on the quality test's corpus (tests/helpers/qualityCorpus.ts: 24 seeded strokes on the generated rock
 * and on each shared scan found), measured in one run with the same metrics and the same surface
 * projection:
 * - ours over its tolerance setting;
 * - RDP + Catmull-Rom (`rdpCatmullRom`) over its tolerance;
 * - the paper's pipeline (`paperPipeline`: path-walking vertices as keys) over its merge angle.
 * Each row pools the strokes of every model: reduction of the key rows against the freehand rows, mean of
 * the per-stroke mean deviations and the largest max (curve → freehand, % of D). The table goes to the log
 * and to the entry's meta; the entry's value is our reduction at the default tolerance.
 */
import { evaluateCurves, type VectorizerScore } from '../../src/core/corpus/evaluateVectorizer';
import { paperPipeline, rdpCatmullRom } from '../../src/core/vectorize/baselines';
import { DEFAULT_SETTINGS } from '../../src/core/vectorize/options';
import type { StrokeInput, VectorCurve } from '../../src/core/vectorize/types';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import { type CorpusModel, loadQualityCorpus } from '../helpers/qualityCorpus';
import type { TestSurface } from '../helpers/surfaces';
import type { BenchEntry, BenchOptions } from './bench';

/** Fractions of D. */
const OUR_TOLERANCES = [0.002, 0.0025, 0.0028, 0.0035, 0.004, 0.005, 0.006];
const RDP_TOLERANCES = [0.003, 0.004, 0.005, 0.006, 0.01, 0.02];
/** Degrees. */
const PAPER_ANGLES = [4, 8, 12, 20, 30];

type Vectorizer = (surface: TestSurface) => (input: StrokeInput) => VectorCurve;

interface Row {
  method: 'ours' | 'RDP + Catmull-Rom' | 'paper (path walking)';
  setting: string;
  reductionPct: number;
  meanPctD: number;
  maxPctD: number;
}

export function entries(options: BenchOptions): BenchEntry[] {
  const meta: Record<string, unknown> = {};
  return [
    {
      name: 'node: quality trade-off against the RDP and paper baselines, quality corpus',
      unit: '% reduction at default tolerance',
      meta,
      async run() {
        const models = await loadQualityCorpus();
        options.log(
          `corpus: ${models.map((m) => `${m.surface.name} ${m.corpus.length}`).join(', ')} strokes; method · setting · reduction % · mean dev %D · max dev %D`,
        );
        const rows: Row[] = [];
        const sweep = (method: Row['method'], setting: string, vectorizer: Vectorizer) => {
          const row = { method, setting, ...pooled(models, vectorizer) };
          rows.push(row);
          options.log(
            `${method} · ${setting} · ${row.reductionPct.toFixed(1)} · ${row.meanPctD.toFixed(3)} · ${row.maxPctD.toFixed(2)}`,
          );
        };
        for (const t of OUR_TOLERANCES)
          sweep(
            'ours',
            `${pct(t)}% of D`,
            (s) => (input) => vectorizeStroke(input, s.surface, { tolerance: t }, s.diagonal),
          );
        for (const t of RDP_TOLERANCES)
          sweep(
            'RDP + Catmull-Rom',
            `${pct(t)}% of D`,
            (s) => (input) => rdpCatmullRom(input, s.surface, t, s.diagonal),
          );
        for (const angle of PAPER_ANGLES)
          sweep(
            'paper (path walking)',
            `${angle}°`,
            (s) => (input) => paperPipeline(input, s.surface, angle, s.diagonal),
          );
        meta.models = models.map((m) => m.surface.name);
        meta.strokes = models.reduce((n, m) => n + m.corpus.length, 0);
        meta.rows = rows;
        const atDefault = rows.find(
          (r) => r.method === 'ours' && r.setting === `${pct(DEFAULT_SETTINGS.tolerance)}% of D`,
        );
        return [atDefault?.reductionPct ?? Number.NaN];
      },
    },
  ];
}

/** One vectorizer over every model's corpus, pooled like the quality test. */
function pooled(models: readonly CorpusModel[], vectorizer: Vectorizer): Omit<Row, 'method' | 'setting'> {
  const scores: VectorizerScore[] = models.map((m) =>
    evaluateCurves(m.corpus, m.surface.surface, m.surface.diagonal, vectorizer(m.surface)),
  );
  const strokes = scores.flatMap((s) => s.perStroke);
  const freehandBytes = strokes.reduce((a, m) => a + m.dataSize.freehandBytes, 0);
  const keyBytes = strokes.reduce((a, m) => a + m.dataSize.keyBytes, 0);
  return {
    reductionPct: (1 - keyBytes / freehandBytes) * 100,
    meanPctD: strokes.reduce((a, m) => a + m.deviation.curveToFreehand.meanPctD, 0) / strokes.length,
    maxPctD: Math.max(...strokes.map((m) => m.deviation.curveToFreehand.maxPctD)),
  };
}

function pct(fraction: number): string {
  return String(Math.round(fraction * 100_000) / 1000);
}
