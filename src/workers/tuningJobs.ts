/**
 * The vectorize worker's jobs for live tuning: each vertex's distance from its freehand stroke (the heat
 * map), and the trade-off curve of data size against deviation over a range of tolerances. Both need each
 * stroke laid on the surface, which costs about as much as vectorizing it: the last few are kept here, per
 * model and stroke (stroke records never change, so the key is enough).
 */
import type { FreehandSamples } from '../core/metrics/onSurfaceDeviation';
import { freehandOnSurface } from '../core/metrics/onSurfaceDeviation';
import { curvePointDistances } from '../core/metrics/pointDeviation';
import { type TradeoffPoint, tradeoffCurve } from '../core/metrics/tradeoff';
import type { SurfaceQuery } from '../core/surface/SurfaceQuery';
import type { VectorizeSettings } from '../core/vectorize/options';
import type { StrokeInput } from '../core/vectorize/types';

export interface DeviationRequest {
  kind: 'deviation';
  modelKey: string;
  /** Jobs for the same curve (or preview) supersede each other. */
  curveKey: string;
  /** The stroke the curve came from: its laid path is cached under this key. */
  strokeKey: string;
  freehand: FreehandSamples;
  /** The curve's dense points, xyz stride 3 (a copy: its buffer is transferred). */
  curve: Float64Array;
  closed: boolean;
  modelDiagonal: number;
}

export interface TradeoffRequest {
  kind: 'tradeoff';
  modelKey: string;
  /** The strokes together; `strokeKey` caches each one's laid path, `id` names its data-size rows. */
  strokes: { strokeKey: string; id: string; input: StrokeInput }[];
  /** The other settings (the tolerance is each of `tolerances`). */
  settings: Partial<VectorizeSettings>;
  /** Fractions of D. */
  tolerances: number[];
  modelDiagonal: number;
  /** Coordinate decimals of the byte counts. */
  decimals: number;
}

export type TuningRequest = DeviationRequest | TradeoffRequest;

export type TuningResult =
  | { kind: 'deviation'; curveKey: string; distances: Float64Array; milliseconds: number }
  | { kind: 'tradeoff'; points: TradeoffPoint[]; milliseconds: number };

/** Laid strokes kept at most: a few selected curves' strokes, tuned again and again. */
const LAID_CACHE_SIZE = 16;

export class TuningJobs {
  /** Insertion order is use order: the first entry is the least recently used. */
  private readonly laid = new Map<string, Float64Array>();

  handle(
    request: TuningRequest,
    surface: SurfaceQuery,
    milliseconds: () => number,
  ): { result: TuningResult; transfer: Transferable[] } {
    const laidOf = (strokeKey: string, freehand: FreehandSamples, closed: boolean) =>
      this.laidFreehand(request.modelKey, strokeKey, freehand, closed, surface, request.modelDiagonal);
    if (request.kind === 'deviation') {
      const distances = curvePointDistances(request.curve, laidOf(request.strokeKey, request.freehand, request.closed));
      return {
        result: { kind: 'deviation', curveKey: request.curveKey, distances, milliseconds: milliseconds() },
        transfer: [distances.buffer],
      };
    }
    const { strokes } = request;
    const points = tradeoffCurve(
      strokes,
      surface,
      request.settings,
      request.tolerances,
      request.modelDiagonal,
      request.decimals,
      (i, closed) => laidOf(strokes[i].strokeKey, strokes[i].input, closed),
    );
    return { result: { kind: 'tradeoff', points, milliseconds: milliseconds() }, transfer: [] };
  }

  private laidFreehand(
    modelKey: string,
    strokeKey: string,
    freehand: FreehandSamples,
    closed: boolean,
    surface: SurfaceQuery,
    modelDiagonal: number,
  ): Float64Array {
    const key = `${modelKey}|${strokeKey}|${closed}|${freehand.points.length}`;
    let laid = this.laid.get(key);
    if (laid) this.laid.delete(key);
    else laid = freehandOnSurface(freehand, surface, closed, modelDiagonal);
    this.laid.set(key, laid);
    if (this.laid.size > LAID_CACHE_SIZE) this.laid.delete(this.laid.keys().next().value as string);
    return laid;
  }
}
