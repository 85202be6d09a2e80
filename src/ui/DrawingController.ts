import { Vector2 } from 'three';
import { hexToRgb, rgbToHex } from '../core/document/color';
import { DrawingDocument } from '../core/document/DrawingDocument';
import type { LayerId } from '../core/document/ids';
import type { ProjectionMode, Rgb } from '../core/document/records';
import {
  corridorHalfWidth,
  type FollowMeasure,
  type FollowSettings,
  formatFollowMeasures,
  MAX_CORRIDOR_FRACTION,
  parseFollowMeasures,
} from '../core/follow/followSettings';
import { History } from '../core/history/History';
import { boundsCenter, boundsDiagonal } from '../core/model/inspectMesh';
import { phaseTimes } from '../core/perf/phaseTimes';
import type { CurveSmoothing } from '../core/vectorize/options';
import { formatScaleRatio } from '../core/xr/placement';
import type { PointerSample } from '../input/pointer';
import { CurveViews } from '../scene/curves/CurveViews';
import { OrientationDiscs } from '../scene/curves/OrientationDiscs';
import { GpuIdleProbe, gpuCaughtUp } from '../scene/gpuFence';
import type { LoadedModel } from '../scene/loading/loadModel';
import { PaintEngine } from '../scene/painting/PaintEngine';
import { PaintSync } from '../scene/painting/PaintSync';
import type { SurfaceHit } from '../scene/picking/SurfacePicker';
import { SurfaceProjector } from '../scene/projection/SurfaceProjector';
import { BvhSurfaceQuery } from '../scene/surface/BvhSurfaceQuery';
import type { Viewer } from '../scene/Viewer';
import { curveEraseOps } from '../tools/curveEraser';
import { EraserCurvePreview } from '../tools/eraserPreview';
import { type BrushSettings, FreehandTool } from '../tools/FreehandTool';
import { type CurveStyle, pickToleranceAt, VectorTool } from '../tools/VectorTool';
import type { AppShell } from './AppShell';
import { CurveActions, formatLength } from './CurveActions';
import { DrawingPanel, formatBrush, type PanelIntents, type PanelState } from './DrawingPanel';
import { FollowSupport } from './FollowSupport';
import { type FollowPanelState, VectorPanel, type VectorPanelIntents, type VectorPanelState } from './VectorPanel';

/** How long the background preparation of the paint's programs keeps asking; past it the first stroke finishes it. */
const PREPARE_PAINT_MAX_MS = 60_000;

/** The tools of the palette. */
export type ToolMode = 'freehand' | 'vector' | 'eraser';
/** Pick tolerance for curves and handles, CSS pixels (desktop). */
const PICK_PIXELS = 9;
/** Pick tolerance in XR, radians (1.5°: about 3 cm at 1.2 m, above a hand ray's jitter after filtering). */
export const PICK_ANGLE_RAD = (1.5 * Math.PI) / 180;
/** Brush and eraser diameters the XR slider offers, world metres (0.5–5 cm), whatever the model's scale. */
export const XR_BRUSH_DIAMETER_M: [number, number] = [0.005, 0.05];
/** Line width of new curves, CSS pixels. */
const DEFAULT_CURVE_WIDTH = 3;

/** Vector mode's cursor radius as a fraction of the model's diagonal. */
const VECTOR_CURSOR_FRACTION = 0.004;
/** Default brush radius as a fraction of the model's bounding-box diagonal (≈ 9 mm on the 2.36 m rock). */
const DEFAULT_RADIUS_FRACTION = 0.004;

/** What the panels show, for the XR panel. */
export interface DrawingState {
  panel: PanelState;
  vector: VectorPanelState;
  banner: string;
}

/** Everything drawn on one model: its document, GPU paint, curve views and tools. */
export interface ModelSession {
  model: LoadedModel;
  doc: DrawingDocument;
  history: History;
  paint: PaintEngine;
  sync: PaintSync;
  /** Whether the GPU has caught up (the replay's pacing); owns a fence, released with the session. */
  gpuIdle: GpuIdleProbe;
  /** The freehand brush. */
  tool: FreehandTool;
  eraser: FreehandTool;
  vector: VectorTool;
  curves: CurveViews;
  /** Each curve's best-fit plane as a small disc, shown on request. */
  discs: OrientationDiscs;
  /** What the eraser stroke being drawn will leave of the curves, shown live. */
  erasePreview: EraserCurvePreview;
  /** The model's surface on the main thread (live curve editing), model space. */
  surface: BvhSurfaceQuery;
  projector: SurfaceProjector;
  diagonal: number;
  radiusRange: [number, number];
}

/** A press during a sliced paint replay says why it does not paint, at most this often. */
const REPLAY_NOTICE_INTERVAL_MS = 4000;

/** The intents that change the document: refused while the drawing is read-only. */
const MUTATING_INTENTS = [
  'clearLayer',
  'addLayer',
  'setLayerVisible',
  'renameLayer',
  'deleteLayer',
  'vectorize',
  'applyToVectorized',
  'finishDraft',
  'setCurveColor',
  'setCurveWidth',
  'setClosed',
  'setSmoothing',
  'deleteKey',
  'deleteCurve',
] as const;

/**
 * Connects the drawing tool, the document, GPU paint and the drawing panel for the current model.
 * Documents are kept per model source while the page lives, so opening another model and coming
 * back finds the drawing again; the autosave (PersistenceController) keeps them across reloads.
 */
export class DrawingController {
  /** When {@link noticeReplay} last spoke (ms, performance.now). */
  private lastReplayNotice = Number.NEGATIVE_INFINITY;
  /**
   * True while the drawing must not change: another tab holds it (Web Locks), or it is being restored from the
   * autosave (a stroke drawn meanwhile would race the restore). Presses do not draw, edits and undo do nothing.
   */
  readOnly = false;
  session: ModelSession | null = null;
  /** Called with the brush radius (model units) whenever it changes, for the cursor. */
  onBrushRadius: (radius: number) => void = () => {};
  /** Spraycan for screen pointers, mimicry for XR (issue 3's defaults); the panel's toggle sets the screen one. */
  readonly brush: BrushSettings = {
    color: [0.95, 0.12, 0.1],
    radius: 0.01,
    projection: 'spraycan',
    xrProjection: 'mimicry',
  };
  /** The eraser's brush: its own size, the freehand projection. */
  readonly eraserBrush: BrushSettings = {
    color: [0, 0, 0],
    radius: 0.02,
    projection: 'spraycan',
    xrProjection: 'mimicry',
    erase: true,
  };
  readonly curveStyle: CurveStyle = { color: [0.1, 0.85, 0.3], width: DEFAULT_CURVE_WIDTH };
  /** Each curve's orientation disc is drawn on the model. */
  private showDiscs = false;
  /** Vector mode snaps taps and dragged keys to other curves' key points (S toggles); kept across models. */
  private snapToKeys = true;
  toolMode: ToolMode = 'freehand';
  /** Called when the tool changes (the cursor's colour follows). */
  onToolMode: (mode: ToolMode) => void = () => {};
  /** Called after the display scale changed (picking and the cursor follow). */
  onModelScale: () => void = () => {};
  /** Follow: its settings and each model's look (colours) for feature following. */
  readonly follow = new FollowSupport();
  /** Vectorize, bitmap policy and measurements of the current model's curves. */
  readonly curveActions = new CurveActions(
    () => this.session,
    () => this.curveStyle,
    () => this.refresh(),
    () => this.resolvedFollow(),
    (kind, text) => this.shell.showMessage(kind, text),
  );
  /** Per model source: its document and its undo history (kept while the page lives). */
  private readonly documents = new Map<string, { doc: DrawingDocument; history: History }>();
  private readonly panel: DrawingPanel;
  /** The Vectors section (live tuning mounts under it). */
  readonly vectorPanel: VectorPanel;
  /** Every command of the panels, one implementation for the desktop panel, the XR panel and the QA handle. */
  readonly intents: PanelIntents & VectorPanelIntents;
  /** Called after every refresh with the panels' state (the XR panel mirrors it). */
  readonly stateListeners = new Set<(state: DrawingState) => void>();
  private unsubscribeDoc: () => void = () => {};

  constructor(
    private readonly viewer: Viewer,
    private readonly shell: AppShell,
  ) {
    this.follow.onLookProblem = (message) => this.shell.showMessage('warning', message);
    this.curveActions.showProgress = (fraction, label, cancel) => this.shell.setProgress(fraction, label, cancel);
    this.intents = {
      setColor: (hex) => {
        this.brush.color = hexToRgb(hex);
        this.refresh();
      },
      setRadius: (r) => {
        this.activeBrush.radius = r;
        this.refresh();
      },
      setTool: (mode) => this.setToolMode(mode),
      setProjection: (p) => {
        // The panel's method applies to the strokes being drawn: in XR the XR method, else the screen one.
        if (this.viewer.inXr) this.brush.xrProjection = p;
        else this.brush.projection = p;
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
      vectorize: () => void this.curveActions.vectorize(),
      setBitmapPolicy: (policy) => {
        this.curveActions.bitmapPolicy = policy;
        this.refresh();
      },
      applyToVectorized: (policy) => this.curveActions.applyToVectorized(policy),
      finishDraft: (closed) => this.session?.vector.finishDraft(closed),
      cancelDraft: () => this.session?.vector.cancelDraft(),
      setCurveColor: (hex) => this.updateSelectedCurve({ color: hexToRgb(hex) }),
      setCurveWidth: (width) => this.updateSelectedCurve({ width }),
      setClosed: (closed) => this.session?.vector.setClosed(closed),
      setSmoothing: (smoothing: CurveSmoothing) =>
        this.session?.vector.setSmoothing(smoothing, this.resolvedFollow(true)),
      setFollow: (changes) => this.setFollow(changes),
      setShowDiscs: (on) => this.setShowDiscs(on),
      deleteKey: () => this.session?.vector.deleteSelection(),
      deleteCurve: () => this.deleteSelectedCurve(),
      setModelScale: (scale) => this.setModelScale(scale),
      setSnapToKeys: (on) => this.setSnapToKeys(on),
    };
    // A read-only tab (another tab holds the drawing, or it is being restored) ignores every intent that changes it.
    for (const name of MUTATING_INTENTS) {
      const run = this.intents[name] as (...args: unknown[]) => unknown;
      (this.intents as unknown as Record<string, unknown>)[name] = (...args: unknown[]) => {
        if (this.readOnly) return;
        return run(...args);
      };
    }
    this.panel = new DrawingPanel(shell.panelHost, this.intents);
    this.vectorPanel = new VectorPanel(this.panel.element, this.intents);
  }

  /** The brush the size slider edits: the eraser's in eraser mode, else the freehand brush. */
  private get activeBrush(): BrushSettings {
    return this.toolMode === 'eraser' ? this.eraserBrush : this.brush;
  }

  /** Switches the tool; an unfinished Tapline is finished (kept) when leaving vector mode. */
  setToolMode(mode: ToolMode): void {
    const s = this.session;
    if (mode === this.toolMode || s?.tool.isDrawing || s?.eraser.isDrawing || s?.vector.isDragging) return;
    if (this.toolMode === 'vector') s?.vector.finishDraft(false);
    this.toolMode = mode;
    this.onToolMode(mode);
    this.refresh();
  }

  /** The vector tool of the current model, if any. */
  get vectorTool(): VectorTool | null {
    return this.session?.vector ?? null;
  }

  /** The busy drawing tool, if a gesture is under way (undo waits for it). */
  private get isBusy(): boolean {
    const s = this.session;
    return !!s && (s.tool.isDrawing || s.eraser.isDrawing || s.vector.isDragging);
  }

  /** Starts drawing on a newly loaded model (the previous model's GPU paint is released). */
  setModel(model: LoadedModel): void {
    this.disposeSession();
    // Per model content, not per name: the library's rocks share a label, two files may share a name.
    const key = `${model.sourceLabel}|${model.contentHash}`;
    let entry = this.documents.get(key);
    if (!entry) {
      const created = new DrawingDocument();
      entry = { doc: created, history: new History(created) };
      this.documents.set(key, entry);
    }
    const { doc, history } = entry;
    const diagonal = boundsDiagonal(model.bounds);
    this.brush.radius = diagonal * DEFAULT_RADIUS_FRACTION;
    this.eraserBrush.radius = diagonal * DEFAULT_RADIUS_FRACTION * 2;
    const paint = new PaintEngine(this.viewer.renderer, model.meshes, model.root);
    // Replay slices are paced by the viewer's frames, which are the session's in XR (window frames stop there), and
    // by the GPU: the next slice is submitted once the GPU has drawn the last one.
    const gl = this.viewer.renderer.getContext() as WebGL2RenderingContext;
    const idle = new GpuIdleProbe(
      gl,
      () => this.viewer.frameCount,
      () => this.viewer.inXr,
    );
    const sync = new PaintSync(doc, paint, {
      yieldBetweenSlices: () => gpuCaughtUp(gl, () => this.viewer.nextFrame()),
      gpuIdle: () => idle.idle(),
    });
    // A large replay (an opened session, a restore) runs in slices: the bar counts it, the layers show as they fill.
    sync.onReplayProgress = (done, total) => {
      this.viewer.requestRender();
      // A load's or an export's bar (with its Cancel) is not taken over, nor hidden when the replay ends.
      if (this.shell.progressCancellable) return;
      this.shell.setProgress(
        total > 0 ? done / total : null,
        `Painting ${done.toLocaleString('en-US')} / ${total.toLocaleString('en-US')} strokes`,
      );
    };
    // A lost WebGL context comes back with empty paint targets: paint is derived, so repaint it.
    paint.onContextRestored = () => {
      sync.repaintAll();
      this.viewer.requestRender();
      // Programs and surface captures went with the context: prepared again in the background.
      if (this.session?.paint === paint) void this.preparePaintPrograms(this.session);
    };
    const projector = new SurfaceProjector(model.meshes, model.root);
    const requestRender = () => this.viewer.requestRender();
    const refused = (message: string) => this.shell.showMessage('error', message);
    const tool = new FreehandTool(doc, projector, paint, sync, () => this.brush, requestRender, refused);
    const eraser = new FreehandTool(doc, projector, paint, sync, () => this.eraserBrush, requestRender, refused);
    // Live editing lays a few spans per frame: cutting sections needs no adjacency, which would stall the
    // main thread for a few hundred ms on the first tap of a big mesh.
    const surface = BvhSurfaceQuery.fromModel(model, { sectionWalk: false });
    const curves = new CurveViews(doc, boundsCenter(model.bounds), requestRender);
    // The eraser cuts the curves it touches in the same undo step as its paint stroke.
    eraser.finishOps = (samples, radius) => curveEraseOps(doc, samples, radius, surface, (id) => curves.hides(id));
    model.root.add(curves.group);
    const discs = new OrientationDiscs();
    model.root.add(discs.group);
    const vector = new VectorTool(
      doc,
      history,
      projector,
      surface,
      diagonal,
      curves,
      () => this.curveStyle,
      (hit) => this.pickTolerance(hit),
      () => {
        this.refresh();
        requestRender();
      },
    );
    vector.snapToKeys = this.snapToKeys;
    vector.followContext = (settings) =>
      this.follow.context(settings, model, surface, diagonal, this.session?.projector.worldPerModel ?? 1);
    vector.taplineFollow = () => this.resolvedFollow();
    // "Last Vectorize: …" is about this model's strokes only.
    this.curveActions.lastFollow = null;
    this.session = {
      model,
      doc,
      history,
      paint,
      sync,
      gpuIdle: idle,
      tool,
      eraser,
      vector,
      curves,
      discs,
      erasePreview: new EraserCurvePreview(doc, curves),
      surface,
      projector,
      diagonal,
      radiusRange: [diagonal * 0.0003, diagonal * 0.05],
    };
    void this.preparePaintPrograms(this.session);
    // Released with the session: documents outlive sessions (a model opened again finds its drawing).
    this.unsubscribeDoc = doc.subscribe(() => {
      this.refresh();
      this.viewer.requestRender();
    });
    this.refresh();
  }

  /**
   * Links the paint's programs and captures its surfaces in the background once a session starts (and after a lost
   * context came back): else the first stroke linked and captured in the frame it paints (0.4 s under software GL,
   * seen by the app's phase timers as one `stampDraw`). A large replay asks the same before its first slice.
   */
  private async preparePaintPrograms(s: ModelSession): Promise<void> {
    if (!s.paint.isPaintable) return;
    const gl = this.viewer.renderer.getContext() as WebGL2RenderingContext;
    try {
      // Asked in a timer task once a fence after the last frame's render has passed: the GPU is idle then, even while
      // frames keep rendering (an orbit, others' cursors), where an idle probe asked after each frame would never be.
      const until = performance.now() + PREPARE_PAINT_MAX_MS;
      do await gpuCaughtUp(gl, () => this.viewer.nextFrame());
      while (this.session === s && !s.paint.prepareReplay(() => true) && performance.now() < until);
    } catch (error) {
      if (this.session === s)
        this.shell.showMessage('error', `Painting cannot start on this device: ${(error as Error).message}`);
    }
  }

  /**
   * Undoes the last document change (a whole stroke, a layer operation, a clear); refused while a stroke is
   * being drawn. Paint follows, since it is derived from the document.
   */
  undo(): boolean {
    const s = this.session;
    if (!s || this.isBusy || this.readOnly) return false;
    const done = s.history.undo();
    this.refresh();
    return done;
  }

  redo(): boolean {
    const s = this.session;
    if (!s || this.isBusy || this.readOnly) return false;
    const done = s.history.redo();
    this.refresh();
    return done;
  }

  /** Says once per few seconds why a press does not paint while an opened drawing's paint is replayed. */
  private noticeReplay(pending: number): void {
    const now = performance.now();
    if (now - this.lastReplayNotice < REPLAY_NOTICE_INTERVAL_MS) return;
    this.lastReplayNotice = now;
    this.shell.showMessage(
      'info',
      `The drawing's paint is still being redrawn (${pending.toLocaleString('en-US')} strokes left): painting resumes when it is done.`,
    );
  }

  /** Whether a press should draw (it hits the model) instead of orbiting. */
  claim(sample: PointerSample): boolean {
    const s = this.session;
    if (!s || this.readOnly) return false;
    // Vectorize all's curves land in slices, as one undo step: no gesture starts in between (~0.4 s at most).
    if (this.curveActions.committing) return false;
    if (this.toolMode === 'vector') return s.vector.claim(sample);
    // Paint waits for a sliced replay: a stroke painted live onto a half-replayed layer would restart its replay.
    if (s.sync.replaying) {
      this.noticeReplay(s.sync.replayPending);
      return false;
    }
    return (this.toolMode === 'eraser' ? s.eraser : s.tool).claim(sample);
  }

  handlePointer(sample: PointerSample): void {
    const s = this.session;
    if (!s) return;
    if (this.toolMode === 'vector') s.vector.handle(sample);
    else (this.toolMode === 'eraser' ? s.eraser : s.tool).handle(sample);
  }

  /** The stroke head while a freehand or eraser stroke is drawn (the cursor sits there). */
  get strokeHead(): SurfaceHit | null {
    const s = this.session;
    return s ? (s.tool.strokeHead ?? s.eraser.strokeHead) : null;
  }

  /** Keyboard commands of the drawing tools; true when the key was used. */
  handleKey(e: KeyboardEvent): boolean {
    const s = this.session;
    if (!s || this.readOnly) return false;
    const key = e.key;
    if (key === 'Enter' && s.vector.isDrawingTapline) s.vector.finishDraft(false);
    else if (key === 'Escape' && s.vector.isDrawingTapline) s.vector.cancelDraft();
    else if (key === 'Escape' && s.vector.selection) s.vector.select(null);
    else if ((key === 'Delete' || key === 'Backspace') && s.vector.selection) this.deleteSelectedKeyOrCurve();
    else if (key === 'V' && e.shiftKey) void this.curveActions.vectorize();
    else if (key === 'b' || key === 'B') this.setToolMode('freehand');
    else if (key === 'v') this.setToolMode('vector');
    else if (key === 'F' && e.shiftKey) this.setFollow({ enabled: !this.follow.settings.enabled });
    else if (key === 'e' || key === 'E') this.setToolMode('eraser');
    else if ((key === 's' || key === 'S') && !e.shiftKey) this.setSnapToKeys(!this.snapToKeys);
    else return false;
    return true;
  }

  /** Whether vector-mode taps and dragged keys snap to other curves' key points. */
  get snapsToKeys(): boolean {
    return this.snapToKeys;
  }

  setSnapToKeys(on: boolean): void {
    this.snapToKeys = on;
    if (this.session) this.session.vector.snapToKeys = on;
    this.refresh();
  }

  /**
   * The Follow settings a new followed curve stores (the default corridor resolved at the current display
   * scale); null while Follow is off, unless `evenIfOff` (choosing the smoothing "follow" for one curve).
   */
  private resolvedFollow(evenIfOff = false): FollowSettings | null {
    const s = this.session;
    if (!s) return null;
    const f = this.follow.settings;
    if (!f.enabled && !evenIfOff) return null;
    const settings = { measures: f.measures, corridor: f.corridor };
    if (settings.corridor !== null) return settings;
    return { ...settings, corridor: corridorHalfWidth(settings, s.diagonal, s.projector.worldPerModel) / s.diagonal };
  }

  /** Shows or hides every curve's orientation disc (kept across models). */
  setShowDiscs(on: boolean): void {
    this.showDiscs = on;
    this.refresh();
    this.viewer.requestRender();
  }

  get showsDiscs(): boolean {
    return this.showDiscs;
  }

  /** Changes the Follow settings from the panels; a mix that does not parse is refused with a message. */
  setFollow(changes: {
    enabled?: boolean;
    measure?: FollowMeasure;
    mix?: string;
    corridorPercent?: number | null;
  }): void {
    const f = this.follow.settings;
    if (changes.enabled !== undefined) f.enabled = changes.enabled;
    if (changes.measure !== undefined) f.measures = { [changes.measure]: 1 };
    if (changes.mix !== undefined) {
      try {
        f.measures = parseFollowMeasures(changes.mix);
      } catch (error) {
        this.shell.showMessage('warning', `${(error as Error).message}: the cost is unchanged.`);
      }
    }
    if (changes.corridorPercent !== undefined) {
      const p = changes.corridorPercent;
      if (p === null) f.corridor = null;
      else if (p > 0 && p <= MAX_CORRIDOR_FRACTION * 100) f.corridor = p / 100;
      else
        this.shell.showMessage(
          'warning',
          `Follow: the corridor must be between 0 and ${MAX_CORRIDOR_FRACTION * 100} % of the model diagonal.`,
        );
    }
    this.refresh();
  }

  private followPanelState(s: ModelSession): FollowPanelState {
    const f = this.follow.settings;
    const names = Object.keys(f.measures) as FollowMeasure[];
    const worldPerModel = s.projector.worldPerModel;
    const auto = corridorHalfWidth({ measures: f.measures, corridor: null }, s.diagonal, worldPerModel);
    const last = this.curveActions.lastFollow;
    return {
      enabled: f.enabled,
      measure: names.length === 1 && f.measures[names[0]] === 1 ? names[0] : 'mix',
      mix: formatFollowMeasures(f.measures),
      corridorPercent: f.corridor === null ? null : Number((f.corridor * 100).toPrecision(3)),
      corridorDefault: `${((auto / s.diagonal) * 100).toFixed(1)} % = ${formatLength(auto, s.model.units)}`,
      status: last
        ? `Last Vectorize: ${last.followed} of ${last.total} followed${last.reasons.length ? ` (${last.reasons.join('; ')})` : ''}`
        : '',
    };
  }

  /** Sets the model's display scale (curves and paint live in model space and scale exactly). */
  setModelScale(scale: number): void {
    this.viewer.setModelScale(scale);
    this.session?.projector.updateTransforms();
    this.onModelScale();
    this.refresh();
  }

  private deleteSelectedKeyOrCurve(): void {
    const vector = this.session?.vector;
    if (!vector) return;
    if (vector.selection?.key != null) vector.deleteSelection();
    else this.deleteSelectedCurve();
  }

  private deleteSelectedCurve(): void {
    const vector = this.session?.vector;
    const curve = vector?.selectedCurve();
    if (!vector || !curve) return;
    this.session?.doc.apply({ type: 'removeCurves', ids: [curve.id] });
    vector.select(null);
  }

  private updateSelectedCurve(changes: { color?: Rgb; width?: number }): void {
    const s = this.session;
    const curve = s?.vector.selectedCurve();
    if (!s || !curve) return;
    if (changes.color) this.curveStyle.color = changes.color;
    if (changes.width) this.curveStyle.width = changes.width;
    s.doc.apply({ type: 'updateCurve', id: curve.id, changes });
  }

  /**
   * The pick tolerance at a hit, in model units: a few pixels at its distance on the desktop; an angle in XR,
   * where a hand ray's jitter and the headset's resolution are angular.
   */
  pickTolerance(hit: SurfaceHit): number {
    const worldPerModel = this.session?.projector.worldPerModel ?? this.viewer.modelScale;
    if (this.viewer.inXr) return pickToleranceAt(hit, Math.tan(PICK_ANGLE_RAD), worldPerModel);
    const camera = this.viewer.camera;
    const height = this.viewer.canvas.clientHeight || 1;
    const radiansPerPixel = (2 * Math.tan((camera.fov * Math.PI) / 360)) / height;
    return pickToleranceAt(hit, PICK_PIXELS * radiansPerPixel, worldPerModel);
  }

  /**
   * Per frame, before rendering: new stamps to the GPU, composites updated. `viewport` (pixels per view, and
   * the pixel ratio for curve widths) overrides the canvas size: an XR layer's views are not the canvas.
   */
  frame(viewport?: { width: number; height: number; pixelRatio: number }): void {
    const session = this.session;
    if (!session) return;
    const drawing = session.tool.isDrawing || session.eraser.isDrawing;
    const calls = session.paint.drawCalls;
    const t0 = performance.now();
    (session.eraser.isDrawing ? session.eraser : session.tool).frame();
    // CPU cost of the paint submit while drawing (the QA handle reports it; benches read it).
    if (drawing) this.frameStats.record(performance.now() - t0, session.paint.drawCalls - calls);
    // The curves under the eraser show what it will leave of them, as the paint goes.
    session.erasePreview.frame(session.eraser.liveSamples, this.eraserBrush.radius);
    if (viewport) {
      session.curves.setViewport(viewport.width, viewport.height, viewport.pixelRatio);
      return;
    }
    // The renderer's cached size (CSS px): reading the canvas's clientWidth here could force a layout.
    const size = this.viewer.renderer.getSize(this.viewport);
    session.curves.setViewport(size.x || 1, size.y || 1, this.viewer.renderer.getPixelRatio());
  }

  private readonly viewport = new Vector2();

  /** CPU milliseconds and draw calls of the per-frame paint submit, over the last frames drawn. */
  readonly frameStats = new FrameStats(600);

  /**
   * The brush radius range, model units: relative to the model's size on the desktop; in XR a world range
   * (0.5–5 cm across) converted at the display scale, so the brush stays hand-sized at any placement.
   */
  radiusRange(): [number, number] {
    const s = this.session;
    if (!s) return [0, 0];
    if (!this.viewer.inXr) return s.radiusRange;
    const perModel = this.viewer.modelScale;
    return [XR_BRUSH_DIAMETER_M[0] / 2 / perModel, XR_BRUSH_DIAMETER_M[1] / 2 / perModel];
  }

  /**
   * After the display scale or the view changed between desktop and XR: brush and eraser radii (model units in
   * the document) are kept inside the range the slider offers at this scale.
   */
  fitBrushesToRange(): void {
    const [lo, hi] = this.radiusRange();
    if (!(hi > 0)) return;
    for (const b of [this.brush, this.eraserBrush]) b.radius = Math.min(hi, Math.max(lo, b.radius));
    this.refresh();
  }

  /** The cursor's radius, model units: the active brush's, or a small fixed marker in vector mode. */
  cursorRadius(): number {
    const s = this.session;
    if (!s) return 0;
    return this.toolMode === 'vector' ? s.diagonal * VECTOR_CURSOR_FRACTION : this.activeBrush.radius;
  }

  /** Re-reads state into the panels (after an external change such as the XR placement). */
  refresh(): void {
    const s = this.session;
    if (!s) return;
    const started = phaseTimes.start('uiRefresh');
    this.refreshPanels(s);
    phaseTimes.end('uiRefresh', started);
  }

  private refreshPanels(s: ModelSession): void {
    const brush = this.activeBrush;
    const range = this.radiusRange();
    this.onBrushRadius(this.cursorRadius());
    const units = s.model.units;
    this.shell.setBanner(this.bannerText(s), this.toolMode);
    const state: PanelState = {
      tool: this.toolMode,
      colorHex: rgbToHex(this.brush.color),
      radius: brush.radius,
      radiusMin: range[0],
      radiusMax: range[1],
      units,
      projection: this.brush.projection,
      layers: [...s.doc.getLayers()]
        .reverse()
        .map((l) => ({ id: l.id, name: l.name, visible: l.visible, strokeCount: s.doc.getStrokes(l.id).length })),
      activeLayerId: s.doc.activeLayerId,
      paintable: s.paint.isPaintable,
      canUndo: s.history.canUndo && !this.isBusy,
      canRedo: s.history.canRedo && !this.isBusy,
    };
    this.panel.render(state);
    const vector: VectorPanelState = {
      ...this.curveActions.panelState(s),
      modelScale: this.viewer.modelScale,
      snapToKeys: this.snapToKeys,
      follow: this.followPanelState(s),
      showDiscs: this.showDiscs,
    };
    s.discs.update(this.showDiscs ? this.curveActions.discsFor(s) : []);
    this.vectorPanel.render(vector);
    if (this.stateListeners.size) {
      const drawingState: DrawingState = { panel: state, vector, banner: this.bannerText(s) };
      for (const listener of this.stateListeners) listener(drawingState);
    }
  }

  private bannerText(s: ModelSession): string {
    const ms = this.viewer.modelScale;
    const xr = this.viewer.inXr;
    // In XR the scale is the placement's ratio ("1 : 215") and sizes are the brush's in the world (metres).
    const scale = xr ? ` · ${formatScaleRatio(ms)}` : ms !== 1 ? ` · scale ${ms.toFixed(2)}×` : '';
    const size = (radius: number) => (xr ? formatBrush(2 * radius * ms, 'm') : formatBrush(2 * radius, s.model.units));
    if (this.toolMode === 'vector') {
      const draft = s.vector.draftKeyCount;
      const what = draft ? `Tapline · ${draft} point${draft === 1 ? '' : 's'}` : 'tap: add point · tap a curve: edit';
      return `Vector · ${what}${scale}`;
    }
    if (this.toolMode === 'eraser') return `Eraser · Ø ${size(this.eraserBrush.radius)}${scale}`;
    const projection = xr ? (this.brush.xrProjection ?? 'mimicry') : this.brush.projection;
    return `Freehand · brush Ø ${size(this.brush.radius)} · ${projectionLabel(projection)}${scale}`;
  }

  private disposeSession(): void {
    this.unsubscribeDoc();
    this.unsubscribeDoc = () => {};
    if (!this.session) return;
    this.session.vector.dispose();
    this.session.curves.dispose();
    this.session.discs.dispose();
    this.session.sync.dispose();
    this.session.gpuIdle.dispose();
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
