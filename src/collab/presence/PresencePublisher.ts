import { Matrix4, type Object3D, Quaternion, type Ray, Vector3 } from 'three';
import type { Awareness } from 'y-protocols/awareness';
import {
  LiveStrokeStream,
  type ParticipantRole,
  type PresenceLiveStroke,
  type PresenceState,
  participantColour,
} from '../../core/collab/presence';
import { rgbToHex } from '../../core/document/color';
import type { Rgb } from '../../core/document/records';
import { S, SAMPLE_STRIDE, type SampleBuffer } from '../../core/document/samples';

/**
 * What the publisher reads, once per tick that may publish. Return long-lived objects (the picker's hit, the
 * camera, the tool's sample buffer): the per-frame path then allocates nothing.
 */
export interface PresenceSources {
  /** The model's root: its world matrix maps model space to the world. Null while no model is open. */
  modelRoot(): Object3D | null;
  /** The local cursor on the surface (model space), or null when the pointer is off the model. */
  cursor(): { readonly pointModel: Vector3; readonly normalModel: Vector3 } | null;
  /** The XR pointer ray in world space and how far it is drawn (world units), or null (desktop, no source). */
  ray(): { readonly ray: Ray; readonly length: number } | null;
  /** The viewer's camera (the headset's pose in XR): its world matrix is the head. */
  head(): Object3D | null;
  /** The samples of the freehand stroke being drawn, or null. */
  liveStroke(): SampleBuffer | null;
  /** The freehand brush: the live stroke's colour and radius (model units). */
  brush(): { readonly color: Rgb; readonly radius: number };
  inXr(): boolean;
}

export interface PresencePublisherOptions {
  name: string;
  role: ParticipantRole;
  /** Publishes at most once per this many milliseconds of the tick's clock. @default 1000 / 15 */
  minIntervalMs?: number;
  /** A live stroke sends at most this many points. @default 128 */
  maxLivePoints?: number;
  /** The clock of the ticks, milliseconds. @default performance.now */
  clock?: () => number;
  /**
   * Runs `tick` once after `delayMs`; returns its cancel. The desktop renders on demand, so a change held back by the
   * rate (the last cursor move, a stroke's end) may see no further frame: a trailing tick sends it.
   * @default setTimeout
   */
  schedule?: (tick: () => void, delayMs: number) => () => void;
}

const scheduleTimeout = (tick: () => void, delayMs: number) => {
  const timer = setTimeout(tick, delayMs);
  return () => clearTimeout(timer);
};

/** Unit vectors and quaternions change "enough" beyond this (≈ 0.06°). */
const DIRECTION_EPSILON = 1e-3;
/** Directions are sent with four decimals: finer than the epsilon, and short on the wire. */
const DIRECTION_DECIMALS = 1e4;

const _inverse = new Matrix4();
const _rootQuat = new Quaternion();
const _rootPos = new Vector3();
const _rootScale = new Vector3();
const _p = new Vector3();
const _q = new Quaternion();
const _s = new Vector3();
const _d = new Vector3();

/** One field's values (this tick's, then the ones sent), with whether the field is present. */
class Slot {
  readonly now: Float64Array;
  readonly sent: Float64Array;
  has = false;
  hasSent = false;
  constructor(size: number) {
    this.now = new Float64Array(size);
    this.sent = new Float64Array(size);
  }

  /** Whether this tick's values differ from the sent ones: presence, or a value beyond its epsilon. */
  changed(epsilons: readonly number[]): boolean {
    if (this.has !== this.hasSent) return true;
    if (!this.has) return false;
    for (let i = 0; i < this.now.length; i++) if (Math.abs(this.now[i] - this.sent[i]) > epsilons[i]) return true;
    return false;
  }

  /** Marks this tick's values sent, rounded as `round` sends them; the wire's values, or null. */
  commit(round: (v: number, i: number) => number): number[] | null {
    this.hasSent = this.has;
    if (!this.has) return null;
    const out = new Array<number>(this.now.length);
    for (let i = 0; i < this.now.length; i++) out[i] = this.sent[i] = round(this.now[i], i);
    return out;
  }
}

/**
 * Publishes the local participant's presence into the room's awareness: who they are, the cursor, the XR ray, the
 * head (camera) pose and the stroke being drawn, all in model space. Call {@link tick} once per frame: it reads the
 * sources at most once per `minIntervalMs`, and sets the awareness state only when something moved beyond the
 * epsilons (a still participant sends nothing; y-protocols renews the state itself every 15 s).
 */
export class PresencePublisher {
  /** Positions change "enough" beyond this, model units; set it from the model's size (e.g. 1e-4 × its diagonal). */
  positionEpsilon = 1e-4;
  private name: string;
  private role: ParticipantRole;
  private inXr = false;
  private userChanged = true;
  private readonly colour: string;
  private readonly minIntervalMs: number;
  private readonly stream: LiveStrokeStream;
  private liveSamples: SampleBuffer | null = null;
  private fed = 0;
  private sentLiveStroke: PresenceLiveStroke | null = null;
  private lastPublishMs = -Infinity;
  private readonly cursor = new Slot(6);
  private readonly ray = new Slot(7);
  private readonly head = new Slot(7);
  private readonly cursorEps = [0, 0, 0, DIRECTION_EPSILON, DIRECTION_EPSILON, DIRECTION_EPSILON];
  private readonly rayEps = [0, 0, 0, DIRECTION_EPSILON, DIRECTION_EPSILON, DIRECTION_EPSILON, 0];
  private readonly headEps = [0, 0, 0, DIRECTION_EPSILON, DIRECTION_EPSILON, DIRECTION_EPSILON, DIRECTION_EPSILON];
  private published = 0;
  private disposed = false;
  private readonly clock: () => number;
  private readonly schedule: NonNullable<PresencePublisherOptions['schedule']>;
  private cancelTrailing: (() => void) | null = null;
  private readonly trailingTick = () => {
    this.cancelTrailing = null;
    this.tick(this.clock());
  };

  constructor(
    private readonly awareness: Awareness,
    private readonly sources: PresenceSources,
    options: PresencePublisherOptions,
  ) {
    this.name = options.name;
    this.role = options.role;
    this.colour = participantColour(awareness.clientID);
    this.minIntervalMs = options.minIntervalMs ?? 1000 / 15;
    this.stream = new LiveStrokeStream(options.maxLivePoints ?? 128, this.minIntervalMs);
    this.clock = options.clock ?? (() => performance.now());
    this.schedule = options.schedule ?? scheduleTimeout;
  }

  /** How many states this publisher has set (benchmarks and tests). */
  get publishCount(): number {
    return this.published;
  }

  setName(name: string): void {
    if (name === this.name) return;
    this.name = name;
    this.userChanged = true;
  }

  setRole(role: ParticipantRole): void {
    if (role === this.role) return;
    this.role = role;
    this.userChanged = true;
  }

  /**
   * Publishes what changed, if the rate allows; true when a state was set. Held back by the rate, it ticks again once
   * the interval is over (whether or not another frame comes). `nowMs`: the frame's time on the publisher's clock.
   */
  tick(nowMs: number = this.clock()): boolean {
    if (this.disposed) return false;
    const wait = this.lastPublishMs + this.minIntervalMs - nowMs;
    if (wait > 0) {
      this.cancelTrailing ??= this.schedule(this.trailingTick, wait);
      return false;
    }
    this.read();
    const eps = this.positionEpsilon;
    this.cursorEps[0] = this.cursorEps[1] = this.cursorEps[2] = eps;
    this.rayEps[0] = this.rayEps[1] = this.rayEps[2] = this.rayEps[6] = eps;
    this.headEps[0] = this.headEps[1] = this.headEps[2] = eps;
    const changed =
      this.userChanged ||
      this.cursor.changed(this.cursorEps) ||
      this.ray.changed(this.rayEps) ||
      this.head.changed(this.headEps) ||
      this.stream.due(nowMs);
    if (!changed) return false;
    this.publish(nowMs);
    return true;
  }

  /** Leaves the room's presence: the others see this participant go. */
  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    this.cancelTrailing?.();
    this.cancelTrailing = null;
    this.awareness.setLocalState(null);
  }

  private read(): void {
    const root = this.sources.modelRoot();
    const inXr = this.sources.inXr();
    if (inXr !== this.inXr) {
      this.inXr = inXr;
      this.userChanged = true;
    }
    this.readLiveStroke();
    if (!root) {
      this.cursor.has = this.ray.has = this.head.has = false;
      return;
    }
    root.updateWorldMatrix(true, false);
    _inverse.copy(root.matrixWorld).invert();
    root.matrixWorld.decompose(_rootPos, _rootQuat, _rootScale);
    _rootQuat.invert();

    const cursor = this.sources.cursor();
    this.cursor.has = !!cursor;
    if (cursor) {
      cursor.pointModel.toArray(this.cursor.now, 0);
      cursor.normalModel.toArray(this.cursor.now, 3);
    }

    const ray = inXr ? this.sources.ray() : null;
    this.ray.has = !!ray;
    if (ray) {
      _p.copy(ray.ray.origin).applyMatrix4(_inverse).toArray(this.ray.now, 0);
      _d.copy(ray.ray.direction).transformDirection(_inverse).toArray(this.ray.now, 3);
      this.ray.now[6] = ray.length / _rootScale.x;
    }

    const head = this.sources.head();
    this.head.has = !!head;
    if (head) {
      head.updateWorldMatrix(true, false);
      head.matrixWorld.decompose(_p, _q, _s);
      _p.applyMatrix4(_inverse).toArray(this.head.now, 0);
      // Model-space orientation: the root's rotation undone (its scale is uniform).
      _q.premultiply(_rootQuat).normalize().toArray(this.head.now, 3);
    }
  }

  /** Feeds the stroke's new samples into the stream; a new buffer (or one cut back by a cancel) is a new stroke. */
  private readLiveStroke(): void {
    const samples = this.sources.liveStroke();
    if (samples !== this.liveSamples || (samples && samples.length < this.fed)) {
      this.stream.end();
      this.liveSamples = samples;
      this.fed = 0;
      if (samples) {
        const brush = this.sources.brush();
        this.stream.begin(rgbToHex(brush.color), brush.radius);
      }
    }
    if (!samples) return;
    const raw = samples.raw;
    for (let i = this.fed; i < samples.length; i++) {
      const base = i * SAMPLE_STRIDE;
      this.stream.push(raw[base + S.px], raw[base + S.py], raw[base + S.pz]);
    }
    this.fed = samples.length;
  }

  private publish(nowMs: number): void {
    this.lastPublishMs = nowMs;
    this.userChanged = false;
    const position = decimalRounding(this.positionEpsilon);
    const direction = (v: number) => Math.round(v * DIRECTION_DECIMALS) / DIRECTION_DECIMALS;
    if (this.stream.due(nowMs)) {
      const live = this.stream.take(nowMs);
      if (live) for (let i = 0; i < live.points.length; i++) live.points[i] = position(live.points[i]);
      this.sentLiveStroke = live;
    }
    const cursor = this.cursor.commit((v, i) => (i < 3 ? position(v) : direction(v)));
    const ray = this.ray.commit((v, i) => (i < 3 || i === 6 ? position(v) : direction(v)));
    const head = this.head.commit((v, i) => (i < 3 ? position(v) : direction(v)));
    const state: PresenceState = {
      user: { name: this.name, colour: this.colour, role: this.role, inXr: this.inXr },
      cursor: cursor ? { point: [cursor[0], cursor[1], cursor[2]], normal: [cursor[3], cursor[4], cursor[5]] } : null,
      ray: ray ? { origin: [ray[0], ray[1], ray[2]], direction: [ray[3], ray[4], ray[5]], length: ray[6] } : null,
      head: head ? { position: [head[0], head[1], head[2]], orientation: [head[3], head[4], head[5], head[6]] } : null,
      liveStroke: this.sentLiveStroke,
    };
    this.awareness.setLocalState(state);
    this.published++;
  }
}

/**
 * Rounds to the power of ten at or below `epsilon`: finer than what counts as a change, and a short decimal on the
 * wire (an exact integer divided or multiplied by a power of ten prints without a tail of digits).
 */
function decimalRounding(epsilon: number): (v: number) => number {
  const exponent = Math.floor(Math.log10(epsilon > 0 && Number.isFinite(epsilon) ? epsilon : 1e-4));
  if (exponent >= 0) {
    const step = 10 ** exponent;
    return (v) => Math.round(v / step) * step;
  }
  const inverse = 10 ** -exponent;
  return (v) => Math.round(v * inverse) / inverse;
}
