import { coordinateDecimals } from '../core/csv/numberFormat';
import { parseStrokesCsv } from '../core/csv/parseStrokesCsv';
import type { CsvStroke, CsvVector, OptionalColumn } from '../core/csv/strokesCsvFormat';
import { writeStrokesCsv } from '../core/csv/writeStrokesCsv';
import { fileToZUp, type UpAxis } from '../core/georef/modelFrame';
import { DEFAULT_SETTINGS } from '../core/vectorize/options';
import type { VectorCurve } from '../core/vectorize/types';
import type { VectorizeArgs } from './args';
import { BvhSurfaceQuery, reductionPct, strokeDataSize, vectorizeStroke } from './engine';
import { CliError, errorText } from './errors';
import { readTextFile, writeFileAtomic } from './files';
import type { CliOutput } from './io';
import { loadModelFile } from './loadModelFile';
import { formatValue, renderTable } from './table';
import { keyRecordsOf, pointsToModel, toCsvVector, vectorToFile } from './vectorKeys';

/**
 * `draw2vector vectorize`: reads the CSV first (a bad file fails before the model is loaded), loads the
 * model and its BVHs, vectorizes each stroke's freehand rows, writes freehand + vector rows atomically and
 * prints a per-stroke summary.
 *
 * CSV x, y, z are file space. A far model loads with an offset (file = model + offset, core/georef/modelFrame.ts),
 * so the freehand points are taken to model space for the vectorizer and its keys and curve back to file space;
 * at offset zero nothing is converted. (Ray origins are not needed: the vectorizer uses only ray directions.)
 *
 * Every column of the input comes back (`radius` and freehand `world_*` as they were). The vector rows get
 * `world_*` too when the input's freehand world coordinates are x, y, z turned Z-up (either axis convention)
 * plus one translation, within {@link WORLD_TOLERANCE}; otherwise they go without, with a warning.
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
  const world = worldTranslation(drawn);
  if (world && 'problem' in world) {
    io.err(`warning: ${args.input}: ${world.problem}; the vector rows are written without world_x, world_y, world_z`);
  }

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
        { points: pointsToModel(f.points, model.frame), rayDirections: f.rayDirections, normals: f.normals },
        surface,
        args.settings,
        diagonal,
      );
    } catch (error) {
      throw new CliError(`${args.input}: stroke "${stroke.id}" could not be vectorized (${errorText(error)})`);
    }
    // File space before the world columns, which are fitted to the freehand rows' file-space x, y, z.
    const vector = vectorToFile(toCsvVector(curve), model.frame);
    if (world && !('problem' in world)) addWorld(vector, world);
    results.push({ stroke: { ...stroke, vector }, ms: performance.now() - start });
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

/** Largest difference (world units: 1 mm in metres) between given and derived world coordinates. */
export const WORLD_TOLERANCE = 1e-3;

/** World = x, y, z turned Z-up by `up`, plus `origin`. */
interface WorldTranslation {
  up: UpAxis;
  origin: [number, number, number];
}

/**
 * How the freehand world columns follow from x, y, z: the axis convention and translation that fit every
 * row within {@link WORLD_TOLERANCE}, a problem (none fits, or both do), or null when no row has them.
 */
function worldTranslation(strokes: CsvStroke[]): WorldTranslation | { problem: string } | null {
  const given = strokes.filter((s) => s.freehand?.world);
  if (given.length === 0) return null;
  const zUp = [0, 0, 0];
  const fits: (WorldTranslation & { worst: number; where: string })[] = [];
  for (const up of ['y', 'z'] as const) {
    // The translation: the mean difference, so that rounding of the written values averages out.
    const sum = [0, 0, 0];
    let count = 0;
    for (const s of given) {
      const { points, world } = s.freehand!;
      for (let i = 0; i < points.length; i += 3) {
        fileToZUp(up, points[i], points[i + 1], points[i + 2], zUp);
        for (let k = 0; k < 3; k++) sum[k] += world![i + k] - zUp[k];
        count++;
      }
    }
    const origin: [number, number, number] = [sum[0] / count, sum[1] / count, sum[2] / count];
    let worst = 0;
    let where = '';
    for (const s of given) {
      const { points, world } = s.freehand!;
      for (let i = 0; i < points.length; i += 3) {
        fileToZUp(up, points[i], points[i + 1], points[i + 2], zUp);
        for (let k = 0; k < 3; k++) {
          const off = Math.abs(world![i + k] - zUp[k] - origin[k]);
          if (off > worst) {
            worst = off;
            where = `stroke "${s.id}" freehand point ${i / 3}`;
          }
        }
      }
    }
    fits.push({ up, origin, worst, where });
  }
  const good = fits.filter((f) => f.worst <= WORLD_TOLERANCE);
  if (good.length === 1) return { up: good[0].up, origin: good[0].origin };
  if (good.length === 2) {
    return { problem: 'world_x, world_y, world_z fit both a Y-up and a Z-up file, so which one is unknown' };
  }
  const best = fits[0].worst <= fits[1].worst ? fits[0] : fits[1];
  return {
    problem: `world_x, world_y, world_z are not x, y, z plus one translation (Y-up or Z-up) within ${WORLD_TOLERANCE}: at ${best.where} they are ${formatValue(best.worst)} off`,
  };
}

/** Gives the vector's keys and curve points world coordinates by `t`. */
function addWorld(vector: CsvVector, t: WorldTranslation): void {
  const worldOf = (points: Float64Array): Float64Array => {
    const out = new Float64Array(points.length);
    const zUp = [0, 0, 0];
    for (let i = 0; i < points.length; i += 3) {
      fileToZUp(t.up, points[i], points[i + 1], points[i + 2], zUp);
      for (let k = 0; k < 3; k++) out[i + k] = zUp[k] + t.origin[k];
    }
    return out;
  };
  vector.keyWorld = worldOf(vector.keys);
  vector.curveWorld = worldOf(vector.curve);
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
