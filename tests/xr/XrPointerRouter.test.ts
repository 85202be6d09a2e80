import { describe, expect, it } from 'vitest';
import type { PointerSample } from '../../src/input/pointer';
import { XrInputTracker, type XrSourceState } from '../../src/input/xr/XrInputTracker';
import { XrPointerRouter, type XrRouterTargets, type XrUiTarget } from '../../src/xr/XrPointerRouter';
import { FAKE_REFERENCE_SPACE, FakeFrame, FakeSession, FakeSource } from '../helpers/fakeXr';

/** Fake scene: which UI each source's ray is on, and a log of everything the router asked. */
class FakeTargets implements XrRouterTargets {
  readonly ui = new Map<number, XrUiTarget>();
  readonly log: string[] = [];
  samples: { phase: string; device: string; pointerId: number; hasPenTip: boolean }[] = [];
  claims = true;
  nearHandle = false;
  uiUnderRay(st: XrSourceState) {
    return this.ui.get(st.key) ?? null;
  }
  pressUi(st: XrSourceState, target: 'panel' | 'menu') {
    this.log.push(`press ${target} ${st.handedness}`);
  }
  beginHandleDrag(st: XrSourceState) {
    this.log.push(`handle begin ${st.handedness}`);
    return true;
  }
  updateHandleDrag(st: XrSourceState) {
    this.log.push(`handle move ${st.handedness}`);
  }
  isNearHandle() {
    return this.nearHandle;
  }
  beginDirectGrab(st: XrSourceState, useGrip: boolean) {
    this.log.push(`grab begin ${st.handedness} ${useGrip ? 'grip' : 'pinch'}`);
    return true;
  }
  updateDirectGrab(st: XrSourceState) {
    this.log.push(`grab move ${st.handedness}`);
  }
  endDrag(st: XrSourceState) {
    this.log.push(`end ${st.handedness}`);
  }
  claim() {
    return this.claims;
  }
  handlePointer(sample: PointerSample) {
    this.samples.push({
      phase: sample.phase,
      device: sample.device,
      pointerId: sample.pointerId,
      hasPenTip: sample.penTip !== null,
    });
  }
}

function setup(...sources: FakeSource[]) {
  const session = new FakeSession();
  session.inputSources = sources;
  const tracker = new XrInputTracker();
  tracker.attach(session.asSession);
  const targets = new FakeTargets();
  const router = new XrPointerRouter(tracker, targets, () => 0);
  const frame = new FakeFrame(session);
  let t = 0;
  const step = () => {
    t += 1000 / 60;
    tracker.update(frame.asFrame, FAKE_REFERENCE_SPACE, t);
    router.route();
  };
  const keyOf = (s: FakeSource) => tracker.stateOf(s.asSource)!.key;
  return { session, tracker, targets, router, step, keyOf };
}

const hl2Hand = (handedness: XRHandedness) => new FakeSource({ handedness, profiles: ['generic-hand-select'] });

describe('XrPointerRouter', () => {
  it('draws from select events alone: down, moves, up, as an xr-hand with a pen tip', () => {
    const right = hl2Hand('right');
    const { session, targets, step } = setup(right);
    step();
    session.fire('selectstart', right);
    step();
    step();
    session.fire('selectend', right);
    step();
    expect(targets.samples.map((s) => s.phase)).toEqual(['down', 'move', 'up']);
    expect(targets.samples.every((s) => s.device === 'xr-hand' && s.hasPenTip)).toBe(true);
  });

  it('a press on the panel or the menu button never starts a stroke', () => {
    const right = hl2Hand('right');
    const { session, targets, step, keyOf } = setup(right);
    step();
    targets.ui.set(keyOf(right), 'panel');
    session.fire('selectstart', right);
    step();
    session.fire('selectend', right);
    step();
    targets.ui.set(keyOf(right), 'menu');
    session.fire('selectstart', right);
    session.fire('selectend', right);
    step();
    step();
    expect(targets.log).toEqual(['press panel right', 'press menu right']);
    expect(targets.samples).toEqual([]);
  });

  it('while one source draws, a second source starts nothing — except on a handle', () => {
    const left = hl2Hand('left');
    const right = hl2Hand('right');
    const { session, targets, step, keyOf, router } = setup(left, right);
    step();
    session.fire('selectstart', right);
    step();
    expect(router.drawingSource?.handedness).toBe('right');
    // The left hand presses on the model: nothing.
    session.fire('selectstart', left);
    step();
    session.fire('selectend', left);
    step();
    // … and on the panel: nothing either.
    targets.ui.set(keyOf(left), 'panel');
    session.fire('selectstart', left);
    step();
    session.fire('selectend', left);
    step();
    expect(targets.log).toEqual([]);
    // On a handle it holds the model while the right hand keeps drawing.
    targets.ui.set(keyOf(left), 'handle');
    session.fire('selectstart', left);
    step();
    session.fire('selectend', left);
    step();
    expect(targets.log).toEqual(['handle begin left', 'end left']);
    session.fire('selectend', right);
    step();
    const phases = targets.samples.map((s) => s.phase);
    expect(phases[0]).toBe('down');
    expect(phases.at(-1)).toBe('up');
    expect(new Set(targets.samples.map((s) => s.pointerId)).size).toBe(1);
  });

  it('a session ending mid-stroke ends the stroke with an up (committed, not cancelled)', () => {
    const right = hl2Hand('right');
    const { session, tracker, targets, step, router } = setup(right);
    step();
    session.fire('selectstart', right);
    step();
    step();
    tracker.releaseAll();
    router.route();
    expect(targets.samples.map((s) => s.phase)).toEqual(['down', 'move', 'up']);
    expect(router.drawingSource).toBeNull();
  });

  it('a source disconnected mid-stroke ends it, and another source may draw next', () => {
    const left = hl2Hand('left');
    const right = hl2Hand('right');
    const { session, targets, step, router } = setup(left, right);
    step();
    session.fire('selectstart', right);
    step();
    session.inputSources = [left];
    step();
    expect(targets.samples.at(-1)!.phase).toBe('up');
    session.fire('selectstart', left);
    step();
    expect(router.drawingSource?.handedness).toBe('left');
  });

  it('a jointed-hand pinch starts nothing while a transient pointer lives (visionOS with hand tracking)', () => {
    const hand = new FakeSource({ joints: true, handedness: 'right' });
    hand.pinch([0, 1.4, -0.4], 0.04);
    const { session, targets, step, router } = setup(hand);
    step();
    const transient = new FakeSource({ targetRayMode: 'transient-pointer', grip: true, handedness: 'none' });
    session.inputSources = [hand, transient];
    hand.pinch([0, 1.4, -0.4], 0.002);
    session.fire('selectstart', transient);
    step();
    expect(router.drawingSource?.kind).toBe('transient');
    expect(targets.samples.filter((s) => s.phase === 'down')).toHaveLength(1);
  });

  it('a controller squeeze grabs the model directly; a trigger while squeezing does not draw', () => {
    const pad = new FakeSource({ gamepad: true, grip: true });
    const { session, targets, step } = setup(pad);
    step();
    session.fire('squeezestart', pad);
    step();
    session.fire('selectstart', pad);
    step();
    session.fire('selectend', pad);
    step();
    session.fire('squeezeend', pad);
    step();
    expect(targets.samples).toEqual([]);
    expect(targets.log[0]).toBe('grab begin right grip');
    expect(targets.log.at(-1)).toBe('end right');
  });

  it('a jointed hand pinching at a handle grabs it instead of drawing', () => {
    const hand = new FakeSource({ joints: true });
    hand.pinch([0, 1.4, -0.4], 0.04);
    const { targets, step } = setup(hand);
    step();
    targets.nearHandle = true;
    hand.pinch([0, 1.4, -0.4], 0.004);
    step();
    hand.pinch([0.01, 1.4, -0.4], 0.004);
    step();
    hand.pinch([0.01, 1.4, -0.4], 0.05);
    step();
    expect(targets.log).toEqual(['grab begin right pinch', 'grab move right', 'end right']);
    expect(targets.samples).toEqual([]);
  });

  it('a squeeze released while the grip is untracked still ends the grab', () => {
    const pad = new FakeSource({ gamepad: true, grip: true });
    const { session, targets, step, router, tracker } = setup(pad);
    step();
    session.fire('squeezestart', pad);
    step();
    pad.gripSpace!.pose = null;
    session.fire('squeezeend', pad);
    step();
    expect(targets.log.at(-1)).toBe('end right');
    expect(router.gestureOf(tracker.states[0])).toBe('none');
  });

  it('reset (a new model) ends a drag under way and cancels a stroke under way', () => {
    const left = hl2Hand('left');
    const right = hl2Hand('right');
    const { session, targets, step, keyOf, router } = setup(left, right);
    step();
    targets.ui.set(keyOf(left), 'handle');
    session.fire('selectstart', left);
    session.fire('selectstart', right);
    step();
    router.reset();
    expect(targets.log).toEqual(['handle begin left', 'end left']);
    expect(targets.samples.map((s) => s.phase)).toEqual(['down', 'cancel']);
    expect(router.drawingSource).toBeNull();
  });
});
