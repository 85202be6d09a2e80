import { coordinateDecimals } from '../core/csv/numberFormat';
import type { StrokeId } from '../core/document/ids';
import { SAMPLE_STRIDE } from '../core/document/samples';
import type { FollowSettings } from '../core/follow/followSettings';
import type { MetricsPair, MetricsReport } from '../core/metrics/report';
import type { TradeoffPoint } from '../core/metrics/tradeoff';
import { boundsDiagonal } from '../core/model/inspectMesh';
import type { VectorizeSettings } from '../core/vectorize/options';
import { strokeInputFromSamples } from '../core/vectorize/strokeInput';
import type { VectorCurve } from '../core/vectorize/types';
import { resolveSettings } from '../core/vectorize/vectorizeStroke';
import type { LoadedModel } from '../scene/loading/loadModel';
import { type SerializedSurfaces, serializeSurfaces, surfaceEntriesOf } from '../scene/surface/BvhSurfaceQuery';
import { looksForTransfer } from '../scene/surface/meshLooks';
import { type AreaOutcome, VectorizeClient, type VectorizeOutcome } from '../workers/VectorizeClient';
import type { MetricsJobOptions } from '../workers/vectorizeJob';
import type { AppShell } from './AppShell';
import type { DrawingController } from './DrawingController';
import type { FollowSupport } from './FollowSupport';

/** The model whose surface the worker holds (or is receiving). */
interface SurfaceState {
  model: LoadedModel;
  /** Unique per load: reloading the same file makes a new key (its BVH is a new one). */
  key: string;
  diagonal: number;
  /** The worker acknowledged this surface. */
  ready: boolean;
  /** The worker has (or is receiving) this surface; false after a failure or a crash, resent on the next job. */
  sent: boolean;
  /** The worker has (or is receiving) the model's look, for Follow. */
  lookSent: boolean;
}

function createVectorizeWorker(): Worker {
  return new Worker(new URL('../workers/vectorize.worker.ts', import.meta.url), { type: 'module' });
}

/**
 * Vectorizes recorded strokes in the vectorize worker, against the current model's surface (sent to the
 * worker once per load). Read-only towards the document: it copies a stroke's samples and never changes
 * a record, so a failed or crashed vectorization cannot lose anything drawn. Jobs for the same stroke
 * supersede each other (the older resolves null), as does loading another model.
 */
export class VectorizeController {
  private readonly client: VectorizeClient<SerializedSurfaces>;
  private surface: SurfaceState | null = null;
  private loads = 0;

  constructor(
    private readonly drawing: DrawingController,
    private readonly shell: AppShell,
    createWorker: () => Worker = createVectorizeWorker,
    private readonly follow: FollowSupport = drawing.follow,
    private readonly worldPerModel: () => number = () => drawing.session?.projector.worldPerModel ?? 1,
  ) {
    this.client = new VectorizeClient(createWorker);
  }

  /** Whether the worker holds the current model's surface. */
  get ready(): boolean {
    return this.surface?.ready ?? false;
  }

  /** Call when a model became current (after the drawing controller switched to it). Never throws. */
  setModel(model: LoadedModel): void {
    this.surface = {
      model,
      key: `${++this.loads}:${model.sourceLabel}`,
      diagonal: boundsDiagonal(model.bounds),
      ready: false,
      sent: false,
      lookSent: false,
    };
    this.sendSurface(this.surface);
  }

  /**
   * The stroke of the current drawing as a vector curve, model space. Resolves null when a newer job for
   * the same stroke (or another model) replaced this one. Rejects with an Error naming the stroke when
   * there is no model, no such stroke, a bad setting, or the worker failed (also shown in the message area).
   */
  async vectorizeStroke(strokeId: string, settings: Partial<VectorizeSettings> = {}): Promise<VectorCurve | null> {
    return (await this.vectorizeStrokeTimed(strokeId, settings))?.curve ?? null;
  }

  /**
   * {@link vectorizeStroke} with the worker's milliseconds for the job; with `follow`, the curve follows the
   * visible feature near the stroke, and the outcome says whether it did.
   */
  vectorizeStrokeTimed(
    strokeId: string,
    settings: Partial<VectorizeSettings> = {},
    follow: FollowSettings | null = null,
  ): Promise<VectorizeOutcome> {
    const fail = (why: string) => Promise.reject(new Error(`Cannot vectorize stroke "${strokeId}": ${why}`));
    const surface = this.surface;
    const session = this.drawing.session;
    if (!surface || !session) return fail('no model is loaded.');
    if (session.model !== surface.model) return fail('the model is still being prepared.');
    const stroke = session.doc.getStroke(strokeId as StrokeId);
    if (!stroke) return fail('there is no such stroke in the current drawing.');
    if (stroke.samples.length < SAMPLE_STRIDE) return fail('the stroke has no samples.');
    try {
      resolveSettings(settings);
    } catch (error) {
      return fail((error as Error).message);
    }
    if (!surface.sent) this.sendSurface(surface);
    if (follow && !surface.lookSent) this.sendLook(surface);
    // A copy of the samples (its buffers are transferred to the worker; the document keeps its own).
    const input = strokeInputFromSamples(stroke.samples);
    const followJob = follow ? this.followJob(follow, surface) : null;
    // Keyed per model, so that a job of the previous model never stands in for one of this model.
    const job = this.client.vectorize(
      `${surface.key}/${strokeId}`,
      input,
      { ...settings },
      surface.diagonal,
      followJob,
    );
    return job.catch((error: unknown) => {
      const text = error instanceof Error ? error.message : String(error);
      this.forgetLostSurface(surface, error);
      const message = `Vectorizing stroke "${strokeId}" failed: ${sentence(text)} Nothing drawn was changed.`;
      this.shell.showMessage('error', message);
      console.warn(message);
      throw new Error(message);
    });
  }

  /**
   * The area the closed curve `curveId` of the current drawing encloses, measured in the worker on a copy
   * of `points`. Resolves null when a newer job for the same curve (or another model) replaced this one.
   * Rejects when the worker cannot measure (no surface, a crash): the caller measures on the main thread.
   */
  measureArea(curveId: string, points: Float64Array): Promise<AreaOutcome> {
    const surface = this.surface;
    if (!surface || this.drawing.session?.model !== surface.model)
      return Promise.reject(new Error('Vectorize worker: the current model is not in the worker.'));
    if (!surface.sent) this.sendSurface(surface);
    return this.client.measureArea(`${surface.key}/${curveId}`, points).catch((error: unknown) => {
      this.forgetLostSurface(surface, error);
      throw error;
    });
  }

  /**
   * The metrics report of `pairs` of the current drawing (built with `metricsPairsOfDocument`; their buffers are
   * transferred), measured in the worker on its surface: the figures of metrics.json in the export ZIP (and of
   * `draw2vector metrics --model` on the exported CSV). Resolves null when a newer report request (or another
   * model) replaced this one. Rejects with an Error when there is no model or the worker failed; nothing is shown
   * (the caller says it where it asked).
   */
  metricsReport(pairs: MetricsPair[], options: MetricsJobOptions): Promise<MetricsReport | null> {
    const surface = this.surface;
    if (!surface || this.drawing.session?.model !== surface.model)
      return Promise.reject(new Error('no model is loaded in the vectorize worker yet.'));
    if (!surface.sent) this.sendSurface(surface);
    return this.client.metricsReport(pairs, options).catch((error: unknown) => {
      this.forgetLostSurface(surface, error);
      throw error;
    });
  }

  /**
   * Live tuning: each vertex of `points` (a curve of the stroke, or a preview of one; left untouched) → its
   * distance from the stroke laid on the surface, in the worker. Resolves null when a newer job for the same
   * `curveKey` replaced it; rejects when there is no model or stroke, or the worker failed.
   */
  pointDistances(
    curveKey: string,
    strokeId: string,
    points: Float64Array,
    closed: boolean,
  ): Promise<Float64Array | null> {
    const surface = this.surface;
    const stroke = this.drawing.session?.doc.getStroke(strokeId as StrokeId);
    if (!surface || this.drawing.session?.model !== surface.model || !stroke)
      return Promise.reject(new Error(`Cannot measure against stroke "${strokeId}": no model or no such stroke.`));
    if (!surface.sent) this.sendSurface(surface);
    const { points: freehand, rayDirections } = strokeInputFromSamples(stroke.samples);
    const strokeKey = `${surface.key}/${strokeId}`;
    const job = this.client.pointDistances(
      `${surface.key}/${curveKey}`,
      strokeKey,
      { points: freehand, rayDirections },
      points.slice(),
      closed,
      surface.diagonal,
    );
    return job.catch((error: unknown) => {
      this.forgetLostSurface(surface, error);
      throw error;
    });
  }

  /** Live tuning: the trade-off curve of the strokes over `tolerances` (fractions of D), in the worker. */
  tradeoff(
    strokeIds: readonly string[],
    settings: Partial<VectorizeSettings>,
    tolerances: number[],
  ): Promise<TradeoffPoint[] | null> {
    const surface = this.surface;
    const session = this.drawing.session;
    if (!surface || session?.model !== surface.model)
      return Promise.reject(new Error('Trade-off: the current model is not in the vectorize worker yet.'));
    if (!surface.sent) this.sendSurface(surface);
    const strokes = strokeIds.flatMap((id) => {
      const stroke = session.doc.getStroke(id as StrokeId);
      if (!stroke || stroke.samples.length < SAMPLE_STRIDE) return [];
      return [{ strokeKey: `${surface.key}/${id}`, id, input: strokeInputFromSamples(stroke.samples) }];
    });
    const decimals = coordinateDecimals(surface.diagonal);
    const job = this.client.tradeoff(strokes, { ...settings }, tolerances, surface.diagonal, decimals);
    return job.catch((error: unknown) => {
      this.forgetLostSurface(surface, error);
      throw error;
    });
  }

  dispose(): void {
    this.client.dispose();
    this.surface = null;
  }

  /**
   * Copies the model's BVHs and positions into the worker (transferred). The copy costs a few ms at 1M
   * triangles on the main thread: done once per load, and again only after the worker lost it.
   */
  private sendSurface(surface: SurfaceState): void {
    surface.sent = true;
    let serialized: ReturnType<typeof serializeSurfaces>;
    try {
      serialized = serializeSurfaces(surfaceEntriesOf(surface.model));
    } catch (error) {
      surface.sent = false;
      this.reportSurfaceFailure(surface, error);
      return;
    }
    this.client.setSurface(surface.key, serialized.payload, serialized.transfer).then(
      () => {
        if (this.surface === surface && surface.sent) surface.ready = true;
      },
      (error: unknown) => {
        if (this.surface !== surface) return;
        surface.sent = false;
        this.reportSurfaceFailure(surface, error);
      },
    );
  }

  /** The model's look into the worker (copies: the main thread keeps its own for live editing). */
  private sendLook(surface: SurfaceState): void {
    surface.lookSent = true;
    // The look falls back to vertex colours by itself when textures cannot be read (FollowSupport says so).
    const { looks, transfer } = looksForTransfer(this.follow.looksOf(surface.model));
    void this.client.setAppearance(looks, transfer).catch((error: unknown) => {
      if (this.surface !== surface) return;
      surface.lookSent = false;
      // A crash while receiving it lost the surface too: the next job resends both.
      this.forgetLostSurface(surface, error);
      console.warn('Vectorizer: the model look could not be sent', error);
    });
  }

  private followJob(settings: FollowSettings, surface: SurfaceState) {
    return this.follow.job(settings, surface.diagonal, this.worldPerModel());
  }

  /** After a failed job: when the worker lost the surface (a crash restarts it empty), the next job resends it. */
  private forgetLostSurface(surface: SurfaceState, error: unknown): void {
    const text = error instanceof Error ? error.message : String(error);
    if (this.surface !== surface || !/crashed|is not loaded in the worker/.test(text)) return;
    surface.ready = false;
    surface.sent = false;
    surface.lookSent = false;
  }

  private reportSurfaceFailure(surface: SurfaceState, error: unknown): void {
    const text = error instanceof Error ? error.message : String(error);
    const message = `Vectorizer: the surface of ${surface.model.name} could not be prepared: ${sentence(text)} Drawing is not affected.`;
    this.shell.showMessage('error', message);
    console.warn(message);
  }
}

/** Ends a message with a full stop, so that another sentence can follow it. */
function sentence(text: string): string {
  return /[.!?]$/.test(text.trim()) ? text.trim() : `${text.trim()}.`;
}
