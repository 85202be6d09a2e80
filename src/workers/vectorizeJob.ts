/**
 * The vectorize worker's logic, apart from the worker shell so that Node tests run it directly. The worker
 * holds the current model's surface (BVHs sent once per model) and answers jobs against it: vectorizing a
 * stroke, measuring the area a closed curve encloses (tens of ms on a big mesh: off the main thread), and the
 * drawing's metrics report (its on-surface deviation lays every freehand stroke on the surface).
 */
import { enclosedArea } from '../core/curves/measure';
import type { FollowSettings } from '../core/follow/followSettings';
import { type FollowOutcome, followStroke } from '../core/follow/followStroke';
import {
  buildMetricsReport,
  type MetricsPair,
  type MetricsReport,
  type MetricsReportOptions,
} from '../core/metrics/report';
import { type MeshLook, meshAppearance, type TriangleSource } from '../core/surface/meshAppearance';
import type { SurfaceAppearance } from '../core/surface/SurfaceAppearance';
import type { SurfaceQuery } from '../core/surface/SurfaceQuery';
import type { VectorizeSettings } from '../core/vectorize/options';
import type { StrokeInput, VectorCurve } from '../core/vectorize/types';
import { vectorizeStroke } from '../core/vectorize/vectorizeStroke';
import type { WorkerReply, WorkerRequest, WorkerScope } from './protocol';
import { TuningJobs, type TuningRequest, type TuningResult } from './tuningJobs';

export type VectorizeRequest<SurfacePayload> =
  | { kind: 'surface'; modelKey: string; payload: SurfacePayload }
  /** The model's look (colours), for Follow; sent after its surface, when first needed. */
  | { kind: 'appearance'; modelKey: string; looks: (MeshLook | null)[] }
  | {
      kind: 'vectorize';
      modelKey: string;
      /** Jobs for the same stroke supersede each other: only the newest queued one runs. */
      strokeKey: string;
      input: StrokeInput;
      settings: Partial<VectorizeSettings>;
      modelDiagonal: number;
      /** Follow the visible feature near the stroke (core/follow/): cost settings and corridor half-width (model units). */
      follow?: FollowJob | null;
    }
  | {
      kind: 'area';
      modelKey: string;
      /** Jobs for the same curve supersede each other (a dragged key point re-measures every frame). */
      curveKey: string;
      /** The closed curve's dense points, xyz stride 3 (a copy: its buffer is transferred). */
      points: Float64Array;
    }
  | {
      kind: 'metrics';
      modelKey: string;
      /** The drawing's strokes with their curves, as the export's metrics pair them (buffers transferred). */
      pairs: MetricsPair[];
      /** The report's options; the surface is the worker's own. */
      options: MetricsJobOptions;
    }
  /** Live tuning (tuningJobs.ts): a curve's per-vertex deviation, and the trade-off curve. */
  | TuningRequest;

/** {@link MetricsReportOptions} without the surface: a metrics job measures on the surface the worker holds. */
export type MetricsJobOptions = Omit<MetricsReportOptions, 'surface'>;

export interface FollowJob {
  settings: FollowSettings;
  halfWidth: number;
}

/** A closed curve's enclosed area, as {@link enclosedArea} gives it: 0 with `error` when not measurable. */
export interface AreaMeasure {
  area: number;
  error?: string;
}

export type VectorizeResult =
  | { kind: 'surface'; modelKey: string; milliseconds: number }
  | { kind: 'appearance'; modelKey: string; milliseconds: number }
  | { kind: 'curve'; strokeKey: string; curve: VectorCurve; milliseconds: number; follow?: FollowOutcome }
  | ({ kind: 'area'; curveKey: string; milliseconds: number } & AreaMeasure)
  | { kind: 'metrics'; report: MetricsReport; milliseconds: number }
  | TuningResult;

/** Thrown for a job a newer one for the same stroke or curve replaced; the client drops it silently. */
export const SUPERSEDED = 'vectorize: superseded by a newer job for the same stroke or curve';

/** The jobs a newer one can supersede: by the stroke or curve they are for. */
type SupersedableJob =
  | { kind: 'vectorize'; strokeKey: string }
  | { kind: 'area'; curveKey: string }
  // One drawing's report at a time: a newer one (the drawing changed again) replaces a queued one.
  | { kind: 'metrics' }
  | { kind: 'deviation'; curveKey: string }
  | { kind: 'tradeoff' };

/**
 * What makes two jobs interchangeable (the newer one supersedes); null for jobs that always run. The client
 * keeps its newest job per key and the worker skips queued jobs with a newer one of the same key: one rule.
 */
export function supersessionKey(request: SupersedableJob): string;
export function supersessionKey(request: SupersedableJob | { kind: 'surface' | 'appearance' }): string | null;
export function supersessionKey(request: SupersedableJob | { kind: 'surface' | 'appearance' }): string | null {
  if (request.kind === 'vectorize') return `stroke:${request.strokeKey}`;
  if (request.kind === 'area') return `area:${request.curveKey}`;
  if (request.kind === 'metrics') return 'metrics';
  if (request.kind === 'deviation') return `deviation:${request.curveKey}`;
  // One trade-off curve at a time: the newest settings' replaces a queued one.
  if (request.kind === 'tradeoff') return 'tradeoff';
  return null;
}

/** An {@link AreaMeasure} of `area` and `error`, without an `error` key when there is none. */
export function areaMeasure({ area, error }: AreaMeasure): AreaMeasure {
  return error === undefined ? { area } : { area, error };
}

export class VectorizeService<SurfacePayload> {
  private modelKey = '';
  private surface: SurfaceQuery | null = null;
  private appearance: SurfaceAppearance | null = null;
  private readonly tuning = new TuningJobs();

  /** @param openSurface a mesh surface (BvhSurfaceQuery) also gives its triangles, which an appearance needs. */
  constructor(
    private readonly openSurface: (payload: SurfacePayload) => SurfaceQuery | (SurfaceQuery & TriangleSource),
  ) {}

  handle(request: VectorizeRequest<SurfacePayload>): { result: VectorizeResult; transfer: Transferable[] } {
    const started = performance.now();
    const milliseconds = () => performance.now() - started;
    if (request.kind === 'surface') {
      // One model at a time: the previous model's BVHs are released.
      this.surface = null;
      this.appearance = null;
      this.surface = this.openSurface(request.payload);
      this.modelKey = request.modelKey;
      return { result: { kind: 'surface', modelKey: request.modelKey, milliseconds: milliseconds() }, transfer: [] };
    }
    const surface = this.surfaceOf(request.modelKey);
    if (request.kind === 'appearance') {
      if (!('triangle' in surface))
        throw new Error('vectorize: this surface has no triangles to read a look from (analytic surface)');
      this.appearance = meshAppearance(surface as SurfaceQuery & TriangleSource, request.looks);
      return { result: { kind: 'appearance', modelKey: request.modelKey, milliseconds: milliseconds() }, transfer: [] };
    }
    if (request.kind === 'area') {
      const measured = areaMeasure(enclosedArea(request.points, surface));
      return {
        result: { kind: 'area', curveKey: request.curveKey, ...measured, milliseconds: milliseconds() },
        transfer: [],
      };
    }
    if (request.kind === 'deviation' || request.kind === 'tradeoff')
      return this.tuning.handle(request, surface, milliseconds);
    if (request.kind === 'metrics') {
      const report = buildMetricsReport(request.pairs, { ...request.options, surface });
      return { result: { kind: 'metrics', report, milliseconds: milliseconds() }, transfer: [] };
    }
    if (request.follow) {
      const { settings, halfWidth } = request.follow;
      const context = { settings, halfWidth, appearance: this.appearance };
      const { curve, outcome } = followStroke(request.input, surface, request.settings, request.modelDiagonal, context);
      return {
        result: { kind: 'curve', strokeKey: request.strokeKey, curve, milliseconds: milliseconds(), follow: outcome },
        transfer: [curve.keys.buffer, curve.curve.buffer],
      };
    }
    const curve = vectorizeStroke(request.input, surface, request.settings, request.modelDiagonal);
    return {
      result: { kind: 'curve', strokeKey: request.strokeKey, curve, milliseconds: milliseconds() },
      transfer: [curve.keys.buffer, curve.curve.buffer],
    };
  }

  private surfaceOf(modelKey: string): SurfaceQuery {
    if (!this.surface || modelKey !== this.modelKey)
      throw new Error(`vectorize: the surface of "${modelKey}" is not loaded in the worker`);
    return this.surface;
  }
}

/**
 * The worker's job loop. Jobs queue up while one runs; before running a job we look ahead, so that of
 * several queued jobs for the same stroke or curve (a key point dragged, redone every frame) only the
 * newest runs; the others are answered with {@link SUPERSEDED}.
 */
export function serveVectorizeJobs<SurfacePayload>(
  scope: WorkerScope,
  service: VectorizeService<SurfacePayload>,
): void {
  type Job = WorkerRequest<VectorizeRequest<SurfacePayload>>;
  const queue: Job[] = [];
  let draining = false;

  const drain = (): void => {
    const job = queue.shift();
    if (!job) {
      draining = false;
      return;
    }
    const { jobId, request } = job;
    try {
      const key = supersessionKey(request);
      if (key !== null && queue.some((later) => supersessionKey(later.request) === key)) throw new Error(SUPERSEDED);
      const { result, transfer } = service.handle(request);
      scope.postMessage({ jobId, kind: 'done', result } satisfies WorkerReply<VectorizeResult>, transfer);
    } catch (error) {
      const message = error instanceof Error ? error.message : String(error);
      scope.postMessage({ jobId, kind: 'error', message } satisfies WorkerReply<VectorizeResult>);
    }
    // Yield between jobs so newly arrived messages join the queue before the next look-ahead.
    setTimeout(drain, 0);
  };

  scope.onmessage = (event: MessageEvent<Job>) => {
    queue.push(event.data);
    if (!draining) {
      draining = true;
      setTimeout(drain, 0);
    }
  };
}
