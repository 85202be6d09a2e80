/**
 * The emulator's shared vocabulary: profile names, the QA handle's type, and what a device shim implements. Kept
 * apart so that the small entry (index.ts), the emulator and its shims import it without importing each other.
 */
import type { XRDevice, XRFrame } from 'iwer';

/** The emulated devices; see {@link PROFILE_NOTES}. */
export const EMULATOR_PROFILES = ['hololens2', 'hololens2-local', 'quest3', 'visionpro', 'visionpro-hands'] as const;
export type EmulatorProfileName = (typeof EMULATOR_PROFILES)[number];

/** One line per profile, for the README table and the fallback warning. */
export const PROFILE_NOTES: Record<EmulatorProfileName, string> = {
  hololens2:
    'HoloLens 2 Edge (default): immersive-ar + immersive-vr, both additive, 60 Hz; hands without joints (hand === null) that fire select on an air tap; no controllers',
  'hololens2-local': "hololens2 without 'local-floor' (tests the fall-back to 'local')",
  quest3: "IWER's Meta Quest 3 as shipped: controllers, jointed hands in hand mode, opaque VR, alpha-blend AR",
  visionpro:
    'Apple Vision Pro, our emulation of natural input: immersive-vr only, opaque, 90 Hz; a transient-pointer source exists only while a hand pinches',
  'visionpro-hands':
    "visionpro that also grants 'hand-tracking': persistent jointed hands (no select) besides the transient pointers",
};

export type Handedness = 'left' | 'right';
export type XrInputMode = 'hand' | 'controller';
export interface Vec3 {
  x: number;
  y: number;
  z: number;
}
export interface Quat {
  x: number;
  y: number;
  z: number;
  w: number;
}

/** One input source of the running session, as plain data (for tests and logs). */
export interface XrInputSummary {
  handedness: string;
  targetRayMode: string;
  profiles: string[];
  /** `inputSource.hand === null` (or undefined): no joints. */
  handIsNull: boolean;
  /** Joint count when `hand` exists, else 0. */
  joints: number;
  gamepad: { mapping: string; buttons: number; axes: number } | null;
}

/**
 * The QA handle on the emulated device (`window.__xrEmulator`), for tests in `page.evaluate`.
 *
 * Coordinates are the emulator's world: the `local-floor` space (floor at y = 0; the `local` space starts at
 * the head). The head starts at (0, 1.6, 0) looking down −Z; hands and controllers at (±0.25, 1.5, −0.4).
 *
 * **Frame-synchronised:** every setter records the change and the emulator applies it at the start of the
 * next XR frame (select / inputsourceschange events fire in that frame, before the page's XR frame
 * callbacks). `await nextFrame()` after a change to know the page has seen it. Frames only run while an
 * immersive session has a base layer.
 */
export interface XrEmulator {
  readonly profile: EmulatorProfileName;
  /** The IWER device (also `window.__xrDevice`), for anything the helpers don't cover (`device.remote`…). */
  readonly device: XRDevice;
  /** XR frames the emulator has started since installation. */
  readonly frameCount: number;
  /**
   * Resolves after `frames` more XR frames (default 1) have run, page callbacks included; gives frameCount. At once
   * when no session runs, and when the session ends while waiting (no more frames will come).
   */
  nextFrame(frames?: number): Promise<number>;
  /** The primary input: 'hand' on hololens2 and visionpro (fixed), 'controller' at first on quest3. */
  readonly inputMode: XrInputMode;
  /** Switches quest3 between controllers and hands; throws on profiles without controllers. */
  setInputMode(mode: XrInputMode): void;
  /**
   * Moves the current primary input of that hand (the hand or the controller; on visionpro the physical hand
   * that drives the transient pointer). The pose is the target ray's: for an identity quaternion the ray
   * points down −Z. Without a quaternion the orientation is kept.
   */
  setPose(handedness: Handedness, position: Vec3, quaternion?: Quat): void;
  /**
   * Pinch strength 0..1 of that hand (IWER's pinch value; joints close as it rises). Any value above 0 is an
   * air tap held (hololens2: selectstart, then select + selectend at 0; visionpro: a transient pointer).
   */
  pinch(handedness: Handedness, value: number): void;
  /** Trigger 0..1 of that controller (select* events); throws on profiles without controllers. */
  trigger(handedness: Handedness, value: number): void;
  /**
   * Squeeze 0..1: the controller's squeeze button (squeeze* events); on hololens2 the hand's grasp value
   * (gamepad button 4, no events: whether Edge fires squeeze on a grasp is unverified). Throws on visionpro.
   */
  squeeze(handedness: Handedness, value: number): void;
  /** The primary action of the current input mode: pinch with hands, trigger with controllers. */
  press(handedness: Handedness, value: number): void;
  headPose(): { position: Vec3; quaternion: Quat };
  /** Moves the head (viewer); without a quaternion the orientation is kept. */
  setHeadPose(position: Vec3, quaternion?: Quat): void;
  /**
   * visionpro: where the eyes look when a pinch begins (the transient pointer's first ray runs from the head
   * towards it); null = straight ahead of the head (the default).
   */
  gazeAt(target: Vec3 | null): void;
  /** The running immersive session's input sources, as plain data ([] without a session). */
  inputSources(): XrInputSummary[];
}

/** A profile's per-frame behaviour, run right after IWER has applied the frame's input (see createEmulator). */
export interface FrameShim {
  onFrame(frame: XRFrame): void;
  /** The session ended: forget pressed state without firing events. */
  onSessionEnd(): void;
}

export function isEmulatorProfile(name: string): name is EmulatorProfileName {
  return (EMULATOR_PROFILES as readonly string[]).includes(name);
}
