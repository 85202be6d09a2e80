import type { VectorizeSettings } from '../core/vectorize/options';
import type { StrokeInput, VectorCurve } from '../core/vectorize/types';
import { SUPERSEDED, type VectorizeRequest, type VectorizeResult } from './vectorizeJob';
import { WorkerClient } from './WorkerClient';

/** A vectorized stroke, or null when a newer job for the same stroke replaced this one. */
export type VectorizeOutcome = { curve: VectorCurve; workerMilliseconds: number } | null;

/**
 * Main-thread side of the vectorize worker. Send the model's surface once (`setSurface`), then vectorize
 * strokes; a newer job for the same stroke key supersedes older ones, which resolve to null.
 */
export class VectorizeClient<SurfacePayload> {
  private readonly client: WorkerClient<VectorizeRequest<SurfacePayload>, VectorizeResult>;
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

  async vectorize(
    strokeKey: string,
    input: StrokeInput,
    settings: Partial<VectorizeSettings>,
    modelDiagonal: number,
  ): Promise<VectorizeOutcome> {
    const token = this.nextToken++;
    this.latestJob.set(strokeKey, token);
    const transfer = [input.points.buffer, input.rayDirections?.buffer, input.normals?.buffer].filter(
      (b): b is ArrayBuffer => b instanceof ArrayBuffer,
    );
    await this.surfaceReady;
    try {
      const result = await this.client.run(
        { kind: 'vectorize', modelKey: this.modelKey, strokeKey, input, settings, modelDiagonal },
        transfer,
      );
      if (result.kind !== 'curve' || this.latestJob.get(strokeKey) !== token) return null;
      this.latestJob.delete(strokeKey);
      return { curve: result.curve, workerMilliseconds: result.milliseconds };
    } catch (error) {
      // A job a newer one (or a new model's surface) replaced is dropped, whatever it failed with: a queued
      // job of the previous model fails in the worker with "not loaded", which is no news to its caller.
      if (error instanceof Error && error.message === SUPERSEDED) return null;
      if (this.latestJob.get(strokeKey) !== token) return null;
      this.latestJob.delete(strokeKey);
      throw error;
    }
  }

  dispose(): void {
    this.client.dispose();
  }
}
