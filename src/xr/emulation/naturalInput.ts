/**
 * visionOS natural input (gaze and pinch) on IWER. **This emulation is ours**: IWER has the
 * 'transient-pointer' enum value but never creates such a source. Behaviour follows the WebKit blog
 * "Introducing Natural Input for WebXR in Apple Vision Pro" and WebKit's visionOS input code:
 * - When a hand's pinch value leaves 0, a new `transient-pointer` XRInputSource appears (inputsourceschange
 *   'added', then selectstart, in that frame). handedness 'none'; profiles ['generic-button-invisible',
 *   'generic-button'] (['generic-button'] when 'hand-tracking' is on); `hand` null; a gamepad with one pressed button.
 * - Its gripSpace is the pinch point (midpoint of the thumb and index tips), following the hand while pinched.
 * - Its targetRaySpace starts on the gaze ray (from the head, straight ahead or towards `gazeAt`) and then
 *   moves rigidly with the pinch: ray(t) = grip(t) · grip(0)⁻¹ · gaze(0), which WebKit computes too. We make
 *   it a child space of the grip with that constant offset, so IWER's pose maths does the following.
 * - When the pinch value returns to 0: select, selectend, then the source is removed (inputsourceschange
 *   'removed'). A hand lost mid-pinch, or a hidden session, cancels: selectend without select.
 * The physical hands (IWER's, with joints) are input sources only when 'hand-tracking' is granted (IWER
 * filters jointed hands otherwise) and never fire select: the transient pointer does.
 */
import {
  P_GAMEPAD,
  P_SESSION,
  P_SPACE,
  type XRDevice,
  type XRFrame,
  XRInputSource,
  XRInputSourceEvent,
  XRSpace,
} from 'iwer';
import { Gamepad, GamepadMappingType } from 'iwer/lib/gamepad/Gamepad.js';
import { Matrix4, Quaternion, Vector3 } from 'three';
import type { FrameShim, Handedness, Vec3 } from './types';

const HANDS: readonly Handedness[] = ['left', 'right'];
const NONE = 'none' as XRInputSource['handedness'];
const TRANSIENT = 'transient-pointer' as XRInputSource['targetRayMode'];
type JointName = Parameters<NonNullable<XRInputSource['hand']>['get']>[0];
const THUMB_TIP = 'thumb-tip' as JointName;
const INDEX_TIP = 'index-finger-tip' as JointName;

interface Action {
  source: XRInputSource;
  grip: XRSpace;
}

export interface NaturalInput extends FrameShim {
  gazeAt(target: Vec3 | null): void;
}

const _offset = new Matrix4();
const _grip = new Matrix4();
const _gaze = new Matrix4();
const _q = new Quaternion();
const _head = new Vector3();
const _target = new Vector3();
const _one = new Vector3(1, 1, 1);
const _up = new Vector3(0, 1, 0);

export function installNaturalInput(device: XRDevice): NaturalInput {
  // Hands never select; their pinch only drives the transient pointers.
  for (const h of HANDS) {
    const pinch = device.hands[h]!.inputSource.gamepad![P_GAMEPAD].buttonsMap.pinch!;
    pinch[P_GAMEPAD].eventTrigger = null;
  }

  const actions: Record<Handedness, Action | null> = { left: null, right: null };
  const live: XRInputSource[] = [];
  let gazeTarget: Vec3 | null = null;

  // The session lists the device's input sources each frame: ours join IWER's.
  const baseInputSources = Object.getOwnPropertyDescriptor(Object.getPrototypeOf(device), 'inputSources')!.get!;
  Object.defineProperty(device, 'inputSources', {
    configurable: true,
    get(): XRInputSource[] {
      const list = baseInputSources.call(device) as XRInputSource[];
      for (const s of live) list.push(s);
      return list;
    },
  });

  function pinchPoint(h: Handedness, out: Float32Array): void {
    // Joint offsets are relative to the hand's target ray space; translation is elements 12..14.
    const hand = device.hands[h]!.inputSource.hand!;
    const a = hand.get(THUMB_TIP)![P_SPACE].offsetMatrix;
    const b = hand.get(INDEX_TIP)![P_SPACE].offsetMatrix;
    out[12] = (a[12] + b[12]) / 2;
    out[13] = (a[13] + b[13]) / 2;
    out[14] = (a[14] + b[14]) / 2;
  }

  function start(h: Handedness, frame: XRFrame): void {
    const session = frame.session;
    const handSpace = device.hands[h]!.inputSource.targetRaySpace;
    const grip = new XRSpace(handSpace);
    const gripOffset = grip[P_SPACE].offsetMatrix as Float32Array;
    pinchPoint(h, gripOffset);

    // gaze(0): from the head, straight ahead or towards the gaze target.
    const p = device.position;
    _head.set(p.x, p.y, p.z);
    if (gazeTarget)
      _q.setFromRotationMatrix(_gaze.lookAt(_head, _target.set(gazeTarget.x, gazeTarget.y, gazeTarget.z), _up));
    else _q.set(device.quaternion.x, device.quaternion.y, device.quaternion.z, device.quaternion.w);
    _gaze.compose(_head, _q, _one);
    // ray offset in grip space = grip(0)⁻¹ · gaze(0)
    _grip.fromArray(handSpace[P_SPACE].offsetMatrix).multiply(_offset.fromArray(gripOffset)).invert().multiply(_gaze);
    const ray = new XRSpace(grip, new Float32Array(_grip.elements));

    const handTracking = session.enabledFeatures.includes('hand-tracking');
    const profiles = handTracking ? ['generic-button'] : ['generic-button-invisible', 'generic-button'];
    const gamepad = new Gamepad({
      mapping: GamepadMappingType.None,
      buttons: [{ id: 'select', type: 'binary' }],
      axes: [],
    });
    gamepad[P_GAMEPAD].buttonsMap.select![P_GAMEPAD].value = 1; // held for the pointer's whole life
    gamepad[P_GAMEPAD].connected = true;
    const source = new XRInputSource(NONE, TRANSIENT, profiles, ray, gamepad, grip);
    Object.defineProperty(source, 'hand', { configurable: true, get: () => null }); // as browsers report it

    actions[h] = { source, grip };
    live.push(source);
    session[P_SESSION].updateActiveInputSources(); // 'added' now, so it precedes selectstart
    session.dispatchEvent(new XRInputSourceEvent('selectstart', { frame, inputSource: source }));
  }

  function end(h: Handedness, frame: XRFrame, cancelled: boolean): void {
    const action = actions[h]!;
    const session = frame.session;
    if (!cancelled) session.dispatchEvent(new XRInputSourceEvent('select', { frame, inputSource: action.source }));
    session.dispatchEvent(new XRInputSourceEvent('selectend', { frame, inputSource: action.source }));
    actions[h] = null;
    live.splice(live.indexOf(action.source), 1);
    session[P_SESSION].updateActiveInputSources(); // 'removed'
  }

  return {
    onFrame(frame: XRFrame) {
      const visible = device.visibilityState === 'visible' && device.primaryInputMode === 'hand';
      for (const h of HANDS) {
        const input = device.hands[h]!;
        const tracked = visible && input.connected;
        const pinched = tracked && input.pinchValue > 0;
        const action = actions[h];
        if (pinched && !action) start(h, frame);
        else if (action && !pinched) end(h, frame, !tracked);
        else if (action) pinchPoint(h, action.grip[P_SPACE].offsetMatrix as Float32Array);
      }
    },
    onSessionEnd() {
      actions.left = actions.right = null;
      live.length = 0;
    },
    gazeAt(target: Vec3 | null) {
      gazeTarget = target ? { x: target.x, y: target.y, z: target.z } : null;
    },
  };
}
