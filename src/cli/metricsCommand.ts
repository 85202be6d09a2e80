import { resolve } from 'node:path';
import { coordinateDecimals } from '../core/csv/numberFormat';
import { parseStrokesCsv } from '../core/csv/parseStrokesCsv';
import type { CsvStroke, ParsedStrokesCsv } from '../core/csv/strokesCsvFormat';
import type { MetricsArgs } from './args';
import {
  BvhSurfaceQuery,
  computeStrokeMetrics,
  curveToFreehandOnSurface,
  type DeviationStats,
  type MetricsSummary,
  type StrokeMetrics,
  summarizeMetrics,
} from './engine';
import { CliError, errorText } from './errors';
import { readTextFile } from './files';
import type { CliOutput } from './io';
import { loadModelFile } from './loadModelFile';
import { formatValue, renderTable } from './table';
import { keyRecordsOf } from './vectorKeys';

/** Where the diagonal D that relative metrics use came from. */
export interface DiagonalSource {
  value: number;
  from: 'model' | 'points';
  /** The model file, or null for the points' bounding box. */
  model: string | null;
  units: 'm' | null;
}

/**
 * `draw2vector metrics`: pairs each stroke's freehand rows (--freehand) with its vector rows (--vector) by
 * stroke id, computes the metrics with the diagonal of the model (--model) or of all the points, and
 * prints them as tables or JSON.
 */
export async function metricsCommand(args: MetricsArgs, io: CliOutput): Promise<void> {
  const freehandFile = await readStrokes(args.freehand);
  const vectorFile = resolve(args.vector) === resolve(args.freehand) ? freehandFile : await readStrokes(args.vector);
  for (const warning of new Set([...freehandFile.warnings, ...vectorFile.warnings])) io.err(`warning: ${warning}`);

  const pairs: { id: string; freehand: CsvStroke; vector: CsvStroke }[] = [];
  for (const stroke of freehandFile.strokes.values()) {
    if (!stroke.freehand) continue;
    const vector = vectorFile.strokes.get(stroke.id);
    if (vector?.vector) pairs.push({ id: stroke.id, freehand: stroke, vector });
    else io.err(`warning: ${args.vector}: stroke "${stroke.id}" has no vector rows; it is left out`);
  }
  for (const stroke of vectorFile.strokes.values()) {
    if (stroke.vector && !freehandFile.strokes.get(stroke.id)?.freehand) {
      io.err(`warning: ${args.freehand}: stroke "${stroke.id}" has no freehand rows; it is left out`);
    }
  }
  if (pairs.length === 0) {
    throw new CliError(`${args.vector}: no stroke has both freehand rows (in ${args.freehand}) and vector rows`);
  }

  const { diagonal, surface } = await findDiagonal(args, pairs, io);
  const decimals = coordinateDecimals(diagonal.value);
  const strokes: CliStrokeMetrics[] = pairs.map((p) => {
    const v = p.vector.vector!;
    const f = p.freehand.freehand!;
    const input = { strokeId: p.id, freehand: f.points, keys: keyRecordsOf(v), curve: v.curve };
    try {
      const metrics = computeStrokeMetrics({ ...input, closed: v.closed }, { modelDiagonal: diagonal.value, decimals });
      if (!surface) return metrics;
      // With the model: also the deviation from the freehand stroke as laid on its surface (no chord sag).
      const onSurface = curveToFreehandOnSurface(v.curve, f, surface, v.closed, diagonal.value);
      return { ...metrics, deviationOnSurface: onSurface };
    } catch (error) {
      throw new CliError(`${args.vector}: stroke "${p.id}": the metrics could not be computed (${errorText(error)})`);
    }
  });
  const total = summarizeMetrics(strokes);
  const totalOnSurface = surface ? summarizeOnSurface(strokes) : undefined;

  if (args.json) {
    io.out(
      JSON.stringify(
        {
          freehandFile: args.freehand,
          vectorFile: args.vector,
          diagonal,
          decimals,
          strokes,
          total: totalOnSurface ? { ...total, deviationOnSurface: totalOnSurface } : total,
        },
        null,
        2,
      ),
    );
    return;
  }
  const units = diagonal.units === 'm' ? 'm' : 'units';
  io.out(
    diagonal.from === 'model'
      ? `D = ${formatValue(diagonal.value)} ${units === 'm' ? 'm' : 'model units'}: the bounding-box diagonal of the model ${diagonal.model}`
      : `D = ${formatValue(diagonal.value)} model units: the bounding-box diagonal of all the points (no --model given)`,
  );
  io.out('');
  io.out(metricsTables(strokes, total, units, totalOnSurface));
}

async function readStrokes(path: string): Promise<ParsedStrokesCsv> {
  return parseStrokesCsv(await readTextFile(path), path);
}

/** A stroke's metrics, with (when --model is given) the deviation from its freehand stroke laid on the surface. */
type CliStrokeMetrics = StrokeMetrics & { deviationOnSurface?: DeviationStats };

type OnSurfaceSummary = ReturnType<typeof summarizeOnSurface>;

/** The on-surface deviation over strokes: mean of the means, max of the maxima (model units and % of D). */
function summarizeOnSurface(strokes: CliStrokeMetrics[]) {
  const all = strokes.map((m) => m.deviationOnSurface!);
  return {
    meanOfMeans: all.reduce((a, d) => a + d.mean, 0) / all.length,
    meanOfMeansPctD: all.reduce((a, d) => a + d.meanPctD, 0) / all.length,
    maxOfMax: Math.max(...all.map((d) => d.max)),
    maxOfMaxPctD: Math.max(...all.map((d) => d.maxPctD)),
  };
}

/** D, from the model (whose surface then comes along) or from the points. */
async function findDiagonal(
  args: MetricsArgs,
  pairs: { freehand: CsvStroke; vector: CsvStroke }[],
  io: CliOutput,
): Promise<{ diagonal: DiagonalSource; surface: BvhSurfaceQuery | null }> {
  if (args.model) {
    const { model, diagonal, warnings } = await loadModelFile(args.model);
    for (const warning of warnings) io.err(`warning: ${warning}`);
    return {
      diagonal: { value: diagonal, from: 'model', model: args.model, units: model.units },
      surface: BvhSurfaceQuery.fromModel(model),
    };
  }
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  const extend = (xyz: Float64Array) => {
    for (let i = 0; i < xyz.length; i++) {
      min[i % 3] = Math.min(min[i % 3], xyz[i]);
      max[i % 3] = Math.max(max[i % 3], xyz[i]);
    }
  };
  for (const p of pairs) {
    extend(p.freehand.freehand!.points);
    extend(p.vector.vector!.keys);
    extend(p.vector.vector!.curve);
  }
  const value = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
  if (!(value > 0)) {
    throw new CliError(`${args.freehand}: all points are at one place, so they give no diagonal: add --model <file>`);
  }
  return { diagonal: { value, from: 'points', model: null, units: null }, surface: null };
}

/**
 * The metrics as three tables, one row per stroke and a total row: data size, deviation of the curve from
 * the freehand stroke, smoothness. The JSON output (--json) has every field.
 */
export function metricsTables(
  strokes: CliStrokeMetrics[],
  total: MetricsSummary,
  units: string,
  totalOnSurface?: OnSurfaceSummary,
): string {
  const f = formatValue;
  const size = strokes[0]?.dataSize.decimals;
  const dataSize = renderTable(
    ['stroke', 'freehand points', 'keys', 'curve points', 'freehand bytes', 'key bytes', 'curve bytes', 'reduction %'],
    [
      ...strokes.map((m) => [
        m.strokeId,
        String(m.freehandPointCount),
        String(m.keyCount),
        String(m.curvePointCount),
        String(m.dataSize.freehandBytes),
        String(m.dataSize.keyBytes),
        String(m.dataSize.curveBytes),
        m.dataSize.reductionPct.toFixed(1),
      ]),
      [
        `total (${total.strokeCount})`,
        String(sum(strokes.map((m) => m.freehandPointCount))),
        String(sum(strokes.map((m) => m.keyCount))),
        String(sum(strokes.map((m) => m.curvePointCount))),
        String(total.dataSize.freehandBytes),
        String(total.dataSize.keyBytes),
        String(total.dataSize.curveBytes),
        total.dataSize.reductionPct.toFixed(1),
      ],
    ],
  );
  const c2f = total.deviation.curveToFreehand;
  const deviation = renderTable(
    [
      'stroke',
      `mean (${units})`,
      `max (${units})`,
      `std (${units})`,
      'mean % D',
      'max % D',
      'std % D',
      'Hausdorff % D',
    ],
    [
      ...strokes.map((m) => {
        const d = m.deviation.curveToFreehand;
        return [
          m.strokeId,
          f(d.mean),
          f(d.max),
          f(d.std),
          f(d.meanPctD),
          f(d.maxPctD),
          f(d.stdPctD),
          f(m.deviation.hausdorffPctD),
        ];
      }),
      [
        'all strokes',
        f(c2f.meanOfMeans),
        f(c2f.maxOfMax),
        f(c2f.meanOfStds),
        f(c2f.meanOfMeansPctD),
        f(c2f.maxOfMaxPctD),
        f(c2f.meanOfStdsPctD),
        f(total.deviation.hausdorffMaxPctD),
      ],
    ],
  );
  const sf = total.smoothness.freehand.resampled;
  const sc = total.smoothness.curve.resampled;
  const smoothness = renderTable(
    ['stroke', 'freehand mean °', 'freehand std °', 'freehand max °', 'curve mean °', 'curve std °', 'curve max °'],
    [
      ...strokes.map((m) => {
        const a = m.smoothness.freehand.resampled;
        const b = m.smoothness.curve.resampled;
        return [m.strokeId, f(a.meanDeg), f(a.stdDeg), f(a.maxDeg), f(b.meanDeg), f(b.stdDeg), f(b.maxDeg)];
      }),
      [
        'all strokes',
        f(sf.meanOfMeansDeg),
        f(sf.meanOfStdsDeg),
        f(sf.maxOfMaxDeg),
        f(sc.meanOfMeansDeg),
        f(sc.meanOfStdsDeg),
        f(sc.maxOfMaxDeg),
      ],
    ],
  );
  const step = strokes[0]?.smoothness.resampleStep;
  const onSurface = totalOnSurface
    ? [
        '',
        'Deviation on the surface (--model): distance of each curve vertex from the freehand stroke laid on the',
        "model's surface (its chords follow the surface, as the paint does)",
        onSurfaceTable(strokes, totalOnSurface, units),
      ]
    : [];
  return [
    `Data size: bytes of the minimal CSV rows at ${size} decimals; reduction = 1 − key bytes / freehand bytes`,
    dataSize,
    `(mean of the per-stroke reductions: ${total.dataSize.meanReductionPct.toFixed(1)} %)`,
    '',
    'Deviation: distance of each curve vertex from the freehand stroke; Hausdorff both ways',
    '(all strokes: mean of means, max of maxima, mean of stds; Hausdorff: the largest)',
    deviation,
    ...onSurface,
    '',
    `Smoothness: turning angles (degrees) after resampling both polylines every ${f(step)} ${units}`,
    '(all strokes: mean of means, mean of stds, max of maxima; lower is smoother)',
    smoothness,
  ].join('\n');
}

function onSurfaceTable(strokes: CliStrokeMetrics[], t: OnSurfaceSummary, units: string): string {
  const f = formatValue;
  return renderTable(
    ['stroke', `mean (${units})`, `max (${units})`, 'mean % D', 'max % D'],
    [
      ...strokes.map((m) => {
        const d = m.deviationOnSurface!;
        return [m.strokeId, f(d.mean), f(d.max), f(d.meanPctD), f(d.maxPctD)];
      }),
      ['all strokes', f(t.meanOfMeans), f(t.maxOfMax), f(t.meanOfMeansPctD), f(t.maxOfMaxPctD)],
    ],
  );
}

function sum(values: number[]): number {
  return values.reduce((a, b) => a + b, 0);
}
