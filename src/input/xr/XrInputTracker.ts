import { Quaternion, Ray, Vector3 } from 'three';
import { type OneEuroClock, OneEuroFilter, type OneEuroSettings } from '../../core/math/oneEuro';

/**
 * How a source decides "pressed":
 * - `hand-joints`: a tracked hand with joints (Quest, most runtimes): our pinch hysteresis on the distance
 *   between the index and thumb tips; select events are ignored (runtimes, and the emulator, fire select as
 *   soon as a pinch begins).
 * - `hand-select`: a hand without joints — HoloLens 2 Edge since version 110 reports `hand === null` — whose
 *   target ray still fires select on an air tap: select events decide.
 * - `controller`: a tracked controller: select (trigger) decides, the trigger's value is pressure.
 * - `transient`: visionOS gaze-and-pinch (`transient-pointer`), which exists only while pinched: pressed while
 *   it lives (select events), the ray starts along the gaze, the grip (the pinch) is the pen tip.
 * - `screen`: anything else (gaze, screen): select events decide, no pen tip.
 */
export type XrSourceKind = 'hand-joints' | 'hand-select' | 'controller' | 'transient' | 'screen';

/** Pinch hysteresis (metres between the index-finger and thumb tip joint centres): start at or below, ... */
export const PINCH_START_M = 0.015;
/** ... release above. Between the two the state holds, so a pinch that eases while drawing keeps drawing. */
export const PINCH_RELEASE_M = 0.03;
/** Pinch strength → pressure: 0 at this distance, ... */
const PINCH_OPEN_M = 0.04;
/** ... 1 at this one (tips touching). */
const PINCH_CLOSED_M = 0.005;
/** A pressed source whose pose stays lost this long is released (its stroke ends and is kept). */
export const LOST_TRACKING_RELEASE_MS = 100;

/**
 * Jitter filter of the target rays (One-Euro), metres and unit-direction components. A hand ray's angular
 * jitter of ~0.3° moves its hit by ~6 mm at 1.2 m; at rest the filter removes most of it, and at drawing
 * speeds its cutoff rises above 10 Hz so the lag stays below a frame or two.
 */
export const RAY_ORIGIN_FILTER: OneEuroSettings = { minCutoffHz: 1.5, beta: 12, derivativeCutoffHz: 1 };
export const RAY_DIRECTION_FILTER: OneEuroSettings = { minCutoffHz: 1.5, beta: 6, derivativeCutoffHz: 1 };

let nextKey = 1000;

/** What the tracker knows of one input source, refreshed every frame; the objects are reused. */
export class XrSourceState {
  /** Stable pointer id while the source lives (the PointerSample's pointerId). */
  readonly key = nextKey++;
  kind: XrSourceKind = 'screen';
  handedness: XRHandedness = 'none';
  /** Target ray, world (= reference) space, filtered when the filter is on. */
  readonly ray = new Ray();
  /** The unfiltered target ray of this frame. */
  readonly rawRay = new Ray();
  /** Whether the target ray's pose was known this frame. */
  tracked = false;
  /** The physical pen tip, world space: pinch midpoint, controller ray origin, transient grip. */
  readonly penTip = new Vector3();
  hasPenTip = false;
  /** Grip pose (controllers, transient pointers), world; for direct grabs. */
  readonly gripPosition = new Vector3();
  readonly gripQuaternion = new Quaternion();
  hasGrip = false;
  /** Index fingertip, world (jointed hands): for poking the panel. */
  readonly indexTip = new Vector3();
  hasIndexTip = false;
  /** Index–thumb tip distance, metres; Infinity without joints. */
  pinchDistance = Number.POSITIVE_INFINITY;
  /** The drawing button (pinch, air tap, trigger) is held. */
  pressed = false;
  /** Pressed since the previous update / released since the previous update. */
  justPressed = false;
  justReleased = false;
  /** The squeeze (grip) button is held: a direct grab on controllers. */
  squeezed = false;
  justSqueezed = false;
  justUnsqueezed = false;
  /** 0..1: pinch strength, trigger value, 0.5 when unknown. */
  pressure = 0.5;
  /** The source has gone (disconnected, or a transient pointer released); dropped at the next update. */
  removed = false;

  /** Select and squeeze events between updates. */
  readonly select = new EventButton();
  readonly squeeze = new EventButton();
  lostSinceMs = Number.NaN;
  jointsLostSinceMs = Number.NaN;
  seenFrame = 0;
  readonly originFilter = new OneEuroFilter(3, RAY_ORIGIN_FILTER);
  readonly directionFilter = new OneEuroFilter(3, RAY_DIRECTION_FILTER);

  constructor(public source: XRInputSource) {}
}

const _m = new Float64Array(3);
const _tip = new Vector3();
const _thumb = new Vector3();

/**
 * XR input over the raw WebXR API (not three's controller groups, whose slots follow arrival order): once per
 * frame, {@link update} reads every input source's target ray, grip and joints, applies the pressed logic of
 * its {@link XrSourceKind}, and leaves one {@link XrSourceState} per source with this frame's transitions.
 * Select and squeeze events only count between updates. Nothing allocates per frame except what the browser's
 * own `getPose` returns; a new source allocates its state once.
 */
export class XrInputTracker {
  /** Live sources, in arrival order; removed ones stay one update with `removed` set. */
  readonly states: XrSourceState[] = [];
  /** The One-Euro jitter filter on target rays (on by default; the panel can switch it off). */
  filterEnabled = true;
  private readonly bySource = new Map<XRInputSource, XrSourceState>();
  private session: XRSession | null = null;
  private frameNumber = 0;
  private readonly clock: OneEuroClock = { nowMs: 0 };

  attach(session: XRSession): void {
    this.detach();
    this.session = session;
    session.addEventListener('selectstart', this.onSelectStart);
    session.addEventListener('selectend', this.onSelectEnd);
    session.addEventListener('squeezestart', this.onSqueezeStart);
    session.addEventListener('squeezeend', this.onSqueezeEnd);
  }

  detach(): void {
    const s = this.session;
    if (s) {
      s.removeEventListener('selectstart', this.onSelectStart);
      s.removeEventListener('selectend', this.onSelectEnd);
      s.removeEventListener('squeezestart', this.onSqueezeStart);
      s.removeEventListener('squeezeend', this.onSqueezeEnd);
    }
    this.session = null;
    this.states.length = 0;
    this.bySource.clear();
  }

  /**
   * Marks every source released and removed (the session ended, or tracking stopped for good): consumers see
   * `justReleased` once, so a stroke under way ends cleanly and is kept.
   */
  releaseAll(): void {
    for (const st of this.states) markGone(st);
  }

  /** Refreshes every source from `frame` (poses in `space`, the world), at `timeMs`. */
  update(frame: XRFrame, space: XRReferenceSpace, timeMs: number): void {
    // The frame's time is read from this field below, not passed on: V8 boxes doubles passed as arguments.
    this.clock.nowMs = timeMs;
    const frameNumber = ++this.frameNumber;
    // Drop what was removed last frame (consumers have seen its release).
    for (let i = this.states.length - 1; i >= 0; i--) {
      if (this.states[i].removed) {
        this.bySource.delete(this.states[i].source);
        this.states.splice(i, 1);
      }
    }
    const sources = frame.session.inputSources;
    for (let i = 0; i < sources.length; i++) {
      const source = sources[i];
      let st = this.bySource.get(source);
      if (!st) {
        st = new XrSourceState(source);
        this.bySource.set(source, st);
        this.states.push(st);
      }
      st.seenFrame = frameNumber;
      this.refresh(st, frame, space);
    }
    for (const st of this.states) {
      if (st.seenFrame === frameNumber) continue;
      // Disconnected, or a transient pointer's pinch released: a release, then gone.
      markGone(st);
    }
  }

  /** The state of a source, if tracked. */
  stateOf(source: XRInputSource): XrSourceState | undefined {
    return this.bySource.get(source);
  }

  private refresh(st: XrSourceState, frame: XRFrame, space: XRReferenceSpace): void {
    const source = st.source;
    st.handedness = source.handedness;
    st.kind = kindOf(source);

    // Target ray.
    const rayPose = frame.getPose(source.targetRaySpace, space);
    const wasTracked = st.tracked;
    st.tracked = !!rayPose;
    if (rayPose) {
      // Component by component: V8 boxes doubles passed to calls it does not inline (Vector3.set and friends),
      // and this runs for every source every frame.
      const p = rayPose.transform.position;
      const o = rayPose.transform.orientation;
      const origin = st.rawRay.origin;
      origin.x = p.x;
      origin.y = p.y;
      origin.z = p.z;
      rotateForward(o.x, o.y, o.z, o.w, st.rawRay.direction);
      if (!wasTracked) {
        st.originFilter.reset();
        st.directionFilter.reset();
      }
      if (this.filterEnabled) filterRay(st, this.clock);
      else st.ray.copy(st.rawRay);
      st.lostSinceMs = Number.NaN;
    } else if (Number.isNaN(st.lostSinceMs)) {
      st.lostSinceMs = this.clock.nowMs;
    }

    // Grip.
    const gripPose = source.gripSpace ? frame.getPose(source.gripSpace, space) : undefined;
    st.hasGrip = !!gripPose;
    if (gripPose) {
      const p = gripPose.transform.position;
      const o = gripPose.transform.orientation;
      const g = st.gripPosition;
      g.x = p.x;
      g.y = p.y;
      g.z = p.z;
      st.gripQuaternion.set(o.x, o.y, o.z, o.w);
    }

    // Joints: pinch distance, pen tip at the tips' midpoint, index tip for poking.
    st.hasIndexTip = false;
    st.pinchDistance = Number.POSITIVE_INFINITY;
    if (st.kind === 'hand-joints') {
      const hand = source.hand!;
      const index = hand.get('index-finger-tip');
      const thumb = hand.get('thumb-tip');
      const ip = index && frame.getJointPose ? frame.getJointPose(index, space) : undefined;
      const tp = thumb && frame.getJointPose ? frame.getJointPose(thumb, space) : undefined;
      if (ip && tp) {
        const a = ip.transform.position;
        const b = tp.transform.position;
        _tip.x = a.x;
        _tip.y = a.y;
        _tip.z = a.z;
        _thumb.x = b.x;
        _thumb.y = b.y;
        _thumb.z = b.z;
        st.indexTip.copy(_tip);
        st.hasIndexTip = true;
        const dx = a.x - b.x;
        const dy = a.y - b.y;
        const dz = a.z - b.z;
        st.pinchDistance = Math.sqrt(dx * dx + dy * dy + dz * dz);
      }
    }

    this.updatePressed(st);
    this.updatePenTip(st);
  }

  private updatePressed(st: XrSourceState): void {
    const timeMs = this.clock.nowMs;
    const wasPressed = st.pressed;
    const wasSqueezed = st.squeezed;
    let pressed: boolean;
    if (st.kind === 'hand-joints') {
      // Our hysteresis decides; select events are ignored (they start at the first hint of a pinch).
      pressed = wasPressed;
      if (Number.isFinite(st.pinchDistance)) {
        if (!pressed && st.pinchDistance <= PINCH_START_M) pressed = true;
        else if (pressed && st.pinchDistance > PINCH_RELEASE_M) pressed = false;
        const strength = (PINCH_OPEN_M - st.pinchDistance) / (PINCH_OPEN_M - PINCH_CLOSED_M);
        st.pressure = strength < 0 ? 0 : strength > 1 ? 1 : strength;
      }
      st.select.clear();
    } else {
      pressed = st.select.consume(wasPressed);
      const trigger = st.kind === 'controller' ? st.source.gamepad?.buttons[0] : undefined;
      // The trigger's value is pressure; a press the gamepad does not (yet) show as a value counts as half.
      st.pressure = trigger && trigger.value > 0 ? clamp01(trigger.value) : 0.5;
    }
    let squeezed = st.squeeze.consume(wasSqueezed);
    // A jointed hand whose joints are lost (its ray may still be tracked) counts as lost for the pinch.
    if (st.kind === 'hand-joints' && !Number.isFinite(st.pinchDistance)) {
      if (Number.isNaN(st.jointsLostSinceMs)) st.jointsLostSinceMs = timeMs;
      if (timeMs - st.jointsLostSinceMs >= LOST_TRACKING_RELEASE_MS) pressed = false;
    } else st.jointsLostSinceMs = Number.NaN;
    // Lost tracking for longer than the grace period: release (the stroke so far is kept).
    if (!st.tracked && !Number.isNaN(st.lostSinceMs) && timeMs - st.lostSinceMs >= LOST_TRACKING_RELEASE_MS) {
      pressed = false;
      squeezed = false;
    }
    st.pressed = pressed;
    st.justPressed = pressed && !wasPressed;
    st.justReleased = !pressed && wasPressed;
    st.squeezed = squeezed;
    st.justSqueezed = squeezed && !wasSqueezed;
    st.justUnsqueezed = !squeezed && wasSqueezed;
  }

  private updatePenTip(st: XrSourceState): void {
    st.hasPenTip = true;
    if (st.kind === 'hand-joints' && Number.isFinite(st.pinchDistance)) {
      // The midpoint of the tips: both close on it, so closing the pinch does not move the pen.
      const t = st.penTip;
      t.x = (_tip.x + _thumb.x) * 0.5;
      t.y = (_tip.y + _thumb.y) * 0.5;
      t.z = (_tip.z + _thumb.z) * 0.5;
    } else if (st.kind === 'transient' && st.hasGrip) {
      st.penTip.copy(st.gripPosition);
    } else if (st.kind === 'controller' || st.kind === 'hand-select') {
      // The ray's origin moves with the controller's tip or the hand (HoloLens 2's hand ray starts at the hand).
      st.penTip.copy(st.rawRay.origin);
    } else {
      st.hasPenTip = false;
    }
  }

  private readonly onSelectStart = (e: Event) => this.buttonOf(e, 'select')?.start();
  private readonly onSelectEnd = (e: Event) => this.buttonOf(e, 'select')?.end();
  private readonly onSqueezeStart = (e: Event) => this.buttonOf(e, 'squeeze')?.start();
  private readonly onSqueezeEnd = (e: Event) => this.buttonOf(e, 'squeeze')?.end();

  private buttonOf(e: Event, which: 'select' | 'squeeze'): EventButton | null {
    const source = (e as XRInputSourceEvent).inputSource;
    if (!source) return null;
    let st = this.bySource.get(source);
    if (!st) {
      // A transient pointer's selectstart can arrive before the first frame that lists it.
      st = new XrSourceState(source);
      st.kind = kindOf(source);
      this.bySource.set(source, st);
      this.states.push(st);
    }
    return st[which];
  }
}

/**
 * A button driven by start/end events between frames. A whole press that starts and ends between two frames
 * (a quick air tap) still shows as pressed for one frame and released at the next.
 */
export class EventButton {
  private starts = 0;
  private ends = 0;
  private held = false;
  private releaseNext = false;

  start(): void {
    this.starts++;
    this.held = true;
  }

  end(): void {
    this.ends++;
    this.held = false;
  }

  clear(): void {
    this.starts = 0;
    this.ends = 0;
    this.held = false;
    this.releaseNext = false;
  }

  /** The pressed state for this frame, given last frame's. */
  consume(was: boolean): boolean {
    let pressed = was;
    if (!was) {
      if (this.starts > 0) {
        pressed = true;
        this.releaseNext = !this.held;
      }
    } else if (this.releaseNext || (this.ends > 0 && !this.held)) {
      pressed = false;
      this.releaseNext = false;
    }
    this.starts = 0;
    this.ends = 0;
    return pressed;
  }
}

/** Released (consumers see `justReleased` once) and removed at the next update. */
function markGone(st: XrSourceState): void {
  st.justPressed = false;
  st.justReleased = st.pressed;
  st.pressed = false;
  st.justSqueezed = false;
  st.justUnsqueezed = st.squeezed;
  st.squeezed = false;
  st.removed = true;
}

function kindOf(source: XRInputSource): XrSourceKind {
  if (source.targetRayMode === 'transient-pointer') return 'transient';
  if (source.targetRayMode !== 'tracked-pointer') return 'screen';
  if (source.hand) return 'hand-joints';
  if (isHandProfile(source.profiles)) return 'hand-select';
  return 'controller';
}

/** Hand input profiles (WebXR input profiles registry): `generic-hand`, `generic-hand-select`, `oculus-hand`… */
function isHandProfile(profiles: readonly string[]): boolean {
  for (const p of profiles) if (p.includes('hand')) return true;
  return false;
}

function filterRay(st: XrSourceState, clock: OneEuroClock): void {
  const o = st.rawRay.origin;
  _m[0] = o.x;
  _m[1] = o.y;
  _m[2] = o.z;
  const fo = st.originFilter.filter(_m, clock);
  const origin = st.ray.origin;
  origin.x = fo[0];
  origin.y = fo[1];
  origin.z = fo[2];
  const d = st.rawRay.direction;
  _m[0] = d.x;
  _m[1] = d.y;
  _m[2] = d.z;
  const fd = st.directionFilter.filter(_m, clock);
  const length = Math.sqrt(fd[0] * fd[0] + fd[1] * fd[1] + fd[2] * fd[2]) || 1;
  const dir = st.ray.direction;
  dir.x = fd[0] / length;
  dir.y = fd[1] / length;
  dir.z = fd[2] / length;
}

/** out = (0, 0, −1) rotated by the unit quaternion (x, y, z, w): a pose's forward, the target ray's direction. */
function rotateForward(x: number, y: number, z: number, w: number, out: Vector3): void {
  out.x = -2 * (x * z + w * y);
  out.y = -2 * (y * z - w * x);
  out.z = -(1 - 2 * (x * x + y * y));
}

function clamp01(x: number): number {
  return x < 0 ? 0 : x > 1 ? 1 : x;
}
