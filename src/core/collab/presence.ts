/**
 * Presence in a shared room (issue 16, part 3): what each participant publishes in the room's awareness — who they
 * are, their cursor, their XR ray, their head and the stroke they are drawing — and the checks a remote state goes
 * through before anything shows it. Everything is in model space (the file's coordinates): each participant's model
 * stands differently in their world (an XR placement, a desktop scale), so world coordinates would not match.
 *
 * Remote states are hostile input: {@link sanitizePresence} builds a fresh, bounded state from own properties only.
 */

export type Vec3 = [number, number, number];
export type Quat = [number, number, number, number];
export type ParticipantRole = 'edit' | 'view';

export interface PresenceUser {
  name: string;
  /** `#rrggbb`. */
  colour: string;
  role: ParticipantRole;
  inXr: boolean;
}

/** Where the participant's pointer meets the surface. */
export interface PresenceCursor {
  point: Vec3;
  /** Unit surface normal. */
  normal: Vec3;
}

/** The XR pointer ray, drawn from its origin for `length` model units (to what it hits). */
export interface PresenceRay {
  origin: Vec3;
  /** Unit direction. */
  direction: Vec3;
  length: number;
}

/** The participant's view: the desktop camera or the headset. Looks along −Z of `orientation`, three's convention. */
export interface PresenceHead {
  position: Vec3;
  /** Unit quaternion x, y, z, w. */
  orientation: Quat;
}

/** A stroke being drawn, before it is committed: decimated to at most {@link MAX_LIVE_POINTS} points. */
export interface PresenceLiveStroke {
  /** The participant's own count of strokes: a new id is a new stroke. */
  id: number;
  /** `#rrggbb`. */
  colour: string;
  /** Brush radius, model units. */
  radius: number;
  /** x, y, z of each point, flat. */
  points: number[];
}

export interface PresenceState {
  user: PresenceUser;
  cursor: PresenceCursor | null;
  ray: PresenceRay | null;
  head: PresenceHead | null;
  liveStroke: PresenceLiveStroke | null;
}

export const NAME_MAX_LENGTH = 32;
/** Points of a live stroke, at most (what the sanitizer accepts; streams send fewer). */
export const MAX_LIVE_POINTS = 256;
/**
 * Remote participants shown, at most: one hostile update can carry thousands of made-up client ids, and each shown
 * participant costs scene objects. Far beyond a meeting's size.
 */
export const MAX_PARTICIPANTS = 64;
/** Coordinates beyond this are refused: georeferenced scans reach ~1e7, nothing real reaches 1e12. */
export const MAX_COORDINATE = 1e12;

const COLOUR = /^#[0-9a-f]{6}$/;
/**
 * Controls and format characters: the bidirectional overrides and isolates among them could reorder the text
 * around a name, zero-width ones make two names look alike.
 */
const UNSAFE_CHARACTERS = /[\p{Cc}\p{Cf}]/gu;

function own(object: object, key: string): unknown {
  return Object.hasOwn(object, key) ? (object as Record<string, unknown>)[key] : undefined;
}

function isRecord(value: unknown): value is object {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}

function finiteArray(value: unknown, length: number): number[] | null {
  if (!Array.isArray(value) || value.length !== length) return null;
  const out = new Array<number>(length);
  for (let i = 0; i < length; i++) {
    const v = value[i];
    if (typeof v !== 'number' || !Number.isFinite(v) || Math.abs(v) > MAX_COORDINATE) return null;
    out[i] = v;
  }
  return out;
}

/** The vector scaled to unit length, or null when it has none. */
function unit<T extends number[]>(v: T | null): T | null {
  if (!v) return null;
  const length = Math.hypot(...v);
  if (!(length > 1e-9)) return null;
  for (let i = 0; i < v.length; i++) v[i] /= length;
  return v;
}

/** A name as it may show: controls removed, white space collapsed, trimmed to {@link NAME_MAX_LENGTH} characters. */
export function cleanName(raw: string): string {
  // Bounded work on a huge string: only its start can survive.
  const cleaned = raw
    .slice(0, NAME_MAX_LENGTH * 4)
    .replace(/\s+/g, ' ')
    .replace(UNSAFE_CHARACTERS, '')
    .replace(/ {2,}/g, ' ')
    .trim();
  // By code points, so a surrogate pair is never cut in half.
  return Array.from(cleaned).slice(0, NAME_MAX_LENGTH).join('').trim();
}

function sanitizeUser(value: unknown): PresenceUser | null {
  if (!isRecord(value)) return null;
  const name = own(value, 'name');
  const colour = own(value, 'colour');
  if (typeof name !== 'string' || typeof colour !== 'string' || !COLOUR.test(colour)) return null;
  const cleaned = cleanName(name);
  if (!cleaned) return null;
  // Anything but an explicit editor is shown as a viewer: the server decides who may edit, the list only tells.
  const role: ParticipantRole = own(value, 'role') === 'edit' ? 'edit' : 'view';
  return { name: cleaned, colour, role, inXr: own(value, 'inXr') === true };
}

function sanitizeCursor(value: unknown): PresenceCursor | null {
  if (!isRecord(value)) return null;
  const point = finiteArray(own(value, 'point'), 3) as Vec3 | null;
  const normal = unit(finiteArray(own(value, 'normal'), 3) as Vec3 | null);
  return point && normal ? { point, normal } : null;
}

function sanitizeRay(value: unknown): PresenceRay | null {
  if (!isRecord(value)) return null;
  const origin = finiteArray(own(value, 'origin'), 3) as Vec3 | null;
  const direction = unit(finiteArray(own(value, 'direction'), 3) as Vec3 | null);
  const length = own(value, 'length');
  if (!origin || !direction || typeof length !== 'number' || !(length > 0) || !(length <= MAX_COORDINATE)) return null;
  return { origin, direction, length };
}

function sanitizeHead(value: unknown): PresenceHead | null {
  if (!isRecord(value)) return null;
  const position = finiteArray(own(value, 'position'), 3) as Vec3 | null;
  const orientation = unit(finiteArray(own(value, 'orientation'), 4) as Quat | null);
  return position && orientation ? { position, orientation } : null;
}

function sanitizeLiveStroke(value: unknown): PresenceLiveStroke | null {
  if (!isRecord(value)) return null;
  const id = own(value, 'id');
  const colour = own(value, 'colour');
  const radius = own(value, 'radius');
  const points = own(value, 'points');
  if (typeof id !== 'number' || !Number.isSafeInteger(id) || id < 0) return null;
  if (typeof colour !== 'string' || !COLOUR.test(colour)) return null;
  if (typeof radius !== 'number' || !(radius > 0) || !(radius <= MAX_COORDINATE)) return null;
  // The length is checked before a single element is read: a huge array costs nothing.
  if (!Array.isArray(points) || points.length % 3 !== 0 || points.length > 3 * MAX_LIVE_POINTS) return null;
  const clean = finiteArray(points, points.length);
  return clean ? { id, colour, radius, points: clean } : null;
}

/**
 * A remote awareness state as the app may use it, or null when it is no participant (no valid user: an empty state,
 * another app's fields, garbage). Each other field that fails its checks is dropped on its own (null), so one bad
 * cursor does not hide the participant. The result shares nothing with the input.
 */
export function sanitizePresence(value: unknown): PresenceState | null {
  if (!isRecord(value)) return null;
  const user = sanitizeUser(own(value, 'user'));
  if (!user) return null;
  return {
    user,
    cursor: sanitizeCursor(own(value, 'cursor')),
    ray: user.inXr ? sanitizeRay(own(value, 'ray')) : null,
    head: sanitizeHead(own(value, 'head')),
    liveStroke: sanitizeLiveStroke(own(value, 'liveStroke')),
  };
}

/** Golden-ratio steps round the hue circle: consecutive ids get far-apart hues. */
const GOLDEN = 0.618033988749895;

/**
 * A participant's colour, the same on every client for a Yjs client id: bright (an additive display shows dark
 * colours as transparent), saturated, hues spread by the golden ratio.
 */
export function participantColour(clientId: number): string {
  const hue = (((Math.abs(Math.trunc(clientId)) % 1_000_003) * GOLDEN) % 1) * 360;
  return hslToHex(hue, 0.8, 0.62);
}

function hslToHex(hue: number, saturation: number, lightness: number): string {
  const a = saturation * Math.min(lightness, 1 - lightness);
  const channel = (n: number) => {
    const k = (n + hue / 30) % 12;
    const c = lightness - a * Math.max(-1, Math.min(k - 3, 9 - k, 1));
    return Math.round(c * 255)
      .toString(16)
      .padStart(2, '0');
  };
  return `#${channel(0)}${channel(8)}${channel(4)}`;
}

/** The name to show: the one the user set (cleaned), else "Guest" and four digits of the client id. */
export function participantName(stored: string | null | undefined, clientId: number): string {
  const chosen = stored ? cleanName(stored) : '';
  return chosen || `Guest ${String(Math.abs(Math.trunc(clientId)) % 10000).padStart(4, '0')}`;
}

/** One row of the participant list. */
export interface ParticipantRow {
  clientId: number;
  name: string;
  colour: string;
  role: ParticipantRole;
  inXr: boolean;
  isLocal: boolean;
  following: boolean;
}

/** The list's rows: the local participant first, then the others by name (then id, so the order is stable). */
export function participantRows(
  local: { clientId: number; user: PresenceUser },
  remote: ReadonlyMap<number, PresenceState>,
  followingId: number | null,
): ParticipantRow[] {
  const others: ParticipantRow[] = [];
  for (const [clientId, state] of remote) {
    if (clientId === local.clientId) continue;
    others.push({ clientId, ...state.user, isLocal: false, following: clientId === followingId });
  }
  others.sort((a, b) => a.name.localeCompare(b.name) || a.clientId - b.clientId);
  return [{ clientId: local.clientId, ...local.user, isLocal: true, following: false }, ...others];
}

/**
 * What to send of a stroke being drawn: its points decimated to at most `maxPoints` (every point until the buffer is
 * full, then every second, fourth… kept, plus the newest, so the line always reaches the pen), at most once per
 * `minIntervalMs` of the caller's clock. The per-sample path allocates nothing.
 */
export class LiveStrokeStream {
  private readonly kept: Float64Array;
  private keptCount = 0;
  private stride = 1;
  private seen = 0;
  private readonly latest = [0, 0, 0];
  private strokeId = -1;
  private colour = '#ffffff';
  private radius = 1;
  private drawing = false;
  /** Something changed since the last {@link take}: a point, the start or the end. */
  private changed = false;
  private lastTakeMs = -Infinity;

  constructor(
    readonly maxPoints = 128,
    readonly minIntervalMs = 1000 / 15,
  ) {
    if (maxPoints < 2 || maxPoints > MAX_LIVE_POINTS) throw new Error(`maxPoints must be 2…${MAX_LIVE_POINTS}`);
    // One slot is the newest point's.
    this.kept = new Float64Array(3 * (maxPoints - 1));
  }

  get isDrawing(): boolean {
    return this.drawing;
  }

  /** Points taken in so far (before decimation). */
  get length(): number {
    return this.seen;
  }

  /** Starts a new stroke (a new id), dropping what was kept of the last. */
  begin(colour: string, radius: number): void {
    this.strokeId++;
    this.colour = colour;
    this.radius = radius;
    this.keptCount = 0;
    this.stride = 1;
    this.seen = 0;
    this.drawing = true;
    this.changed = true;
  }

  push(x: number, y: number, z: number): void {
    if (!this.drawing) return;
    this.latest[0] = x;
    this.latest[1] = y;
    this.latest[2] = z;
    if (this.seen % this.stride === 0) {
      if (3 * this.keptCount === this.kept.length) this.halve();
      // After halving, the stride doubled: this point may no longer be one to keep.
      if (this.seen % this.stride === 0) {
        this.kept.set(this.latest, 3 * this.keptCount);
        this.keptCount++;
      }
    }
    this.seen++;
    this.changed = true;
  }

  /** The stroke ended (committed or cancelled): the next take says so. */
  end(): void {
    if (!this.drawing) return;
    this.drawing = false;
    this.changed = true;
  }

  /** Whether {@link take} has something to send now: a change, and the interval passed (a start or an end at once). */
  due(nowMs: number): boolean {
    if (!this.changed) return false;
    if (!this.drawing || this.seen === 0) return true;
    return nowMs - this.lastTakeMs >= this.minIntervalMs;
  }

  /** What to publish: the stroke so far, or null once it ended. Marks it sent at `nowMs`. */
  take(nowMs: number): PresenceLiveStroke | null {
    this.changed = false;
    this.lastTakeMs = nowMs;
    if (!this.drawing) return null;
    const lastKept = this.seen > 0 && (this.seen - 1) % this.stride === 0;
    const n = this.keptCount + (this.seen > 0 && !lastKept ? 1 : 0);
    const points = new Array<number>(3 * n);
    for (let i = 0; i < 3 * this.keptCount; i++) points[i] = this.kept[i];
    if (n > this.keptCount) {
      points[3 * this.keptCount] = this.latest[0];
      points[3 * this.keptCount + 1] = this.latest[1];
      points[3 * this.keptCount + 2] = this.latest[2];
    }
    return { id: this.strokeId, colour: this.colour, radius: this.radius, points };
  }

  /** Keeps every second kept point (the first included) and doubles the stride. */
  private halve(): void {
    const k = this.kept;
    let j = 0;
    for (let i = 0; i < this.keptCount; i += 2, j++) {
      k[3 * j] = k[3 * i];
      k[3 * j + 1] = k[3 * i + 1];
      k[3 * j + 2] = k[3 * i + 2];
    }
    this.keptCount = j;
    this.stride *= 2;
  }
}

/** `v` turned by the unit quaternion `q` (x, y, z, w). */
function rotate(q: Quat, v: Vec3): Vec3 {
  const [x, y, z, w] = q;
  // t = 2 q×v; v' = v + w t + q×t
  const tx = 2 * (y * v[2] - z * v[1]);
  const ty = 2 * (z * v[0] - x * v[2]);
  const tz = 2 * (x * v[1] - y * v[0]);
  return [v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz), v[2] + w * tz + (x * ty - y * tx)];
}

/**
 * Where a view faces on the ground: the angle about +Y that turns −Z onto it. Looking nearly straight down (or up),
 * the top (or bottom) of the picture says where.
 */
function heading(orientation: Quat): number {
  const f = rotate(orientation, [0, 0, -1]);
  let hx = f[0];
  let hz = f[2];
  if (Math.hypot(hx, hz) < 0.1) {
    const up = rotate(orientation, [0, 1, 0]);
    const sign = f[1] < 0 ? 1 : -1;
    hx = sign * up[0];
    hz = sign * up[2];
  }
  return Math.atan2(-hx, -hz);
}

/**
 * Follow in XR moves the model, not the headset: the placement (position, and yaw about +Y — the model stays upright;
 * the scale is kept) that puts a participant's head at the local head, their heading onto the local one. `head` is in
 * the placement's own frame (the model's root mapped into it), `local` in the world. The same eye point in model
 * space and the same heading: the participant's picture of the model, at any scale.
 */
export function placementToSeeFrom(
  head: { position: Vec3; orientation: Quat },
  scale: number,
  local: { position: Vec3; orientation: Quat },
): { position: Vec3; yaw: number } {
  const yaw = heading(local.orientation) - heading(head.orientation);
  const c = Math.cos(yaw);
  const s = Math.sin(yaw);
  const [x, y, z] = head.position.map((v) => v * scale);
  // R_y(yaw) applied to the scaled head, then moved onto the local head.
  const turned: Vec3 = [x * c + z * s, y, -x * s + z * c];
  return {
    position: [local.position[0] - turned[0], local.position[1] - turned[1], local.position[2] - turned[2]],
    yaw,
  };
}
