import { coordinateDecimals } from '../core/csv/numberFormat';
import { parseStrokesCsv } from '../core/csv/parseStrokesCsv';
import type { CsvStroke, OptionalColumn } from '../core/csv/strokesCsvFormat';
import { writeStrokesCsv } from '../core/csv/writeStrokesCsv';
import { DEFAULT_SETTINGS } from '../core/vectorize/options';
import type { VectorCurve } from '../core/vectorize/types';
import type { VectorizeArgs } from './args';
import { BvhSurfaceQuery, reductionPct, strokeDataSize, vectorizeStroke } from './engine';
import { CliError, errorText } from './errors';
import { readTextFile, writeFileAtomic } from './files';
import type { CliOutput } from './io';
import { loadModelFile } from './loadModelFile';
import { formatValue, renderTable } from './table';
import { keyRecordsOf, toCsvVector } from './vectorKeys';

/**
 * `draw2vector vectorize`: reads the CSV first (a bad file fails before the model is loaded), loads the
 * model and its BVHs, vectorizes each stroke's freehand rows, writes freehand + vector rows atomically and
 * prints a per-stroke summary.
 */
export async function vectorizeCommand(args: VectorizeArgs, io: CliOutput): Promise<void> {
  const parsed = parseStrokesCsv(await readTextFile(args.input), args.input);
  for (const warning of parsed.warnings) io.err(`warning: ${warning}`);
  const strokes = [...parsed.strokes.values()];
  for (const s of strokes) {
    if (!s.freehand) io.err(`warning: ${args.input}: stroke "${s.id}" has no freehand rows and is left out`);
  }
  const drawn = strokes.filter((s) => s.freehand);
  if (drawn.length === 0) throw new CliError(`${args.input}: has no freehand rows to vectorize`);

  const { model, diagonal, warnings } = await loadModelFile(args.model);
  for (const warning of warnings) io.err(`warning: ${warning}`);
  const surface = BvhSurfaceQuery.fromModel(model);

  const results: { stroke: CsvStroke; ms: number }[] = [];
  for (const stroke of drawn) {
    const f = stroke.freehand!;
    const start = performance.now();
    let curve: VectorCurve;
    try {
      curve = vectorizeStroke(
        { points: f.points, rayDirections: f.rayDirections, normals: f.normals },
        surface,
        args.settings,
        diagonal,
      );
    } catch (error) {
      throw new CliError(`${args.input}: stroke "${stroke.id}" could not be vectorized (${errorText(error)})`);
    }
    results.push({ stroke: { ...stroke, vector: toCsvVector(curve) }, ms: performance.now() - start });
  }

  const decimals = coordinateDecimals(diagonal);
  // Everything the input had is written back, and whether each curve is closed.
  const columns: OptionalColumn[] = [...new Set<OptionalColumn>([...parsed.optionalColumns, 'closed'])];
  let text: string;
  try {
    text = writeStrokesCsv(
      results.map((r) => r.stroke),
      { decimals, columns },
    );
  } catch (error) {
    throw new CliError(`${args.output}: not written: ${errorText(error)}`);
  }
  await writeFileAtomic(args.output, text);

  const units = model.units === 'm' ? 'm' : 'model units';
  const tolerance = args.settings.tolerance ?? DEFAULT_SETTINGS.tolerance;
  io.out(
    `${args.input} on ${args.model}: D = ${formatValue(diagonal)} ${units}, tolerance ${tolerance} D = ${formatValue(tolerance * diagonal)} ${units}`,
  );
  io.out('');
  io.out(summaryTable(results, decimals));
  io.out('');
  const rows = text.split('\n').length - 2;
  io.out(`Wrote ${args.output}: ${results.length} strokes, ${rows} rows, ${decimals} decimals.`);
}

/** Per stroke: sizes, whether closed, data size of the minimal rows (the metrics' definition), time. */
function summaryTable(results: { stroke: CsvStroke; ms: number }[], decimals: number): string {
  const total = { points: 0, keys: 0, curve: 0, closed: 0, freehandBytes: 0, keyBytes: 0, ms: 0 };
  const rows = results.map(({ stroke, ms }) => {
    const f = stroke.freehand!;
    const v = stroke.vector!;
    const size = strokeDataSize(stroke.id, f.points, keyRecordsOf(v), v.curve, decimals);
    const counts = [f.points.length / 3, v.keys.length / 3, v.curve.length / 3];
    total.points += counts[0];
    total.keys += counts[1];
    total.curve += counts[2];
    total.closed += v.closed ? 1 : 0;
    total.freehandBytes += size.freehandBytes;
    total.keyBytes += size.keyBytes;
    total.ms += ms;
    return [
      stroke.id,
      ...counts.map(String),
      v.closed ? 'yes' : 'no',
      String(size.freehandBytes),
      String(size.keyBytes),
      size.reductionPct.toFixed(1),
      ms.toFixed(1),
    ];
  });
  rows.push([
    `total (${results.length})`,
    String(total.points),
    String(total.keys),
    String(total.curve),
    `${total.closed} closed`,
    String(total.freehandBytes),
    String(total.keyBytes),
    reductionPct(total.freehandBytes, total.keyBytes).toFixed(1),
    total.ms.toFixed(1),
  ]);
  const header = ['stroke', 'freehand points', 'keys', 'curve points', 'closed', 'freehand bytes', 'key bytes'];
  return renderTable([...header, 'reduction %', 'ms'], rows);
}
