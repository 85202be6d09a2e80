import { Ray, type Vector3 } from 'three';

/** Every input device becomes this one stream: a ray, a pressed state, pressure and time. */
export type PointerDevice = 'mouse' | 'pen' | 'touch' | 'xr-controller' | 'xr-hand';
export type PointerPhase = 'down' | 'move' | 'up' | 'cancel';

/**
 * One pointer sample, world space. Adapters own and reuse the object (and its vectors): a
 * listener must copy what it keeps. The XR adapters of a later issue fill the same fields.
 */
export class PointerSample {
  phase: PointerPhase = 'move';
  pointerId = 0;
  device: PointerDevice = 'mouse';
  /** The pointing ray: camera ray for the mouse, target ray for XR controllers and hands. */
  readonly ray = new Ray();
  /**
   * The physical pen tip (XR fingertip or controller tip), when the device has one; mimicry
   * projection moves with it. Null for the mouse, whose pen tip is virtual (see SurfaceProjector).
   */
  penTip: Vector3 | null = null;
  /** Whether the drawing button (left button, trigger, pinch, air tap) is held. */
  pressed = false;
  /** 0..1; 0.5 when the device reports none. */
  pressure = 0.5;
  /** Milliseconds, performance.now() clock. */
  timeMs = 0;
  /** Modifier that turns a left drag into navigation (Alt), for mouse users. */
  navigate = false;
  /** Modifier that adds a tapped curve to the selection or takes it out (Shift, Ctrl or ⌘), for mouse users. */
  addToSelection = false;
}

export type PointerListener = (sample: PointerSample) => void;
