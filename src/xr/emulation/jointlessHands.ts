/**
 * HoloLens 2 hands as Edge reports them since version 110: tracked-pointer sources whose `hand` is null even
 * when 'hand-tracking' was granted, whose target ray fires select on an air tap. IWER's hands always carry
 * joints, so this shim patches its two hand input sources in place (their identity stays, so the events and
 * `inputSources` carry the same objects):
 * - `hand` reads null. IWER's session filter (`!source.hand || handTracking`) then lists them in every
 *   session, as Edge does. Their joint update is switched off: nothing can reach the joints any more.
 * - `profiles` = ['generic-hand-select-grasp', 'generic-hand-select']: Chromium's OpenXR list for the
 *   Microsoft hand interaction profile (device/vr/openxr/openxr_interaction_profiles.h, 2021–2023), the Edge
 *   generation on HoloLens 2. Newer Chromium adds 'generic-fixed-hand' / 'generic-trigger-squeeze'. **[device]**
 * - the gamepad is Chromium's for that profile: 'xr-standard', select value at button 0, grasp at button 4
 *   (padded slots between), no axes.
 * - select events in the spec's order, which Chromium follows: selectstart when the pinch value leaves 0,
 *   select then selectend when it returns to 0 (IWER itself fires select with selectstart on press).
 */
import { P_GAMEPAD, P_INPUT_SOURCE, type XRDevice, type XRFrame, XRInputSourceEvent } from 'iwer';
import type { XRHandInput } from 'iwer/lib/device/XRHandInput.js';
import { Gamepad, GamepadMappingType } from 'iwer/lib/gamepad/Gamepad.js';
import type { FrameShim, Handedness } from './types';

export const HOLOLENS_HAND_PROFILES = ['generic-hand-select-grasp', 'generic-hand-select'];
const HANDS: readonly Handedness[] = ['left', 'right'];

/** Sets the grasp value (gamepad button 4) of a patched hand; IWER applies it at the next frame. */
export function setGrasp(input: XRHandInput, value: number): void {
  if (value < 0 || value > 1) throw new RangeError(`grasp value ${value} is outside 0..1`);
  input.inputSource.gamepad![P_GAMEPAD].buttonsMap.grasp![P_GAMEPAD].pendingValue = value;
}

export function installJointlessHands(device: XRDevice): FrameShim {
  for (const h of HANDS) {
    const input = device.hands[h]!;
    const source = input.inputSource;
    source[P_INPUT_SOURCE].profiles = HOLOLENS_HAND_PROFILES.slice();
    source[P_INPUT_SOURCE].gamepad = new Gamepad({
      mapping: GamepadMappingType.XRStandard,
      // 'pinch' is the id IWER's hand reads its pinch value from; no eventTrigger: we fire select ourselves.
      buttons: [{ id: 'pinch', type: 'analog' }, null, null, null, { id: 'grasp', type: 'analog' }],
      axes: [],
    });
    input.updateHandPose(); // once, so the grip space takes the relaxed pose's offset
    input.updateHandPose = () => {};
    Object.defineProperty(source, 'hand', { configurable: true, get: () => null });
  }

  const pressed: Record<Handedness, boolean> = { left: false, right: false };
  return {
    onFrame(frame: XRFrame) {
      const session = frame.session;
      const live = device.visibilityState === 'visible';
      for (const h of HANDS) {
        const input = device.hands[h]!;
        const down = live && input.connected && input.pinchValue > 0;
        if (down === pressed[h]) continue;
        const inputSource = input.inputSource;
        if (down) session.dispatchEvent(new XRInputSourceEvent('selectstart', { frame, inputSource }));
        else {
          // A hand lost mid-tap cancels: selectend without select.
          if (live && input.connected) session.dispatchEvent(new XRInputSourceEvent('select', { frame, inputSource }));
          session.dispatchEvent(new XRInputSourceEvent('selectend', { frame, inputSource }));
        }
        pressed[h] = down;
      }
    },
    onSessionEnd() {
      pressed.left = pressed.right = false;
    },
  };
}
