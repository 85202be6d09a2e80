import type { FollowOutcome } from '../core/follow/followStroke';
import type { MetricsPair, MetricsReport } from '../core/metrics/report';
import type { MeshLook } from '../core/surface/meshAppearance';
import type { VectorizeSettings } from '../core/vectorize/options';
import type { StrokeInput, VectorCurve } from '../core/vectorize/types';
import type { TuningResult } from './tuningJobs';
import {
  type AreaMeasure,
  areaMeasure,
  type FollowJob,
  type MetricsJobOptions,
  SUPERSEDED,
  supersessionKey,
  type VectorizeRequest,
  type VectorizeResult,
} from './vectorizeJob';
import { WorkerClient } from './WorkerClient';

/** A vectorized stroke, or null when a newer job for the same stroke replaced this one. */
export type VectorizeOutcome = { curve: VectorCurve; workerMilliseconds: number; follow?: FollowOutcome } | null;

/** A closed curve's enclosed area, or null when a newer job for the same curve replaced this one. */
export type AreaOutcome = (AreaMeasure & { workerMilliseconds: number }) | null;

/**
 * Main-thread side of the vectorize worker. Send the model's surface once (`setSurface`), then vectorize
 * strokes and measure closed curves; a newer job for the same stroke (or curve) key supersedes older ones,
 * which resolve to null, as do jobs sent before another model's surface.
 */
export class VectorizeClient<SurfacePayload> {
  private readonly client: WorkerClient<VectorizeRequest<SurfacePayload>, VectorizeResult>;
  /** The token of the newest job per supersession key (the worker's {@link supersessionKey}). */
  private readonly latestJob = new Map<string, number>();
  private nextToken = 1;
  private modelKey = '';
  private surfaceReady: Promise<unknown> = Promise.resolve();

  constructor(createWorker: () => Worker) {
    this.client = new WorkerClient('Vectorize worker', createWorker);
  }

  /** Sends the surface of a newly loaded model; jobs sent after this run against it. */
  setSurface(modelKey: string, payload: SurfacePayload, transfer: Transferable[]): Promise<void> {
    this.modelKey = modelKey;
    this.latestJob.clear();
    const ready = this.client.run({ kind: 'surface', modelKey, payload }, transfer);
    this.surfaceReady = ready.catch(() => {});
    return ready.then(() => {});
  }

  /** Sends the current model's look (for Follow); its buffers are transferred. Jobs sent after it see it. */
  setAppearance(looks: (MeshLook | null)[], transfer: Transferable[]): Promise<void> {
    const modelKey = this.modelKey;
    const ready = this.surfaceReady.then(() => this.client.run({ kind: 'appearance', modelKey, looks }, transfer));
    this.surfaceReady = ready.catch(() => {});
    return ready.then(() => {});
  }

  /** Vectorizes a stroke (following the feature near it with `follow`); the input's buffers are transferred (the caller passes a copy). */
  async vectorize(
    strokeKey: string,
    input: StrokeInput,
    settings: Partial<VectorizeSettings>,
    modelDiagonal: number,
    follow: FollowJob | null = null,
  ): Promise<VectorizeOutcome> {
    const transfer = [input.points.buffer, input.rayDirections?.buffer, input.normals?.buffer].filter(
      (b): b is ArrayBuffer => b instanceof ArrayBuffer,
    );
    const key = supersessionKey({ kind: 'vectorize', strokeKey });
    const result = await this.runLatest(key, transfer, (modelKey) => ({
      kind: 'vectorize',
      modelKey,
      strokeKey,
      input,
      settings,
      modelDiagonal,
      follow,
    }));
    if (result?.kind !== 'curve') return null;
    const outcome: VectorizeOutcome = { curve: result.curve, workerMilliseconds: result.milliseconds };
    if (result.follow) outcome.follow = result.follow;
    return outcome;
  }

  /** The area a closed curve encloses, measured in the worker on a copy of `points` (left untouched). */
  async measureArea(curveKey: string, points: Float64Array): Promise<AreaOutcome> {
    const copy = points.slice();
    const key = supersessionKey({ kind: 'area', curveKey });
    const result = await this.runLatest(key, [copy.buffer], (modelKey) => ({
      kind: 'area',
      modelKey,
      curveKey,
      points: copy,
    }));
    if (result?.kind !== 'area') return null;
    return { ...areaMeasure(result), workerMilliseconds: result.milliseconds };
  }

  /**
   * The metrics report of `pairs` (their buffers are transferred: the caller passes copies), measured on the
   * worker's surface; null when a newer report request replaced this one.
   */
  async metricsReport(pairs: MetricsPair[], options: MetricsJobOptions): Promise<MetricsReport | null> {
    const transfer: ArrayBuffer[] = [];
    for (const p of pairs) {
      for (const a of [p.freehand, p.rayDirections, p.vector.keys, p.vector.curve])
        if (a?.buffer instanceof ArrayBuffer) transfer.push(a.buffer);
    }
    const key = supersessionKey({ kind: 'metrics' });
    const result = await this.runLatest(key, transfer, (modelKey) => ({ kind: 'metrics', modelKey, pairs, options }));
    return result?.kind === 'metrics' ? result.report : null;
  }

  /**
   * Each vertex's distance from its freehand stroke laid on the surface (the tuning heat map); every buffer
   * is transferred (the caller passes copies). Null when a newer job for the same curve key replaced it.
   */
  async pointDistances(
    curveKey: string,
    strokeKey: string,
    freehand: { points: Float64Array; rayDirections: Float64Array | null },
    curve: Float64Array,
    closed: boolean,
    modelDiagonal: number,
  ): Promise<Float64Array | null> {
    const transfer = [freehand.points.buffer, freehand.rayDirections?.buffer, curve.buffer].filter(
      (b): b is ArrayBuffer => b instanceof ArrayBuffer,
    );
    const key = supersessionKey({ kind: 'deviation', curveKey });
    const result = await this.runLatest(key, transfer, (modelKey) => ({
      kind: 'deviation',
      modelKey,
      curveKey,
      strokeKey,
      freehand,
      curve,
      closed,
      modelDiagonal,
    }));
    return result?.kind === 'deviation' ? result.distances : null;
  }

  /** The trade-off curve of some strokes (their inputs are transferred); null when a newer one replaced it. */
  async tradeoff(
    strokes: { strokeKey: string; id: string; input: StrokeInput }[],
    settings: Partial<VectorizeSettings>,
    tolerances: number[],
    modelDiagonal: number,
    decimals: number,
  ): Promise<Extract<TuningResult, { kind: 'tradeoff' }>['points'] | null> {
    const transfer: ArrayBuffer[] = [];
    for (const { input } of strokes)
      for (const a of [input.points, input.rayDirections, input.normals])
        if (a?.buffer instanceof ArrayBuffer) transfer.push(a.buffer);
    const result = await this.runLatest(supersessionKey({ kind: 'tradeoff' }), transfer, (modelKey) => ({
      kind: 'tradeoff',
      modelKey,
      strokes,
      settings,
      tolerances,
      modelDiagonal,
      decimals,
    }));
    return result?.kind === 'tradeoff' ? result.points : null;
  }

  dispose(): void {
    this.client.dispose();
  }

  /**
   * Runs a job once the surface is in, and resolves null unless it is still the newest job for `key`
   * (of this model: a new surface forgets every key). The request is built after the wait, for the model
   * current then.
   */
  private async runLatest(
    key: string,
    transfer: Transferable[],
    request: (modelKey: string) => VectorizeRequest<SurfacePayload>,
  ): Promise<VectorizeResult | null> {
    const token = this.nextToken++;
    this.latestJob.set(key, token);
    await this.surfaceReady;
    // Replaced while waiting for the surface: not worth sending.
    if (this.latestJob.get(key) !== token) return null;
    try {
      const result = await this.client.run(request(this.modelKey), transfer);
      if (this.latestJob.get(key) !== token) return null;
      this.latestJob.delete(key);
      return result;
    } catch (error) {
      // A job a newer one (or a new model's surface) replaced is dropped, whatever it failed with: a queued
      // job of the previous model fails in the worker with "not loaded", which is no news to its caller.
      if (error instanceof Error && error.message === SUPERSEDED) return null;
      if (this.latestJob.get(key) !== token) return null;
      this.latestJob.delete(key);
      throw error;
    }
  }
}
