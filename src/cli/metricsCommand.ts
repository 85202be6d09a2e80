import { resolve } from 'node:path';
import { parseStrokesCsv } from '../core/csv/parseStrokesCsv';
import type { CsvStroke, ParsedStrokesCsv } from '../core/csv/strokesCsvFormat';
import type { Vec3 } from '../core/georef/modelFrame';
import {
  buildMetricsReport,
  curveOrientationOfReport,
  type MetricsDiagonal,
  type MetricsPair,
  type MetricsReport,
  MetricsReportError,
  metricsReportJson,
  type OnSurfaceSummary,
  pairsDiagonal,
  type ReportStrokeMetrics,
} from '../core/metrics/report';
import { type CurveOrientation, formatOrientation, orientationAxesOf } from '../core/orientation/curveOrientation';
import { type OrientationAxes, Y_UP_AXES } from '../core/orientation/planeFit';
import type { MetricsArgs } from './args';
import { BvhSurfaceQuery, type MetricsSummary } from './engine';
import { CliError } from './errors';
import { readTextFile } from './files';
import type { CliOutput } from './io';
import { loadModelFile } from './loadModelFile';
import { formatValue, renderTable } from './table';
import { keyRecordsOf } from './vectorKeys';

/**
 * `draw2vector metrics`: pairs each stroke's freehand rows (--freehand) with its vector rows (--vector) by
 * stroke id, computes the metrics report (`core/metrics/report.ts`) with the diagonal of the model (--model)
 * or of all the points, and prints it as tables or as its JSON (schema `draw2vector-metrics/1`). Dip and dip
 * direction are in --up and --north when given, else in the model's up and north with --model, else in glTF's
 * (up +Y, north −Z), as the table says.
 */
export async function metricsCommand(args: MetricsArgs, io: CliOutput): Promise<void> {
  const freehandFile = await readStrokes(args.freehand);
  const vectorFile = resolve(args.vector) === resolve(args.freehand) ? freehandFile : await readStrokes(args.vector);
  for (const warning of new Set([...freehandFile.warnings, ...vectorFile.warnings])) io.err(`warning: ${warning}`);

  const pairs: MetricsPair[] = [];
  for (const stroke of freehandFile.strokes.values()) {
    if (!stroke.freehand) continue;
    const vector = vectorFile.strokes.get(stroke.id)?.vector;
    if (vector) pairs.push(metricsPairOf(stroke.id, stroke.freehand, vector));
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

  const { diagonal, surface, surfaceOffset, orientationAxes } = await findDiagonal(args, pairs, io);
  let report: MetricsReport;
  try {
    report = buildMetricsReport(pairs, {
      modelDiagonal: diagonal.value,
      diagonalSource: diagonal.from,
      modelName: diagonal.model,
      units: diagonal.units,
      freehandFile: args.freehand,
      vectorFile: args.vector,
      surface: surface ?? undefined,
      // The pairs are in file space (CSV x, y, z), the surface in model space.
      surfaceOffset,
      orientationAxes,
    });
  } catch (error) {
    if (error instanceof MetricsReportError) throw new CliError(`${args.vector}: ${error.message}`);
    throw error;
  }

  if (args.json) {
    // One io.out line per call: the file's text without its final newline.
    io.out(metricsReportJson(report).slice(0, -1));
    return;
  }
  const units = diagonal.units === 'm' ? 'm' : 'units';
  io.out(
    diagonal.from === 'model'
      ? `D = ${formatValue(diagonal.value)} ${units === 'm' ? 'm' : 'model units'}: the bounding-box diagonal of the model ${diagonal.model}`
      : `D = ${formatValue(diagonal.value)} model units: the bounding-box diagonal of all the points (no --model given)`,
  );
  io.out('');
  io.out(metricsTables(report.strokes, report.total, units, report.total.deviationOnSurface));
  io.out('');
  const axesFrom = args.orientationAxes
    ? ', from --up and --north'
    : args.model
      ? ''
      : ', as in glTF: no --model given';
  io.out(
    orientationTable(
      report.strokes.map((m) => ({ strokeId: m.strokeId, orientation: curveOrientationOfReport(m.orientation) })),
      describeAxes(orientationAxes) + axesFrom,
    ),
  );
}

async function readStrokes(path: string): Promise<ParsedStrokesCsv> {
  return parseStrokesCsv(await readTextFile(path), path);
}

/** A stroke's CSV stages as the report measures them (keys as key records: positions and normals). */
function metricsPairOf(
  id: string,
  freehand: NonNullable<CsvStroke['freehand']>,
  vector: NonNullable<CsvStroke['vector']>,
): MetricsPair {
  return {
    id,
    freehand: freehand.points,
    rayDirections: freehand.rayDirections,
    vector: { keys: keyRecordsOf(vector), curve: vector.curve, closed: vector.closed },
  };
}

/**
 * D, from the model (whose surface, in model space, then comes along with the offset from model to file
 * space, and whose frame gives up and north) or from the points (up and north then glTF's).
 */
async function findDiagonal(
  args: MetricsArgs,
  pairs: readonly MetricsPair[],
  io: CliOutput,
): Promise<{
  diagonal: MetricsDiagonal;
  surface: BvhSurfaceQuery | null;
  surfaceOffset?: Vec3;
  orientationAxes: OrientationAxes;
}> {
  if (args.model) {
    const { model, diagonal, warnings } = await loadModelFile(args.model);
    for (const warning of warnings) io.err(`warning: ${warning}`);
    return {
      diagonal: { value: diagonal, from: 'model', model: args.model, units: model.units },
      surface: BvhSurfaceQuery.fromModel(model),
      surfaceOffset: model.frame.offset,
      // Directions are the same in file and model space: the offset only moves.
      orientationAxes: orientationAxesOf(model.frame, args.orientationAxes),
    };
  }
  const value = pairsDiagonal(pairs);
  if (!(value > 0)) {
    throw new CliError(`${args.freehand}: all points are at one place, so they give no diagonal: add --model <file>`);
  }
  return {
    diagonal: { value, from: 'points', model: null, units: null },
    surface: null,
    orientationAxes: args.orientationAxes ?? Y_UP_AXES,
  };
}

/**
 * The metrics as three tables, one row per stroke and a total row: data size, deviation of the curve from
 * the freehand stroke, smoothness. The JSON output (--json) has every field.
 */
export function metricsTables(
  strokes: ReportStrokeMetrics[],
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

function onSurfaceTable(strokes: ReportStrokeMetrics[], t: OnSurfaceSummary, units: string): string {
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

/**
 * Each curve's best-fit plane: dip and dip direction (in words, as curves.csv and the DXF say it) or why there
 * is none, and the plane's quality. `axes` says which way up and north are. Shared with `vectorize`.
 */
export function orientationTable(
  curves: readonly { strokeId: string; orientation: CurveOrientation }[],
  axes: string,
): string {
  const f = formatValue;
  return [
    `Orientation: best-fit plane of each curve, dip → dip direction clockwise from north (${axes})`,
    '(planarity near 1: spread over a plane; linearity near 1: straight; strength ln(λ2/λ3) below 1.5: no plane)',
    renderTable(
      ['stroke', 'points', 'planarity', 'linearity', 'strength', 'orientation'],
      curves.map(({ strokeId, orientation: o }) => [
        strokeId,
        String(o.pointCount),
        f(o.planarity),
        f(o.linearity),
        f(o.strength),
        formatOrientation(o),
      ]),
    ),
  ].join('\n');
}

/** "up +Y, north −Z" for axis-aligned axes, else the vectors. */
export function describeAxes(axes: OrientationAxes): string {
  const name = (v: readonly number[]) => {
    const axis = v.findIndex((c) => c !== 0);
    const aligned = v.filter((c) => c !== 0).length === 1;
    if (!aligned) return `(${v.map((c) => formatValue(c)).join(', ')})`;
    return `${v[axis] > 0 ? '+' : '−'}${'XYZ'[axis]}`;
  };
  return `up ${name(axes.up)}, north ${name(axes.north)}`;
}

function sum(values: number[]): number {
  return values.reduce((a, b) => a + b, 0);
}
