/**
 * What the app does with curves beyond drawing them: the Vectorize action (worker results → curves, one undo
 * step, with the bitmap policy), showing/hiding/removing the paint of vectorized strokes, and measurements
 * (length, enclosed area; cached per record, since records never change) for the selection panel and QA.
 * The area costs tens of ms on big meshes, so it is measured in the vectorize worker; the main thread
 * measures it only when there is no worker (Node) or the worker could not.
 */
import { keyIndexOf } from '../core/curves/keyIndex';
import { curveLength, enclosedArea } from '../core/curves/measure';
import { rgbToHex } from '../core/document/color';
import type { DocOp, DrawingDocument } from '../core/document/DrawingDocument';
import type { CurveId, StrokeId } from '../core/document/ids';
import type { CurveRecord } from '../core/document/records';
import type { FollowSettings } from '../core/follow/followSettings';
import type { FollowOutcome } from '../core/follow/followStroke';
import type { ModelFrame } from '../core/georef/modelFrame';
import type { History } from '../core/history/History';
import {
  type CurveOrientation,
  curveOrientation,
  formatOrientation,
  meanKeyNormal,
  orientationAxesOf,
} from '../core/orientation/curveOrientation';
import { fitPlane } from '../core/orientation/planeFit';
import type { SurfaceQuery } from '../core/surface/SurfaceQuery';
import { KEY_STRIDE, type VectorCurve } from '../core/vectorize/types';
import type { OrientationDisc } from '../scene/curves/OrientationDiscs';
import { yieldToMain } from '../scene/scheduling';
import type { CurveStyle, VectorTool } from '../tools/VectorTool';
import type { BitmapPolicy, SelectedCurveState, VectorPanelState } from './VectorPanel';

/** The parts of a model session curves need. */
export interface CurveSession {
  doc: DrawingDocument;
  vector: VectorTool;
  /** The model's surface on the main thread. */
  surface: SurfaceQuery;
  /** Bounding-box diagonal, model units. */
  diagonal: number;
  model: { units: 'm' | null; frame: ModelFrame };
  /** The drawing's undo history: a commit applied in slices is one step of it. */
  history?: History;
}

/** Operations of one commit applied per task (see CurveActions.commit). */
export const COMMIT_SLICE_OPS = 400;

/** A closed curve's enclosed area: 0 with `error` when it cannot be measured. */
export interface AreaMeasure {
  area: number;
  error?: string;
}

/** A curve's measurements, model units; `area` is null for open curves and until the area is measured. */
export interface CurveMeasure {
  length: number;
  area: number | null;
  areaError?: string;
  /** Why `area` is null for a closed curve: the worker is measuring it, or (main thread) a drag is on. */
  areaPending?: 'measuring' | 'after the drag';
}

/**
 * The area of one record against one surface (a record outlives a model switch: its document is kept).
 * `measured` is null while the worker measures; `inWorker` false means measure on the main thread.
 */
interface AreaEntry {
  surface: SurfaceQuery;
  measured: AreaMeasure | null;
  inWorker: boolean;
}

/** Vectorize jobs queued in the worker at once: enough to keep it busy, few enough for Cancel to act at once. */
const VECTORIZE_JOBS_IN_FLIGHT = 4;

/**
 * Runs `job` over `items` with at most `inFlight` running at a time, in order, and settles each like
 * Promise.allSettled. Once `stopped()` is true no new job starts; the items not started are rejected.
 */
export async function settleInTurn<T, R>(
  items: readonly T[],
  inFlight: number,
  job: (item: T) => Promise<R>,
  stopped: () => boolean = () => false,
): Promise<PromiseSettledResult<R>[]> {
  const results: PromiseSettledResult<R>[] = new Array(items.length);
  let next = 0;
  const lane = async () => {
    while (next < items.length) {
      const i = next++;
      if (stopped()) {
        results[i] = { status: 'rejected', reason: new Error('cancelled') };
        continue;
      }
      try {
        results[i] = { status: 'fulfilled', value: await job(items[i]) };
      } catch (reason) {
        results[i] = { status: 'rejected', reason };
      }
    }
  };
  await Promise.all(Array.from({ length: Math.min(inFlight, items.length) }, lane));
  return results;
}

export class CurveActions {
  bitmapPolicy: BitmapPolicy = 'keep';
  /**
   * Vectorizes one stroke of the current document in the worker, following the feature near it with
   * `follow` (set by the composition root). Null when a newer job replaced it.
   */
  vectorizeStroke:
    | ((id: StrokeId, follow: FollowSettings | null) => Promise<{ curve: VectorCurve; follow?: FollowOutcome } | null>)
    | null = null;
  /**
   * Shows Vectorize's progress (strokes done of all) with a Cancel, or hides it with null (set by the
   * controller: the shell's progress bar).
   */
  showProgress: (fraction: number | null, label?: string, cancel?: () => void) => void = () => {};
  /** How the last Vectorize with Follow went: strokes followed, and why the others were not. */
  lastFollow: { followed: number; total: number; reasons: string[] } | null = null;
  /**
   * Measures a closed curve's enclosed area off the main thread (set by the composition root); resolves
   * null when a newer request for the same curve replaced this one, rejects when the worker cannot.
   */
  measureArea: ((id: CurveId, points: Float64Array) => Promise<AreaMeasure | null>) | null = null;
  private vectorizing = false;
  private readonly areaCache = new WeakMap<CurveRecord, AreaEntry>();

  constructor(
    private readonly session: () => CurveSession | null,
    private readonly style: () => CurveStyle,
    private readonly changed: () => void,
    /** The Follow settings Vectorize uses, or null while Follow is off. */
    private readonly followSettings: () => FollowSettings | null = () => null,
    private readonly notify: (kind: 'info' | 'warning', text: string) => void = () => {},
  ) {}

  /**
   * Vectorizes strokes in the worker and adds their curves in one undo step, doing with the strokes' paint
   * what {@link bitmapPolicy} says. By default: every paint stroke that shows and has no curve yet; each
   * curve goes to its stroke's layer. Strokes removed meanwhile are skipped; a failed stroke is reported and the others still land.
   * Returns the new curves' ids.
   */
  async vectorize(strokeIds?: readonly StrokeId[]): Promise<CurveId[]> {
    const s = this.session();
    const run = this.vectorizeStroke;
    if (!s || !run || this.vectorizing) return [];
    const ids = strokeIds ?? vectorizableStrokes(s.doc).map((stroke) => stroke.id);
    if (ids.length === 0) return [];
    this.vectorizing = true;
    this.changed();
    // Several strokes show their progress and can be cancelled: jobs go out a few at a time, so Cancel
    // stops the rest from being sent, and nothing of this run lands in the drawing.
    let cancelled = false;
    const cancel = () => {
      cancelled = true;
    };
    const showsProgress = ids.length > 1;
    let finished = 0;
    const progress = () => {
      if (showsProgress && !cancelled)
        this.showProgress(finished / ids.length, `Vectorizing ${finished} of ${ids.length} strokes`, cancel);
    };
    try {
      const follow = this.followSettings();
      progress();
      const results = await settleInTurn(
        ids,
        VECTORIZE_JOBS_IN_FLIGHT,
        (id) =>
          run(id, follow).finally(() => {
            finished++;
            progress();
          }),
        () => cancelled,
      );
      if (cancelled) {
        this.notify('info', `Vectorize cancelled: ${finished} of ${ids.length} strokes were done, none was changed.`);
        return [];
      }
      if (this.session() !== s) return [];
      const ops: DocOp[] = [];
      const done: StrokeId[] = [];
      const created: CurveId[] = [];
      let followCount = 0;
      const reasons: string[] = [];
      results.forEach((result, i) => {
        const stroke = s.doc.getStroke(ids[i]);
        if (result.status !== 'fulfilled' || !result.value || !stroke) return;
        const { curve, follow: outcome } = result.value;
        const followed = follow !== null && outcome?.followed === true;
        if (follow) {
          if (followed) followCount++;
          else if (outcome?.reason) reasons.push(outcome.reason);
        }
        const id = s.doc.createId('curve');
        created.push(id);
        done.push(stroke.id);
        ops.push({
          type: 'addCurve',
          curve: {
            id,
            layerId: stroke.layerId,
            color: stroke.color,
            width: this.style().width,
            closed: curve.closed,
            smoothing: followed ? 'follow' : 'catmull-rom',
            follow: followed ? follow : null,
            keys: curve.keys,
            points: curve.curve,
            keyIndex: keyIndexOf(curve.keys, curve.curve, 1e-9 * s.diagonal),
            sourceStrokeId: stroke.id,
          },
        });
      });
      if (this.bitmapPolicy === 'hide' && done.length)
        ops.push({ type: 'setStrokesVisible', ids: done, visible: false });
      if (this.bitmapPolicy === 'remove' && done.length) ops.push({ type: 'removeStrokes', ids: done });
      if (ops.length && !(await this.commit(s, ops))) return [];
      if (follow && created.length > 0) this.reportFollow(followCount, created.length, reasons);
      return created;
    } finally {
      if (showsProgress) this.showProgress(null);
      this.vectorizing = false;
      this.changed();
    }
  }

  /**
   * Applies a run's operations as one undo step. Many (Vectorize all: 5,000 curves) go a slice per task inside one
   * history gesture: in one task, their records, autosave rows and curve views took ~0.4 s. False when the drawing
   * was replaced meanwhile (what was applied stays in its own history, as one step).
   */
  private async commit(s: CurveSession, ops: DocOp[]): Promise<boolean> {
    if (ops.length <= COMMIT_SLICE_OPS || !s.history) {
      s.doc.apply(ops);
      return true;
    }
    const gesture = s.history.beginGesture('vectorize');
    this.committingSlices = true;
    try {
      for (let from = 0; from < ops.length; from += COMMIT_SLICE_OPS) {
        if (from > 0) {
          await yieldToMain();
          if (this.session() !== s) return false;
        }
        s.doc.apply(ops.slice(from, from + COMMIT_SLICE_OPS));
      }
      return true;
    } finally {
      this.committingSlices = false;
      s.history.endGesture(gesture);
    }
  }

  /**
   * True while a commit lands in slices: the drawing tools refuse new gestures meanwhile (a stroke or a drag would
   * end its history gesture, or fold into its undo step).
   */
  get committing(): boolean {
    return this.committingSlices;
  }

  private committingSlices = false;

  /** Says how Follow went: the panel keeps it, a message says it when a stroke found no feature. */
  private reportFollow(followed: number, total: number, reasons: string[]): void {
    this.lastFollow = { followed, total, reasons: [...new Set(reasons)] };
    if (followed === total) return;
    const which = total === 1 ? 'The stroke' : `${total - followed} of ${total} strokes`;
    const why = this.lastFollow.reasons.join('; ') || 'no feature found';
    this.notify('warning', `Follow: ${which} kept the ordinary curve (${why}).`);
  }

  /** Shows, hides or removes the paint of every stroke that has a curve, in one undo step. */
  applyToVectorized(policy: BitmapPolicy): void {
    const doc = this.session()?.doc;
    if (!doc) return;
    const ids = vectorizedStrokeIds(doc);
    if (ids.length === 0) return;
    if (policy === 'remove') doc.apply({ type: 'removeStrokes', ids });
    else doc.apply({ type: 'setStrokesVisible', ids, visible: policy === 'keep' });
  }

  /**
   * A curve's structural orientation in the model's axes (cached per record: records never change). With
   * several curves, the plane through all their points together.
   */
  orientationOf(s: CurveSession, curves: readonly CurveRecord[]): CurveOrientation {
    const one = curves.length === 1 ? curves[0] : null;
    const cache = this.cacheOf(s.model.frame);
    const cached = one ? cache.orientations.get(one) : undefined;
    if (cached) return cached;
    const axes = orientationAxesOf(s.model.frame);
    let orientation: CurveOrientation;
    if (one) orientation = curveOrientation(one.points, axes, meanKeyNormal(one.keys));
    else {
      // A closed curve's repeated end point counts once, as for one curve.
      const parts = curves.map((c) =>
        c.closed && c.points.length > 3 ? c.points.subarray(0, c.points.length - 3) : c.points,
      );
      const all = new Float64Array(parts.reduce((n, p) => n + p.length, 0));
      let o = 0;
      for (const p of parts) {
        all.set(p, o);
        o += p.length;
      }
      const keys = new Float64Array(curves.reduce((n, c) => n + c.keys.length, 0));
      o = 0;
      for (const c of curves) {
        keys.set(c.keys, o);
        o += c.keys.length;
      }
      orientation = curveOrientation(all, axes, meanKeyNormal(keys));
    }
    if (one) cache.orientations.set(one, orientation);
    return orientation;
  }

  /** Orientations and discs per record, per frame: a new north or up (a new frame) measures them again. */
  private readonly caches = new WeakMap<
    ModelFrame,
    { orientations: WeakMap<CurveRecord, CurveOrientation>; discs: WeakMap<CurveRecord, OrientationDisc | null> }
  >();

  private cacheOf(frame: ModelFrame) {
    let cache = this.caches.get(frame);
    if (!cache) {
      cache = { orientations: new WeakMap(), discs: new WeakMap() };
      this.caches.set(frame, cache);
    }
    return cache;
  }

  /**
   * The orientation discs of the shown curves that define a plane: centred on the curve's points, in its
   * best-fit plane, sized to the curve (cached per record).
   */
  discsFor(s: CurveSession): OrientationDisc[] {
    const out: OrientationDisc[] = [];
    const discs = this.cacheOf(s.model.frame).discs;
    for (const curve of s.doc.getCurves()) {
      if (!s.doc.isShown(curve)) continue;
      let disc = discs.get(curve);
      if (disc === undefined) {
        disc = this.discOf(s, curve);
        discs.set(curve, disc);
      }
      if (disc) out.push(disc);
    }
    return out;
  }

  private discOf(s: CurveSession, curve: CurveRecord): OrientationDisc | null {
    const orientation = this.orientationOf(s, [curve]);
    if (orientation.undefinedReason !== undefined) return null;
    const axes = orientationAxesOf(s.model.frame);
    const points = curve.closed ? curve.points.subarray(0, curve.points.length - 3) : curve.points;
    const fit = fitPlane(points, axes);
    const [nx, ny, nz] = fit.normal;
    const up = axes.up;
    // Down the steepest slope: −up made parallel to the plane.
    const along = up[0] * nx + up[1] * ny + up[2] * nz;
    let dx = -up[0] + along * nx;
    let dy = -up[1] + along * ny;
    let dz = -up[2] + along * nz;
    const length = Math.hypot(dx, dy, dz) || 1;
    dx /= length;
    dy /= length;
    dz /= length;
    const radius = Math.min(0.04 * s.diagonal, Math.max(0.005 * s.diagonal, 0.12 * curveLength(curve.points)));
    return {
      id: curve.id,
      centre: fit.centroid,
      normal: fit.normal,
      downDip: [dx, dy, dz],
      radius,
      color: curve.color,
    };
  }

  /** The vector panel's state, but the display scale, snapping and Follow (the controller's). */
  panelState(s: CurveSession): Omit<VectorPanelState, 'modelScale' | 'snapToKeys' | 'follow' | 'showDiscs'> {
    const ids = s.vector.selectedCurveIds;
    const grouped = ids.map((id) => s.doc.getCurve(id)).filter((c): c is CurveRecord => c !== undefined);
    const groupOrientation = grouped.length > 1 ? this.orientationOf(s, grouped) : null;
    return {
      group: groupOrientation
        ? {
            count: grouped.length,
            orientation: orientationText(groupOrientation),
            orientationUndefined: groupOrientation.undefinedReason !== undefined,
          }
        : null,
      vectorizable: vectorizableStrokes(s.doc).length,
      vectorizing: this.vectorizing,
      bitmapPolicy: this.bitmapPolicy,
      vectorizedStrokes: vectorizedStrokeIds(s.doc).length,
      draftKeys: s.vector.draftKeyCount,
      selected: this.selectedCurveState(s),
      curveCount: s.doc.curveCount,
    };
  }

  /** The selection panel's view of the selected curve, with its measurements. */
  private selectedCurveState(s: CurveSession): SelectedCurveState | null {
    const curve = s.vector.selectedCurve();
    if (!curve) return null;
    return {
      id: curve.id,
      colorHex: rgbToHex(curve.color),
      width: curve.width,
      closed: curve.closed,
      smoothing: curve.smoothing,
      keyCount: curve.keys.length / KEY_STRIDE,
      selectedKey: s.vector.selection?.key ?? null,
      length: formatLength(curveLength(curve.points), s.model.units),
      area: curve.closed ? this.areaText(s, curve) : null,
      ...orientationState(this.orientationOf(s, [curve])),
    };
  }

  /**
   * Length and (closed curves) enclosed area, model units. The area is cached per record and surface; until
   * the worker answers it is null (`areaPending`), and the answer refreshes the panel.
   */
  measure(curve: CurveRecord): CurveMeasure {
    const length = curveLength(curve.points);
    const s = this.session();
    if (!curve.closed || !s) return { length, area: null };
    const entry = this.areaEntry(s, curve);
    if (entry.measured) return { length, area: entry.measured.area, areaError: entry.measured.error };
    if (entry.inWorker) return { length, area: null, areaPending: 'measuring' };
    // The main thread measures only without a worker, and not on every frame of a drag: once it ends.
    if (s.vector.isDragging) return { length, area: null, areaPending: 'after the drag' };
    entry.measured = enclosedAreaOf(curve, s.surface);
    return { length, area: entry.measured.area, areaError: entry.measured.error };
  }

  /**
   * A closed curve's enclosed area for the exports: the one already measured (by the worker or here) when the cache
   * has it, else measured now; null for open curves and loops that cannot be measured.
   */
  exportArea(curve: CurveRecord): number | null {
    const s = this.session();
    if (!curve.closed || !s) return null;
    const cached = this.areaCache.get(curve);
    const measured =
      cached?.surface === s.surface && cached.measured ? cached.measured : enclosedAreaOf(curve, s.surface);
    return measured.error ? null : measured.area;
  }

  /** The record's cache entry for the session's surface; a new one asks the worker, when there is one. */
  private areaEntry(s: CurveSession, curve: CurveRecord): AreaEntry {
    const cached = this.areaCache.get(curve);
    if (cached?.surface === s.surface) return cached;
    const entry: AreaEntry = { surface: s.surface, measured: null, inWorker: !!this.measureArea };
    this.areaCache.set(curve, entry);
    if (this.measureArea) this.measureInWorker(this.measureArea, curve, entry);
    return entry;
  }

  private measureInWorker(
    measureArea: NonNullable<CurveActions['measureArea']>,
    curve: CurveRecord,
    entry: AreaEntry,
  ): void {
    // Answers for an entry the cache no longer holds (its record's surface changed) are dropped.
    const current = () => this.areaCache.get(curve) === entry;
    // Only the current model's panel shows an answer: an old model's stays in the cache, unshown.
    const refresh = () => {
      if (this.session()?.surface === entry.surface) this.changed();
    };
    measureArea(curve.id, curve.points).then(
      (measured) => {
        if (!current()) return;
        entry.inWorker = false;
        // Superseded: a newer record of the curve is being measured; this one is asked again if shown again.
        if (!measured) this.areaCache.delete(curve);
        else {
          entry.measured = pickArea(measured);
          refresh();
        }
      },
      () => {
        if (!current()) return;
        // The worker could not: the main thread measures it on the refresh.
        entry.inWorker = false;
        refresh();
      },
    );
  }

  private areaText(s: CurveSession, curve: CurveRecord): string {
    const m = this.measure(curve);
    if (m.areaPending === 'measuring') return 'measuring…';
    if (m.areaPending === 'after the drag') return 'measured after the drag';
    return m.areaError ? `not measurable (${m.areaError})` : formatArea(m.area ?? 0, s.model.units);
  }
}

/** The area and error of a measurement, without what else it carries. */
function pickArea({ area, error }: AreaMeasure): AreaMeasure {
  return error === undefined ? { area } : { area, error };
}

function enclosedAreaOf(curve: CurveRecord, surface: SurfaceQuery): AreaMeasure {
  return pickArea(enclosedArea(curve.points, surface));
}

/** Paint strokes that show (visible, on a visible layer) and have no curve yet: what Vectorize converts. */
function vectorizableStrokes(doc: DrawingDocument) {
  const vectorized = new Set(doc.getCurves().map((c) => c.sourceStrokeId));
  return doc.getStrokes().filter((st) => !st.erase && doc.isShown(st) && !vectorized.has(st.id));
}

/** Strokes that still exist and have a curve vectorized from them. */
function vectorizedStrokeIds(doc: DrawingDocument): StrokeId[] {
  const ids = new Set<StrokeId>();
  for (const curve of doc.getCurves())
    if (curve.sourceStrokeId && doc.getStroke(curve.sourceStrokeId)) ids.add(curve.sourceStrokeId);
  return [...ids];
}

/** A length with units: mm/cm/m when the model is in metres, plain units otherwise. */
export function formatLength(length: number, units: 'm' | null): string {
  if (units !== 'm') return `${length.toPrecision(4)} units`;
  if (length < 0.1) return `${(length * 1000).toFixed(1)} mm`;
  if (length < 1) return `${(length * 100).toFixed(2)} cm`;
  return `${length.toFixed(3)} m`;
}

/** An area with units: cm²/m² when the model is in metres, plain units² otherwise. */
export function formatArea(area: number, units: 'm' | null): string {
  if (units !== 'm') return `${area.toPrecision(4)} units²`;
  if (area < 0.01) return `${(area * 1e4).toFixed(2)} cm²`;
  return `${area.toFixed(4)} m²`;
}

/** The orientation as the panel shows it: the angles with the plane's quality, or the warning. */
function orientationText(o: CurveOrientation): string {
  if (o.undefinedReason !== undefined) return `No plane: ${o.undefinedReason}`;
  return `Orientation ${formatOrientation(o)} · planarity ${o.planarity.toFixed(2)}`;
}

function orientationState(o: CurveOrientation): { orientation: string; orientationUndefined: boolean } {
  return { orientation: orientationText(o), orientationUndefined: o.undefinedReason !== undefined };
}
