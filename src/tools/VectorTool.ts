import {
  type BuildCurveOptions,
  type BuiltCurve,
  buildCurve,
  rebuildAround,
  splineOptions,
} from '../core/curves/buildCurve';
import { insertKey, nearestKey, nearestOnCurve, removeKey, replaceKey } from '../core/curves/editKeys';
import type { DrawingDocument } from '../core/document/DrawingDocument';
import type { CurveId } from '../core/document/ids';
import type { CurveRecord, CurveSpline, Rgb } from '../core/document/records';
import type { FollowSettings } from '../core/follow/followSettings';
import type { FollowContext } from '../core/follow/followStroke';
import type { Gesture, History } from '../core/history/History';
import { createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../core/surface/SurfaceQuery';
import type { CurveSmoothing } from '../core/vectorize/options';
import { KEY_STRIDE, readKey, writeKey } from '../core/vectorize/types';
import type { PointerSample } from '../input/pointer';
import { SurfaceHit } from '../scene/picking/SurfacePicker';
import type { SurfaceProjector } from '../scene/projection/SurfaceProjector';

/** What the vector tool needs to know about the current look of new curves. */
export interface CurveStyle {
  color: Rgb;
  /** CSS pixels. */
  width: number;
}

/** The selected curve and, if any, its selected key point. */
export interface CurveSelection {
  curveId: CurveId;
  key: number | null;
}

/** What the tool shows besides the document: the selection's handles and the Tapline being drawn. */
export interface VectorToolView {
  setSelection(id: CurveId | null, key: number | null): void;
  setDraft(points: Float64Array | null, keys: Float64Array | null): void;
  /** The curve a tap would select (under the cursor), shown highlighted; null for none. */
  setHover(id: CurveId | null): void;
  /** The curves selected together (Shift/Ctrl+tap), highlighted; empty for none. */
  setGroup(ids: readonly CurveId[]): void;
  /** Curves the view keeps out of sight although the document shows them (study references): not pickable. */
  hides?(id: CurveId): boolean;
}

/**
 * A pick tolerance in model units (what {@link VectorTool} takes) that looks the same at any distance and display
 * scale: `spread` world units per world unit of distance from the ray's origin, at the hit's distance (world),
 * divided by the world length of a model unit (SurfaceProjector.worldPerModel). On screen, spread =
 * pixels · 2·tan(fov / 2) / viewport height; in XR, the tangent of a fixed angle.
 */
export function pickToleranceAt(hit: SurfaceHit, spread: number, worldPerModel: number): number {
  return (hit.distance * spread) / worldPerModel;
}

/** Tapline curves join their taps with straight lines laid on the surface, as in the paper's vector mode. */
const TAPLINE_SMOOTHING: CurveSmoothing = 'none';

/**
 * Vector mode ("Tapline", the green cursor) and curve editing, in model space:
 * - tap the surface to place points; consecutive points join with surface-following segments; Enter (or
 *   {@link finishDraft}) ends an open curve, a tap on the first point closes it, Escape cancels;
 * - tap a curve to select it: its key points show as handles; drag a handle along the surface (the curve
 *   re-smooths and re-projects live, one undo step per drag); tap the selected curve between handles to
 *   insert a key point there; {@link deleteSelection} removes the selected key point or the curve;
 * - tap empty surface to deselect;
 * - Tapline taps and dragged keys snap to the key points of other visible curves nearby ({@link snapToKeys}).
 * Every document change goes through `doc.apply`, so undo covers it; the selection is not in the document.
 */
export class VectorTool {
  selection: CurveSelection | null = null;
  /** The Tapline's keys so far (stride KEY_STRIDE); records copy what they keep, so it is passed as is. */
  private draftKeys: Float64Array = new Float64Array(0);
  /** The rubber band's two keys: the last tap and the cursor. */
  private readonly bandKeys = new Float64Array(2 * KEY_STRIDE);
  private draftCurve: BuiltCurve | null = null;
  private drag: { curveId: CurveId; key: number; gesture: Gesture; built: BuiltCurve } | null = null;
  private readonly hit = new SurfaceHit();
  /** Curves selected beside {@link selection} (Shift/Ctrl+tap). */
  private group = new Set<CurveId>();
  /** Every tap on a curve toggles it in the selection (the XR panel's "Select several"). */
  groupMode = false;
  /**
   * Feature following (core/follow/), set by the controller: the context to follow with the given settings
   * (null while the model's look is not available: spans are then laid as surface lines).
   */
  followContext: (settings: FollowSettings) => FollowContext | null = () => null;
  /** The Follow settings new Tapline segments follow the feature with; null while Follow is off. */
  taplineFollow: () => FollowSettings | null = () => null;
  private readonly point = createSurfacePoint();
  /** Curves made by this tool (the QA handle reads it). */
  lastCurveId: CurveId | null = null;
  /**
   * Whether a Tapline tap or a dragged key near a key point of another visible curve takes that key's exact
   * place (so fault lines join exactly); within the pick tolerance. On by default, as in CAD tools.
   */
  snapToKeys = true;

  constructor(
    private readonly doc: DrawingDocument,
    private readonly history: History,
    private readonly projector: SurfaceProjector,
    private readonly surface: SurfaceQuery,
    private readonly modelDiagonal: number,
    private readonly view: VectorToolView,
    private readonly style: () => CurveStyle,
    /** Pick tolerance in model units for a hit (a few pixels at its distance). */
    private readonly pickTolerance: (hit: SurfaceHit) => number,
    private readonly changed: () => void,
  ) {}

  get isDrawingTapline(): boolean {
    return this.draftKeys.length > 0;
  }

  get draftKeyCount(): number {
    return this.draftKeys.length / KEY_STRIDE;
  }

  get isDragging(): boolean {
    return this.drag !== null;
  }

  /** On press: a press on the surface is the tool's (to place, select, insert or drag). */
  claim(sample: PointerSample): boolean {
    return this.projector.pick(sample.ray, this.hit);
  }

  handle(sample: PointerSample): void {
    switch (sample.phase) {
      case 'down':
        if (this.projector.pick(sample.ray, this.hit)) this.press(sample.addToSelection || this.groupMode);
        break;
      case 'move':
        if (this.drag && sample.pressed && this.projector.pick(sample.ray, this.hit)) this.dragTo();
        break;
      case 'up':
        this.endDrag(true);
        break;
      case 'cancel':
        this.endDrag(false);
        break;
    }
  }

  /** Ends the Tapline as an open curve (a single tap makes a one-point curve). */
  finishDraft(closed = false): CurveId | null {
    if (!this.isDrawingTapline) return null;
    const keys = this.draftKeys;
    const count = keys.length / KEY_STRIDE;
    const isClosed = closed && count >= 3;
    const follow = this.taplineFollow();
    const smoothing: CurveSmoothing = follow ? 'follow' : TAPLINE_SMOOTHING;
    const built = this.finishedDraft(keys, isClosed, smoothing, follow);
    const id = this.doc.createId('curve');
    const { color, width } = this.style();
    this.doc.apply({
      type: 'addCurve',
      curve: {
        id,
        layerId: this.doc.activeLayerId,
        color,
        width,
        closed: built.closed,
        smoothing,
        follow,
        keys,
        points: built.points,
        keyIndex: built.keyIndex,
      },
    });
    this.cancelDraft();
    this.lastCurveId = id;
    this.select({ curveId: id, key: null });
    return id;
  }

  cancelDraft(): void {
    this.draftKeys = new Float64Array(0);
    this.draftCurve = null;
    this.view.setDraft(null, null);
    this.changed();
  }

  select(selection: CurveSelection | null): void {
    this.selection = selection;
    if (this.group.size > 0) {
      this.group.clear();
      this.view.setGroup([]);
    }
    this.view.setSelection(selection?.curveId ?? null, selection?.key ?? null);
    this.changed();
  }

  /**
   * Puts a curve into the selection beside the others, or takes it out (Shift/Ctrl+tap; in XR the panel's
   * "Select several" makes every tap do it). The curve tapped last is the one the panel edits.
   */
  toggleInSelection(id: CurveId): void {
    if (!this.doc.getCurve(id)) return;
    const members = new Set(this.selectedCurveIds);
    if (members.has(id)) members.delete(id);
    else members.add(id);
    const primary = members.has(id) ? id : ([...members].pop() ?? null);
    this.selection = primary ? { curveId: primary, key: null } : null;
    this.group = members;
    this.view.setSelection(primary, null);
    this.view.setGroup(members.size > 1 ? [...members] : []);
    this.changed();
  }

  /** Every selected curve that still exists: the panel's one and those selected beside it, in document order. */
  get selectedCurveIds(): CurveId[] {
    const ids = new Set(this.group);
    if (this.selection) ids.add(this.selection.curveId);
    return this.doc
      .getCurves()
      .filter((c) => ids.has(c.id))
      .map((c) => c.id);
  }

  /** The selected curve, if it still exists (after an undo it may not: then the selection clears). */
  selectedCurve(): CurveRecord | undefined {
    const id = this.selection?.curveId;
    const curve = id ? this.doc.getCurve(id) : undefined;
    if (id && !curve) this.select(null);
    else if (curve && this.selection?.key != null && this.selection.key >= curve.keys.length / KEY_STRIDE)
      this.select({ curveId: curve.id, key: null });
    return curve;
  }

  /** Deletes the selected key point (a curve needs one key; a closed one three, or it opens), else the curve. */
  deleteSelection(): boolean {
    const curve = this.selectedCurve();
    if (!curve || this.drag) return false;
    const key = this.selection?.key;
    const count = curve.keys.length / KEY_STRIDE;
    if (key == null || count <= 1) {
      this.doc.apply({ type: 'removeCurves', ids: [curve.id] });
      this.select(null);
      return true;
    }
    const keys = removeKey(curve.keys, key);
    this.relay(curve, keys, curve.closed && count - 1 >= 3);
    this.select({ curveId: curve.id, key: null });
    return true;
  }

  /** Opens a closed curve or closes an open one (three keys or more). */
  setClosed(closed: boolean): boolean {
    const curve = this.selectedCurve();
    if (!curve || curve.closed === closed || (closed && curve.keys.length / KEY_STRIDE < 3)) return false;
    this.relay(curve, curve.keys, closed);
    return true;
  }

  /**
   * Lays the selected curve again with another smoothing, in one undo step. `follow` follows the feature
   * between its keys with the curve's own cost settings, or `followSettings` when it has none yet.
   */
  setSmoothing(smoothing: CurveSmoothing, followSettings: FollowSettings | null = null): boolean {
    const curve = this.selectedCurve();
    if (!curve || curve.smoothing === smoothing) return false;
    if (smoothing === 'follow' && !curve.follow && !followSettings) return false;
    this.relay(curve, curve.keys, curve.closed, smoothing, curve.follow ?? followSettings);
    return true;
  }

  /**
   * Moves key `key` of the selected curve to `to` (the QA handle and tests use it; drags do the same). A
   * point off the surface goes to its closest surface point: a key never leaves the surface.
   */
  moveKey(key: number, to: SurfacePoint): boolean {
    const curve = this.selectedCurve();
    if (!curve || !(key >= 0 && key < curve.keys.length / KEY_STRIDE) || !this.onSurface(to)) return false;
    this.relay(curve, replaceKey(curve.keys, key, this.projected), curve.closed);
    return true;
  }

  /** Inserts a key point at `at` (put onto the surface) into the key span it lies nearest to; −1 if refused. */
  insertKeyAt(curve: CurveRecord, at: SurfacePoint): number {
    if (!this.doc.getCurve(curve.id) || !this.onSurface(at)) return -1;
    const p = this.projected;
    const near = nearestOnCurve(curve.points, curve.keyIndex, curve.closed, p.x, p.y, p.z);
    const index = near.span + 1;
    this.relay(curve, insertKey(curve.keys, index, p), curve.closed);
    this.select({ curveId: curve.id, key: index });
    return index;
  }

  private readonly projected = createSurfacePoint();

  /** The surface point closest to `p` into {@link projected}; false for non-finite input or an empty surface. */
  private onSurface(p: SurfacePoint): boolean {
    if (![p.x, p.y, p.z].every(Number.isFinite)) return false;
    return this.surface.closestPoint(p.x, p.y, p.z, Number.POSITIVE_INFINITY, this.projected);
  }

  /**
   * The cursor moved (or left the surface): highlights the curve a tap would select, and rebuilds the
   * Tapline preview towards the cursor (rubber band).
   */
  hover(hit: SurfaceHit | null): void {
    if (!this.isDrawingTapline || !this.draftCurve) {
      let id: CurveId | null = null;
      if (hit && !this.drag) {
        const p = this.fromHit(hit, this.point);
        id = this.curveNear(p, this.pickTolerance(hit))?.id ?? null;
      }
      this.view.setHover(id);
      return;
    }
    this.view.setHover(null);
    if (!hit) {
      this.view.setDraft(this.draftCurve.points, this.draftKeys);
      return;
    }
    // The last segment to the cursor, laid on the surface like the others.
    const keys = this.draftKeys;
    this.bandKeys.set(keys.subarray(keys.length - KEY_STRIDE));
    // The band ends where a tap would put the point: snapped, if it would snap.
    const end = this.fromHit(hit, this.point);
    this.snap(end, this.pickTolerance(hit), null);
    writeKey(this.bandKeys, 1, end);
    const follow = this.taplineFollow();
    const band = buildCurve(
      this.bandKeys,
      false,
      follow ? 'follow' : TAPLINE_SMOOTHING,
      this.surface,
      this.modelDiagonal,
      this.layOptions(follow),
    );
    this.view.setDraft(joinSpan(this.draftCurve.points, band.points), keys);
  }

  dispose(): void {
    this.endDrag(false);
    this.cancelDraft();
  }

  // ---- internals ----

  private press(addToSelection = false): void {
    const tolerance = this.pickTolerance(this.hit);
    this.fromHit(this.hit, this.point);
    const p = this.point;
    if (this.isDrawingTapline) {
      const first = nearestKey(this.draftKeys.subarray(0, KEY_STRIDE), p.x, p.y, p.z);
      if (this.draftKeyCount >= 3 && first.distance <= tolerance) this.finishDraft(true);
      else {
        this.snap(p, tolerance, null);
        this.addDraftKey(p);
      }
      return;
    }
    if (addToSelection) {
      const picked = this.curveNear(p, tolerance);
      if (picked) this.toggleInSelection(picked.id);
      return;
    }
    const selected = this.selectedCurve();
    if (selected) {
      const key = nearestKey(selected.keys, p.x, p.y, p.z);
      if (key.distance <= tolerance) {
        this.select({ curveId: selected.id, key: key.index });
        this.startDrag(selected, key.index);
        return;
      }
      const near = nearestOnCurve(selected.points, selected.keyIndex, selected.closed, p.x, p.y, p.z);
      if (near.distance <= tolerance) {
        this.insertKeyAt(selected, p);
        return;
      }
    }
    const picked = this.curveNear(p, tolerance);
    if (picked) this.select({ curveId: picked.id, key: null });
    else if (selected) this.select(null);
    else this.addDraftKey(p);
  }

  /**
   * With {@link snapToKeys}: moves p onto the nearest key point of a visible curve (not `except`) within
   * the tolerance, copying the key exactly (position, normal, mesh, face). Whether it snapped.
   */
  private snap(p: SurfacePoint, tolerance: number, except: CurveId | null): boolean {
    if (!this.snapToKeys) return false;
    let source: Float64Array | null = null;
    let index = -1;
    let bestDistance = tolerance;
    for (const curve of this.doc.getCurves()) {
      if (curve.id === except || !this.pickable(curve)) continue;
      const near = nearestKey(curve.keys, p.x, p.y, p.z);
      if (near.index >= 0 && near.distance <= bestDistance) {
        source = curve.keys;
        index = near.index;
        bestDistance = near.distance;
      }
    }
    if (!source) return false;
    readKey(source, index, p);
    return true;
  }

  /** Shown by the document and not hidden by the view: what a tap may select or snap to. */
  private pickable(curve: CurveRecord): boolean {
    return this.doc.isShown(curve) && !this.view.hides?.(curve.id);
  }

  /** The visible curve nearest to p within the tolerance (topmost layer first on ties). */
  private curveNear(p: SurfacePoint, tolerance: number): CurveRecord | null {
    let best: CurveRecord | null = null;
    let bestDistance = tolerance;
    for (const curve of this.doc.getCurves()) {
      if (!this.pickable(curve)) continue;
      const near = nearestOnCurve(curve.points, curve.keyIndex, curve.closed, p.x, p.y, p.z);
      if (near.distance <= bestDistance) {
        best = curve;
        bestDistance = near.distance;
      }
    }
    return best;
  }

  /**
   * The draft laid as the finished curve: its spans are laid already (span by span, as buildCurve lays them),
   * so only a closing span is added. Laid afresh when the draft is not there or Follow changed meanwhile.
   */
  private finishedDraft(
    keys: Float64Array,
    closed: boolean,
    smoothing: CurveSmoothing,
    follow: FollowSettings | null,
  ): BuiltCurve {
    const draft = this.draftCurve;
    const count = keys.length / KEY_STRIDE;
    const fresh = () => buildCurve(keys, closed, smoothing, this.surface, this.modelDiagonal, this.layOptions(follow));
    if (!draft || draft.keyIndex.length !== count || this.draftSmoothing !== smoothing || count < 2) return fresh();
    if (!closed) return draft;
    this.bandKeys.set(keys.subarray((count - 1) * KEY_STRIDE));
    this.bandKeys.set(keys.subarray(0, KEY_STRIDE), KEY_STRIDE);
    const span = buildCurve(this.bandKeys, false, smoothing, this.surface, this.modelDiagonal, this.layOptions(follow));
    const points = joinSpan(draft.points, span.points);
    // Exactly the first point again at the end, as buildCurve closes a loop.
    points.set(points.subarray(0, 3), points.length - 3);
    return { points, keyIndex: draft.keyIndex.slice(), closed: true };
  }

  /** The smoothing the draft was laid with (Follow may be switched while a Tapline is drawn). */
  private draftSmoothing: CurveSmoothing = TAPLINE_SMOOTHING;

  private addDraftKey(p: SurfacePoint): void {
    this.draftKeys = insertKey(this.draftKeys, this.draftKeyCount, p);
    const follow = this.taplineFollow();
    const smoothing = follow ? 'follow' : TAPLINE_SMOOTHING;
    const previous = this.draftCurve;
    const count = this.draftKeyCount;
    if (previous && count >= 2 && previous.keyIndex.length === count - 1 && this.draftSmoothing === smoothing) {
      // Only the new segment is laid (followed): a long Tapline costs the same per tap as a short one.
      this.bandKeys.set(this.draftKeys.subarray((count - 2) * KEY_STRIDE));
      const span = buildCurve(
        this.bandKeys,
        false,
        smoothing,
        this.surface,
        this.modelDiagonal,
        this.layOptions(follow),
      );
      const points = joinSpan(previous.points, span.points);
      const keyIndex = new Int32Array(count);
      keyIndex.set(previous.keyIndex);
      keyIndex[count - 1] = points.length / 3 - 1;
      this.draftCurve = { points, keyIndex, closed: false };
    } else {
      this.draftSmoothing = smoothing;
      this.draftCurve = buildCurve(
        this.draftKeys,
        false,
        smoothing,
        this.surface,
        this.modelDiagonal,
        this.layOptions(follow),
      );
    }
    this.view.setDraft(this.draftCurve.points, this.draftKeys);
    this.changed();
  }

  private startDrag(curve: CurveRecord, key: number): void {
    const gesture = this.history.beginGesture('Move key point');
    const built: BuiltCurve = { points: curve.points, keyIndex: curve.keyIndex, closed: curve.closed };
    this.drag = { curveId: curve.id, key, gesture, built };
  }

  private dragTo(): void {
    const drag = this.drag!;
    const curve = this.doc.getCurve(drag.curveId);
    if (!curve) return;
    this.fromHit(this.hit, this.point);
    this.snap(this.point, this.pickTolerance(this.hit), curve.id);
    const keys = replaceKey(curve.keys, drag.key, this.point);
    // Only the spans the key shapes are laid again: live at any curve length.
    drag.built = rebuildAround(
      drag.built,
      keys,
      drag.key,
      curve.closed,
      curve.smoothing,
      this.surface,
      this.modelDiagonal,
      this.layOptions(curve.smoothing === 'follow' ? curve.follow : null, curve.spline),
    );
    this.doc.apply({
      type: 'updateCurve',
      id: curve.id,
      changes: { keys, points: drag.built.points, keyIndex: drag.built.keyIndex, closed: drag.built.closed },
    });
  }

  private endDrag(commit: boolean): void {
    const drag = this.drag;
    if (!drag) return;
    this.drag = null;
    if (commit) this.history.endGesture(drag.gesture);
    else this.history.cancelGesture(drag.gesture);
    this.changed();
  }

  /** Lays a curve again from new keys (and closed flag, smoothing) and writes it to the document. */
  private relay(
    curve: CurveRecord,
    keys: Float64Array,
    closed: boolean,
    smoothing = curve.smoothing,
    follow = curve.follow,
  ): void {
    const options = this.layOptions(smoothing === 'follow' ? follow : null, curve.spline);
    const built = buildCurve(keys, closed, smoothing, this.surface, this.modelDiagonal, options);
    this.doc.apply({
      type: 'updateCurve',
      id: curve.id,
      changes: { keys, points: built.points, keyIndex: built.keyIndex, closed: built.closed, smoothing, follow },
    });
  }

  /** buildCurve's options for a curve followed with `follow` (none for other curves), laid with its own spline. */
  private layOptions(follow: FollowSettings | null, spline: CurveSpline | null = null): BuildCurveOptions {
    return { ...splineOptions(spline), follow: follow ? this.followContext(follow) : null };
  }

  private fromHit(hit: SurfaceHit, out: SurfacePoint): SurfacePoint {
    out.x = hit.pointModel.x;
    out.y = hit.pointModel.y;
    out.z = hit.pointModel.z;
    out.nx = hit.normalModel.x;
    out.ny = hit.normalModel.y;
    out.nz = hit.normalModel.z;
    out.mesh = hit.meshIndex;
    out.face = hit.faceIndex;
    return out;
  }
}

/** A laid polyline with the next span appended (the span starts on the polyline's last point, kept once). */
function joinSpan(points: Float64Array, span: Float64Array): Float64Array {
  const out = new Float64Array(points.length + span.length - 3);
  out.set(points);
  out.set(span.subarray(3), points.length);
  return out;
}
