import { DrawingDocument } from '../core/document/DrawingDocument';
import type { LayerId } from '../core/document/ids';
import type { ProjectionMode, Rgb } from '../core/document/records';
import { History } from '../core/history/History';
import { boundsDiagonal } from '../core/model/inspectMesh';
import type { PointerSample } from '../input/pointer';
import type { LoadedModel } from '../scene/loading/loadModel';
import { PaintEngine } from '../scene/painting/PaintEngine';
import { PaintSync } from '../scene/painting/PaintSync';
import { SurfaceProjector } from '../scene/projection/SurfaceProjector';
import type { Viewer } from '../scene/Viewer';
import { type BrushSettings, FreehandTool } from '../tools/FreehandTool';
import type { AppShell } from './AppShell';
import { DrawingPanel, formatBrush, type PanelState } from './DrawingPanel';

/** Default brush radius as a fraction of the model's bounding-box diagonal (≈ 9 mm on the 2.36 m rock). */
const DEFAULT_RADIUS_FRACTION = 0.004;

/** Everything drawn on one model: its document, GPU paint and freehand tool. */
interface ModelSession {
  model: LoadedModel;
  doc: DrawingDocument;
  history: History;
  paint: PaintEngine;
  sync: PaintSync;
  tool: FreehandTool;
  radiusRange: [number, number];
}

/**
 * Connects the drawing tool, the document, GPU paint and the drawing panel for the current model.
 * Documents are kept per model source while the page lives, so opening another model and coming
 * back finds the drawing again (saving to disk arrives with the export issue).
 */
export class DrawingController {
  session: ModelSession | null = null;
  /** Called with the brush radius (model units) whenever it changes, for the cursor. */
  onBrushRadius: (radius: number) => void = () => {};
  readonly brush: BrushSettings = { color: [0.95, 0.12, 0.1], radius: 0.01, projection: 'spraycan' };
  /** Per model source: its document and its undo history (kept while the page lives). */
  private readonly documents = new Map<string, { doc: DrawingDocument; history: History }>();
  private readonly panel: DrawingPanel;
  private unsubscribeDoc: () => void = () => {};

  constructor(
    private readonly viewer: Viewer,
    private readonly shell: AppShell,
  ) {
    this.panel = new DrawingPanel(shell.panelHost, {
      setColor: (hex) => {
        this.brush.color = hexToRgb(hex);
        this.refresh();
      },
      setRadius: (r) => {
        this.brush.radius = r;
        this.refresh();
      },
      setProjection: (p) => {
        this.brush.projection = p;
        this.refresh();
      },
      clearLayer: () => this.session?.doc.apply({ type: 'clearLayer', layerId: this.session.doc.activeLayerId }),
      undo: () => this.undo(),
      redo: () => this.redo(),
      addLayer: () => {
        const doc = this.session?.doc;
        if (!doc) return;
        const id = doc.createId('layer');
        doc.apply({ type: 'addLayer', name: doc.suggestLayerName(), id });
        doc.setActiveLayer(id);
        this.refresh();
      },
      selectLayer: (id) => {
        this.session?.doc.setActiveLayer(id as LayerId);
        this.refresh();
      },
      setLayerVisible: (id, visible) =>
        this.session?.doc.apply({ type: 'setLayerVisible', id: id as LayerId, visible }),
      renameLayer: (id, name) => this.session?.doc.apply({ type: 'renameLayer', id: id as LayerId, name }),
      deleteLayer: (id) => this.session?.doc.apply({ type: 'removeLayer', id: id as LayerId }),
    });
  }

  /** Starts drawing on a newly loaded model (the previous model's GPU paint is released). */
  setModel(model: LoadedModel): void {
    this.disposeSession();
    const key = model.sourceLabel;
    let entry = this.documents.get(key);
    if (!entry) {
      const created = new DrawingDocument();
      entry = { doc: created, history: new History(created) };
      this.documents.set(key, entry);
    }
    const { doc, history } = entry;
    const diagonal = boundsDiagonal(model.bounds);
    this.brush.radius = diagonal * DEFAULT_RADIUS_FRACTION;
    const paint = new PaintEngine(this.viewer.renderer, model.meshes, model.root);
    const sync = new PaintSync(doc, paint);
    const projector = new SurfaceProjector(model.meshes, model.root);
    const tool = new FreehandTool(
      doc,
      projector,
      paint,
      sync,
      () => this.brush,
      () => this.viewer.requestRender(),
      (message) => this.shell.showMessage('error', message),
    );
    this.session = { model, doc, history, paint, sync, tool, radiusRange: [diagonal * 0.0003, diagonal * 0.05] };
    // Released with the session: documents outlive sessions (a model opened again finds its drawing).
    this.unsubscribeDoc = doc.subscribe(() => {
      this.refresh();
      this.viewer.requestRender();
    });
    this.refresh();
  }

  /**
   * Undoes the last document change (a whole stroke, a layer operation, a clear); refused while a stroke is
   * being drawn. Paint follows, since it is derived from the document.
   */
  undo(): boolean {
    const s = this.session;
    if (!s || s.tool.isDrawing) return false;
    const done = s.history.undo();
    this.refresh();
    return done;
  }

  redo(): boolean {
    const s = this.session;
    if (!s || s.tool.isDrawing) return false;
    const done = s.history.redo();
    this.refresh();
    return done;
  }

  /** Whether a press should draw (it hits the model) instead of orbiting. */
  claim(sample: PointerSample): boolean {
    return this.session?.tool.claim(sample) ?? false;
  }

  handlePointer(sample: PointerSample): void {
    this.session?.tool.handle(sample);
  }

  /** Per frame, before rendering: new stamps to the GPU, composites updated. */
  frame(): void {
    const session = this.session;
    if (!session) return;
    const drawing = session.tool.isDrawing;
    const calls = session.paint.drawCalls;
    const t0 = performance.now();
    session.tool.frame();
    // CPU cost of the paint submit while drawing (the QA handle reports it; benches read it).
    if (drawing) this.frameStats.record(performance.now() - t0, session.paint.drawCalls - calls);
  }

  /** CPU milliseconds and draw calls of the per-frame paint submit, over the last frames drawn. */
  readonly frameStats = new FrameStats(600);

  private refresh(): void {
    const s = this.session;
    if (!s) return;
    this.onBrushRadius(this.brush.radius);
    const units = s.model.units;
    this.shell.setBanner(
      `Freehand · brush Ø ${formatBrush(2 * this.brush.radius, units)} · ${projectionLabel(this.brush.projection)}`,
    );
    const state: PanelState = {
      colorHex: rgbToHex(this.brush.color),
      radius: this.brush.radius,
      radiusMin: s.radiusRange[0],
      radiusMax: s.radiusRange[1],
      units,
      projection: this.brush.projection,
      layers: [...s.doc.getLayers()]
        .reverse()
        .map((l) => ({ id: l.id, name: l.name, visible: l.visible, strokeCount: s.doc.getStrokes(l.id).length })),
      activeLayerId: s.doc.activeLayerId,
      paintable: s.paint.isPaintable,
      canUndo: s.history.canUndo && !s.tool.isDrawing,
      canRedo: s.history.canRedo && !s.tool.isDrawing,
    };
    this.panel.render(state);
  }

  private disposeSession(): void {
    this.unsubscribeDoc();
    this.unsubscribeDoc = () => {};
    if (!this.session) return;
    this.session.sync.dispose();
    this.session.paint.dispose();
    this.session = null;
  }
}

/** A ring of the last N per-frame measurements; allocation-free to record. */
export class FrameStats {
  private readonly ms: Float64Array;
  private readonly calls: Float64Array;
  private count = 0;
  constructor(private readonly capacity: number) {
    this.ms = new Float64Array(capacity);
    this.calls = new Float64Array(capacity);
  }
  record(ms: number, drawCalls: number): void {
    this.ms[this.count % this.capacity] = ms;
    this.calls[this.count % this.capacity] = drawCalls;
    this.count++;
  }
  reset(): void {
    this.count = 0;
  }
  summary(): { frames: number; medianMs: number; p95Ms: number; maxMs: number; meanDrawCalls: number } {
    const n = Math.min(this.count, this.capacity);
    const ms = [...this.ms.subarray(0, n)].sort((a, b) => a - b);
    const calls = this.calls.subarray(0, n).reduce((s, x) => s + x, 0);
    return {
      frames: this.count,
      medianMs: n ? ms[n >> 1] : 0,
      p95Ms: n ? ms[Math.min(n - 1, Math.floor(n * 0.95))] : 0,
      maxMs: n ? ms[n - 1] : 0,
      meanDrawCalls: n ? calls / n : 0,
    };
  }
}

function projectionLabel(p: ProjectionMode): string {
  return p === 'mimicry' ? 'mimicry' : 'spraycan';
}

function hexToRgb(hex: string): Rgb {
  const n = Number.parseInt(hex.slice(1), 16);
  return [((n >> 16) & 255) / 255, ((n >> 8) & 255) / 255, (n & 255) / 255];
}

function rgbToHex(c: Rgb): string {
  return `#${c
    .map((x) =>
      Math.round(x * 255)
        .toString(16)
        .padStart(2, '0'),
    )
    .join('')}`;
}
