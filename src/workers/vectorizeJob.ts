/**
 * The vectorize worker's logic, apart from the worker shell so that Node tests run it directly. The worker
 * holds the current model's surface (BVHs sent once per model) and answers vectorize jobs against it.
 */
import type { SurfaceQuery } from '../core/surface/SurfaceQuery';
import type { VectorizeSettings } from '../core/vectorize/options';
import type { StrokeInput, VectorCurve } from '../core/vectorize/types';
import { vectorizeStroke } from '../core/vectorize/vectorizeStroke';

export type VectorizeRequest<SurfacePayload> =
  | { kind: 'surface'; modelKey: string; payload: SurfacePayload }
  | {
      kind: 'vectorize';
      modelKey: string;
      /** Jobs for the same stroke supersede each other: only the newest queued one runs. */
      strokeKey: string;
      input: StrokeInput;
      settings: Partial<VectorizeSettings>;
      modelDiagonal: number;
    };

export type VectorizeResult =
  | { kind: 'surface'; modelKey: string; milliseconds: number }
  | { kind: 'curve'; strokeKey: string; curve: VectorCurve; milliseconds: number };

/** Thrown for a job a newer one for the same stroke replaced; the client drops it silently. */
export const SUPERSEDED = 'vectorize: superseded by a newer job for the same stroke';

export class VectorizeService<SurfacePayload> {
  private modelKey = '';
  private surface: SurfaceQuery | null = null;

  constructor(private readonly openSurface: (payload: SurfacePayload) => SurfaceQuery) {}

  handle(request: VectorizeRequest<SurfacePayload>): { result: VectorizeResult; transfer: Transferable[] } {
    const started = performance.now();
    if (request.kind === 'surface') {
      // One model at a time: the previous model's BVHs are released.
      this.surface = null;
      this.surface = this.openSurface(request.payload);
      this.modelKey = request.modelKey;
      return {
        result: { kind: 'surface', modelKey: request.modelKey, milliseconds: performance.now() - started },
        transfer: [],
      };
    }
    if (!this.surface || request.modelKey !== this.modelKey) {
      throw new Error(`vectorize: the surface of "${request.modelKey}" is not loaded in the worker`);
    }
    const curve = vectorizeStroke(request.input, this.surface, request.settings, request.modelDiagonal);
    return {
      result: { kind: 'curve', strokeKey: request.strokeKey, curve, milliseconds: performance.now() - started },
      transfer: [curve.keys.buffer, curve.curve.buffer],
    };
  }
}
