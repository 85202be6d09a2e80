/**
 * Emulated XR devices for QA (`?xr=emulate&device=<profile>`), in every build. This module is small and
 * free of IWER: {@link installEmulator} fetches the emulator (IWER plus our shims, `./emulator`) as its own
 * lazy chunk, so nothing of it reaches the main bundle.
 */
import type { XRDevice } from 'iwer';
import {
  EMULATOR_PROFILES,
  type EmulatorProfileName,
  isEmulatorProfile,
  PROFILE_NOTES,
  type XrEmulator,
} from './types';

export * from './types';

declare global {
  interface Window {
    /** The emulated IWER device, with `?xr=emulate`. */
    __xrDevice?: XRDevice;
    /** Our handle on it, with `?xr=emulate`. */
    __xrEmulator?: XrEmulator;
  }
}

/**
 * Installs the emulated WebXR runtime over `navigator.xr` (`installRuntime({ forceInstall: true })`, since
 * Chromium has a native one) and exposes `window.__xrDevice` and `window.__xrEmulator`. Call it before
 * anything touches `navigator.xr` or creates the renderer. An unknown profile falls back to hololens2.
 */
export async function installEmulator(profile: string): Promise<XrEmulator> {
  let name: EmulatorProfileName = 'hololens2';
  if (isEmulatorProfile(profile)) name = profile;
  else
    console.warn(
      `xr emulation: unknown device "${profile}"; using hololens2. Valid: ${EMULATOR_PROFILES.map((p) => `${p} (${PROFILE_NOTES[p]})`).join('; ')}`,
    );
  const { createEmulator } = await import('./emulator');
  const emulator = createEmulator(name);
  window.__xrDevice = emulator.device;
  window.__xrEmulator = emulator;
  return emulator;
}
