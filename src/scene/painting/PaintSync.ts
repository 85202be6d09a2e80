import type { DrawingDocument } from '../../core/document/DrawingDocument';
import type { DocumentDiff } from '../../core/document/diff';
import type { LayerId, StrokeId } from '../../core/document/ids';
import type { StrokeRecord } from '../../core/document/records';
import { SAMPLE_STRIDE } from '../../core/document/samples';
import { STAMP_FLOATS, writeStrokeStamps } from '../../core/paint/strokeStamps';
import { phaseTimes } from '../../core/perf/phaseTimes';
import { yieldToFrame } from '../scheduling';
import type { LayerSnapshot, PaintEngine } from './PaintEngine';
import { STAMPS_PER_DRAW } from './RawStampPass';

/**
 * Stamps per replay batch (one PaintEngine.stamp call): one draw's worth, as a live frame submits them. Each call
 * draws the triangles in its stamps' box; batches of a whole stroke (512 stamps) made each of their draws rasterize
 * every triangle under the stroke's full extent: the 1 M-point long session took 24 s to replay on the 1 M rock.
 */
const REPLAY_BATCH = STAMPS_PER_DRAW;
/** A checkpoint of a layer is taken every this many strokes added to it. */
export const CHECKPOINT_EVERY = 16;
/** Checkpoints kept per layer (each costs one layer of GPU memory). */
export const CHECKPOINTS_PER_LAYER = 2;

/**
 * A change that replays at least this many strokes (an opened session, a restored autosave) is replayed in slices
 * across tasks; smaller ones (an undo, a removal) stay immediate, so the paint is exact when the change returns.
 */
export const SLICED_REPLAY_MIN_STROKES = 200;
/** Main-thread milliseconds of stamping per slice (one slice per frame), before it yields to input and rendering. */
export const REPLAY_SLICE_MS = 10;

export interface PaintSyncOptions {
  /** See {@link SLICED_REPLAY_MIN_STROKES}. */
  slicedFrom?: number;
  /** See {@link REPLAY_SLICE_MS}; each slice paints at least one stroke. */
  sliceMs?: number;
  /**
   * Whether the GPU has caught up with everything submitted (a GpuIdleProbe): the replay finishes its programs'
   * links only then (see PaintEngine.prepareReplay). @default always
   */
  gpuIdle?: () => boolean;
  /** Ends the current task between slices (default: after the next frame, so that the layers show as they fill). */
  yieldBetweenSlices?: () => Promise<void>;
}

/** A layer being rebuilt in slices: `strokes` are the layer's strokes as the document holds them now. */
interface LayerReplay {
  strokes: readonly StrokeRecord[];
  /** Strokes restored from a checkpoint (not replayed). */
  from: number;
  next: number;
}

interface Checkpoint {
  /** The layer's strokes, in order, that the snapshot holds. */
  strokeIds: StrokeId[];
  snapshot: LayerSnapshot;
}

/**
 * Keeps the GPU paint equal to the document: paint is derived from strokes. Strokes the freehand
 * tool painted live are only recorded; any other change (undo, redo, a loaded session, removed
 * strokes, cleared layers) repaints the layers it touched by replaying their strokes, through
 * the same stamp function the live tool uses, so the result is identical.
 *
 * So that a rebuild does not grow with the document, every {@link CHECKPOINT_EVERY} strokes a
 * layer's paint is copied on the GPU (the last {@link CHECKPOINTS_PER_LAYER} copies are kept): a
 * rebuild restores the newest checkpoint whose strokes are still the layer's first strokes, in
 * order, and replays only the strokes after it. Undoing recent strokes therefore replays at most
 * about CHECKPOINT_EVERY × CHECKPOINTS_PER_LAYER strokes, whatever the size of the document.
 */
export class PaintSync {
  private readonly livePainted = new Set<StrokeId>();
  private readonly checkpoints = new Map<LayerId, Checkpoint[]>();
  private readonly sinceCheckpoint = new Map<LayerId, number>();
  /** Strokes replayed by the last rebuild (tests and the QA handle read it). */
  lastReplayCount = 0;
  /**
   * The last change that rebuilt layers (a loaded session or autosave, an undo, a removal): layers rebuilt, strokes
   * replayed and the milliseconds this thread spent submitting them (the GPU finishes later). For the QA handle.
   */
  lastRebuild: { layers: number; strokes: number; ms: number } | null = null;
  private readonly replay = new Float32Array(REPLAY_BATCH * STAMP_FLOATS);
  private readonly unsubscribe: () => void;
  repaintCount = 0;
  /**
   * Called after each slice of a sliced replay with the strokes replayed so far and the total, and once with
   * `null` when no replay is left (the UI shows progress and renders the layers as they fill).
   */
  onReplayProgress: ((done: number, total: number) => void) | null = null;
  private readonly replays = new Map<LayerId, LayerReplay>();
  private replayLoop: Promise<void> | null = null;
  /** Strokes replayed and layers finished by the sliced replay under way, and its main-thread ms so far. */
  private sliced = { strokes: 0, layers: 0, ms: 0 };
  private disposed = false;
  private readonly slicedFrom: number;
  private readonly sliceMs: number;
  private readonly gpuIdle: () => boolean;
  private readonly yieldBetweenSlices: () => Promise<void>;

  constructor(
    private readonly doc: DrawingDocument,
    private readonly engine: PaintEngine,
    options: PaintSyncOptions = {},
  ) {
    this.slicedFrom = options.slicedFrom ?? SLICED_REPLAY_MIN_STROKES;
    this.sliceMs = options.sliceMs ?? REPLAY_SLICE_MS;
    this.yieldBetweenSlices = options.yieldBetweenSlices ?? yieldToFrame;
    this.gpuIdle = options.gpuIdle ?? (() => true);
    this.unsubscribe = doc.subscribe((diff) => this.onChange(diff));
    this.syncLayers();
    this.repaintLayers(doc.getLayers().map((l) => l.id));
  }

  /** The tool calls this before committing a stroke it has already painted. */
  markLivePainted(id: StrokeId): void {
    this.livePainted.add(id);
  }

  /** Rebuilds a layer on the GPU from the document (from its newest valid checkpoint), at once. */
  repaintLayer(layerId: LayerId): void {
    // An immediate rebuild supersedes a sliced one of the same layer.
    this.replays.delete(layerId);
    const replay = this.planReplay(layerId);
    for (let i = replay.from; i < replay.strokes.length; i++) this.paintStroke(replay.strokes[i]);
    this.finishReplay(layerId, replay);
  }

  /**
   * After the WebGL context came back: every GPU texture is gone, checkpoints included, so they are dropped
   * and every layer is replayed from the document.
   */
  repaintAll(): void {
    for (const layerId of [...this.checkpoints.keys()]) this.dropCheckpoints(layerId);
    this.repaintLayers(this.doc.getLayers().map((l) => l.id));
  }

  /** Whether a sliced replay is under way: the paint does not show the whole document yet. */
  get replaying(): boolean {
    return this.replays.size > 0;
  }

  /** Strokes the sliced replay under way has still to paint (0 when none runs). */
  get replayPending(): number {
    let pending = 0;
    for (const r of this.replays.values()) pending += r.strokes.length - r.next;
    return pending;
  }

  /** Resolves once no sliced replay is left (at once when none runs). */
  whenReplayed(): Promise<void> {
    return this.replayLoop ?? Promise.resolve();
  }

  /** GPU bytes held by checkpoints. */
  get checkpointBytes(): number {
    let bytes = 0;
    for (const list of this.checkpoints.values()) for (const c of list) bytes += this.engine.snapshotBytes(c.snapshot);
    return bytes;
  }

  dispose(): void {
    this.disposed = true;
    this.replays.clear();
    this.unsubscribe();
    for (const list of this.checkpoints.values()) for (const c of list) this.engine.disposeSnapshot(c.snapshot);
    this.checkpoints.clear();
  }

  /** Restores the layer's newest valid checkpoint (or clears it): what is left to replay is from `from` on. */
  private planReplay(layerId: LayerId): LayerReplay {
    const strokes = this.doc.getStrokes(layerId);
    const checkpoint = this.newestValidCheckpoint(layerId, strokes);
    let from = 0;
    if (checkpoint) {
      this.engine.restoreLayer(layerId, checkpoint.snapshot);
      from = checkpoint.strokeIds.length;
    } else {
      this.engine.clearLayer(layerId);
    }
    return { strokes, from, next: from };
  }

  /** Called once a layer's paint holds all of `replay.strokes`. */
  private finishReplay(layerId: LayerId, replay: LayerReplay): void {
    const replayed = replay.strokes.length - replay.from;
    this.lastReplayCount = replayed;
    this.sinceCheckpoint.set(layerId, replayed);
    // A long replay (an opened session, a restored autosave) is kept as a checkpoint at once: otherwise the
    // first undo after it would replay the whole layer again, until CHECKPOINT_EVERY new strokes made one.
    if (replayed >= CHECKPOINT_EVERY) this.takeCheckpoint(layerId, replay.strokes);
    this.repaintCount++;
  }

  /**
   * Rebuilds layers: at once when the replay is short, else in slices (a layer already being sliced restarts from
   * its newest valid checkpoint, so that it replays the document as it is now).
   */
  private repaintLayers(layerIds: Iterable<LayerId>): void {
    const started = phaseTimes.start('replayPlan');
    try {
      this.planRepaint(layerIds, started);
    } finally {
      phaseTimes.end('replayPlan', started);
    }
  }

  private planRepaint(layerIds: Iterable<LayerId>, started: number): void {
    const plans = new Map<LayerId, LayerReplay>();
    let toReplay = 0;
    for (const id of layerIds) {
      if (!this.doc.getLayer(id)) continue;
      this.replays.delete(id);
      const plan = this.planReplay(id);
      plans.set(id, plan);
      toReplay += plan.strokes.length - plan.from;
    }
    if (plans.size === 0) return;
    if (toReplay < this.slicedFrom) {
      let strokes = 0;
      for (const [id, plan] of plans) {
        for (let i = plan.from; i < plan.strokes.length; i++) this.paintStroke(plan.strokes[i]);
        this.finishReplay(id, plan);
        strokes += plan.strokes.length - plan.from;
      }
      this.lastRebuild = { layers: plans.size, strokes, ms: performance.now() - started };
      return;
    }
    for (const [id, plan] of plans) this.replays.set(id, plan);
    this.sliced.ms += performance.now() - started;
    this.replayLoop ??= this.runReplays();
  }

  /** Paints the queued layer replays a slice per task, until none is left. */
  private async runReplays(): Promise<void> {
    this.engine.deferLinkFinish = true;
    try {
      while (this.replays.size > 0) {
        // The change that queued the replay (a load, whose autosave may write in the same task) returns first.
        await this.yieldBetweenSlices();
        if (this.disposed) return;
        // Not before the programs a slice draws with are ready (PaintEngine.prepareReplay): it would wait for them.
        if (!this.engine.prepareReplay(this.gpuIdle)) continue;
        const started = phaseTimes.start('replaySlice');
        // Layers the last slice finished painting are kept as checkpoints now, once the GPU has drawn that slice:
        // a checkpoint's copy (and its program's first use) waits for every command queued before it.
        for (const [layerId, replay] of this.replays) {
          if (replay.next < replay.strokes.length) break;
          this.replays.delete(layerId);
          this.finishReplay(layerId, replay);
          this.sliced.layers++;
        }
        while (this.replays.size > 0) {
          const replay = this.replays.values().next().value as LayerReplay;
          this.paintStroke(replay.strokes[replay.next++]);
          this.sliced.strokes++;
          if (replay.next >= replay.strokes.length || performance.now() - started >= this.sliceMs) break;
        }
        this.sliced.ms += phaseTimes.end('replaySlice', started);
        const pending = this.replayPending;
        if (pending > 0) this.onReplayProgress?.(this.sliced.strokes, this.sliced.strokes + pending);
      }
      this.lastReplayCount = this.sliced.strokes;
      this.lastRebuild = { ...this.sliced };
    } finally {
      this.engine.deferLinkFinish = false;
      this.sliced = { strokes: 0, layers: 0, ms: 0 };
      this.replayLoop = null;
      if (!this.disposed) this.onReplayProgress?.(0, 0);
    }
  }

  private newestValidCheckpoint(layerId: LayerId, strokes: readonly StrokeRecord[]): Checkpoint | null {
    const list = this.checkpoints.get(layerId) ?? [];
    for (let k = list.length - 1; k >= 0; k--) {
      const ids = list[k].strokeIds;
      if (ids.length <= strokes.length && ids.every((id, i) => strokes[i].id === id)) return list[k];
    }
    return null;
  }

  /** Called after a stroke was painted onto the end of its layer. */
  private strokeAdded(layerId: LayerId): void {
    const count = (this.sinceCheckpoint.get(layerId) ?? 0) + 1;
    this.sinceCheckpoint.set(layerId, count);
    if (count >= CHECKPOINT_EVERY) this.takeCheckpoint(layerId, this.doc.getStrokes(layerId));
  }

  /** Copies the layer's paint, which holds exactly `strokes` (the layer's strokes, in order), as a checkpoint. */
  private takeCheckpoint(layerId: LayerId, strokes: readonly StrokeRecord[]): void {
    const started = phaseTimes.start('checkpoint');
    this.engine.flush();
    const list = this.checkpoints.get(layerId) ?? [];
    list.push({ strokeIds: strokes.map((s) => s.id), snapshot: this.engine.snapshotLayer(layerId) });
    while (list.length > CHECKPOINTS_PER_LAYER) this.engine.disposeSnapshot(list.shift()!.snapshot);
    this.checkpoints.set(layerId, list);
    this.sinceCheckpoint.set(layerId, 0);
    phaseTimes.end('checkpoint', started);
  }

  private dropCheckpoints(layerId: LayerId): void {
    for (const c of this.checkpoints.get(layerId) ?? []) this.engine.disposeSnapshot(c.snapshot);
    this.checkpoints.delete(layerId);
    this.sinceCheckpoint.delete(layerId);
  }

  private paintStroke(stroke: StrokeRecord): void {
    // A hidden stroke still counts towards checkpoints (it is one of the layer's strokes), it just paints nothing.
    if (!stroke.visible) return;
    const n = stroke.samples.length / SAMPLE_STRIDE;
    const style = { color: stroke.color, radius: stroke.radius, erase: stroke.erase };
    for (let from = 0; from < n; from += REPLAY_BATCH) {
      const to = Math.min(n, from + REPLAY_BATCH);
      const count = writeStrokeStamps(stroke.samples, from, to, style, this.replay, 0);
      this.engine.stamp(stroke.layerId, this.replay, count);
    }
  }

  private onChange(diff: DocumentDiff): void {
    const repaint = new Set<LayerId>();
    const appended: StrokeRecord[] = [];
    let layersChanged = false;
    // The newest stroke of each layer, looked up once per layer: a loaded session adds thousands of strokes in
    // one diff, and filtering the layer's strokes for each of them would be quadratic.
    const newest = new Map<LayerId, StrokeId | undefined>();
    const newestOf = (layerId: LayerId) => {
      if (!newest.has(layerId)) newest.set(layerId, this.doc.getStrokes(layerId).at(-1)?.id);
      return newest.get(layerId);
    };
    // Curves are vectors, drawn by their own views: they never touch the paint.
    for (const r of Object.values(diff.added)) {
      if (r.typeName === 'curve') continue;
      if (r.typeName === 'layer') {
        layersChanged = true;
        continue;
      }
      // Strokes are appended in creation order; one that sorts before existing ones needs a rebuild.
      if (newestOf(r.layerId) !== r.id) {
        this.livePainted.delete(r.id);
        repaint.add(r.layerId);
        continue;
      }
      appended.push(r);
    }
    for (const [from, to] of Object.values(diff.updated)) {
      if (from.typeName === 'layer') layersChanged = true;
      else if (to.typeName === 'stroke') {
        repaint.add(from.layerId);
        repaint.add(to.layerId);
      }
    }
    for (const r of Object.values(diff.removed)) {
      if (r.typeName === 'layer') {
        layersChanged = true;
        this.dropCheckpoints(r.id);
        this.replays.delete(r.id);
      } else if (r.typeName === 'stroke') repaint.add(r.layerId);
    }
    for (const r of appended) {
      // A layer rebuilt below paints its new strokes itself: painted here too, and counted towards a checkpoint,
      // the checkpoint would hold this stroke alone under the ids of the whole layer.
      if (repaint.has(r.layerId)) {
        this.livePainted.delete(r.id);
        continue;
      }
      // A layer being sliced paints it in its turn, after the strokes before it; painted live already (out of
      // order), the layer is replayed again.
      const sliced = this.replays.get(r.layerId);
      if (sliced) {
        if (this.livePainted.delete(r.id)) repaint.add(r.layerId);
        else sliced.strokes = this.doc.getStrokes(r.layerId);
        continue;
      }
      if (!this.livePainted.delete(r.id)) this.paintStroke(r);
      this.strokeAdded(r.layerId);
    }
    if (layersChanged) this.syncLayers();
    if (repaint.size > 0) this.repaintLayers(repaint);
  }

  private syncLayers(): void {
    this.engine.setLayers(this.doc.getLayers().map((l) => ({ id: l.id, visible: l.visible })));
  }
}
