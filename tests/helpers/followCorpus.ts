/**
 * The seeded corpus feature following is measured on (issue 13): hand-drawn strokes (the quality corpus's
 * hand model: drift 0.5 % of D RMS, tremor, noise) along stretches of the generated rock's true fault trace
 * and its strongest strata contacts (core/model/rockSlabTruth.ts), with the textured rock to follow them on.
 * Shared by the unit test and the benchmark, so both score the same strokes.
 */
import { drawByHand, type SimulatedFreehand } from '../../src/core/corpus/generateCorpus';
import type { FollowSettings } from '../../src/core/follow/followSettings';
import { createRandom } from '../../src/core/math/random';
import { distancesToPolyline } from '../../src/core/metrics/polylineDistance';
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import type { RockSlabOptions } from '../../src/core/model/rockSlab';
import { rockSlabTruthTraces, type TruthTrace } from '../../src/core/model/rockSlabTruth';
import { meshAppearance } from '../../src/core/surface/meshAppearance';
import type { SurfaceAppearance } from '../../src/core/surface/SurfaceAppearance';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { modelImages, modelLooks } from '../../src/scene/surface/meshLooks';
import { nodeServices } from './nodeServices';

export const FOLLOW_SEED = 20_261_224;
export const ROCK_SLAB: RockSlabOptions = {};
/** public/library.json's rock-slab-hd. */
export const ROCK_SLAB_HD: RockSlabOptions = { cellSizeM: 0.00385, textureSize: 2048 };

export interface TexturedRock {
  name: string;
  options: RockSlabOptions;
  model: LoadedModel;
  surface: BvhSurfaceQuery;
  appearance: SurfaceAppearance;
  diagonal: number;
  traces: TruthTrace[];
}

/** The generated rock loaded as the app loads it, with its look and its true traces. */
export async function texturedRock(name: string, options: RockSlabOptions): Promise<TexturedRock> {
  const model = await loadModel({ kind: 'generated', id: 'rock-slab', options }, nodeServices());
  const surface = BvhSurfaceQuery.fromModel(model);
  const appearance = meshAppearance(surface, modelLooks(model, modelImages(model, null)));
  return {
    name,
    options,
    model,
    surface,
    appearance,
    diagonal: boundsDiagonal(model.bounds),
    traces: rockSlabTruthTraces(options),
  };
}

export interface FollowCase {
  id: string;
  kind: 'fault' | 'contact';
  /** The stretch crosses the rounded edge from the front face onto the top. */
  edgeCrossing: boolean;
  /** The true trace over the stretch the hand drew (xyz stride 3). */
  truth: Float64Array;
  /** The whole true trace the stretch is part of (distances are measured to it). */
  trace: TruthTrace;
  freehand: SimulatedFreehand;
  settings: FollowSettings;
}

const FAULT_SETTINGS: FollowSettings = { measures: { darkness: 1 }, corridor: null };
const CONTACT_SETTINGS: FollowSettings = { measures: { gradient: 1 }, corridor: null };

export interface FollowCaseOptions {
  /** Every fault stretch this long (metres) instead of 0.3–0.7 m: the speed benchmark's 1 m stroke. */
  faultLengthM?: number;
}

/**
 * `faults` strokes along the fault (every other one across the front-to-top edge) and `contacts` along the
 * strongest contacts, each a stretch 0.3–0.7 m long, drawn by the hand model. Deterministic.
 */
export function followCases(
  rock: TexturedRock,
  faults: number,
  contacts: number,
  seed = FOLLOW_SEED,
  options: FollowCaseOptions = {},
): FollowCase[] {
  const random = createRandom(seed);
  const D = rock.diagonal;
  const out: FollowCase[] = [];
  const fault = rock.traces.filter((t) => t.kind === 'fault').sort((a, b) => b.points.length - a.points.length)[0];
  const crossing = fault ? edgeCrossings(rock, fault) : [];
  for (let i = 0; i < faults && fault; i++) {
    const edge = i % 2 === 0 && crossing.length > 0;
    const drawnLength = 0.3 + 0.4 * random();
    const length = options.faultLengthM ?? drawnLength;
    const centre = edge
      ? crossing[Math.floor(random() * crossing.length)]
      : Math.floor(random() * (fault.points.length / 3));
    const truth = stretch(fault, centre, length);
    const drawn = drawUntilOk(random, rock, truth, D);
    if (drawn)
      out.push({
        id: `fault-${i}`,
        kind: 'fault',
        edgeCrossing: edge,
        truth,
        trace: fault,
        freehand: drawn,
        settings: FAULT_SETTINGS,
      });
  }
  const strong = rock.traces
    .filter((t) => t.kind === 'contact' && polylineLength(t.points) >= 0.4)
    .sort((a, b) => b.contrast - a.contrast)
    .slice(0, Math.max(1, contacts));
  for (let i = 0; i < contacts && strong.length > 0; i++) {
    const trace = strong[i % strong.length];
    const length = Math.min(0.3 + 0.4 * random(), 0.8 * polylineLength(trace.points));
    const centre = Math.floor(random() * (trace.points.length / 3));
    const truth = stretch(trace, centre, length);
    const drawn = drawUntilOk(random, rock, truth, D);
    if (drawn)
      out.push({
        id: `contact-${i}`,
        kind: 'contact',
        edgeCrossing: false,
        truth,
        trace,
        freehand: drawn,
        settings: CONTACT_SETTINGS,
      });
  }
  return out;
}

function drawUntilOk(
  random: () => number,
  rock: TexturedRock,
  truth: Float64Array,
  D: number,
): SimulatedFreehand | null {
  for (let attempt = 0; attempt < 20; attempt++) {
    const stroke = drawByHand(random, rock.surface, truth, false, D, 1);
    if (stroke) return stroke.freehand;
  }
  return null;
}

/** Indices of the fault trace where it passes from the front face (normal +z) onto the top (normal +y). */
function edgeCrossings(rock: TexturedRock, trace: TruthTrace): number[] {
  const p = createSurfacePoint();
  const n = trace.points.length / 3;
  const faceOf = (i: number): 'front' | 'top' | 'other' => {
    const b = i * 3;
    rock.surface.closestPoint(trace.points[b], trace.points[b + 1], trace.points[b + 2], Infinity, p);
    return p.nz > 0.8 ? 'front' : p.ny > 0.8 ? 'top' : 'other';
  };
  const step = 200; // 10 cm at 0.5 mm spacing
  const out: number[] = [];
  let previous = faceOf(0);
  for (let i = step; i < n; i += step) {
    const face = faceOf(i);
    if ((previous === 'front' && face !== 'front') || (previous !== 'top' && face === 'top')) out.push(i);
    if (face !== 'other') previous = face;
  }
  return out;
}

/** The stretch of `length` (metres) of a trace centred on point `centre` (wrapping round a closed trace). */
function stretch(trace: TruthTrace, centre: number, length: number): Float64Array {
  const p = trace.points;
  const n = p.length / 3 - (trace.closed ? 1 : 0);
  const at = (i: number) => (trace.closed ? ((i % n) + n) % n : Math.min(n - 1, Math.max(0, i)));
  const spacing = polylineLength(p) / Math.max(1, p.length / 3 - 1);
  const half = Math.round(length / 2 / spacing);
  const points: number[] = [];
  let last = -1;
  for (let i = centre - half; i <= centre + half; i++) {
    const j = at(i);
    if (j === last) continue;
    last = j;
    points.push(p[j * 3], p[j * 3 + 1], p[j * 3 + 2]);
  }
  return Float64Array.from(points);
}

export function polylineLength(p: Float64Array): number {
  let total = 0;
  for (let i = 3; i < p.length; i += 3) total += Math.hypot(p[i] - p[i - 3], p[i + 1] - p[i - 2], p[i + 2] - p[i - 1]);
  return total;
}

export interface FollowScore {
  /** Curve → true trace, % of D. */
  meanPctD: number;
  maxPctD: number;
  /** Fraction of the stretch's points within 0.5 % of D (issue 14's δ) and within 0.1 % of D of the curve. */
  coverage: number;
  coverageTight: number;
}

/** How well a curve lies on a case's true trace. */
export function scoreCurve(curve: Float64Array, c: FollowCase, D: number): FollowScore {
  const toTrace = distancesToPolyline(curve, c.trace.points, false);
  let sum = 0;
  let max = 0;
  for (const d of toTrace) {
    sum += d;
    max = Math.max(max, d);
  }
  const back = distancesToPolyline(c.truth, curve, false);
  let covered = 0;
  let tight = 0;
  for (const d of back) {
    if (d <= 0.005 * D) covered++;
    if (d <= 0.001 * D) tight++;
  }
  return {
    meanPctD: (100 * sum) / toTrace.length / D,
    maxPctD: (100 * max) / D,
    coverage: covered / back.length,
    coverageTight: tight / back.length,
  };
}
