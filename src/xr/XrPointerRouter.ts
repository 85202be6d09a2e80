import { PointerSample } from '../input/pointer';
import type { XrInputTracker, XrSourceState } from '../input/xr/XrInputTracker';

/** What a source's press went to, until its release. */
export type XrGesture = 'none' | 'panel' | 'handle' | 'draw' | 'grab';

/** The interactive things in the scene a press can land on, nearest first along the ray. */
export type XrUiTarget = 'panel' | 'menu' | 'handle';

/** What the router asks of the scene; the session controller implements it over the panel, handles and drawing. */
export interface XrRouterTargets {
  /** The UI the source's ray hits before the model surface (panel, menu button, handle), or null. */
  uiUnderRay(st: XrSourceState): XrUiTarget | null;
  /** A press on the panel or the menu button (feedback within the frame). */
  pressUi(st: XrSourceState, target: 'panel' | 'menu'): void;
  /** Handle drags by ray: begin (false when refused), follow, end. */
  beginHandleDrag(st: XrSourceState): boolean;
  updateHandleDrag(st: XrSourceState): void;
  /** Direct grabs (controller squeeze; a jointed hand pinching at a handle): begin, follow, end. */
  isNearHandle(st: XrSourceState): boolean;
  beginDirectGrab(st: XrSourceState, useGrip: boolean): boolean;
  updateDirectGrab(st: XrSourceState, useGrip: boolean): void;
  endDrag(st: XrSourceState): void;
  /** The drawing tools, as the mouse feeds them: claim decides on press whether the gesture draws. */
  claim(sample: PointerSample): boolean;
  handlePointer(sample: PointerSample): void;
}

/**
 * Turns each frame's XR source states into actions. One rule set for every device:
 * - a press whose ray first hits the panel, the menu button or a handle never starts a stroke;
 * - only one source draws at a time: while it does, another source's press does nothing unless it lands on a
 *   handle (one hand may hold the model while the other draws);
 * - while a visionOS transient pointer lives, jointed-hand pinches start nothing (the same pinch would draw twice);
 * - a release, a removed source or the session's end (`tracker.releaseAll()`) ends the gesture: a stroke ends
 *   with an 'up' and is committed.
 * Every device feeds the drawing through the one {@link PointerSample} stream; nothing here allocates per frame.
 */
export class XrPointerRouter {
  private readonly gestures = new Map<XrSourceState, XrGesture>();
  private drawer: XrSourceState | null = null;
  private readonly sample = new PointerSample();

  constructor(
    private readonly tracker: XrInputTracker,
    private readonly targets: XrRouterTargets,
    private readonly now: () => number = () => performance.now(),
  ) {}

  /** The source drawing now, if any. */
  get drawingSource(): XrSourceState | null {
    return this.drawer;
  }

  gestureOf(st: XrSourceState): XrGesture {
    return this.gestures.get(st) ?? 'none';
  }

  /** Routes this frame's transitions of every source (call after `tracker.update`, or after `releaseAll`). */
  route(): void {
    const states = this.tracker.states;
    let transientAlive = false;
    for (let i = 0; i < states.length; i++)
      if (states[i].kind === 'transient' && !states[i].removed) transientAlive = true;
    for (let i = 0; i < states.length; i++) {
      const st = states[i];
      if (st.justPressed) this.press(st, transientAlive);
      else if (st.pressed) this.hold(st);
      if (st.justReleased) this.release(st);
      this.squeeze(st);
      if (st.removed) this.forget(st);
    }
  }

  /**
   * Ends every gesture (a new model: nothing under way may refer to the old one): drags end, a stroke is
   * cancelled (its drawing session is being replaced).
   */
  reset(): void {
    for (const [st, gesture] of this.gestures) {
      if (gesture === 'handle' || gesture === 'grab') this.targets.endDrag(st);
      else if (gesture === 'draw') {
        this.fill(st, 'cancel');
        this.targets.handlePointer(this.sample);
      }
    }
    this.gestures.clear();
    this.drawer = null;
  }

  private press(st: XrSourceState, transientAlive: boolean): void {
    if (this.gestureOf(st) === 'grab') return; // a controller held by its squeeze: the trigger changes nothing
    this.gestures.set(st, 'none');
    if (!st.tracked) return;
    const ui = this.targets.uiUnderRay(st);
    if (ui === 'handle') {
      if (this.targets.beginHandleDrag(st)) this.gestures.set(st, 'handle');
      return;
    }
    if (this.drawer) return; // while another source draws, only handles respond
    if (ui) {
      this.targets.pressUi(st, ui);
      this.gestures.set(st, 'panel');
      return;
    }
    if (st.kind === 'hand-joints' && transientAlive) return;
    if (st.kind === 'hand-joints' && this.targets.isNearHandle(st)) {
      if (this.targets.beginDirectGrab(st, false)) this.gestures.set(st, 'grab');
      return;
    }
    this.fill(st, 'down');
    if (!this.targets.claim(this.sample)) return;
    this.targets.handlePointer(this.sample);
    this.drawer = st;
    this.gestures.set(st, 'draw');
  }

  private hold(st: XrSourceState): void {
    const gesture = this.gestureOf(st);
    if (gesture === 'draw') {
      // An untracked frame (within the grace period) adds no sample; the stroke waits for the pose.
      if (!st.tracked) return;
      this.fill(st, 'move');
      this.targets.handlePointer(this.sample);
    } else if (gesture === 'handle' && st.tracked) {
      this.targets.updateHandleDrag(st);
    } else if (gesture === 'grab' && !st.squeezed) {
      this.targets.updateDirectGrab(st, false);
    }
  }

  private release(st: XrSourceState): void {
    const gesture = this.gestureOf(st);
    if (gesture === 'draw') {
      this.fill(st, 'up');
      this.targets.handlePointer(this.sample);
      this.drawer = null;
    } else if (gesture === 'handle' || (gesture === 'grab' && !st.squeezed)) {
      this.targets.endDrag(st);
    }
    if (gesture !== 'grab' || !st.squeezed) this.gestures.set(st, 'none');
  }

  /** Controllers: the squeeze button grabs the model directly (two squeezes: a two-handed scale). */
  private squeeze(st: XrSourceState): void {
    const gesture = this.gestureOf(st);
    // Begin and follow need the grip's pose; the end never waits for it (a squeeze released untracked).
    if (st.justSqueezed && gesture === 'none' && st.hasGrip) {
      if (this.targets.beginDirectGrab(st, true)) this.gestures.set(st, 'grab');
    } else if (st.squeezed && gesture === 'grab' && st.hasGrip) {
      this.targets.updateDirectGrab(st, true);
    } else if ((st.justUnsqueezed || st.removed) && gesture === 'grab') {
      this.targets.endDrag(st);
      this.gestures.set(st, 'none');
    }
  }

  private forget(st: XrSourceState): void {
    this.gestures.delete(st);
    if (this.drawer === st) this.drawer = null;
  }

  private fill(st: XrSourceState, phase: PointerSample['phase']): void {
    const s = this.sample;
    s.phase = phase;
    s.pointerId = st.key;
    s.device = st.kind === 'controller' ? 'xr-controller' : 'xr-hand';
    s.ray.copy(st.ray);
    s.penTip = st.hasPenTip ? st.penTip : null;
    s.pressed = phase === 'down' || phase === 'move';
    s.pressure = st.pressure;
    s.timeMs = this.now();
    s.navigate = false;
    s.addToSelection = false;
  }
}
