import { type CompressedTexture, type Mesh, Ray, type Texture, Vector3 } from 'three';
import type { PresenceQaParticipant } from '../collab/presence/RemotePresence';
import type { CurveId, StrokeId } from '../core/document/ids';
import type { CurveRecord } from '../core/document/records';
import { S, SAMPLE_STRIDE } from '../core/document/samples';
import { serializeDocument } from '../core/document/serialize';
import type { ModelFrame } from '../core/georef/modelFrame';
import { boundsSize } from '../core/model/inspectMesh';
import { type PhaseTimesSnapshot, phaseTimes } from '../core/perf/phaseTimes';
import { createSurfacePoint } from '../core/surface/SurfaceQuery';
import type { VectorizeSettings } from '../core/vectorize/options';
import { KEY_STRIDE } from '../core/vectorize/types';
import type { CursorView } from '../scene/CursorView';
import { sha256HexSync } from '../scene/loading/contentHash';
import type { LoadedModel } from '../scene/loading/loadModel';
import { SurfaceHit } from '../scene/picking/SurfacePicker';
import { BvhSurfaceQuery } from '../scene/surface/BvhSurfaceQuery';
import type { Viewer } from '../scene/Viewer';
import type { AutosaveState } from '../storage/Autosave';
import type { AnalysisQaState } from '../ui/AnalysisPanel';
import type { AppShell, ShellMessage } from '../ui/AppShell';
import type { CollabQaState } from '../ui/CollabController';
import type { DrawingController } from '../ui/DrawingController';
import type { ModelController } from '../ui/ModelController';
import type { QAStudyState } from '../ui/StudyController';
import type { TuningQaState } from '../ui/TuningController';
import type { VectorizeController } from '../ui/VectorizeController';

/** A surface hit as plain JSON. Points and normals are in model space (the file's coordinates). */
export interface QAHit {
  point: [number, number, number];
  normal: [number, number, number];
  meshIndex: number;
  faceIndex: number;
  uv: [number, number] | null;
  distance: number;
}

export interface QAModelState {
  name: string;
  source: string;
  format: string;
  meshCount: number;
  triangleCount: number;
  vertexCount: number;
  degenerateTriangleCount: number;
  bboxMin: [number, number, number];
  bboxMax: [number, number, number];
  bboxSize: [number, number, number];
  units: 'm' | null;
  bvhReady: boolean;
  /** Textures bound to the model's materials, and how many of them are GPU-compressed (KTX2). */
  textureCount: number;
  compressedTextureCount: number;
}

/** One recorded stroke sample as JSON (model space, the file's coordinates). */
export interface QASample {
  p: [number, number, number];
  n: [number, number, number];
  uv: [number, number] | null;
  rayOrigin: [number, number, number];
  rayDir: [number, number, number];
  t: number;
  pressure: number;
  mesh: number;
  face: number;
  filled: boolean;
}

export interface QAStroke {
  id: string;
  layerId: string;
  sampleCount: number;
  color: [number, number, number];
  radius: number;
  projection: string;
  device: string;
  /** An eraser stroke. */
  erase: boolean;
  visible: boolean;
}

/** A stroke vectorized in the worker, as JSON (model space). */
export interface QAVectorized {
  closed: boolean;
  keyCount: number;
  /** Vertices of the dense on-surface polyline. */
  curvePointCount: number;
  /** Key points, xyz only (stride 3). */
  keys: number[];
  /** The dense on-surface polyline, xyz stride 3. */
  curve: number[];
  /** Milliseconds the job took in the worker. */
  workerMs: number;
}

export interface QACurve {
  id: string;
  layerId: string;
  closed: boolean;
  smoothing: string;
  color: [number, number, number];
  width: number;
  visible: boolean;
  keyCount: number;
  pointCount: number;
  /** Key positions, model space, xyz flattened. */
  keys: number[];
  sourceStrokeId: string | null;
  /** Along the surface, model units. */
  length: number;
  /** Enclosed surface area of a closed curve, model units²; null for open curves, and until the worker measured it. */
  area: number | null;
  /** A followed curve's cost settings (smoothing `follow`), else null. */
  follow: { measures: Record<string, number>; corridor: number | null } | null;
  /** A Catmull-Rom curve's own kind and points per span (live tuning), or null for the defaults. */
  spline: { catmullRomKind: string; samplesPerSpan: number } | null;
  /** The best-fit plane of its points (model's axes): dip and dip direction, degrees, and its quality; or why none. */
  orientation: {
    dip: number | null;
    dipDirection: number | null;
    planarity: number;
    linearity: number;
    strength: number;
    undefinedReason: string | null;
  };
}

/** One XR input source, as the XR controller sees it this frame (world = the XR reference space). */
export interface QAXrSource {
  key: number;
  /** How it decides "pressed": hand-joints (pinch), hand-select (HoloLens 2), controller, transient, screen. */
  kind: string;
  targetRayMode: string;
  handedness: string;
  /** Whether `inputSource.hand` exists (false on HoloLens 2 Edge). */
  hasJoints: boolean;
  profiles: string[];
  tracked: boolean;
  pressed: boolean;
  /** What its press went to: none, panel, handle, draw, grab. */
  gesture: string;
  pressure: number;
  /** Index–thumb tip distance, metres (jointed hands). */
  pinchDistance: number | null;
  /** The (filtered) target ray, world. */
  ray: { origin: number[]; direction: number[] };
  penTip: number[] | null;
  /** Where the ray meets the model, model space; null when it hits nothing or the panel first. */
  cursor: number[] | null;
}

export interface QAXrState {
  presenting: boolean;
  mode: string | null;
  blendMode: string | null;
  /** The reference space the session uses: local-floor if granted, else local. */
  referenceSpace: string | null;
  enabledFeatures: string[];
  sources: QAXrSource[];
  panel: {
    open: boolean;
    visible: boolean;
    menuButton: [number, number, number];
    /** Every panel item with its world centre (aim a ray at `position` to press it). */
    items: {
      id: string;
      label: string;
      position: [number, number, number];
      active: boolean;
      disabled: boolean;
      visible: boolean;
    }[];
  };
  /** Manipulation handles (grab bar, corner scale handles), world centres. */
  handles: { kind: 'grab' | 'scale'; position: [number, number, number] }[];
  /** The model's placement in the world: bounding-box centre position, yaw, world per model unit, "1 : N". */
  placement: {
    position: number[];
    yaw: number;
    scale: number;
    ratio: string;
    /** The bounding-box centre in model space (what `position` places). */
    center: [number, number, number];
  } | null;
  rayFilter: boolean;
  settings: { framebufferScaleFactor: number; foveation: number };
  brushColorHex: string;
}

/** What the lazily loaded XR controller tells the QA handle. */
export interface XrQaProvider {
  qaState(): QAXrState;
  readonly frameStats: { summary(): QAState['paintFrames'] };
}

export interface QAState {
  /** True once the first load (default, ?model= or fallback) has finished, successfully or not. */
  ready: boolean;
  loading: boolean;
  /** Successful loads so far; wait for it to grow after opening a file. */
  loadCount: number;
  /** Loads whose result was dropped because a newer load or Cancel superseded them (they finished anyway). */
  loadsDropped: number;
  model: QAModelState | null;
  mode: 'freehand' | 'vector' | 'eraser';
  brush: { color: [number, number, number]; radius: number; projection: string } | null;
  layers: { id: string; name: string; visible: boolean; strokeCount: number }[];
  activeLayerId: string | null;
  strokes: QAStroke[];
  /** Paint targets: whether the model can be painted, texels and GPU bytes in use. */
  paint: {
    paintable: boolean;
    gpuBytes: number;
    sizes: number[];
    /** The last change that repainted layers from the document: layers, strokes replayed, main-thread ms. */
    lastRebuild: { layers: number; strokes: number; ms: number } | null;
    /** Strokes a sliced replay (a large open or restore) has still to paint: 0 once the paint shows the document. */
    replaying: number;
  } | null;
  /** What three's renderer holds on the GPU (`renderer.info`): geometries, textures, shader programs (read-only). */
  renderer: {
    geometries: number;
    textures: number;
    programs: number;
    /** MSAA of the view: off under a software renderer unless `?antialias=on`. */
    antialias: boolean;
    /** The WebGL renderer's name, and whether it is a software one (SwiftShader, llvmpipe…). */
    rendererName: string;
    software: boolean;
  };
  /** CPU cost of the per-frame paint submit while drawing (stamp upload + GPU command encoding). */
  paintFrames: { frames: number; medianMs: number; p95Ms: number; maxMs: number; meanDrawCalls: number };
  cursor: { visible: boolean; color: string; point: [number, number, number] | null };
  /** `ready` once the vectorize worker holds the current model's surface. */
  vectorizer: { ready: boolean };
  curves: QACurve[];
  selection: { curveId: string; key: number | null } | null;
  /** Orientation discs drawn on the model (the panel's "Orientation discs"): whether shown, and how many. */
  orientationDiscs: { shown: boolean; count: number };
  /** Every selected curve: the panel's one and those Shift/Ctrl+tapped beside it (document order). */
  selectedCurveIds: string[];
  /** Follow's settings and how the last Vectorize with Follow went. */
  follow: {
    enabled: boolean;
    measures: Record<string, number>;
    corridor: number | null;
    last: { followed: number; total: number; reasons: string[] } | null;
  };
  /** Points of the Tapline being drawn (0: none). */
  draftKeys: number;
  /** Whether vector-mode taps and dragged keys snap to other curves' key points. */
  snapToKeys: boolean;
  modelScale: number;
  /** Undo and redo steps of the current model's document, and the bytes of records they keep alive (estimate). */
  history: { undo: number; redo: number; heldBytes: number };
  messages: ShellMessage[];
  frameCount: number;
  /** WebXR: what the browser offers (`supported`), and the session's state (empty until the XR module loads). */
  xr: QAXrState & { supported: { ar: boolean; vr: boolean } };
  /** The app's own time for its XR frame work (input → projection → stroke → paint submit → panel), ms. */
  xrFrames: QAState['paintFrames'];
  /**
   * Autosave of the open drawing: `revision` counts its committed changes, `savedRevision` the highest one on
   * disk; `pending` writes in flight; `lastError` the last failure (null once writes work); `persisted` what
   * `navigator.storage.persist()` answered; `writable` false in a read-only tab; `readOnly` the drawing's state.
   */
  autosave: AutosaveState & { readOnly: boolean };
  /**
   * Live tuning of the selected curves: `active` (the section shows), `curveIds` tuned, `excluded` (`curveId`,
   * `reason`), `settings` (`tolerancePct`, `tolerance` = fraction of D, `smoothing`, `catmullRomKind`,
   * `samplesPerSpan`, `follow`), `pending`, `preview` per curve (`keyCount`, `pointCount`, `maxDistance`,
   * `meanDistance`, model units) or null, `heatmap` (`curveId`, `min`, `max`, `units`) or null, `tradeoff` per
   * tolerance (`tolerance` fraction of D, `reductionPct`, `meanPctD`, `maxPctD`) or null, `error`.
   */
  tuning: TuningQaState;
  /**
   * The Analysis panel: `open`, `computing`, `error`; each measured stroke's figures (`strokeId`, `curveId` and the
   * metrics report's fields: `freehandPointCount`, `keyCount`, `dataSize`, `deviation`, `deviationOnSurface`,
   * `smoothness`, …) and the drawing's (`total`); every bar's client rectangle (`chart`, `series`, `strokeId`,
   * `curveId`, `x`, `y`, `width`, `height`); the stroke whose bars are highlighted and the one outlined in 3D.
   */
  analysis: AnalysisQaState;
  /** The current model's frame: offset added on export, up axis, georeference. */
  frame: {
    offset: [number, number, number];
    up: string;
    georeference: { origin: [number, number, number]; epsg: number | null; source: string } | null;
  } | null;
  /**
   * Study mode: `open` (the reference copy shows), `active` (a task runs), `task`, `participant`, `method`,
   * `timeLimitMs`, `deltaPctD` (δ, % of D), `reference` (`kind`, `pointCount`, `closed`, `curveId`, `sample`: ≤ 64
   * of its points, `points`: all, flat xyz) or null, `dots` (the training's ten dots, model space, in order; aim
   * with `modelToScreen`) or null, `copyOffset` (model units), `hiddenCurveIds` (reference curves hidden while
   * study mode is open), `restored`, `attempts` (the scored records, as in the results CSV), `answers`
   * (questionnaires), `status` (the panel's line), `shortStatus` (the XR panel's), `computing`,
   * `questionnaireOpen`. Null before study mode exists.
   */
  study: QAStudyState | null;
  /**
   * Live collaboration: `status` (none, connecting, joining, synced, offline, refused), `roomId`, `role` (edit or
   * view), `synced`, `joined` (the document is mirrored), `lastError` (a refusal, a refused record), `unsyncedChanges`
   * (local changes the server has not confirmed) and `rejectedRecords`.
   */
  collab: CollabQaState;
  /**
   * Presence in the room: `inRoom`, `following` (the client id followed, or null), `shown` (participants drawn in the
   * scene) and `participants` (the others: `clientId`, `name`, `colour`, `role`, `inXr`, `cursor` (model space) or
   * null, `hasRay`, `hasHead`, `liveStroke` (`id`, `points` arrived) or null).
   */
  presence: PresenceQaState;
}

export interface PresenceQaState {
  inRoom: boolean;
  following: number | null;
  shown: number;
  participants: PresenceQaParticipant[];
}

/**
 * `window.draw2vector`: the documented automation handle for QA (Playwright, also against a
 * production build). It observes and aims; it never changes the document: tests drive the UI.
 */
export interface Draw2VectorHandle {
  readonly version: string;
  state(): QAState;
  /** Client (CSS pixel) position of a model-space point; `inView` false when off screen or behind. */
  modelToScreen(point: [number, number, number]): { x: number; y: number; inView: boolean } | null;
  /** The surface hit under a client (CSS pixel) position, or null. */
  screenToSurface(x: number, y: number): QAHit | null;
  /** Renders a frame and reads the canvas pixel under a client position: [r, g, b, a] 0..255. */
  readPixel(x: number, y: number): [number, number, number, number];
  /** Fraction of canvas pixels that differ from the background colour (a render smoke test). */
  coverage(): number;
  /** Resolves once the paint shows the whole document (a large open or restore replays it in slices). */
  whenPainted(): Promise<void>;
  /**
   * SHA-256 of the document's records as serialized (not its per-participant active layer): equal in every
   * participant of a room that holds the same document. Null without a model.
   */
  documentHash(): string | null;
  /** Undoes / redoes one step, as Ctrl+Z / Ctrl+Shift+Z do; false when refused or nothing to do. */
  undo(): boolean;
  redo(): boolean;
  /** Stops and resumes rendering (benchmarks measure loading without software-GL frames). */
  setRenderingPaused(paused: boolean): void;
  /** `state().frameCount` without the snapshot: polled every animation frame on drawings of thousands of records. */
  frameCount(): number;
  /**
   * The app's always-on main-thread phase timers (render, paint-replay slice, document load…): per phase count,
   * total and longest, and the recent phases of 16 ms or more on the page clock (to match a `longtask` entry).
   */
  phaseTimes(): PhaseTimesSnapshot;
  /** Every sample of a stroke, or null if it does not exist. */
  strokeSamples(id: string): QASample[] | null;
  /**
   * A texel of the paint at a mesh's UV: of one layer, or (layerId omitted) of the composited,
   * seam-dilated display texture. RGBA 0..255 (premultiplied), or null when not paintable.
   */
  readPaint(meshIndex: number, u: number, v: number, layerId?: string): [number, number, number, number] | null;
  /** Painted texels (alpha > 0) of one layer on one mesh, and the texture size. */
  paintedTexels(meshIndex: number, layerId?: string): { count: number; size: number } | null;
  /**
   * Vectorizes a stroke of the current drawing in the worker (the document is not changed). Null when a
   * newer call for the same stroke superseded this one; rejects with a message naming the stroke.
   */
  vectorize(strokeId: string, settings?: Partial<VectorizeSettings>): Promise<QAVectorized | null>;
  /** Distance (model units) from a model-space point to the surface, on the main thread; null without a model. */
  surfaceDistance(x: number, y: number, z: number): number | null;
  /** Switches the tool, as the palette buttons do. */
  setTool(mode: 'freehand' | 'vector' | 'eraser'): void;
  /** The Vectorize button: converts the active layer's strokes (or the given ones); resolves the new curve ids. */
  vectorizeStrokes(strokeIds?: string[]): Promise<string[]>;
  /** Dense on-surface points of a curve, model space, xyz flattened; null when there is no such curve. */
  curvePoints(id: string): number[] | null;
  /** Selects a curve (and key) as a tap would; null deselects. False when the curve does not exist. */
  selectCurve(id: string | null, key?: number | null): boolean;
  /** Adds a curve to the selection or takes it out, as Shift/Ctrl+tap does. False when there is no such curve. */
  toggleCurveInSelection(id: string): boolean;
  /** Changes the Follow settings as the panel does (`mix` in the CLI's syntax, corridor in % of D). */
  setFollow(changes: { enabled?: boolean; measure?: string; mix?: string; corridorPercent?: number | null }): void;
  /** World (the XR reference space, or the desktop scene) position of a model-space point. */
  modelToWorld(point: [number, number, number]): [number, number, number] | null;
  /** Model-space position of a world point. */
  worldToModel(point: [number, number, number]): [number, number, number] | null;
  /** Eraser / model scale controls, as the panel sets them. */
  setEraserRadius(radius: number): void;
  setModelScale(scale: number): void;
  /** A few colours sampled evenly along what a curve shows (sRGB 0..255): heat-map colours, or its own colour. */
  curveColors(id: string, count?: number): [number, number, number][] | null;
}

declare global {
  interface Window {
    draw2vector?: Draw2VectorHandle;
  }
}

/**
 * Curve listings per record (an edit makes a new record) and model frame: state() is polled on drawings of thousands
 * of curves, and a listing copies keys and measures length and orientation. Only a closed curve's area is read anew
 * (the worker measures it later). Callers get a shallow copy; its arrays are shared, read-only.
 */
const curveListings = new WeakMap<CurveRecord, { frame: unknown; listing: QACurve }>();

function describeCurve(c: CurveRecord, drawing: DrawingController): QACurve {
  const frame = drawing.session?.model.frame;
  const cached = curveListings.get(c);
  if (cached && cached.frame === frame)
    return { ...cached.listing, area: c.closed ? drawing.curveActions.measure(c).area : null };
  const listing = listCurve(c, drawing);
  curveListings.set(c, { frame, listing });
  return { ...listing };
}

function listCurve(c: CurveRecord, drawing: DrawingController): QACurve {
  const keys: number[] = [];
  for (let k = 0; k < c.keys.length; k += KEY_STRIDE) keys.push(c.keys[k], c.keys[k + 1], c.keys[k + 2]);
  const measured = drawing.curveActions.measure(c);
  return {
    id: c.id,
    layerId: c.layerId,
    closed: c.closed,
    smoothing: c.smoothing,
    color: [...c.color],
    width: c.width,
    visible: c.visible,
    keyCount: c.keys.length / KEY_STRIDE,
    pointCount: c.points.length / 3,
    keys,
    sourceStrokeId: c.sourceStrokeId,
    length: measured.length,
    area: measured.area,
    follow: c.follow ? { measures: { ...c.follow.measures }, corridor: c.follow.corridor } : null,
    spline: c.spline ? { ...c.spline } : null,
    orientation: orientationJsonOf(drawing, c),
  };
}

function orientationJsonOf(drawing: DrawingController, c: CurveRecord): QACurve['orientation'] {
  const s = drawing.session;
  const o = s ? drawing.curveActions.orientationOf(s, [c]) : null;
  if (!o)
    return { dip: null, dipDirection: null, planarity: 0, linearity: 0, strength: 0, undefinedReason: 'no model' };
  const { planarity, linearity, strength } = o;
  return o.undefinedReason !== undefined
    ? { dip: null, dipDirection: null, planarity, linearity, strength, undefinedReason: o.undefinedReason }
    : { dip: o.dip, dipDirection: o.dipDirection, planarity, linearity, strength, undefinedReason: null };
}

const EMPTY_FRAMES = { frames: 0, medianMs: 0, p95Ms: 0, maxMs: 0, meanDrawCalls: 0 };
/** The Analysis panel before its chunk has loaded: closed, nothing measured. */
const NO_ANALYSIS: AnalysisQaState = {
  open: false,
  computing: false,
  error: null,
  strokes: [],
  total: null,
  bars: [],
  highlightedStrokeId: null,
  outlinedStrokeId: null,
};

/** Presence before the app wired it, and outside a room. */
const NO_PRESENCE: PresenceQaState = { inRoom: false, following: null, shown: 0, participants: [] };

const NO_COLLAB: CollabQaState = {
  status: 'none',
  roomId: null,
  role: null,
  synced: false,
  joined: false,
  lastError: null,
  unsyncedChanges: 0,
  rejectedRecords: 0,
};

/** The XR state before the XR module has loaded (the browser offers no immersive mode, or not yet checked). */
const NO_XR: QAXrState = {
  presenting: false,
  mode: null,
  blendMode: null,
  referenceSpace: null,
  enabledFeatures: [],
  sources: [],
  panel: { open: false, visible: false, menuButton: [0, 0, 0], items: [] },
  handles: [],
  placement: null,
  rayFilter: true,
  settings: { framebufferScaleFactor: 1, foveation: 0 },
  brushColorHex: '',
};

function countTextures(meshes: readonly Mesh[]): { textureCount: number; compressedTextureCount: number } {
  const textures = new Set<Texture>();
  for (const mesh of meshes) {
    for (const material of Array.isArray(mesh.material) ? mesh.material : [mesh.material]) {
      for (const value of Object.values(material)) if ((value as Texture)?.isTexture) textures.add(value as Texture);
    }
  }
  const compressed = [...textures].filter((t) => (t as CompressedTexture).isCompressedTexture).length;
  return { textureCount: textures.size, compressedTextureCount: compressed };
}

function frameJson(frame: ModelFrame): QAState['frame'] {
  const g = frame.georeference;
  return {
    offset: [...frame.offset],
    up: frame.up,
    georeference: g ? { origin: [...g.origin], epsg: g.epsg, source: g.source } : null,
  };
}

export function installQAHandle(deps: {
  version: string;
  viewer: Viewer;
  shell: AppShell;
  models: ModelController;
  cursor: CursorView;
  drawing: DrawingController;
  vectorizer: VectorizeController;
  isReady: () => boolean;
  autosave: () => AutosaveState;
  /** The XR controller, once its chunk has loaded. */
  xr: () => XrQaProvider | null;
  /** The Analysis panel, once its chunk has loaded. */
  analysis?: () => AnalysisQaState | null;
  tuning: () => TuningQaState;
  study?: () => QAStudyState;
  collab?: () => CollabQaState;
  presence?: () => PresenceQaState;
}): Draw2VectorHandle {
  const { viewer, shell, models, cursor, drawing, vectorizer } = deps;
  // surfaceDistance: one query per model, built on first use (the BVHs exist already); weakly held, so a model
  // replaced since is not kept alive by the handle.
  const surfaceQueries = new WeakMap<LoadedModel, BvhSurfaceQuery>();
  const closest = createSurfacePoint();
  const ray = new Ray();
  const hit = new SurfaceHit();
  const world = new Vector3();
  const modelToWorld = (p: [number, number, number]) => {
    const m = models.model;
    if (!m) return null;
    return world.set(p[0], p[1], p[2]).applyMatrix4(m.root.matrixWorld);
  };
  const readCanvas = (x0: number, y0: number, w: number, h: number) => {
    // Render and read in the same task: no preserveDrawingBuffer needed.
    viewer.renderNow();
    const gl = viewer.renderer.getContext();
    const out = new Uint8Array(w * h * 4);
    gl.readPixels(x0, y0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, out);
    return out;
  };
  const handle: Draw2VectorHandle = {
    version: deps.version,
    state() {
      const m = models.model;
      const cursorPoint =
        cursor.visible && m
          ? world.copy(cursor.object.position).applyMatrix4(m.root.matrixWorld.clone().invert())
          : null;
      return {
        ready: deps.isReady(),
        loading: models.loading,
        loadCount: models.loadCount,
        loadsDropped: models.droppedLoads,
        model: m
          ? {
              name: m.name,
              source: m.sourceLabel,
              format: m.format,
              meshCount: m.meshes.length,
              triangleCount: m.triangleCount,
              vertexCount: m.vertexCount,
              degenerateTriangleCount: m.degenerateTriangleCount,
              bboxMin: [...m.bounds.min],
              bboxMax: [...m.bounds.max],
              bboxSize: boundsSize(m.bounds),
              units: m.units,
              bvhReady: m.meshes.every((mesh) => Boolean(mesh.geometry.boundsTree)),
              ...countTextures(m.meshes),
            }
          : null,
        mode: drawing.toolMode,
        brush: drawing.session
          ? { color: [...drawing.brush.color], radius: drawing.brush.radius, projection: drawing.brush.projection }
          : null,
        layers: drawing.session
          ? drawing.session.doc.getLayers().map((l) => ({
              id: l.id,
              name: l.name,
              visible: l.visible,
              strokeCount: drawing.session!.doc.getStrokes(l.id).length,
            }))
          : [],
        activeLayerId: drawing.session?.doc.activeLayerId ?? null,
        strokes: drawing.session
          ? drawing.session.doc.getStrokes().map((st) => ({
              id: st.id,
              layerId: st.layerId,
              sampleCount: st.samples.length / SAMPLE_STRIDE,
              color: [...st.color],
              radius: st.radius,
              projection: st.projection,
              device: st.device,
              erase: st.erase,
              visible: st.visible,
            }))
          : [],
        paint: drawing.session
          ? {
              paintable: drawing.session.paint.isPaintable,
              gpuBytes: drawing.session.paint.gpuBytes,
              sizes: drawing.session.model.meshes.map((_, i) => drawing.session!.paint.sizeOf(i)),
              lastRebuild: drawing.session.sync.lastRebuild,
              replaying: drawing.session.sync.replayPending,
            }
          : null,
        renderer: {
          geometries: viewer.renderer.info.memory.geometries,
          textures: viewer.renderer.info.memory.textures,
          programs: viewer.renderer.info.programs?.length ?? 0,
          antialias: viewer.rendering.antialias,
          rendererName: viewer.rendering.rendererName,
          software: viewer.rendering.software,
        },
        paintFrames: drawing.frameStats.summary(),
        cursor: {
          visible: cursor.visible,
          color: cursor.mode === 'freehand' ? 'red' : cursor.mode === 'vector' ? 'green' : 'white',
          point: cursorPoint ? [cursorPoint.x, cursorPoint.y, cursorPoint.z] : null,
        },
        vectorizer: { ready: vectorizer.ready },
        curves: drawing.session ? drawing.session.doc.getCurves().map((c) => describeCurve(c, drawing)) : [],
        selection: drawing.vectorTool?.selection
          ? { curveId: drawing.vectorTool.selection.curveId, key: drawing.vectorTool.selection.key }
          : null,
        selectedCurveIds: drawing.vectorTool?.selectedCurveIds ?? [],
        orientationDiscs: { shown: drawing.showsDiscs, count: drawing.session?.discs.count ?? 0 },
        follow: {
          ...drawing.follow.settings,
          measures: { ...drawing.follow.settings.measures },
          last: drawing.curveActions.lastFollow,
        },
        draftKeys: drawing.vectorTool?.draftKeyCount ?? 0,
        snapToKeys: drawing.snapsToKeys,
        modelScale: viewer.modelScale,
        history: {
          undo: drawing.session?.history.undoCount ?? 0,
          redo: drawing.session?.history.redoCount ?? 0,
          heldBytes: drawing.session?.history.heldBytes ?? 0,
        },
        messages: shell.log.slice(-20),
        frameCount: viewer.frameCount,
        xr: { ...(deps.xr()?.qaState() ?? NO_XR), supported: shell.xrSupport },
        xrFrames: deps.xr()?.frameStats.summary() ?? EMPTY_FRAMES,
        autosave: { ...deps.autosave(), readOnly: drawing.readOnly },
        frame: models.model ? frameJson(models.model.frame) : null,
        analysis: deps.analysis?.() ?? NO_ANALYSIS,
        tuning: deps.tuning(),
        study: deps.study?.() ?? null,
        collab: deps.collab?.() ?? NO_COLLAB,
        presence: deps.presence?.() ?? NO_PRESENCE,
      };
    },
    modelToWorld(p) {
      const w = modelToWorld(p);
      return w ? [w.x, w.y, w.z] : null;
    },
    worldToModel(p) {
      const m = models.model;
      if (!m) return null;
      m.root.updateMatrixWorld();
      const v = new Vector3(p[0], p[1], p[2]).applyMatrix4(m.root.matrixWorld.clone().invert());
      return [v.x, v.y, v.z];
    },
    modelToScreen(p) {
      const w = modelToWorld(p);
      return w ? viewer.clientFromWorld(w) : null;
    },
    screenToSurface(x, y) {
      const picker = drawing.session?.projector.picker;
      if (!picker) return null;
      viewer.camera.updateMatrixWorld();
      if (!picker.pick(viewer.rayFromClient(x, y, ray), hit)) return null;
      return {
        point: hit.pointModel.toArray() as [number, number, number],
        normal: hit.normalModel.toArray() as [number, number, number],
        meshIndex: hit.meshIndex,
        faceIndex: hit.faceIndex,
        uv: hit.hasUV ? [hit.uv.x, hit.uv.y] : null,
        distance: hit.distance,
      };
    },
    readPixel(x, y) {
      const rect = viewer.canvas.getBoundingClientRect();
      const ratio = viewer.renderer.getPixelRatio();
      const px = Math.floor((x - rect.left) * ratio);
      const py = Math.floor((rect.bottom - y) * ratio);
      const p = readCanvas(px, py, 1, 1);
      return [p[0], p[1], p[2], p[3]];
    },
    documentHash() {
      const doc = drawing.session?.doc;
      if (!doc) return null;
      return sha256HexSync(new TextEncoder().encode(serializeDocument({ records: doc.getSnapshot().records })));
    },
    whenPainted() {
      return drawing.session?.sync.whenReplayed() ?? Promise.resolve();
    },
    coverage() {
      const gl = viewer.renderer.getContext();
      const w = gl.drawingBufferWidth;
      const h = gl.drawingBufferHeight;
      const pixels = readCanvas(0, 0, w, h);
      const [br, bg, bb] = [pixels[0], pixels[1], pixels[2]];
      let differing = 0;
      for (let i = 0; i < pixels.length; i += 4) {
        if (Math.abs(pixels[i] - br) + Math.abs(pixels[i + 1] - bg) + Math.abs(pixels[i + 2] - bb) > 12) differing++;
      }
      return differing / (w * h);
    },
    setRenderingPaused(paused) {
      viewer.setPaused(paused);
    },
    frameCount() {
      return viewer.frameCount;
    },
    phaseTimes() {
      return phaseTimes.snapshot();
    },
    undo() {
      return drawing.undo();
    },
    redo() {
      return drawing.redo();
    },
    strokeSamples(id) {
      const stroke = drawing.session?.doc.getStroke(id as StrokeId);
      if (!stroke) return null;
      const a = stroke.samples;
      const out: QASample[] = [];
      for (let o = 0; o < a.length; o += SAMPLE_STRIDE) {
        out.push({
          p: [a[o + S.px], a[o + S.py], a[o + S.pz]],
          n: [a[o + S.nx], a[o + S.ny], a[o + S.nz]],
          uv: Number.isNaN(a[o + S.u]) ? null : [a[o + S.u], a[o + S.v]],
          rayOrigin: [a[o + S.ox], a[o + S.oy], a[o + S.oz]],
          rayDir: [a[o + S.dx], a[o + S.dy], a[o + S.dz]],
          t: a[o + S.t],
          pressure: a[o + S.pressure],
          mesh: a[o + S.mesh],
          face: a[o + S.face],
          filled: a[o + S.filled] === 1,
        });
      }
      return out;
    },
    readPaint(meshIndex, u, v, layerId) {
      return drawing.session?.paint.readTexel(meshIndex, layerId ?? null, u, v) ?? null;
    },
    paintedTexels(meshIndex, layerId) {
      const session = drawing.session;
      if (!session) return null;
      session.paint.flush(true);
      const layer = session.paint.readLayer(meshIndex, layerId ?? session.doc.activeLayerId);
      if (!layer) return null;
      let count = 0;
      for (let i = 3; i < layer.pixels.length; i += 4) if (layer.pixels[i] > 0) count++;
      return { count, size: layer.size };
    },
    async vectorize(strokeId, settings) {
      const outcome = await vectorizer.vectorizeStrokeTimed(strokeId, settings);
      if (!outcome) return null;
      const { keys, curve, closed } = outcome.curve;
      const keyCount = keys.length / KEY_STRIDE;
      const xyz: number[] = [];
      for (let k = 0; k < keyCount; k++)
        xyz.push(keys[k * KEY_STRIDE], keys[k * KEY_STRIDE + 1], keys[k * KEY_STRIDE + 2]);
      return {
        closed,
        keyCount,
        curvePointCount: curve.length / 3,
        keys: xyz,
        curve: Array.from(curve),
        workerMs: outcome.workerMilliseconds,
      };
    },
    setTool(mode) {
      drawing.setToolMode(mode);
    },
    vectorizeStrokes(ids) {
      return drawing.curveActions.vectorize(ids as StrokeId[] | undefined);
    },
    curvePoints(id) {
      const curve = drawing.session?.doc.getCurve(id as CurveId);
      return curve ? Array.from(curve.points) : null;
    },
    selectCurve(id, key = null) {
      const tool = drawing.vectorTool;
      if (!tool) return false;
      if (id === null) {
        tool.select(null);
        return true;
      }
      const curve = drawing.session?.doc.getCurve(id as CurveId);
      if (!curve) return false;
      tool.select({
        curveId: curve.id,
        key: key !== null && key >= 0 && key < curve.keys.length / KEY_STRIDE ? key : null,
      });
      return true;
    },
    toggleCurveInSelection(id) {
      const tool = drawing.vectorTool;
      if (!tool || !drawing.session?.doc.getCurve(id as CurveId)) return false;
      tool.toggleInSelection(id as CurveId);
      return true;
    },
    setFollow(changes) {
      drawing.setFollow(changes as Parameters<DrawingController['setFollow']>[0]);
    },
    setEraserRadius(radius) {
      if (radius > 0 && Number.isFinite(radius)) drawing.eraserBrush.radius = radius;
    },
    setModelScale(scale) {
      drawing.setModelScale(scale);
    },
    curveColors(id, count = 5) {
      return drawing.session?.curves.sampledColors(id as CurveId, count) ?? null;
    },
    surfaceDistance(x, y, z) {
      const m = models.model;
      if (!m) return null;
      const query = surfaceQueries.get(m) ?? BvhSurfaceQuery.fromModel(m);
      surfaceQueries.set(m, query);
      if (!query.closestPoint(x, y, z, Infinity, closest)) return null;
      return Math.hypot(closest.x - x, closest.y - y, closest.z - z);
    },
  };
  window.draw2vector = handle;
  return handle;
}
