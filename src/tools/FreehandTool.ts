import { Vector3 } from 'three';
import type { DocOp, DrawingDocument } from '../core/document/DrawingDocument';
import type { StrokeId } from '../core/document/ids';
import type { ProjectionMode, Rgb } from '../core/document/records';
import { SampleBuffer } from '../core/document/samples';
import { STAMP_FLOATS, writeStrokeStamps } from '../core/paint/strokeStamps';
import type { PointerDevice, PointerSample } from '../input/pointer';
import type { PaintEngine } from '../scene/painting/PaintEngine';
import type { PaintSync } from '../scene/painting/PaintSync';
import { SurfaceHit } from '../scene/picking/SurfacePicker';
import { fillGap } from '../scene/projection/fillGap';
import type { SurfaceProjector } from '../scene/projection/SurfaceProjector';
import { writeSample } from '../scene/projection/writeSample';

export interface BrushSettings {
  /** sRGB 0..1. */
  color: Rgb;
  /** Brush sphere radius, model units. */
  radius: number;
  /** Projection of screen pointers (mouse, pen, touch): the ray is where the user looks and points. */
  projection: ProjectionMode;
  /**
   * Projection of XR controllers and hands, whose pointer is a tracked pen tip in space: mimicry
   * follows the surface with it (the paper). @default 'mimicry'
   */
  xrProjection?: ProjectionMode;
  /** The eraser: strokes remove paint where the brush touches instead of adding it. @default false */
  erase?: boolean;
}

/** Stamps buffered per frame before they go to the GPU (gap filling can add many). */
const FRAME_STAMPS = 4096;

/**
 * Freehand drawing: pointer samples → surface points → stroke samples → paint. One stroke per
 * press; a ray that leaves the model ends the stroke cleanly, and a new one starts where it comes
 * back while the button is still held. The per-frame path (move → project → gap fill → append →
 * stamp) allocates nothing; a stroke's sample buffer is allocated once when it starts.
 *
 * Paint is drawn live, then the finished stroke is committed to the document in one operation;
 * a cancelled stroke is repainted away from the document, so it leaves no trace.
 */
export class FreehandTool {
  private samples: SampleBuffer | null = null;
  private strokeStartMs = 0;
  private stampedUpTo = 0;
  private readonly last = new SurfaceHit();
  private readonly hit = new SurfaceHit();
  private readonly stamps = new Float32Array(FRAME_STAMPS * STAMP_FLOATS);
  private style = { color: [0, 0, 0] as Rgb, radius: 0.01, erase: false };
  private method: ProjectionMode = 'spraycan';
  private device: PointerSample['device'] = 'mouse';
  private readonly rayOrigin = new Vector3();
  private readonly rayDir = new Vector3();
  private pendingTime = 0;
  private pendingPressure = 0.5;
  /** Committed strokes, for the QA handle and tests. */
  lastStrokeId: StrokeId | null = null;
  /**
   * More changes to make with a finished stroke, in the same undo step (the eraser cuts curves with it).
   * Gets the stroke's compact samples and brush radius (model units).
   */
  finishOps: ((samples: Float64Array, radius: number) => DocOp[]) | null = null;

  constructor(
    private readonly doc: DrawingDocument,
    private readonly projector: SurfaceProjector,
    private readonly paint: PaintEngine | null,
    private readonly paintSync: PaintSync | null,
    private readonly settings: () => BrushSettings,
    private readonly requestRender: () => void,
    private readonly onRefused: (message: string) => void = (m) => console.warn(m),
  ) {}

  get isDrawing(): boolean {
    return this.samples !== null;
  }

  /** The samples of the stroke being drawn (read-only, valid until the next sample), or null. */
  get liveSamples(): SampleBuffer | null {
    return this.samples;
  }

  /** The stroke's latest surface point while drawing (the cursor sits there: with mimicry it is not under the ray). */
  get strokeHead(): SurfaceHit | null {
    return this.samples ? this.last : null;
  }

  /** On press: whether this gesture draws (the ray hits the model) rather than navigates. */
  claim(sample: PointerSample): boolean {
    return this.projector.pick(sample.ray, this.hit);
  }

  handle(sample: PointerSample): void {
    switch (sample.phase) {
      case 'down':
        this.startStroke(sample);
        break;
      case 'move':
        if (!sample.pressed) return;
        if (!this.samples) this.startStroke(sample);
        else this.continueStroke(sample);
        break;
      case 'up':
        this.finishStroke();
        break;
      case 'cancel':
        this.cancelStroke();
        break;
    }
    this.requestRender();
  }

  /** Sends this frame's new stamps to the GPU; call once per frame before rendering. */
  frame(): void {
    const paint = this.paint;
    if (!paint) return;
    const s = this.samples;
    // One batch: three's GL state is given back once, after the stamps and the composite (also on a throw).
    paint.beginBatch();
    try {
      if (s && s.length > this.stampedUpTo) {
        const layer = this.doc.activeLayerId;
        while (this.stampedUpTo < s.length) {
          const to = Math.min(s.length, this.stampedUpTo + FRAME_STAMPS);
          const n = writeStrokeStamps(s.raw, this.stampedUpTo, to, this.style, this.stamps, 0);
          paint.stamp(layer, this.stamps, n);
          this.stampedUpTo = to;
        }
      }
      // A composite waiting for its program to link needs another frame (rendering is on demand), asked for once
      // this frame has rendered: a request made while it renders is cleared when it ends.
      if (!paint.flush()) queueMicrotask(this.requestRender);
    } finally {
      paint.endBatch();
    }
  }

  private startStroke(sample: PointerSample): void {
    const settings = this.settings();
    const method = projectionFor(settings, sample.device);
    if (!this.projector.beginStroke(method, sample.ray, this.hit, sample.penTip)) return;
    this.style = { color: settings.color, radius: settings.radius, erase: settings.erase ?? false };
    this.method = method;
    this.device = sample.device;
    this.samples = new SampleBuffer(2048);
    this.strokeStartMs = sample.timeMs;
    this.stampedUpTo = 0;
    this.projector.rayToModel(sample.ray, this.rayOrigin, this.rayDir);
    writeSample(this.samples, this.hit, this.rayOrigin, this.rayDir, 0, sample.pressure, false);
    this.last.copy(this.hit);
  }

  private continueStroke(sample: PointerSample): void {
    const samples = this.samples!;
    if (!this.projector.continueStroke(sample.ray, this.hit, sample.penTip)) {
      // Off the model: end this stroke here; the next hit while pressed starts a new one.
      this.finishStroke();
      return;
    }
    const t = sample.timeMs - this.strokeStartMs;
    // Gap filling along the surface keeps fast strokes continuous (the paper: "if the distance
    // between points is greater than the brush size, connect them along the surface").
    this.projector.rayToModel(sample.ray, this.rayOrigin, this.rayDir);
    if (this.last.pointModel.distanceTo(this.hit.pointModel) > this.style.radius) {
      this.pendingTime = t;
      this.pendingPressure = sample.pressure;
      // fillGap walks in world space; the brush radius is in model units.
      const step = (this.style.radius / 2) * this.projector.worldPerModel;
      fillGap(this.projector, this.last, this.hit, step, this.emitFilled);
    }
    writeSample(samples, this.hit, this.rayOrigin, this.rayDir, t, sample.pressure, false);
    this.last.copy(this.hit);
  }

  /** Gap points carry the ray and time of the sample that ended the gap. */
  private readonly emitFilled = (hit: SurfaceHit): void => {
    if (this.samples)
      writeSample(this.samples, hit, this.rayOrigin, this.rayDir, this.pendingTime, this.pendingPressure, true);
  };

  private finishStroke(): void {
    const samples = this.samples;
    if (!samples) return;
    this.frame();
    this.samples = null;
    this.projector.endStroke();
    const id = this.doc.createId('stroke');
    this.paintSync?.markLivePainted(id);
    const recorded = samples.toArray();
    let extra: DocOp[] = [];
    try {
      extra = this.finishOps?.(recorded, this.style.radius) ?? [];
    } catch (error) {
      // The stroke itself is kept: only the extra changes are lost, and the user is told.
      this.onRefused(`The eraser could not cut the curves: ${(error as Error).message}`);
    }
    try {
      this.doc.apply([
        {
          type: 'addStroke',
          stroke: {
            id,
            layerId: this.doc.activeLayerId,
            color: this.style.color,
            radius: this.style.radius,
            projection: this.method,
            device: this.device,
            samples: recorded,
            erase: this.style.erase,
          },
        },
        ...extra,
      ]);
      this.lastStrokeId = id;
    } catch (error) {
      // The document refused the stroke (it never should): take its live paint away again.
      this.paintSync?.repaintLayer(this.doc.activeLayerId);
      this.onRefused(`The stroke could not be recorded: ${(error as Error).message}`);
    }
  }

  private cancelStroke(): void {
    if (!this.samples) return;
    this.samples = null;
    this.projector.endStroke();
    // The live paint of the cancelled stroke is not in the document: rebuild the layer without it.
    this.paintSync?.repaintLayer(this.doc.activeLayerId);
  }
}

/** The projection a stroke of `device` uses: the brush's XR method for XR input, its screen method otherwise. */
export function projectionFor(settings: BrushSettings, device: PointerDevice): ProjectionMode {
  return device === 'xr-controller' || device === 'xr-hand'
    ? (settings.xrProjection ?? 'mimicry')
    : settings.projection;
}
