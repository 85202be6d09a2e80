/**
 * Device configurations of the emulated profiles. IWER ships only Meta headsets, so HoloLens 2 and Vision Pro
 * are composed here from what their browsers report (sources in the comments; **[device]** = unverified).
 */
import { metaQuest3, type XRDeviceConfig } from 'iwer';
import type { EmulatorProfileName, XrInputMode } from './types';

// IWER types these as enums it does not export; the string values are the WebXR ones.
type BlendMode = NonNullable<XRDeviceConfig['environmentBlendModes']['immersive-ar']>;
const ADDITIVE = 'additive' as BlendMode;
const OPAQUE = 'opaque' as BlendMode;
const WORLD_SPACE = 'world-space' as XRDeviceConfig['interactionMode'];

/** How a profile's hands behave on top of IWER's. */
export type HandModel = 'iwer' | 'jointless' | 'natural-input';

export interface ProfileSpec {
  config: XRDeviceConfig;
  inputMode: XrInputMode;
  hands: HandModel;
}

/**
 * Edge on HoloLens 2: WebXR with immersive-ar (Edge 91), hand-tracking / hit-test / anchors (Edge 93); the
 * display is see-through, so both modes are additive. 'local-floor' is **[device]**. The browser's own user
 * agent is kept (the HL2 one is a desktop Edge string anyway).
 */
function hololens2(localFloor: boolean): XRDeviceConfig {
  return {
    name: localFloor ? 'HoloLens 2 (emulated)' : 'HoloLens 2 without local-floor (emulated)',
    controllerConfig: undefined,
    supportedSessionModes: ['inline', 'immersive-vr', 'immersive-ar'],
    supportedFeatures: localFloor
      ? ['viewer', 'local', 'local-floor', 'hand-tracking', 'hit-test', 'anchors']
      : ['viewer', 'local', 'hand-tracking', 'hit-test', 'anchors'],
    supportedFrameRates: [60],
    internalNominalFrameRate: 60,
    environmentBlendModes: { 'immersive-ar': ADDITIVE, 'immersive-vr': ADDITIVE },
    interactionMode: WORLD_SPACE,
    isSystemKeyboardSupported: false,
    userAgent: navigator.userAgent,
  };
}

/**
 * Safari on visionOS 2: immersive-vr only, opaque, 90 Hz; natural input (transient pointers) always,
 * 'hand-tracking' only when the user allows it. visionOS Safari reports a macOS user agent; the browser's own
 * is kept.
 */
function visionPro(handTracking: boolean): XRDeviceConfig {
  return {
    name: handTracking ? 'Apple Vision Pro with hand tracking (emulated)' : 'Apple Vision Pro (emulated)',
    controllerConfig: undefined,
    supportedSessionModes: ['inline', 'immersive-vr'],
    supportedFeatures: handTracking
      ? ['viewer', 'local', 'local-floor', 'hand-tracking']
      : ['viewer', 'local', 'local-floor'],
    supportedFrameRates: [90],
    internalNominalFrameRate: 90,
    environmentBlendModes: { 'immersive-vr': OPAQUE },
    interactionMode: WORLD_SPACE,
    isSystemKeyboardSupported: false,
    userAgent: navigator.userAgent,
  };
}

export function profileSpec(name: EmulatorProfileName): ProfileSpec {
  switch (name) {
    case 'hololens2':
      return { config: hololens2(true), inputMode: 'hand', hands: 'jointless' };
    case 'hololens2-local':
      return { config: hololens2(false), inputMode: 'hand', hands: 'jointless' };
    case 'quest3':
      return { config: metaQuest3, inputMode: 'controller', hands: 'iwer' };
    case 'visionpro':
      return { config: visionPro(false), inputMode: 'hand', hands: 'natural-input' };
    case 'visionpro-hands':
      return { config: visionPro(true), inputMode: 'hand', hands: 'natural-input' };
  }
}
