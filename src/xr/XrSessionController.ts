import { Box3, Euler, Matrix4, Quaternion, type Ray, Vector3 } from 'three';
import type { ParticipantRow } from '../core/collab/presence';
import { rgbToHex } from '../core/document/color';
import { boundsCenter, boundsSize } from '../core/model/inspectMesh';
import { formatScaleRatio, initialPlacement } from '../core/xr/placement';
import { XrInputTracker, type XrSourceState } from '../input/xr/XrInputTracker';
import type { QAXrSource, QAXrState, XrQaProvider } from '../qa/qaHandle';
import { SurfaceHit } from '../scene/picking/SurfacePicker';
import type { Viewer } from '../scene/Viewer';
import type { DrawingController, DrawingState } from '../ui/DrawingController';
import { FrameStats } from '../ui/DrawingController';
import type { ModelController } from '../ui/ModelController';
import type { XrStudyHook } from '../ui/StudyController';
import { createHandleHit, ModelHandles } from './handles/ModelHandles';
import { createPanelHit, MENU_BUTTON_ID, PokeGate, XrPanel } from './panel/XrPanel';
import { XrPointerRouter, type XrRouterTargets, type XrUiTarget } from './XrPointerRouter';
import { XrPointerView } from './XrPointerViews';
import {
  nextFollowMeasure,
  roomFollowTarget,
  stepCorridor,
  XR_STEP,
  XR_SWATCHES,
  xrItemStates,
  xrPanelRows,
  xrRoomPanelItemStates,
  xrRoomPanelRow,
  xrRoomPanelSignature,
  xrRowsSignature,
  xrStudyItemStates,
} from './xrPanelLayout';

export type XrMode = 'immersive-ar' | 'immersive-vr';

/** Rendering settings of immersive sessions (the desktop's XR settings; HoloLens 2 values in the README). */
export interface XrRenderSettings {
  /** WebXR framebuffer scale: 1 is the device's default resolution; lower is faster (GPU-bound headsets). */
  framebufferScaleFactor: number;
  /** Fixed foveation 0..1 where the device supports it (Quest); ignored elsewhere. */
  foveation: number;
}

/** What the controller keeps per source: its visuals and this frame's hits. */
interface SourceRoute {
  view: XrPointerView;
  /** Whether the ray's first hit this frame is the model surface (the cursor shows there). */
  onSurface: boolean;
  /** How far the ray is drawn: to its first hit (surface or panel). */
  rayLength: number | undefined;
  /** The UI under the ray this frame, nearer than the surface. */
  ui: XrUiTarget | null;
  readonly hit: SurfaceHit;
}

/** What presence publishes of the pointing source: its world ray, how far it is drawn, its point on the surface. */
export interface XrPresencePointer {
  readonly ray: Ray;
  readonly length: number;
  readonly hit: SurfaceHit | null;
}

/** A ray that meets nothing is drawn this long, metres (as the pointer views draw it). */
const FREE_RAY_LENGTH_M = 2.5;

/** Haptic pulse on a panel press (controllers), strength 0..1 and milliseconds. */
const PRESS_PULSE = { intensity: 0.6, durationMs: 25 };
/** A jointed hand's pinch this close to a manipulation handle grabs it directly, metres. */
const DIRECT_GRAB_REACH_M = 0.06;
/** Where the panel stands relative to the head at placement: forward, left, down (metres), turned to face it. */
const PANEL_OFFSET = { forward: 0.7, left: 0.25, down: 0.1 };
/** The panel is wide and short: HoloLens 2 sees 43° × 29°, so 0.52 m × ~0.2 m fits at 0.7 m with a glance down. */
const PANEL_WIDTH_M = 0.52;

/** The range of the model's largest extent in the world that scaling allows, metres. */
const MIN_EXTENT_M = 0.05;
const MAX_EXTENT_M = 20;

const _up = new Vector3(0, 1, 0);
const _forward = new Vector3();
const _v = new Vector3();
const _q = new Quaternion();
const _euler = new Euler();
const _box = new Box3();
const _m = new Matrix4();

/**
 * The immersive session: entering and leaving (reference-space negotiation, rendering settings, placement
 * restored per model), and each XR frame: input → routing (panel, menu button, handles, drawing) → paint submit →
 * panel. Every device feeds the drawing through the same {@link PointerSample} stream as the mouse; only one
 * source draws at a time, and a second source's press does nothing then unless it lands on a handle.
 *
 * Lives in the lazily loaded XR chunk: the main bundle only checks `isSessionSupported` and imports this module
 * when XR is offered.
 */
export class XrSessionController implements XrQaProvider {
  readonly tracker = new XrInputTracker();
  readonly panel: XrPanel;
  readonly handles: ModelHandles;
  /** The app's own time for its XR frame work (input → projection → stroke → paint submit → panel). */
  readonly frameStats = new FrameStats(600);
  readonly settings: XrRenderSettings;
  session: XRSession | null = null;
  mode: XrMode | null = null;
  referenceSpaceType: XRReferenceSpaceType | null = null;
  /** Called when the session has ended and the desktop view is back. */
  onExit: () => void = () => {};
  /** The panel's "Next model": opens the next model of the library (placed anew in front of the user). */
  onNextModel: () => void = () => {};
  /** The panel's Drawing row: save (into the browser), export all (ZIP), start over (confirmed by a second press). */
  onDrawingCommand: (command: 'save' | 'export-all' | 'start-over') => void = () => {};
  /** Study mode (set by the composition root): the study items of the panel's Drawing row show and drive it. */
  study: XrStudyHook | null = null;
  /** The Room row's Share: creates a room as the page's Share does (its code shows on the row), or shows the code. */
  onShare: () => void = () => {};
  /** The Room row's Join by code: the code is typed on the page (an immersive session has no keyboard). */
  onJoinByCode: () => void = () => {};
  /** The Room row's Follow: the placement that shows the model from where that participant looks, or null. */
  onRoomFollow: (clientId: number) => { position: Vector3; quaternion: Quaternion; scale: number } | null = () => null;
  /** Until when (performance.now() ms) a second Start over press confirms it. */
  private startOverArmedUntil = 0;

  private readonly routes = new Map<XrSourceState, SourceRoute>();
  private readonly freeViews: XrPointerView[] = [];
  private readonly router: XrPointerRouter;
  /** The brush and eraser radii before entering: XR fits them to its world range, leaving gives them back. */
  private desktopRadii: [number, number] | null = null;
  private placed = false;
  private initial: { position: Vector3; quaternion: Quaternion; scale: number } | null = null;
  /** The last placement per model source: re-entering restores it. */
  private readonly lastPlacement = new Map<string, { position: Vector3; quaternion: Quaternion; scale: number }>();
  private readonly panelHit = createPanelHit();
  private readonly menuHit = createPanelHit();
  private readonly poke = new PokeGate();
  private readonly handleHit = createHandleHit();
  private viewport = { width: 1, height: 1, pixelRatio: 1 };
  private rowsSignature = '';
  /** The room's participants (empty outside a room) and the Room row's note (the code, how Share went). */
  private roomRows: readonly ParticipantRow[] = [];
  private roomNote = '';
  private readonly pointer: { ray: Ray | null; length: number; hit: SurfaceHit | null } = {
    ray: null,
    length: FREE_RAY_LENGTH_M,
    hit: null,
  };
  private lastState: DrawingState | null = null;
  private readonly unsubscribe: () => void;

  constructor(
    private readonly viewer: Viewer,
    private readonly drawing: DrawingController,
    private readonly models: ModelController,
    settings: XrRenderSettings,
  ) {
    this.settings = settings;
    this.router = new XrPointerRouter(this.tracker, this.targets);
    this.panel = new XrPanel([], { width: PANEL_WIDTH_M, labelWidth: 0.06 });
    this.panel.object.name = 'xr-panel';
    this.panel.object.visible = false;
    this.panel.onPress = (id) => this.onPanelPress(id);
    // A one-hand direct grab keeps the model upright: a turning wrist must not tilt a rock face.
    this.handles = new ModelHandles(viewer.placement, (out) => this.modelBoxInPlacement(out), {
      uprightDirectGrab: true,
    });
    this.handles.object.visible = false;
    this.handles.onChange = () => this.afterPlacementChange();
    viewer.scene.add(this.panel.object, this.handles.object);
    const listener = (state: DrawingState) => this.mirror(state);
    drawing.stateListeners.add(listener);
    this.unsubscribe = () => drawing.stateListeners.delete(listener);
  }

  get isPresenting(): boolean {
    return this.session !== null;
  }

  /**
   * Requests a session in `mode` (from a user gesture). `local-floor` and `hand-tracking` are optional: without
   * `local-floor` the session uses `local`, which every immersive session grants.
   */
  async enter(mode: XrMode): Promise<void> {
    // A second click while the first request is under way would be refused by the browser.
    if (this.session || this.entering) return;
    this.entering = true;
    try {
      await this.startSession(mode);
    } finally {
      this.entering = false;
    }
  }

  private entering = false;

  private async startSession(mode: XrMode): Promise<void> {
    const xr = navigator.xr;
    if (!xr) throw new Error('WebXR is not available in this browser.');
    const session = await xr.requestSession(mode, { optionalFeatures: ['local-floor', 'hand-tracking'] });
    try {
      const renderer = this.viewer.renderer;
      const floor = session.enabledFeatures
        ? session.enabledFeatures.includes('local-floor')
        : await session.requestReferenceSpace('local-floor').then(
            () => true,
            () => false,
          );
      this.referenceSpaceType = floor ? 'local-floor' : 'local';
      renderer.xr.enabled = true;
      renderer.xr.setReferenceSpaceType(this.referenceSpaceType);
      renderer.xr.setFramebufferScaleFactor(this.settings.framebufferScaleFactor);
      this.viewer.enterXrView();
      await renderer.xr.setSession(session);
      renderer.xr.setFoveation(this.settings.foveation);
    } catch (error) {
      this.viewer.exitXrView();
      await session.end().catch(() => {});
      throw error;
    }
    this.session = session;
    this.mode = mode;
    this.placed = false;
    this.desktopRadii = [this.drawing.brush.radius, this.drawing.eraserBrush.radius];
    // Each session's frames are timed afresh (QA and the bench read one session's frames).
    this.frameStats.reset();
    this.tracker.attach(session);
    session.addEventListener('end', this.onSessionEnd);
    session.addEventListener('visibilitychange', this.onVisibilityChange);
    this.viewer.xrFrame = (time, frame) => this.frame(time, frame);
    this.panel.object.visible = true;
    this.handles.object.visible = true;
    this.drawing.refresh();
  }

  /** Ends the session (the user's Exit); {@link onSessionEnd} does the rest, as for a system end. */
  async exit(): Promise<void> {
    await this.session?.end().catch(() => {});
  }

  dispose(): void {
    this.unsubscribe();
    this.panel.dispose();
    this.handles.dispose();
  }

  /** A new model while presenting: placed anew in front of the user. */
  onModelChanged(): void {
    this.router.reset();
    this.handles.endAll();
    if (!this.session) return;
    this.placed = false;
    this.desktopRadii = null; // the new model has its own default sizes
  }

  /** One XR frame, before rendering (Viewer.xrFrame). */
  frame(timeMs: number, frame: XRFrame): void {
    const t0 = performance.now();
    const space = this.viewer.renderer.xr.getReferenceSpace();
    if (!space) return;
    if (!this.placed && !this.place(frame, space)) return;
    this.tracker.update(frame, space, timeMs);
    this.route();
    this.drawing.frame(this.viewport);
    this.panel.update(timeMs);
    this.frameStats.record(performance.now() - t0, 0);
  }

  /**
   * The pointer presence publishes this frame: the drawing source (its cursor on the stroke's head), else the first
   * tracked source (its cursor where its ray meets the surface); null without one. One object, reused.
   */
  presencePointer(): XrPresencePointer | null {
    const drawingSource = this.router.drawingSource;
    let source = drawingSource;
    // A loop, not find(): this runs every XR frame.
    const states = this.tracker.states;
    for (let i = 0; !source && i < states.length; i++)
      if (states[i].tracked && !states[i].removed && this.routes.has(states[i])) source = states[i];
    const route = source && this.routes.get(source);
    if (!source || !route) return null;
    const p = this.pointer;
    p.ray = source.ray;
    p.length = route.rayLength ?? FREE_RAY_LENGTH_M;
    p.hit = drawingSource ? this.drawing.strokeHead : route.onSurface ? route.hit : null;
    return p as XrPresencePointer;
  }

  /** The room's participants (empty: not in a room) and the Room row's note; the row is rebuilt only when needed. */
  setRoomRows(rows: readonly ParticipantRow[], note: string): void {
    this.roomRows = rows;
    this.roomNote = note;
    const state = this.lastState;
    if (!state) return;
    // Rows come on every change of the list (a join, a name, Follow): the rest of the panel is left alone then.
    if (this.signatureOf(state) !== this.rowsSignature) this.mirror(state);
    else for (const [id, itemState] of xrRoomPanelItemStates(rows, note)) this.panel.setItemState(id, itemState);
  }

  // ---- placement ----

  /** Places the model (restored, or 1.2 m in front of the head) and the panel; false without a head pose yet. */
  private place(frame: XRFrame, space: XRReferenceSpace): boolean {
    const model = this.models.model;
    const pose = frame.getViewerPose(space);
    if (!pose || !model) return false;
    const p = pose.transform.position;
    const o = pose.transform.orientation;
    _q.set(o.x, o.y, o.z, o.w);
    _forward.set(0, 0, -1).applyQuaternion(_q);
    const fresh = initialPlacement(boundsSize(model.bounds), [p.x, p.y, p.z], [_forward.x, _forward.y, _forward.z]);
    this.initial = {
      position: new Vector3(...fresh.position),
      quaternion: new Quaternion().setFromAxisAngle(_up, fresh.yaw),
      scale: fresh.scale,
    };
    // Scaling keeps the model's largest extent in the world between a hand's width and a large room.
    const extent = Math.max(...boundsSize(model.bounds), 1e-12);
    this.handles.minScale = MIN_EXTENT_M / extent;
    this.handles.maxScale = MAX_EXTENT_M / extent;
    const restored = this.lastPlacement.get(model.sourceLabel) ?? this.initial;
    this.applyPlacement(restored);
    this.placePanel(p.x, p.y, p.z);
    // The views' size for screen-space curve widths: the layer's framebuffer, split between the views.
    // three uses a projection layer (one texture per view) where the browser offers WebXR Layers, else a
    // WebGL layer split between the views.
    const state = this.session?.renderState;
    const projection = state?.layers?.[0] as { textureWidth?: number; textureHeight?: number } | undefined;
    const layer = state?.baseLayer;
    const views = Math.max(1, pose.views.length);
    const width = projection?.textureWidth ?? (layer ? layer.framebufferWidth / views : 0);
    const height = projection?.textureHeight ?? layer?.framebufferHeight ?? 0;
    if (width > 0 && height > 0) this.viewport = { width, height, pixelRatio: Math.max(1, height / 720) };
    this.placed = true;
    return true;
  }

  private applyPlacement(p: { position: Vector3; quaternion: Quaternion; scale: number }): void {
    const placement = this.viewer.placement;
    placement.position.copy(p.position);
    placement.quaternion.copy(p.quaternion);
    this.viewer.setModelScale(p.scale);
    this.afterPlacementChange();
    this.commitPlacement();
  }

  /** After the model moved or scaled (every drag frame): picking re-reads transforms, the handles follow. */
  private afterPlacementChange(): void {
    this.viewer.placement.updateMatrixWorld(true);
    this.drawing.session?.projector.updateTransforms();
    this.handles.updateLayout();
  }

  /**
   * When a placement change is done (a drag ends, a panel press): it is kept for re-entry, the brushes fit the
   * new scale's range, and the panels show the new ratio.
   */
  private commitPlacement(): void {
    const model = this.models.model;
    if (model) {
      const placement = this.viewer.placement;
      this.lastPlacement.set(model.sourceLabel, {
        position: placement.position.clone(),
        quaternion: placement.quaternion.clone(),
        scale: placement.scale.x,
      });
    }
    this.drawing.fitBrushesToRange();
  }

  private placePanel(hx: number, hy: number, hz: number): void {
    // Forward and left of the head, horizontal; the panel turns to face the head. Looking straight down: −Z.
    const horizontal = Math.hypot(_forward.x, _forward.z) > 1e-6;
    const yaw = horizontal ? Math.atan2(-_forward.x, -_forward.z) : 0;
    const fx = -Math.sin(yaw);
    const fz = -Math.cos(yaw);
    const o = this.panel.object;
    o.position.set(
      hx + fx * PANEL_OFFSET.forward + fz * PANEL_OFFSET.left,
      hy - PANEL_OFFSET.down,
      hz + fz * PANEL_OFFSET.forward - fx * PANEL_OFFSET.left,
    );
    _v.set(hx, o.position.y, hz).sub(o.position);
    o.quaternion.setFromEuler(_euler.set(0, Math.atan2(_v.x, _v.z), 0));
    // Tilt back a little: the panel sits below eye height.
    o.rotateX(-0.25);
    o.updateMatrixWorld(true);
  }

  private resetPlacement(): void {
    if (this.initial) this.applyPlacement(this.initial);
  }

  /** The model's bounding box in the placement's frame (the handles turn and scale with the placement). */
  private modelBoxInPlacement(out: Box3): Box3 {
    const model = this.models.model;
    if (!model) return out.makeEmpty();
    const b = model.bounds;
    _box.min.set(b.min[0], b.min[1], b.min[2]);
    _box.max.set(b.max[0], b.max[1], b.max[2]);
    this.viewer.placement.updateMatrixWorld(true);
    _m.copy(this.viewer.placement.matrixWorld).invert().multiply(model.root.matrixWorld);
    return out.copy(_box).applyMatrix4(_m);
  }

  // ---- routing ----

  private route(): void {
    const states = this.tracker.states;
    let hoverHit: SurfaceHit | null = null;
    for (let i = 0; i < states.length; i++) {
      const st = states[i];
      const r = this.routeOf(st);
      this.hover(st, r);
      if (r.onSurface && !hoverHit) hoverHit = r.hit;
    }
    this.router.route();
    for (let i = 0; i < states.length; i++) {
      const st = states[i];
      const r = this.routeOf(st);
      this.pokePanel(st);
      this.show(st, r);
      if (st.removed) this.dropRoute(st, r);
    }
    if (this.drawing.toolMode === 'vector' && !this.drawing.vectorTool?.isDragging)
      this.drawing.vectorTool?.hover(hoverHit);
  }

  private routeOf(st: XrSourceState): SourceRoute {
    let r = this.routes.get(st);
    if (!r) {
      const view = this.freeViews.pop() ?? new XrPointerView();
      this.viewer.scene.add(view.object);
      r = { view, onSurface: false, rayLength: undefined, ui: null, hit: new SurfaceHit() };
      this.routes.set(st, r);
    }
    return r;
  }

  private dropRoute(st: XrSourceState, r: SourceRoute): void {
    r.view.hideAll();
    this.viewer.scene.remove(r.view.object);
    this.freeViews.push(r.view);
    this.routes.delete(st);
    this.panel.setHover(st.key, null);
    this.handles.setHover(st.key, null);
    this.poke.reset(st.key);
  }

  /** What the ray points at: panel (hover highlight) or the model surface (cursor). */
  private hover(st: XrSourceState, r: SourceRoute): void {
    r.onSurface = false;
    r.rayLength = undefined;
    r.ui = null;
    if (!st.tracked || this.router.gestureOf(st) === 'draw') {
      this.panel.setHover(st.key, null);
      this.handles.setHover(st.key, null);
      return;
    }
    const onPanel = this.panel.hitTest(st.ray, this.panelHit);
    const onMenu = this.panel.hitTestMenuButton(st.ray, this.menuHit);
    const onHandle = this.handles.hitTest(st.ray, this.handleHit);
    this.handles.setHover(st.key, onHandle ? this.handleHit.handle : null);
    const uiDistance = Math.min(
      onPanel ? this.panelHit.distance : Infinity,
      onMenu ? this.menuHit.distance : Infinity,
      onHandle ? this.handleHit.distance : Infinity,
    );
    this.panel.setHover(
      st.key,
      onMenu && this.menuHit.distance <= uiDistance ? MENU_BUTTON_ID : onPanel ? this.panelHit.itemId : null,
    );
    const picker = this.drawing.session?.projector.picker;
    // Handles are drawn over the model (no depth test), so they win wherever the ray meets them; the panel and
    // the menu button win when they are nearer than the surface.
    const surfaceHit = !!picker?.pick(st.ray, r.hit);
    if (onHandle) {
      r.ui = 'handle';
      this.panel.setHover(st.key, null); // what lights up is what a press does
    } else if (surfaceHit && r.hit.distance < uiDistance) r.onSurface = true;
    else if (uiDistance < Infinity) r.ui = onMenu && this.menuHit.distance === uiDistance ? 'menu' : 'panel';
    r.rayLength = r.onSurface ? r.hit.distance : uiDistance < Infinity ? uiDistance : undefined;
  }

  // ---- what the router asks of the scene (XrRouterTargets) ----

  private readonly targets: XrRouterTargets = {
    uiUnderRay: (st) => this.routes.get(st)?.ui ?? null,
    pressUi: (st, target) => {
      this.panel.hitTest(st.ray, this.panelHit);
      const pressed =
        target === 'menu'
          ? this.panel.press(MENU_BUTTON_ID)
          : !!this.panelHit.itemId && this.panel.press(this.panelHit.itemId);
      if (pressed) this.pulse(st);
    },
    beginHandleDrag: (st) => {
      if (!this.handles.hitTest(st.ray, this.handleHit)) return false;
      return this.handles.beginRayDrag(
        st.key,
        this.handleHit.kind,
        st.ray.origin,
        st.ray.direction,
        this.handleHit.point,
      );
    },
    updateHandleDrag: (st) => this.handles.updateRayDrag(st.key, st.ray.origin, st.ray.direction),
    isNearHandle: (st) => this.nearHandle(st.penTip),
    beginDirectGrab: (st, useGrip) =>
      useGrip
        ? this.handles.beginDirectGrab(st.key, st.gripPosition, st.gripQuaternion)
        : this.handles.beginDirectGrab(st.key, st.penTip, this.handQuaternion(st)),
    updateDirectGrab: (st, useGrip) =>
      useGrip
        ? this.handles.updateDirectGrab(st.key, st.gripPosition, st.gripQuaternion)
        : this.handles.updateDirectGrab(st.key, st.penTip, this.handQuaternion(st)),
    endDrag: (st) => {
      this.handles.endDrag(st.key);
      this.commitPlacement();
    },
    claim: (sample) => this.drawing.claim(sample),
    handlePointer: (sample) => this.drawing.handlePointer(sample),
  };

  /** Jointed hands press panel items by touching them with the index fingertip. */
  private pokePanel(st: XrSourceState): void {
    // While a stroke is drawn nothing else starts (a poke on Next model would drop the stroke's session).
    if (!st.hasIndexTip || this.router.drawingSource) return;
    const item = this.poke.update(st.key, this.panel, st.indexTip, this.panelHit);
    if (item) this.panel.press(item);
  }

  private show(st: XrSourceState, r: SourceRoute): void {
    const view = r.view;
    if (!st.tracked || st.removed) {
      view.hideAll();
      return;
    }
    view.setMode(this.drawing.toolMode);
    const head = this.router.gestureOf(st) === 'draw' ? this.drawing.strokeHead : null;
    const cursorHit = head ?? (r.onSurface ? r.hit : null);
    view.showCursor(cursorHit, this.drawing.cursorRadius() * this.viewer.modelScale);
    view.showRay(st.ray, r.rayLength);
    view.showTip(st.kind === 'hand-joints' || st.kind === 'transient' ? st.penTip : null);
    view.showBody(st.kind === 'controller' && st.hasGrip ? st.gripPosition : null, st.gripQuaternion);
  }

  /** Only at a press: whether a jointed hand's pinch is within reach of a handle. */
  private nearHandle(point: Vector3): boolean {
    for (const h of this.handles.handles()) {
      if (_v.fromArray(h.position).distanceTo(point) <= DIRECT_GRAB_REACH_M) return true;
    }
    return false;
  }

  private handQuaternion(st: XrSourceState): Quaternion {
    // The hand's grip orientation where the runtime gives one, else the ray's (it turns with the hand).
    if (st.hasGrip) return _q.copy(st.gripQuaternion);
    return _q.setFromUnitVectors(_forward.set(0, 0, -1), st.ray.direction);
  }

  private pulse(st: XrSourceState): void {
    const actuator = st.source.gamepad?.hapticActuators?.[0] as
      | { pulse?: (value: number, ms: number) => Promise<boolean> }
      | undefined;
    void actuator?.pulse?.(PRESS_PULSE.intensity, PRESS_PULSE.durationMs)?.catch(() => {});
  }

  // ---- panel ----

  private onPanelPress(id: string): void {
    const d = this.drawing;
    const intents = d.intents;
    const state = this.lastState;
    if (id === MENU_BUTTON_ID) return; // the panel toggled itself
    if (id.startsWith('study-')) {
      this.study?.xrPress(id);
      return;
    }
    const followed = roomFollowTarget(id);
    if (followed !== null) {
      const placement = this.onRoomFollow(followed);
      if (placement) this.applyPlacement(placement);
      return;
    }
    if (id === 'room-share') this.onShare();
    else if (id === 'room-join') this.onJoinByCode();
    else if (id.startsWith('tool-')) intents.setTool(id.slice(5) as 'freehand' | 'vector' | 'eraser');
    else if (id.startsWith('color-')) intents.setColor(XR_SWATCHES[Number(id.slice(6))] ?? XR_SWATCHES[0]);
    else if (id === 'brush-smaller' || id === 'brush-larger') {
      const [lo, hi] = d.radiusRange();
      const r = (state?.panel.radius ?? lo) * (id === 'brush-larger' ? XR_STEP : 1 / XR_STEP);
      intents.setRadius(Math.min(hi, Math.max(lo, r)));
    } else if (id.startsWith('projection-')) intents.setProjection(id.slice(11) as 'spraycan' | 'mimicry');
    else if (id === 'undo') intents.undo();
    else if (id === 'redo') intents.redo();
    else if (id === 'clear-layer') intents.clearLayer();
    else if (id === 'vectorize') intents.vectorize();
    else if (id === 'finish-curve') intents.finishDraft(false);
    else if (id === 'snap') intents.setSnapToKeys(!d.snapsToKeys);
    else if (id === 'follow-toggle') intents.setFollow({ enabled: !d.follow.settings.enabled });
    else if (id === 'follow-cost' && state)
      intents.setFollow({ measure: nextFollowMeasure(state.vector.follow.measure) });
    else if ((id === 'corridor-narrower' || id === 'corridor-wider') && state) {
      const next = stepCorridor(state.vector.follow.corridorPercent, id === 'corridor-wider' ? 1 : -1);
      if (next !== undefined) intents.setFollow({ corridorPercent: next });
    } else if (id === 'select-several') {
      const tool = d.vectorTool;
      if (tool) tool.groupMode = !tool.groupMode;
      d.refresh();
    } else if (id === 'layer-add') intents.addLayer();
    else if (id.startsWith('layer-select-')) intents.selectLayer(id.slice(13));
    else if (id.startsWith('layer-visible-')) {
      const layerId = id.slice(14);
      const layer = state?.panel.layers.find((l) => l.id === layerId);
      if (layer) intents.setLayerVisible(layerId, !layer.visible);
    } else if (id === 'scale-up' || id === 'scale-down') {
      const scale = this.viewer.modelScale * (id === 'scale-up' ? XR_STEP : 1 / XR_STEP);
      intents.setModelScale(Math.min(this.handles.maxScale, Math.max(this.handles.minScale, scale)));
      this.afterPlacementChange();
      this.commitPlacement();
    } else if (id === 'scale-reset') this.resetPlacement();
    else if (id === 'ray-filter') {
      this.tracker.filterEnabled = !this.tracker.filterEnabled;
      d.refresh();
    } else if (id === 'model-next') this.onNextModel();
    else if (id === 'close-panel') this.panel.setOpen(false);
    else if (id === 'exit-xr') void this.exit();
    else if (id === 'save-drawing') this.onDrawingCommand('save');
    else if (id === 'export-all') this.onDrawingCommand('export-all');
    else if (id === 'start-over') {
      // No dialogs in an immersive session: a second press within 4 s confirms.
      const now = performance.now();
      if (now < this.startOverArmedUntil) {
        this.startOverArmedUntil = 0;
        this.onDrawingCommand('start-over');
      } else this.startOverArmedUntil = now + 4000;
      d.refresh();
    }
  }

  /** Mirrors the drawing's state and the room into the panel (rows rebuilt only when the layers or the Room row change). */
  private mirror(state: DrawingState): void {
    this.lastState = state;
    const signature = this.signatureOf(state);
    if (signature !== this.rowsSignature) {
      this.rowsSignature = signature;
      // The Room row last: Share, who is in the room and Follow.
      this.panel.setRows([...xrPanelRows(state), xrRoomPanelRow(this.roomRows, this.roomNote)]);
    }
    const scale = this.viewer.modelScale;
    for (const [id, itemState] of xrItemStates(
      state,
      {
        rayFilter: this.tracker.filterEnabled,
        scale,
        startOverArmed: performance.now() < this.startOverArmedUntil,
        selectSeveral: this.drawing.vectorTool?.groupMode ?? false,
      },
      this.drawing.brush.xrProjection ?? 'mimicry',
    ))
      this.panel.setItemState(id, itemState);
    for (const [id, itemState] of xrStudyItemStates(this.study?.xrState() ?? null))
      this.panel.setItemState(id, itemState);
    for (const [id, itemState] of xrRoomPanelItemStates(this.roomRows, this.roomNote))
      this.panel.setItemState(id, itemState);
    const mode = state.panel.tool;
    const color = mode === 'freehand' ? '#ff6b6b' : mode === 'vector' ? '#5cf08a' : '#f4f4f4';
    this.panel.setBanner(state.banner, color);
  }

  private signatureOf(state: DrawingState): string {
    return `${xrRowsSignature(state)}#${xrRoomPanelSignature(this.roomRows, this.roomNote)}`;
  }

  // ---- session end ----

  private readonly onVisibilityChange = () => {
    // The system took over the display (a menu, the headset taken off): end strokes cleanly.
    if (this.session?.visibilityState === 'hidden') this.releaseAll();
  };

  private readonly onSessionEnd = () => {
    // Any stroke under way ends and is committed (its samples so far are the user's work).
    this.releaseAll();
    const session = this.session;
    session?.removeEventListener('end', this.onSessionEnd);
    session?.removeEventListener('visibilitychange', this.onVisibilityChange);
    this.tracker.detach();
    this.session = null;
    this.mode = null;
    this.router.reset();
    this.viewer.xrFrame = null;
    this.panel.object.visible = false;
    this.handles.object.visible = false;
    this.viewer.exitXrView();
    this.drawing.session?.projector.updateTransforms();
    if (this.desktopRadii) [this.drawing.brush.radius, this.drawing.eraserBrush.radius] = this.desktopRadii;
    this.desktopRadii = null;
    this.drawing.fitBrushesToRange();
    // "Select several" is the panel's: the desktop has Shift/Ctrl+tap instead and no switch to turn it off.
    const vectorTool = this.drawing.vectorTool;
    if (vectorTool) vectorTool.groupMode = false;
    this.drawing.refresh();
    this.onExit();
  };

  /** Ends every gesture now (session end, display hidden): strokes commit, drags end, visuals go. */
  private releaseAll(): void {
    this.tracker.releaseAll();
    this.router.route();
    for (const [st, r] of this.routes) this.dropRoute(st, r);
    this.handles.endAll();
  }

  // ---- QA ----

  qaState(): QAXrState {
    const session = this.session;
    const placement = this.viewer.placement;
    _euler.setFromQuaternion(placement.quaternion, 'YXZ');
    return {
      presenting: !!session,
      mode: this.mode,
      blendMode: session?.environmentBlendMode ?? null,
      referenceSpace: this.referenceSpaceType,
      enabledFeatures: session?.enabledFeatures ? [...session.enabledFeatures] : [],
      sources: this.tracker.states.map((st): QAXrSource => {
        const route = this.routes.get(st);
        return {
          key: st.key,
          kind: st.kind,
          targetRayMode: st.source.targetRayMode,
          handedness: st.handedness,
          hasJoints: !!st.source.hand,
          profiles: [...st.source.profiles],
          tracked: st.tracked,
          pressed: st.pressed,
          gesture: this.router.gestureOf(st),
          pressure: st.pressure,
          pinchDistance: Number.isFinite(st.pinchDistance) ? st.pinchDistance : null,
          ray: { origin: st.ray.origin.toArray(), direction: st.ray.direction.toArray() },
          penTip: st.hasPenTip ? st.penTip.toArray() : null,
          cursor: route?.onSurface ? route.hit.pointModel.toArray() : null,
        };
      }),
      panel: {
        open: this.panel.isOpen,
        visible: this.panel.object.visible,
        menuButton: this.panel.menuButtonPosition(),
        items: this.panel.items(),
      },
      handles: this.handles.handles(),
      placement:
        session && this.placed
          ? {
              position: placement.position.toArray(),
              yaw: _euler.y,
              scale: this.viewer.modelScale,
              ratio: formatScaleRatio(this.viewer.modelScale),
              center: boundsCenter(this.models.model?.bounds ?? { min: [0, 0, 0], max: [0, 0, 0] }),
            }
          : null,
      rayFilter: this.tracker.filterEnabled,
      settings: { ...this.settings },
      brushColorHex: rgbToHex(this.drawing.brush.color),
    };
  }
}
