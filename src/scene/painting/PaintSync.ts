import type { DrawingDocument } from '../../core/document/DrawingDocument';
import type { DocumentDiff } from '../../core/document/diff';
import type { LayerId, StrokeId } from '../../core/document/ids';
import type { StrokeRecord } from '../../core/document/records';
import { SAMPLE_STRIDE } from '../../core/document/samples';
import { STAMP_FLOATS, writeStrokeStamps } from '../../core/paint/strokeStamps';
import type { PaintEngine } from './PaintEngine';

/** Stamps per replay batch (one PaintEngine.stamp call). */
const REPLAY_BATCH = 512;

/**
 * Keeps the GPU paint equal to the document: paint is derived from strokes. Strokes the freehand
 * tool painted live are only recorded; any other change (undo, redo, a loaded session, removed
 * strokes, cleared layers) repaints the layers it touched by replaying their strokes, through
 * the same stamp function the live tool uses, so the result is identical.
 */
export class PaintSync {
  private readonly livePainted = new Set<StrokeId>();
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

  /** Clears a layer on the GPU and replays every stroke of it (the derived-paint rebuild). */
  repaintLayer(layerId: LayerId): void {
    this.engine.clearLayer(layerId);
    for (const stroke of this.doc.getStrokes(layerId)) this.paintStroke(stroke);
    this.repaintCount++;
  }

  dispose(): void {
    this.unsubscribe();
  }

  private paintStroke(stroke: StrokeRecord): void {
    const n = stroke.samples.length / SAMPLE_STRIDE;
    const style = { color: stroke.color, radius: stroke.radius };
    for (let from = 0; from < n; from += REPLAY_BATCH) {
      const to = Math.min(n, from + REPLAY_BATCH);
      const count = writeStrokeStamps(stroke.samples, from, to, style, this.replay, 0);
      this.engine.stamp(stroke.layerId, this.replay, count);
    }
  }

  private onChange(diff: DocumentDiff): void {
    const repaint = new Set<LayerId>();
    let layersChanged = false;
    for (const r of Object.values(diff.added)) {
      if (r.typeName === 'layer') layersChanged = true;
      else if (this.livePainted.delete(r.id)) continue;
      else this.paintStroke(r);
    }
    for (const [from, to] of Object.values(diff.updated)) {
      if (from.typeName === 'layer') layersChanged = true;
      else if (to.typeName === 'stroke') {
        repaint.add(from.layerId);
        repaint.add(to.layerId);
      }
    }
    for (const r of Object.values(diff.removed)) {
      if (r.typeName === 'layer') layersChanged = true;
      else repaint.add(r.layerId);
    }
    if (layersChanged) this.syncLayers();
    for (const id of repaint) if (this.doc.getLayer(id)) this.repaintLayer(id);
  }

  private syncLayers(): void {
    this.engine.setLayers(this.doc.getLayers().map((l) => ({ id: l.id, visible: l.visible })));
  }
}
