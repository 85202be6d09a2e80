/**
 * The XR input path — tracker and router, every frame for every source — allocates no objects (measured as in
 * tests/helpers/allocationSampler.ts; boxed numbers are not counted). The fake frame hands out preallocated poses,
 * as a browser's would be its own allocation, not ours.
 */
import { describe, expect, it } from 'vitest';
import { XrInputTracker } from '../../src/input/xr/XrInputTracker';
import { XrPointerRouter } from '../../src/xr/XrPointerRouter';
import { objectSamples } from '../helpers/allocationSampler';

const FRAMES = 20_000;
const OURS = /src\/(input|xr)\//;

function pose() {
  return {
    pose: { transform: { position: { x: 0, y: 1.5, z: -0.3, w: 1 }, orientation: { x: 0, y: 0, z: 0, w: 1 } } },
  };
}

describe('XR input allocates nothing per frame', () => {
  it('tracker + router: a jointed hand pinching and releasing, a HoloLens 2 hand tapping, a controller', async () => {
    const ray = pose();
    const index = pose();
    const thumb = pose();
    const hl2Ray = pose();
    const padRay = pose();
    const padGrip = pose();
    const jointed = {
      handedness: 'right',
      targetRayMode: 'tracked-pointer',
      profiles: ['generic-hand'],
      targetRaySpace: ray,
      hand: new Map([
        ['index-finger-tip', index],
        ['thumb-tip', thumb],
      ]),
    };
    const hl2 = {
      handedness: 'left',
      targetRayMode: 'tracked-pointer',
      profiles: ['generic-hand-select'],
      targetRaySpace: hl2Ray,
      hand: null,
    };
    const pad = {
      handedness: 'right',
      targetRayMode: 'tracked-pointer',
      profiles: ['generic-trigger'],
      targetRaySpace: padRay,
      gripSpace: padGrip,
      hand: null,
      gamepad: { buttons: [{ value: 0.6 }] },
    };
    const session = Object.assign(new EventTarget(), { inputSources: [jointed, hl2, pad] });
    const frame = {
      session,
      getPose: (s: typeof ray) => s.pose,
      getJointPose: (s: typeof ray) => s.pose,
    } as unknown as XRFrame;
    const tracker = new XrInputTracker();
    tracker.attach(session as unknown as XRSession);
    let moves = 0;
    const router = new XrPointerRouter(
      tracker,
      {
        uiUnderRay: () => null,
        pressUi: () => {},
        beginHandleDrag: () => false,
        updateHandleDrag: () => {},
        isNearHandle: () => false,
        beginDirectGrab: () => false,
        updateDirectGrab: () => {},
        endDrag: () => {},
        claim: () => true,
        handlePointer: () => {
          moves++;
        },
      },
      () => 0,
    );
    // Select events come from the browser (they allocate there); here a tap every 32 frames, outside the frame.
    const tap = new Event('selectstart') as Event & { inputSource: unknown };
    tap.inputSource = hl2;
    const untap = new Event('selectend') as Event & { inputSource: unknown };
    untap.inputSource = hl2;
    let t = 0;
    const samples = await objectSamples(
      (i) => {
        t += 1000 / 60;
        const p = ray.pose.transform.position;
        p.x = (i % 100) * 0.001;
        const gap = (i >> 5) & 1 ? 0.004 : 0.05; // pinch closes and opens every 32 frames
        index.pose.transform.position.x = p.x + gap;
        thumb.pose.transform.position.x = p.x;
        if ((i & 31) === 0) session.dispatchEvent((i >> 5) & 1 ? tap : untap);
        tracker.update(frame, {} as XRReferenceSpace, t);
        router.route();
      },
      FRAMES,
      OURS,
    );
    expect(moves).toBeGreaterThan(FRAMES / 4);
    expect(samples).toBeLessThan(FRAMES / 40);
  });
});
