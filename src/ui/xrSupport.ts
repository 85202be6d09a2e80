/**
 * The main bundle's part of XR: which immersive modes the browser offers, and the XR rendering settings kept in
 * localStorage. Everything else of XR lives in the lazily loaded chunk (src/xr/).
 */
export interface XrSupport {
  ar: boolean;
  vr: boolean;
}

export interface StoredXrSettings {
  framebufferScaleFactor: number;
  foveation: number;
}

const SETTINGS_KEY = 'draw2vector.xr-settings';
/** HoloLens 2 and Quest render at their default resolution; lower it on a GPU-bound device (README). */
export const DEFAULT_XR_SETTINGS: StoredXrSettings = { framebufferScaleFactor: 1, foveation: 0 };

/** `isSessionSupported` for both immersive modes; false where WebXR is missing or the check throws. */
export async function detectXrSupport(xr: XRSystem | undefined = navigator.xr): Promise<XrSupport> {
  if (!xr) return { ar: false, vr: false };
  const check = (mode: XRSessionMode) => xr.isSessionSupported(mode).catch(() => false);
  const [ar, vr] = await Promise.all([check('immersive-ar'), check('immersive-vr')]);
  return { ar, vr };
}

export function loadXrSettings(
  storage: Pick<Storage, 'getItem'> | undefined = globalThis.localStorage,
): StoredXrSettings {
  try {
    const raw = JSON.parse(storage?.getItem(SETTINGS_KEY) ?? 'null') as Partial<StoredXrSettings> | null;
    return {
      framebufferScaleFactor: inRange(raw?.framebufferScaleFactor, 0.25, 2, DEFAULT_XR_SETTINGS.framebufferScaleFactor),
      foveation: inRange(raw?.foveation, 0, 1, DEFAULT_XR_SETTINGS.foveation),
    };
  } catch {
    return { ...DEFAULT_XR_SETTINGS };
  }
}

export function saveXrSettings(
  settings: StoredXrSettings,
  storage: Pick<Storage, 'setItem'> | undefined = globalThis.localStorage,
): void {
  try {
    storage?.setItem(SETTINGS_KEY, JSON.stringify(settings));
  } catch {
    // Private mode or a full quota: the settings still apply to this page.
  }
}

function inRange(value: unknown, lo: number, hi: number, fallback: number): number {
  return typeof value === 'number' && Number.isFinite(value) && value >= lo && value <= hi ? value : fallback;
}
