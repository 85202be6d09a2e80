import { Color, type Group } from 'three';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { LineSegments2 } from 'three/addons/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/addons/lines/LineSegmentsGeometry.js';
import type { CurveId, LayerId } from '../../core/document/ids';
import type { CurveRecord } from '../../core/document/records';

/**
 * Curves per merged line: small enough that an edit, a hover or a removal rebuilds only a few hundred curves'
 * segments, big enough that 5,000 curves are a few dozen draw calls rather than 5,000.
 */
export const CURVES_PER_BATCH = 256;
/**
 * Segments written per task before the rest waits for the next one: a whole drawing vectorized at once
 * (thousands of curves) fills its batches over several tasks, so that no single task stalls the page.
 */
export const SEGMENTS_PER_SLICE = 60_000;

/** What a batch needs of a curve's view: its record and whether it is drawn in its batch now. */
export interface BatchedCurve {
  record: CurveRecord;
  /** Shown (curve visible, not hidden, not under an overlay or the eraser preview); its layer is the batch's. */
  inBatch: boolean;
}

/** Where a curve's segments are in a batch's geometry (for tests and picking by segment). */
export interface BatchRange {
  id: CurveId;
  firstSegment: number;
  segments: number;
}

const SCRATCH_COLOR = new Color();

/**
 * The plain curves of one layer at one drawn width as ONE LineSegments2 with per-vertex colours: one draw call
 * instead of one per curve. Rebuilt whole (new geometry, the old one disposed: replacing attributes of a live
 * geometry would leave their GPU buffers behind) when a member changes, by {@link CurveBatches}.
 */
export class CurveBatch {
  readonly members = new Set<CurveId>();
  readonly material: LineMaterial;
  line: LineSegments2 | null = null;
  ranges: BatchRange[] = [];

  constructor(
    readonly key: string,
    readonly layerId: LayerId,
    readonly width: number,
  ) {
    this.material = new LineMaterial({ color: 0xffffff, linewidth: width, vertexColors: true, worldUnits: false });
  }

  /** Segments a rebuild would write now. */
  segmentCount(views: ReadonlyMap<CurveId, BatchedCurve>): number {
    let n = 0;
    for (const id of this.members) {
      const view = views.get(id);
      if (view?.inBatch) n += Math.max(0, view.record.points.length / 3 - 1);
    }
    return n;
  }

  rebuild(views: ReadonlyMap<CurveId, BatchedCurve>, origin: readonly [number, number, number], group: Group): number {
    const total = this.segmentCount(views);
    this.disposeLine();
    this.ranges = [];
    if (total === 0) return 0;
    const positions = new Float32Array(total * 6);
    const colors = new Float32Array(total * 6);
    const [ox, oy, oz] = origin;
    let s = 0;
    for (const id of this.members) {
      const view = views.get(id);
      if (!view?.inBatch) continue;
      const { points, color } = view.record;
      const n = points.length / 3;
      if (n < 2) continue;
      // sRGB → linear once per curve (three's colour management treats attributes as linear).
      SCRATCH_COLOR.setRGB(color[0], color[1], color[2], 'srgb');
      const { r, g, b } = SCRATCH_COLOR;
      this.ranges.push({ id, firstSegment: s, segments: n - 1 });
      for (let i = 0; i < n - 1; i++, s++) {
        const o = s * 6;
        const p = i * 3;
        positions[o] = points[p] - ox;
        positions[o + 1] = points[p + 1] - oy;
        positions[o + 2] = points[p + 2] - oz;
        positions[o + 3] = points[p + 3] - ox;
        positions[o + 4] = points[p + 4] - oy;
        positions[o + 5] = points[p + 5] - oz;
        colors[o] = r;
        colors[o + 1] = g;
        colors[o + 2] = b;
        colors[o + 3] = r;
        colors[o + 4] = g;
        colors[o + 5] = b;
      }
    }
    const geometry = new LineSegmentsGeometry();
    geometry.setPositions(positions);
    geometry.setColors(colors);
    this.line = new LineSegments2(geometry, this.material);
    this.line.renderOrder = 1;
    this.line.name = `curves:${this.key}`;
    this.line.userData.ranges = this.ranges;
    group.add(this.line);
    return total;
  }

  disposeLine(): void {
    if (!this.line) return;
    this.line.removeFromParent();
    this.line.geometry.dispose();
    this.line = null;
  }

  dispose(): void {
    this.disposeLine();
    this.material.dispose();
  }
}

/**
 * The batches of a drawing's curves, keyed by layer and drawn width (a layer's visibility is its batches'
 * `visible`, no rebuild), each at most {@link CURVES_PER_BATCH} curves. Changes mark batches dirty; they are
 * rebuilt together after the current task (a microtask: every change of a burst, e.g. 5,000 curves added or
 * restyled, costs one rebuild, and still before the next frame renders), at most {@link SEGMENTS_PER_SLICE}
 * segments per task, the rest in the following tasks, each ending with a render request.
 */
export class CurveBatches {
  private readonly byKey = new Map<string, CurveBatch[]>();
  private readonly dirty = new Set<CurveBatch>();
  private scheduled = false;
  private disposed = false;
  /** Slices run since construction (tests check that big arrivals are spread over several). */
  slices = 0;

  constructor(
    private readonly views: ReadonlyMap<CurveId, BatchedCurve>,
    private readonly origin: readonly [number, number, number],
    private readonly group: Group,
    private readonly configure: (material: LineMaterial) => void,
    private readonly requestRender: () => void,
    private readonly layerShown: (id: LayerId) => boolean,
  ) {}

  /** A batch of this layer and width with room for one more curve (a new one when all are full). */
  batchFor(layerId: LayerId, width: number): CurveBatch {
    const key = `${layerId}|${width}`;
    let list = this.byKey.get(key);
    if (!list) {
      list = [];
      this.byKey.set(key, list);
    }
    let batch = list.find((b) => b.members.size < CURVES_PER_BATCH);
    if (!batch) {
      batch = new CurveBatch(`${key}|${list.length}`, layerId, width);
      this.configure(batch.material);
      list.push(batch);
    }
    return batch;
  }

  add(batch: CurveBatch, id: CurveId): void {
    batch.members.add(id);
    this.markDirty(batch);
  }

  remove(batch: CurveBatch, id: CurveId): void {
    batch.members.delete(id);
    if (batch.members.size > 0) {
      this.markDirty(batch);
      return;
    }
    // An empty batch goes at once: a full one takes its place for new curves.
    const key = `${batch.layerId}|${batch.width}`;
    const list = this.byKey.get(key);
    if (list) {
      list.splice(list.indexOf(batch), 1);
      if (list.length === 0) this.byKey.delete(key);
    }
    this.dirty.delete(batch);
    batch.dispose();
    this.requestRender();
  }

  markDirty(batch: CurveBatch): void {
    this.dirty.add(batch);
    if (this.scheduled || this.disposed) return;
    this.scheduled = true;
    queueMicrotask(() => this.slice());
  }

  /** Shows each batch with its layer. */
  refreshLayers(): void {
    for (const batch of this.all()) if (batch.line) batch.line.visible = this.layerShown(batch.layerId);
  }

  /** Every batch (for the resolution and tests). */
  *all(): IterableIterator<CurveBatch> {
    for (const list of this.byKey.values()) yield* list;
  }

  /** Whether batches wait for a rebuild. */
  get pending(): boolean {
    return this.dirty.size > 0;
  }

  /** Rebuilds every dirty batch now (tests, and before anything that must see the final geometry). */
  flush(): void {
    while (this.dirty.size > 0 && !this.disposed) this.rebuildSome(Number.POSITIVE_INFINITY);
  }

  dispose(): void {
    this.disposed = true;
    for (const batch of this.all()) batch.dispose();
    this.byKey.clear();
    this.dirty.clear();
  }

  private slice(): void {
    this.scheduled = false;
    if (this.disposed || this.dirty.size === 0) return;
    this.slices++;
    this.rebuildSome(SEGMENTS_PER_SLICE);
    if (this.dirty.size > 0) {
      this.scheduled = true;
      // A task, not an animation frame: window frames stop in an immersive XR session.
      setTimeout(() => this.slice(), 0);
    }
  }

  /** Rebuilds dirty batches until `budget` segments are written (at least one batch). */
  private rebuildSome(budget: number): void {
    let written = 0;
    for (const batch of this.dirty) {
      if (written > 0 && written + batch.segmentCount(this.views) > budget) break;
      this.dirty.delete(batch);
      written += batch.rebuild(this.views, this.origin, this.group);
      if (batch.line) batch.line.visible = this.layerShown(batch.layerId);
      if (written >= budget) break;
    }
    this.requestRender();
  }
}
