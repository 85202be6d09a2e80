import { coordinateDecimals } from '../core/csv/numberFormat';
import { parseStrokesCsv } from '../core/csv/parseStrokesCsv';
import type { CsvStroke, CsvVector, OptionalColumn } from '../core/csv/strokesCsvFormat';
import { writeStrokesCsv } from '../core/csv/writeStrokesCsv';
import { MIN_CONTRAST } from '../core/follow/followPath';
import {
  COLOUR_MEASURES,
  corridorHalfWidth,
  DEFAULT_CORRIDOR_FRACTION,
  DEFAULT_CORRIDOR_WORLD_M,
  FOLLOW_MEASURES,
  type FollowSettings,
  formatFollowMeasures,
  needsColour,
} from '../core/follow/followSettings';
import { type FollowContext, type FollowOutcome, followStroke } from '../core/follow/followStroke';
import { fileToZUp, type UpAxis } from '../core/georef/modelFrame';
import {
  type CurveOrientation,
  curveOrientation,
  meanKeyNormal,
  orientationAxesOf,
} from '../core/orientation/curveOrientation';
import { meshAppearance } from '../core/surface/meshAppearance';
import { DEFAULT_SETTINGS } from '../core/vectorize/options';
import type { VectorCurve } from '../core/vectorize/types';
import { modelLooks } from '../scene/surface/meshLooks';
import type { VectorizeArgs } from './args';
import { BvhSurfaceQuery, reductionPct, strokeDataSize, vectorizeStroke } from './engine';
import { CliError, errorText } from './errors';
import { readTextFile, writeFileAtomic } from './files';
import type { CliOutput } from './io';
import { type CliModel, type CliModelWithImages, loadModelFile, loadModelWithImages } from './loadModelFile';
import { describeAxes, orientationTable } from './metricsCommand';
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
 *
 * With --follow each stroke is the guide of a feature-following search (core/follow/followStroke.ts) on the
 * model's look (its textures, read in Node, or vertex colours); where the corridor holds no feature the stroke
 * keeps its vectorized curve and the output says why. Either way each curve's orientation is printed, in the
 * model's up and north or those of --up and --north.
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

  // Colour is read only when a measure needs it: decoding a texture costs time and memory.
  const withColour = args.follow !== null && needsColour(args.follow.measures);
  const loaded = withColour ? await loadModelWithImages(args.model) : await loadModelFile(args.model);
  const { model, diagonal, warnings } = loaded;
  for (const warning of warnings) io.err(`warning: ${warning}`);
  const surface = BvhSurfaceQuery.fromModel(model);
  const follow = args.follow && followContext(args.follow, args.model, loaded, surface, diagonal, io);
  const axes = orientationAxesOf(model.frame, args.orientationAxes);

  const results: StrokeResult[] = [];
  for (const stroke of drawn) {
    const f = stroke.freehand!;
    const start = performance.now();
    const input = { points: pointsToModel(f.points, model.frame), rayDirections: f.rayDirections, normals: f.normals };
    let curve: VectorCurve;
    let outcome: FollowOutcome | null = null;
    try {
      if (follow) ({ curve, outcome } = followStroke(input, surface, args.settings, diagonal, follow));
      else curve = vectorizeStroke(input, surface, args.settings, diagonal);
    } catch (error) {
      throw new CliError(`${args.input}: stroke "${stroke.id}" could not be vectorized (${errorText(error)})`);
    }
    const ms = performance.now() - start;
    // Model space: directions are the same in file space, and the keys' normals say whether it is one face.
    const orientation = curveOrientation(curve.curve, axes, meanKeyNormal(curve.keys));
    // File space before the world columns, which are fitted to the freehand rows' file-space x, y, z.
    const vector = vectorToFile(toCsvVector(curve), model.frame);
    if (world && !('problem' in world)) addWorld(vector, world);
    results.push({ stroke: { ...stroke, vector }, ms, outcome, orientation });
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
  if (follow) {
    const half = `${formatValue(follow.halfWidth)} ${units}`;
    const given = follow.settings.corridor;
    io.out(
      `Follow ${formatFollowMeasures(follow.settings.measures)}: corridor ±${half} ${given === null ? `(the default: ${DEFAULT_CORRIDOR_FRACTION} D or ${DEFAULT_CORRIDOR_WORLD_M} ${units}, the larger)` : `(${given} D)`}`,
    );
  }
  io.out('');
  io.out(summaryTable(results, decimals));
  if (follow) {
    io.out('');
    io.out(followTable(results));
  }
  io.out('');
  const axesFrom = args.orientationAxes ? ', from --up and --north' : '';
  io.out(
    orientationTable(
      results.map((r) => ({ strokeId: r.stroke.id, orientation: r.orientation })),
      describeAxes(axes) + axesFrom,
    ),
  );
  io.out('');
  const rows = text.split('\n').length - 2;
  io.out(`Wrote ${args.output}: ${results.length} strokes, ${rows} rows, ${decimals} decimals.`);
}

interface StrokeResult {
  stroke: CsvStroke;
  ms: number;
  /** How the Follow went; null without --follow. */
  outcome: FollowOutcome | null;
  orientation: CurveOrientation;
}

/**
 * The Follow context of the run: the corridor (worldPerModelUnit 1: the CLI shows nothing at a scale) and the
 * model's look when a colour measure is asked. Textures that could not be read, or a model without colour,
 * are warnings: the colour measures are then skipped (followPath says so per stroke), the shape ones still
 * run, and a stroke with nothing left to follow keeps its vectorized curve.
 */
function followContext(
  settings: FollowSettings,
  modelName: string,
  loaded: CliModel | CliModelWithImages,
  surface: BvhSurfaceQuery,
  diagonal: number,
  io: CliOutput,
): FollowContext {
  const halfWidth = corridorHalfWidth(settings, diagonal, 1);
  if (!('images' in loaded)) return { settings, appearance: null, halfWidth };
  const colour = COLOUR_MEASURES.filter((m) => settings.measures[m] !== undefined);
  const shape = FOLLOW_MEASURES.filter((m) => !COLOUR_MEASURES.includes(m) && settings.measures[m] !== undefined);
  const fallback = (someMeshes: boolean) => {
    const where = someMeshes ? ' on the meshes it textures' : '';
    if (shape.length > 0) return `following by shape only (${shape.join(', ')})${where}`;
    const kept = someMeshes ? 'strokes there keep' : 'the strokes keep';
    return `nothing to follow by colour (${colour.join(', ')})${where}: ${kept} their vectorized curve`;
  };
  const meshCount = loaded.model.meshes.length;
  for (const problem of loaded.imageProblems) {
    io.err(`warning: ${problem.message}; ${fallback(problem.meshes.length < meshCount)}`);
  }
  const looks = modelLooks(loaded.model, loaded.images);
  if (looks.some((look) => look !== null)) return { settings, appearance: meshAppearance(surface, looks), halfWidth };
  if (loaded.imageProblems.length === 0) {
    io.err(`warning: ${modelName}: has no colour (no texture, no vertex colours); ${fallback(false)}`);
  }
  return { settings, appearance: null, halfWidth };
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

/** Per stroke: whether the feature was followed, how clearly (contrast), by what, and why not. */
function followTable(results: readonly StrokeResult[]): string {
  const rows = results.map(({ stroke, outcome }) => {
    const o = outcome!;
    const notes = o.followed ? [] : [`${o.reason}: the vectorized curve is kept`];
    // With no measure left, the reason ("nothing to follow: …") already names the skipped ones.
    if (o.measures.length > 0) for (const s of o.skipped) notes.push(`${s.measure} skipped: ${s.reason}`);
    return [
      stroke.id,
      o.followed ? 'yes' : 'no',
      formatValue(o.contrast),
      o.measures.join(', ') || '–',
      notes.join('; '),
    ];
  });
  const followed = results.filter((r) => r.outcome!.followed).length;
  return [
    `Followed ${followed} of ${results.length} strokes (contrast: 1 − mean cost along the path / over the corridor; below ${MIN_CONTRAST}: no clear feature)`,
    renderTable(['stroke', 'followed', 'contrast', 'measures', 'note'], rows),
  ].join('\n');
}

/** Per stroke: sizes, whether closed, data size of the minimal rows (the metrics' definition), time. */
function summaryTable(results: readonly StrokeResult[], decimals: number): string {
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
