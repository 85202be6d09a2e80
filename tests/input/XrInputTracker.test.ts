import { Quaternion, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import {
  EventButton,
  LOST_TRACKING_RELEASE_MS,
  PINCH_RELEASE_M,
  PINCH_START_M,
  XrInputTracker,
} from '../../src/input/xr/XrInputTracker';
import { FAKE_REFERENCE_SPACE, FakeFrame, FakeSession, FakeSource } from '../helpers/fakeXr';

function setup(...sources: FakeSource[]) {
  const session = new FakeSession();
  session.inputSources = sources;
  const tracker = new XrInputTracker();
  tracker.attach(session.asSession);
  const frame = new FakeFrame(session);
  let t = 0;
  const step = () => {
    t += 1000 / 60;
    tracker.update(frame.asFrame, FAKE_REFERENCE_SPACE, t);
    return tracker;
  };
  return { session, tracker, step, time: () => t };
}

describe('XrInputTracker: jointed hands (pinch hysteresis)', () => {
  it(`starts at ≤ ${PINCH_START_M * 1000} mm, holds until > ${PINCH_RELEASE_M * 1000} mm, and ignores select events`, () => {
    const hand = new FakeSource({ joints: true });
    const { session, tracker, step } = setup(hand);
    const st = () => tracker.states[0];
    hand.pinch([0, 1.5, -0.4], 0.0475); // IWER pinch 0.5
    session.fire('selectstart', hand); // the emulator fires select at the first hint of a pinch
    step();
    expect(st().kind).toBe('hand-joints');
    expect(st().pressed).toBe(false);
    hand.pinch([0, 1.5, -0.4], 0.006); // 0.95
    step();
    expect(st().pressed).toBe(true);
    expect(st().justPressed).toBe(true);
    hand.pinch([0, 1.5, -0.4], 0.021); // 0.78: between the thresholds → still drawing
    step();
    expect(st().pressed).toBe(true);
    expect(st().justPressed).toBe(false);
    hand.pinch([0, 1.5, -0.4], 0.038); // 0.6 → ends
    session.fire('selectend', hand);
    step();
    expect(st().pressed).toBe(false);
    expect(st().justReleased).toBe(true);
  });

  it('puts the pen tip at the tips’ midpoint, so closing a pinch with a still hand does not move it', () => {
    const hand = new FakeSource({ joints: true });
    const { tracker, step } = setup(hand);
    const tips: number[][] = [];
    for (const d of [0.04, 0.02, 0.012, 0.006, 0.002]) {
      hand.pinch([0.1, 1.4, -0.5], d);
      step();
      tips.push(tracker.states[0].penTip.toArray());
    }
    for (const tip of tips) expect(Math.hypot(tip[0] - 0.1, tip[1] - 1.4, tip[2] + 0.5)).toBeLessThan(1e-9);
  });

  it('turns pinch strength into pressure: stronger pinch, more pressure, within 0..1', () => {
    const hand = new FakeSource({ joints: true });
    const { tracker, step } = setup(hand);
    const pressures: number[] = [];
    for (const d of [0.014, 0.01, 0.005, 0.001]) {
      hand.pinch([0, 1.5, -0.4], d);
      step();
      pressures.push(tracker.states[0].pressure);
    }
    for (let i = 1; i < pressures.length; i++) expect(pressures[i]).toBeGreaterThan(pressures[i - 1] - 1e-12);
    expect(pressures[0]).toBeGreaterThan(0);
    expect(pressures[3]).toBe(1);
  });
});

describe('XrInputTracker: joint-less hands (HoloLens 2) and controllers decide by select events', () => {
  it('a HoloLens 2 hand (hand === null, hand profile) is pressed between selectstart and selectend', () => {
    const hand = new FakeSource({ profiles: ['generic-hand-select', 'generic-hand'] });
    hand.targetRaySpace.set([0.2, 1.4, -0.3], [0, 0, 0, 1]);
    const { session, tracker, step } = setup(hand);
    step();
    const st = tracker.states[0];
    expect(st.kind).toBe('hand-select');
    expect(st.pressed).toBe(false);
    session.fire('select', hand);
    session.fire('selectstart', hand);
    step();
    expect(st.pressed).toBe(true);
    expect(st.justPressed).toBe(true);
    expect(st.hasPenTip).toBe(true);
    expect(st.penTip.toArray()).toEqual([0.2, 1.4, -0.3]);
    step();
    expect(st.pressed).toBe(true);
    session.fire('selectend', hand);
    step();
    expect(st.justReleased).toBe(true);
  });

  it('an air tap shorter than a frame is still one press and one release', () => {
    const hand = new FakeSource({ profiles: ['generic-hand-select'] });
    const { session, tracker, step } = setup(hand);
    step();
    session.fire('selectstart', hand);
    session.fire('selectend', hand);
    step();
    expect(tracker.states[0].justPressed).toBe(true);
    step();
    expect(tracker.states[0].justReleased).toBe(true);
    step();
    expect(tracker.states[0].pressed).toBe(false);
  });

  it('a controller reads the trigger value as pressure', () => {
    const pad = new FakeSource({ gamepad: true, grip: true });
    const { session, tracker, step } = setup(pad);
    step();
    pad.gamepad!.buttons[0].value = 0.7;
    session.fire('selectstart', pad);
    step();
    expect(tracker.states[0].kind).toBe('controller');
    expect(tracker.states[0].pressed).toBe(true);
    expect(tracker.states[0].pressure).toBeCloseTo(0.7);
    expect(tracker.states[0].hasGrip).toBe(true);
  });

  it('squeeze events drive the grab state of controllers', () => {
    const pad = new FakeSource({ gamepad: true, grip: true });
    const { session, tracker, step } = setup(pad);
    step();
    session.fire('squeezestart', pad);
    step();
    expect(tracker.states[0].justSqueezed).toBe(true);
    session.fire('squeezeend', pad);
    step();
    expect(tracker.states[0].justUnsqueezed).toBe(true);
  });
});

describe('XrInputTracker: transient pointers (visionOS gaze and pinch)', () => {
  it('a source that appears pinched is pressed at once, its grip is the pen tip, and its removal releases it', () => {
    const { session, tracker, step } = setup();
    step();
    expect(tracker.states).toHaveLength(0);
    const transient = new FakeSource({ targetRayMode: 'transient-pointer', grip: true, profiles: [] });
    transient.targetRaySpace.set([0, 1.6, 0]);
    transient.gripSpace!.set([0.15, 1.3, -0.35]);
    session.inputSources = [transient];
    session.fire('selectstart', transient); // before the first frame that lists it
    step();
    const st = tracker.states[0];
    expect(st.kind).toBe('transient');
    expect(st.justPressed).toBe(true);
    expect(st.penTip.toArray()).toEqual([0.15, 1.3, -0.35]);
    expect(st.ray.origin.toArray()).toEqual([0, 1.6, 0]);
    session.fire('selectend', transient);
    session.inputSources = [];
    step();
    expect(st.justReleased).toBe(true);
    expect(st.removed).toBe(true);
    step();
    expect(tracker.states).toHaveLength(0);
  });
});

describe('XrInputTracker: tracking and session end', () => {
  it('a pressed source whose pose is lost is released after the grace period, not before', () => {
    const hand = new FakeSource({ profiles: ['generic-hand'] });
    const { session, tracker, step } = setup(hand);
    step();
    session.fire('selectstart', hand);
    step();
    hand.targetRaySpace.pose = null;
    step();
    expect(tracker.states[0].pressed).toBe(true);
    const frames = Math.ceil(LOST_TRACKING_RELEASE_MS / (1000 / 60)) + 1;
    let released = false;
    for (let i = 0; i < frames; i++) released ||= step().states[0].justReleased;
    expect(released).toBe(true);
  });

  it('a source disconnected while pressed is released once, then dropped', () => {
    const pad = new FakeSource({ gamepad: true });
    const { session, tracker, step } = setup(pad);
    step();
    session.fire('selectstart', pad);
    step();
    session.inputSources = [];
    step();
    expect(tracker.states[0].justReleased).toBe(true);
    expect(tracker.states[0].removed).toBe(true);
  });

  it('releaseAll (session end) releases every pressed source', () => {
    const a = new FakeSource({ gamepad: true, handedness: 'left' });
    const b = new FakeSource({ gamepad: true, handedness: 'right' });
    const { session, tracker, step } = setup(a, b);
    step();
    session.fire('selectstart', b);
    step();
    tracker.releaseAll();
    expect(tracker.states.map((s) => s.justReleased)).toEqual([false, true]);
    expect(tracker.states.every((s) => !s.pressed && s.removed)).toBe(true);
  });
});

describe('XrInputTracker: jitter filter', () => {
  it('smooths a trembling ray at rest and passes it through when switched off', () => {
    const hand = new FakeSource({ profiles: ['generic-hand'] });
    const { tracker, step } = setup(hand);
    let filteredSpread = 0;
    let rawSpread = 0;
    for (let i = 0; i < 120; i++) {
      const jitter = (i % 2 ? 1 : -1) * 0.002;
      hand.targetRaySpace.set([jitter, 1.5, -0.3]);
      step();
      if (i > 30) {
        filteredSpread = Math.max(filteredSpread, Math.abs(tracker.states[0].ray.origin.x));
        rawSpread = Math.max(rawSpread, Math.abs(tracker.states[0].rawRay.origin.x));
      }
    }
    expect(filteredSpread).toBeLessThan(rawSpread / 3);
    tracker.filterEnabled = false;
    hand.targetRaySpace.set([0.01, 1.5, -0.3]);
    step();
    expect(tracker.states[0].ray.origin.x).toBe(0.01);
  });
});

describe('EventButton', () => {
  it('holds between start and end, and turns a start+end within one frame into one pressed frame', () => {
    const b = new EventButton();
    expect(b.consume(false)).toBe(false);
    b.start();
    expect(b.consume(false)).toBe(true);
    expect(b.consume(true)).toBe(true);
    b.end();
    expect(b.consume(true)).toBe(false);
    b.start();
    b.end();
    expect(b.consume(false)).toBe(true);
    expect(b.consume(true)).toBe(false);
  });
});

describe('XrInputTracker: poses', () => {
  it('turns a pose orientation into the ray direction as three does (−Z rotated), for turned and tilted poses', () => {
    const hand = new FakeSource({ profiles: ['generic-hand'] });
    const { tracker, step } = setup(hand);
    tracker.filterEnabled = false;
    for (const [x, y, z, angle] of [
      [0, 1, 0, Math.PI / 2],
      [1, 0, 0, 0.4],
      [0.3, -0.8, 0.5, 2.1],
    ]) {
      const q = new Quaternion().setFromAxisAngle(new Vector3(x, y, z).normalize(), angle);
      hand.targetRaySpace.set([0, 1.5, 0], [q.x, q.y, q.z, q.w]);
      step();
      const expected = new Vector3(0, 0, -1).applyQuaternion(q);
      expect(tracker.states[0].ray.direction.distanceTo(expected)).toBeLessThan(1e-12);
    }
  });

  it('an open hand closing to 21 mm does not start a pinch (only ≤ 15 mm does)', () => {
    const hand = new FakeSource({ joints: true });
    const { tracker, step } = setup(hand);
    hand.pinch([0, 1.5, -0.4], 0.06);
    step();
    hand.pinch([0, 1.5, -0.4], 0.021);
    step();
    expect(tracker.states[0].pressed).toBe(false);
  });

  it('a pinching hand whose joints are lost is released after the grace period', () => {
    const hand = new FakeSource({ joints: true });
    const { tracker, step } = setup(hand);
    hand.pinch([0, 1.5, -0.4], 0.004);
    step();
    expect(tracker.states[0].pressed).toBe(true);
    hand.hand!.get('index-finger-tip')!.pose = null;
    let released = false;
    for (let i = 0; i < 10; i++) released ||= step().states[0].justReleased;
    expect(released).toBe(true);
  });
});
