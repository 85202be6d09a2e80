/**
 * A long drawing session, generated: thousands of hand-model strokes (`generateCorpus.ts`) recorded as the app
 * records them (every sample field of `samples.ts`), spread over a few layers, as a document snapshot or a whole
 * session file written by the app's own writer. The long-session benchmark opens one of 5,000 strokes and
 * 1,000,000 points on the 1 M-triangle rock; the correctness test runs a smaller one through the document, the
 * history, the session file, the autosave's records and Vectorize. Deterministic for a seed and a surface.
 *
 * Pure: the caller passes the surface, the UV lookup and what the session says about its model.
 */

import { DrawingDocument } from '../document/DrawingDocument';
import { createIdFactory } from '../document/ids';
import type { DocumentSnapshot, LayerRecord, Rgb } from '../document/records';
import { S, SAMPLE_STRIDE } from '../document/samples';
import type { Bounds3 } from '../model/inspectMesh';
import type { BvhSignature, SessionFile, SessionModelRef, SessionSettings } from '../session/sessionFile';
import { createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import { generateStroke, TRUTH_LENGTH_MAX_FRACTION, TRUTH_LENGTH_MIN_FRACTION } from './generateCorpus';
import {
  HAND_MEAN_SPEED_MAX_M_PER_S,
  HAND_MEAN_SPEED_MIN_M_PER_S,
  SAMPLE_RATE_HZ,
  STUDY_MODEL_DIAGONAL_M,
} from './handModel';

/** The long session: 5,000 strokes, 1,000,000 points. */
export const LONG_SESSION_STROKES = 5000;
export const LONG_SESSION_POINTS = 1_000_000;

/** Layer colours, one per layer in turn (a field geologist's faults, contacts, bedding…). */
const LAYER_COLORS: readonly Rgb[] = [
  [0.95, 0.12, 0.1],
  [0.1, 0.45, 0.95],
  [0.95, 0.75, 0.1],
  [0.2, 0.8, 0.3],
];
/** Brush radius as a fraction of D: the app's default brush (DrawingController's DEFAULT_RADIUS_FRACTION). */
const BRUSH_FRACTION = 0.004;
/** The pointer ray starts this far (fraction of D) in front of the surface, as a camera would. */
const RAY_BACK_FRACTION = 0.5;
/** Strokes are this far apart in time (ms): a few seconds of drawing and looking between strokes. */
const STROKE_INTERVAL_MS = 4000;

export interface LongSessionOptions {
  /** 32-bit seed of the corpus. */
  seed: number;
  surface: SurfaceQuery;
  bounds: Bounds3;
  modelDiagonal: number;
  /** @default LONG_SESSION_STROKES */
  strokeCount?: number;
  /** Points over all strokes the hand's speed is chosen for (the total comes out within a few %). @default LONG_SESSION_POINTS */
  targetPoints?: number;
  /** Layers the strokes are spread over, in runs (a user draws a while on one layer). @default 3 */
  layerCount?: number;
  /** The texture coordinate at a surface point (its mesh and face known), [NaN, NaN] without UVs. @default no UVs */
  uvAt?: (p: SurfacePoint, out: [number, number]) => void;
  /** createdAt of the first stroke, ms since the epoch. @default 2026-12-01T09:00:00Z */
  startTime?: number;
  /** Called every 100 strokes (generation takes ~20 s for the full session on the 1 M rock). */
  onProgress?: (strokesDone: number) => void;
}

/**
 * The mean samples per stroke of the hand model at speed scale 1: 60 Hz × E[length] × E[1 / speed], with the
 * length uniform in the truth range (× D) and the speed uniform in the hand's range (× D / 2.36 m), so D cancels.
 */
export function meanSamplesPerStroke(speedScale = 1): number {
  const meanLengthFraction = (TRUTH_LENGTH_MIN_FRACTION + TRUTH_LENGTH_MAX_FRACTION) / 2;
  const meanInverseSpeed =
    Math.log(HAND_MEAN_SPEED_MAX_M_PER_S / HAND_MEAN_SPEED_MIN_M_PER_S) /
    (HAND_MEAN_SPEED_MAX_M_PER_S - HAND_MEAN_SPEED_MIN_M_PER_S);
  return 1 + (SAMPLE_RATE_HZ * meanLengthFraction * STUDY_MODEL_DIAGONAL_M * meanInverseSpeed) / speedScale;
}

/**
 * The long session's document: `strokeCount` hand-model strokes with every sample field filled as a live
 * spraycan stroke fills it (point, normal, UV, ray, time, pressure, mesh, face), in creation order, on
 * `layerCount` layers. Ids are deterministic (`stroke:long-00000001`…).
 */
export function generateLongSessionDocument(options: LongSessionOptions): DocumentSnapshot {
  const strokeCount = options.strokeCount ?? LONG_SESSION_STROKES;
  const targetPoints = options.targetPoints ?? LONG_SESSION_POINTS;
  const layerCount = Math.max(1, options.layerCount ?? 3);
  const D = options.modelDiagonal;
  const startTime = options.startTime ?? Date.UTC(2026, 11, 1, 9);
  // The hand's speed is steered so that the total lands on targetPoints: samples − 1 ∝ 1 / speedScale, and the
  // estimate of that constant starts from the hand model's expectation, then follows the strokes drawn.
  let intervalsAtScale1 = meanSamplesPerStroke() - 1;
  let pointsSoFar = 0;
  let clock = startTime;
  const doc = new DrawingDocument({ ids: createIdFactory('long-'), now: () => clock });
  const layers: LayerRecord[] = [doc.getLayers()[0]];
  for (let i = 1; i < layerCount; i++) {
    const id = doc.createId('layer');
    doc.apply({ type: 'addLayer', name: `Layer ${i + 1}`, id });
    layers.push(doc.getLayer(id)!);
  }
  const corpus = {
    seed: options.seed,
    surface: options.surface,
    bounds: options.bounds,
    modelDiagonal: D,
    count: strokeCount,
    speedScale: 1,
  };
  const uv: [number, number] = [Number.NaN, Number.NaN];
  const at = createSurfacePoint();
  const runLength = Math.max(1, Math.ceil(strokeCount / (layerCount * 4)));
  for (let i = 0; i < strokeCount; i++) {
    const wanted = Math.max(3, (targetPoints - pointsSoFar) / (strokeCount - i));
    corpus.speedScale = Math.min(4, Math.max(0.25, intervalsAtScale1 / (wanted - 1)));
    const simulated = generateStroke(corpus, i);
    const { points, normals, rayDirections } = simulated.freehand;
    const n = points.length / 3;
    intervalsAtScale1 += ((n - 1) * corpus.speedScale - intervalsAtScale1) / (i + 2);
    pointsSoFar += n;
    const samples = new Float64Array(n * SAMPLE_STRIDE);
    for (let k = 0; k < n; k++) {
      const o = k * SAMPLE_STRIDE;
      const [x, y, z] = [points[3 * k], points[3 * k + 1], points[3 * k + 2]];
      // The corpus records points, not where they lie: the face (and so the UV) is the point's own.
      const found = options.surface.closestPoint(x, y, z, 1e-6 * D, at);
      if (found && options.uvAt) options.uvAt(at, uv);
      else uv[0] = uv[1] = Number.NaN;
      const [dx, dy, dz] = [rayDirections[3 * k], rayDirections[3 * k + 1], rayDirections[3 * k + 2]];
      samples[o + S.px] = x;
      samples[o + S.py] = y;
      samples[o + S.pz] = z;
      // The app's normals face the pointer: against the ray.
      const facing = normals[3 * k] * dx + normals[3 * k + 1] * dy + normals[3 * k + 2] * dz > 0 ? -1 : 1;
      samples[o + S.nx] = facing * normals[3 * k];
      samples[o + S.ny] = facing * normals[3 * k + 1];
      samples[o + S.nz] = facing * normals[3 * k + 2];
      samples[o + S.u] = uv[0];
      samples[o + S.v] = uv[1];
      samples[o + S.ox] = x - RAY_BACK_FRACTION * D * dx;
      samples[o + S.oy] = y - RAY_BACK_FRACTION * D * dy;
      samples[o + S.oz] = z - RAY_BACK_FRACTION * D * dz;
      samples[o + S.dx] = dx;
      samples[o + S.dy] = dy;
      samples[o + S.dz] = dz;
      samples[o + S.t] = simulated.timesMs[k];
      samples[o + S.pressure] = 0.5;
      samples[o + S.mesh] = found ? at.mesh : 0;
      samples[o + S.face] = found ? at.face : 0;
      samples[o + S.filled] = 0;
    }
    const layer = layers[Math.floor(i / runLength) % layerCount];
    doc.apply({
      type: 'addStroke',
      stroke: {
        layerId: layer.id,
        color: LAYER_COLORS[layer.order % LAYER_COLORS.length],
        radius: BRUSH_FRACTION * D,
        projection: 'spraycan',
        device: 'mouse',
        samples,
      },
    });
    clock += STROKE_INTERVAL_MS;
    if ((i + 1) % 100 === 0) options.onProgress?.(i + 1);
  }
  doc.setActiveLayer(layers[0].id);
  return doc.getSnapshot();
}

/** What a session file says besides its document (the app's own model reference and BVH signature). */
export interface LongSessionContext {
  model: SessionModelRef;
  bvh: BvhSignature;
  app: string;
  settings?: SessionSettings;
}

/** The long session as a session file (write it with `writeSessionFile`). */
export function longSessionFile(document: DocumentSnapshot, context: LongSessionContext): SessionFile {
  return {
    savedAt: new Date(Date.UTC(2026, 11, 1, 18)).toISOString(),
    app: context.app,
    model: context.model,
    bvh: context.bvh,
    settings: context.settings ?? {},
    document,
  };
}

/** Strokes and points of a document. */
export function countStrokePoints(snapshot: DocumentSnapshot): { strokes: number; points: number } {
  let strokes = 0;
  let points = 0;
  for (const r of snapshot.records) {
    if (r.typeName !== 'stroke') continue;
    strokes++;
    points += r.samples.length / SAMPLE_STRIDE;
  }
  return { strokes, points };
}
