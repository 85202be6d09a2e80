import { type Camera, type Object3D, Quaternion, Vector3 } from 'three';
import type { PresenceState } from '../../core/collab/presence';

/** What Follow drives: the orbit controls' target (the camera looks at it) and their user-interaction event. */
export interface FollowControls {
  readonly target: Vector3;
  update(): boolean;
  addEventListener(type: 'start', listener: () => void): void;
  removeEventListener(type: 'start', listener: () => void): void;
}

/** The camera closes this fraction of the way per time constant: smooth, and there within about half a second. */
const TIME_CONSTANT_MS = 150;
/** Longest step a frame may take (a tab that was hidden jumps no further than this). */
const MAX_STEP_MS = 100;
/** Converged when both the camera and its target are this close to the goal, relative to the view distance. */
const SETTLED = 1e-4;

const _forward = new Vector3();
const _q = new Quaternion();
const _rootQ = new Quaternion();
const _p = new Vector3();
const _s = new Vector3();

/**
 * Follow (issue 16): the desktop camera goes where a participant looks — at their head, in model space, mapped to
 * this viewer's world by the local model's placement — and glides there each frame until the user moves the camera
 * (any orbit, pan or zoom) or stops it. It looks at the participant's cursor when they have one: following an XR host
 * shows where they are going to modify; otherwise along their view, as far as the orbit's target was.
 */
export class PresenceFollow {
  /** Called when following starts or stops (the participant list shows it). */
  onChange: (clientId: number | null) => void = () => {};
  private followed: number | null = null;
  private lastMs = Number.NaN;
  private readonly goalPosition = new Vector3();
  private readonly goalTarget = new Vector3();
  private readonly onUserMove = () => this.stop();

  constructor(
    private readonly camera: Camera,
    private readonly controls: FollowControls,
    private readonly participants: () => ReadonlyMap<number, PresenceState>,
    private readonly modelRoot: () => Object3D | null,
    /** Asks for the next frame while the camera is on its way (rendering is on demand). */
    private readonly requestRender: () => void,
  ) {
    controls.addEventListener('start', this.onUserMove);
  }

  get following(): number | null {
    return this.followed;
  }

  start(clientId: number): void {
    if (this.followed === clientId) return;
    this.followed = clientId;
    this.lastMs = Number.NaN;
    this.onChange(clientId);
    this.requestRender();
  }

  stop(): void {
    if (this.followed === null) return;
    this.followed = null;
    this.onChange(null);
  }

  /**
   * Before each desktop render: one step towards the followed participant's view. Stops when they left or no
   * longer publish a head. Returns whether the camera moved.
   */
  frame(nowMs: number): boolean {
    if (this.followed === null) return false;
    const state = this.participants().get(this.followed);
    const root = this.modelRoot();
    if (!state?.head) {
      this.stop();
      return false;
    }
    if (!root) return false;
    this.goal(state, root);
    const dt = Number.isNaN(this.lastMs) ? 1000 / 60 : Math.min(MAX_STEP_MS, Math.max(0, nowMs - this.lastMs));
    this.lastMs = nowMs;
    const k = 1 - Math.exp(-dt / TIME_CONSTANT_MS);
    const position = this.camera.position;
    const target = this.controls.target;
    const scale = Math.max(this.goalPosition.distanceTo(this.goalTarget), 1e-9);
    const settled =
      position.distanceTo(this.goalPosition) <= SETTLED * scale &&
      target.distanceTo(this.goalTarget) <= SETTLED * scale;
    if (settled) {
      position.copy(this.goalPosition);
      target.copy(this.goalTarget);
    } else {
      position.lerp(this.goalPosition, k);
      target.lerp(this.goalTarget, k);
    }
    this.controls.update();
    // A request made while a frame renders is cleared when it ends: ask once this one is done.
    if (!settled) queueMicrotask(this.requestRender);
    return !settled;
  }

  dispose(): void {
    this.controls.removeEventListener('start', this.onUserMove);
    this.followed = null;
  }

  /** Where the camera should be and what it should look at, in this viewer's world. */
  private goal(state: PresenceState, root: Object3D): void {
    const head = state.head!;
    root.updateWorldMatrix(true, false);
    root.matrixWorld.decompose(_p, _rootQ, _s);
    this.goalPosition.fromArray(head.position).applyMatrix4(root.matrixWorld);
    if (state.cursor) {
      this.goalTarget.fromArray(state.cursor.point).applyMatrix4(root.matrixWorld);
      // A cursor right at the head would leave no direction to look along: fall back to the view.
      if (this.goalTarget.distanceToSquared(this.goalPosition) > 0) return;
    }
    const distance = Math.max(this.camera.position.distanceTo(this.controls.target), 1e-6);
    _q.fromArray(head.orientation).premultiply(_rootQ);
    _forward.set(0, 0, -1).applyQuaternion(_q);
    this.goalTarget.copy(this.goalPosition).addScaledVector(_forward, distance);
  }
}
