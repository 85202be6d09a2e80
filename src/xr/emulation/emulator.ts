/**
 * The emulator proper (a lazy chunk with IWER): builds the IWER device of a profile, installs the profile's
 * shims, and implements the {@link XrEmulator} QA handle.
 */
import { P_DEVICE, XRDevice, type XRFrame, type XRSession } from 'iwer';
import { installJointlessHands, setGrasp } from './jointlessHands';
import { installNaturalInput, type NaturalInput } from './naturalInput';
import { profileSpec } from './profiles';
import type {
  EmulatorProfileName,
  FrameShim,
  Handedness,
  Quat,
  Vec3,
  XrEmulator,
  XrInputMode,
  XrInputSummary,
} from './types';

export function createEmulator(profile: EmulatorProfileName): XrEmulator {
  const spec = profileSpec(profile);
  const device = new XRDevice(spec.config);
  device.primaryInputMode = spec.inputMode;
  device.installRuntime({ forceInstall: true });

  let natural: NaturalInput | null = null;
  let shim: FrameShim | null = null;
  if (spec.hands === 'jointless') shim = installJointlessHands(device);
  else if (spec.hands === 'natural-input') shim = natural = installNaturalInput(device);

  // IWER calls the device's onFrameStart at the start of every XR frame, after it has applied pending input
  // values and poses and before it lists the session's input sources and runs the page's callbacks: the one
  // place where a shim sees this frame's input and can still fire events within the frame.
  let frameCount = 0;
  let session: XRSession | null = null;
  const waiters: { frame: number; resolve: (n: number) => void }[] = [];
  const state = device[P_DEVICE];
  const iwerFrameStart = state.onFrameStart;
  state.onFrameStart = (frame: XRFrame) => {
    iwerFrameStart(frame);
    if (frame.session !== session) {
      const s = frame.session;
      session = s;
      s.addEventListener('end', () => {
        if (session === s) session = null;
        shim?.onSessionEnd();
        // No more frames will come: whoever waits for one continues (a test pressing "Exit XR" waits for frames).
        for (const w of waiters.splice(0)) w.resolve(frameCount);
      });
    }
    shim?.onFrame(frame);
    frameCount++;
    // Resolved promises continue after this frame's callbacks: the page has seen the frame.
    for (let i = waiters.length - 1; i >= 0; i--) {
      if (waiters[i].frame <= frameCount) waiters.splice(i, 1)[0].resolve(frameCount);
    }
  };

  const hasControllers = Object.keys(device.controllers).length > 0;
  const controller = (h: Handedness) => {
    const c = device.controllers[h];
    if (!c) throw new Error(`xr emulation: ${profile} has no controllers`);
    return c;
  };
  const hand = (h: Handedness) => device.hands[h]!;

  return {
    profile,
    device,
    get frameCount() {
      return frameCount;
    },
    nextFrame(frames = 1) {
      if (!session) return Promise.resolve(frameCount);
      return new Promise((resolve) => waiters.push({ frame: frameCount + frames, resolve }));
    },
    get inputMode() {
      return device.primaryInputMode;
    },
    setInputMode(mode: XrInputMode) {
      if (mode === 'controller' && !hasControllers) throw new Error(`xr emulation: ${profile} has no controllers`);
      device.primaryInputMode = mode;
    },
    setPose(h: Handedness, position: Vec3, quaternion?: Quat) {
      const input = device.primaryInputMode === 'hand' ? hand(h) : controller(h);
      input.position.set(position.x, position.y, position.z);
      if (quaternion) input.quaternion.set(quaternion.x, quaternion.y, quaternion.z, quaternion.w);
    },
    pinch(h: Handedness, value: number) {
      hand(h).updatePinchValue(value);
    },
    trigger(h: Handedness, value: number) {
      controller(h).updateButtonValue('trigger', value);
    },
    squeeze(h: Handedness, value: number) {
      if (device.primaryInputMode === 'controller') controller(h).updateButtonValue('squeeze', value);
      else if (spec.hands === 'jointless') setGrasp(hand(h), value);
      else throw new Error(`xr emulation: no squeeze on ${profile} hands`);
    },
    press(h: Handedness, value: number) {
      if (device.primaryInputMode === 'hand') hand(h).updatePinchValue(value);
      else controller(h).updateButtonValue('trigger', value);
    },
    headPose() {
      const p = device.position;
      const q = device.quaternion;
      return { position: { x: p.x, y: p.y, z: p.z }, quaternion: { x: q.x, y: q.y, z: q.z, w: q.w } };
    },
    setHeadPose(position: Vec3, quaternion?: Quat) {
      device.position.set(position.x, position.y, position.z);
      if (quaternion) device.quaternion.set(quaternion.x, quaternion.y, quaternion.z, quaternion.w);
    },
    gazeAt(target: Vec3 | null) {
      if (!natural) throw new Error(`xr emulation: gazeAt is for visionpro, not ${profile}`);
      natural.gazeAt(target);
    },
    inputSources() {
      const s = device.activeSession;
      return s ? Array.from(s.inputSources, summarize) : [];
    },
  };
}

function summarize(source: XRDevice['inputSources'][number]): XrInputSummary {
  const hand = source.hand;
  const gamepad = source.gamepad;
  return {
    handedness: source.handedness,
    targetRayMode: source.targetRayMode,
    profiles: source.profiles.slice(),
    handIsNull: hand == null,
    joints: hand ? hand.size : 0,
    gamepad: gamepad ? { mapping: gamepad.mapping, buttons: gamepad.buttons.length, axes: gamepad.axes.length } : null,
  };
}
