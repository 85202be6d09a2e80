/**
 * Fake WebXR objects for adapter tests: a session with input sources, spaces whose poses tests set, a frame
 * that answers getPose/getJointPose from them. Only what the adapters read is implemented.
 */
export class FakeSpace {
  /** null: not tracked this frame. */
  pose: { position: [number, number, number]; orientation: [number, number, number, number] } | null = {
    position: [0, 0, 0],
    orientation: [0, 0, 0, 1],
  };
  set(position: [number, number, number], orientation: [number, number, number, number] = [0, 0, 0, 1]): this {
    this.pose = { position, orientation };
    return this;
  }
}

export interface FakeSourceOptions {
  handedness?: XRHandedness;
  targetRayMode?: XRTargetRayMode;
  profiles?: string[];
  /** Jointed hand: index and thumb tip spaces. */
  joints?: boolean;
  gamepad?: boolean;
  grip?: boolean;
}

export class FakeSource {
  readonly handedness: XRHandedness;
  readonly targetRayMode: XRTargetRayMode;
  readonly profiles: string[];
  readonly targetRaySpace = new FakeSpace();
  readonly gripSpace: FakeSpace | undefined;
  readonly hand: Map<string, FakeSpace> | null;
  readonly gamepad: { buttons: { value: number; pressed: boolean }[] } | undefined;

  constructor(o: FakeSourceOptions = {}) {
    this.handedness = o.handedness ?? 'right';
    this.targetRayMode = o.targetRayMode ?? 'tracked-pointer';
    this.profiles = o.profiles ?? (o.joints ? ['generic-hand'] : ['generic-trigger']);
    this.gripSpace = o.grip ? new FakeSpace() : undefined;
    this.hand = o.joints
      ? new Map([
          ['index-finger-tip', new FakeSpace()],
          ['thumb-tip', new FakeSpace()],
        ])
      : null;
    this.gamepad = o.gamepad ? { buttons: [{ value: 0, pressed: false }] } : undefined;
  }

  /** Puts the index and thumb tips `distance` metres apart around `mid`, along x. */
  pinch(mid: [number, number, number], distance: number): this {
    this.hand!.get('index-finger-tip')!.set([mid[0] + distance / 2, mid[1], mid[2]]);
    this.hand!.get('thumb-tip')!.set([mid[0] - distance / 2, mid[1], mid[2]]);
    return this;
  }

  get asSource(): XRInputSource {
    return this as unknown as XRInputSource;
  }
}

export class FakeSession extends EventTarget {
  inputSources: FakeSource[] = [];
  readonly environmentBlendMode: XREnvironmentBlendMode = 'additive';

  fire(type: 'selectstart' | 'selectend' | 'select' | 'squeezestart' | 'squeezeend', source: FakeSource): void {
    const e = new Event(type) as Event & { inputSource: FakeSource };
    e.inputSource = source;
    this.dispatchEvent(e);
  }

  get asSession(): XRSession {
    return this as unknown as XRSession;
  }
}

function poseOf(space: FakeSpace) {
  const p = space.pose;
  if (!p) return undefined;
  return {
    transform: {
      position: { x: p.position[0], y: p.position[1], z: p.position[2], w: 1 },
      orientation: { x: p.orientation[0], y: p.orientation[1], z: p.orientation[2], w: p.orientation[3] },
    },
  };
}

export class FakeFrame {
  constructor(readonly session: FakeSession) {}
  getPose(space: FakeSpace): ReturnType<typeof poseOf> {
    return poseOf(space);
  }
  getJointPose(space: FakeSpace): ReturnType<typeof poseOf> {
    return poseOf(space);
  }
  get asFrame(): XRFrame {
    return this as unknown as XRFrame;
  }
}

export const FAKE_REFERENCE_SPACE = {} as XRReferenceSpace;
