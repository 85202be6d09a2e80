import type { DrawingDocument } from '../../core/document/DrawingDocument';
import type { DocumentDiff } from '../../core/document/diff';
import type { LayerId, StrokeId } from '../../core/document/ids';
import type { StrokeRecord } from '../../core/document/records';
import { SAMPLE_STRIDE } from '../../core/document/samples';
import { STAMP_FLOATS, writeStrokeStamps } from '../../core/paint/strokeStamps';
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

  constructor(
    private readonly doc: DrawingDocument,
    private readonly engine: PaintEngine,
  ) {
    this.unsubscribe = doc.subscribe((diff) => this.onChange(diff));
    this.syncLayers();
    for (const layer of doc.getLayers()) this.repaintLayer(layer.id);
  }

  /** The tool calls this before committing a stroke it has already painted. */
  markLivePainted(id: StrokeId): void {
    this.livePainted.add(id);
  }

  /** Rebuilds a layer on the GPU from the document (from its newest valid checkpoint). */
  repaintLayer(layerId: LayerId): void {
    const strokes = this.doc.getStrokes(layerId);
    const checkpoint = this.newestValidCheckpoint(layerId, strokes);
    let from = 0;
    if (checkpoint) {
      this.engine.restoreLayer(layerId, checkpoint.snapshot);
      from = checkpoint.strokeIds.length;
    } else {
      this.engine.clearLayer(layerId);
    }
    for (let i = from; i < strokes.length; i++) this.paintStroke(strokes[i]);
    this.lastReplayCount = strokes.length - from;
    this.sinceCheckpoint.set(layerId, strokes.length - from);
    // A long replay (an opened session, a restored autosave) is kept as a checkpoint at once: otherwise the
    // first undo after it would replay the whole layer again, until CHECKPOINT_EVERY new strokes made one.
    if (strokes.length - from >= CHECKPOINT_EVERY) this.takeCheckpoint(layerId, strokes);
    this.repaintCount++;
  }

  /**
   * After the WebGL context came back: every GPU texture is gone, checkpoints included, so they are dropped
   * and every layer is replayed from the document.
   */
  repaintAll(): void {
    for (const layerId of [...this.checkpoints.keys()]) this.dropCheckpoints(layerId);
    for (const layer of this.doc.getLayers()) this.repaintLayer(layer.id);
  }

  /** GPU bytes held by checkpoints. */
  get checkpointBytes(): number {
    let bytes = 0;
    for (const list of this.checkpoints.values()) for (const c of list) bytes += this.engine.snapshotBytes(c.snapshot);
    return bytes;
  }

  dispose(): void {
    this.unsubscribe();
    for (const list of this.checkpoints.values()) for (const c of list) this.engine.disposeSnapshot(c.snapshot);
    this.checkpoints.clear();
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
    this.engine.flush();
    const list = this.checkpoints.get(layerId) ?? [];
    list.push({ strokeIds: strokes.map((s) => s.id), snapshot: this.engine.snapshotLayer(layerId) });
    while (list.length > CHECKPOINTS_PER_LAYER) this.engine.disposeSnapshot(list.shift()!.snapshot);
    this.checkpoints.set(layerId, list);
    this.sinceCheckpoint.set(layerId, 0);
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
      } else if (r.typeName === 'stroke') repaint.add(r.layerId);
    }
    for (const r of appended) {
      // A layer rebuilt below paints its new strokes itself: painted here too, and counted towards a checkpoint,
      // the checkpoint would hold this stroke alone under the ids of the whole layer.
      if (repaint.has(r.layerId)) {
        this.livePainted.delete(r.id);
        continue;
      }
      if (!this.livePainted.delete(r.id)) this.paintStroke(r);
      this.strokeAdded(r.layerId);
    }
    if (layersChanged) this.syncLayers();
    if (repaint.size === 0) return;
    const started = performance.now();
    let layers = 0;
    let strokes = 0;
    for (const id of repaint) {
      if (!this.doc.getLayer(id)) continue;
      this.repaintLayer(id);
      layers++;
      strokes += this.lastReplayCount;
    }
    this.lastRebuild = { layers, strokes, ms: performance.now() - started };
  }

  private syncLayers(): void {
    this.engine.setLayers(this.doc.getLayers().map((l) => ({ id: l.id, visible: l.visible })));
  }
}
