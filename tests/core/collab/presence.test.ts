import fc from 'fast-check';
import { Group, Object3D, Quaternion, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import {
  cleanName,
  LiveStrokeStream,
  MAX_COORDINATE,
  MAX_LIVE_POINTS,
  NAME_MAX_LENGTH,
  type PresenceState,
  participantColour,
  participantName,
  participantRows,
  placementToSeeFrom,
  sanitizePresence,
} from '../../../src/core/collab/presence';

const valid = (): PresenceState => ({
  user: { name: 'Ana', colour: '#3fa2e0', role: 'edit', inXr: true },
  cursor: { point: [1, 2, 3], normal: [0, 0, 1] },
  ray: { origin: [0, 1.6, 2], direction: [0, 0, -1], length: 1.5 },
  head: { position: [0, 1.6, 2], orientation: [0, 0, 0, 1] },
  liveStroke: { id: 4, colour: '#f21f1a', radius: 0.01, points: [0, 0, 0, 1, 0, 0, 2, 0.5, 0] },
});

/** Every guarantee a sanitized state gives to the code that shows it. */
function expectSafe(state: PresenceState): void {
  const finite = (values: readonly number[], length: number) => {
    expect(values).toHaveLength(length);
    for (const v of values) expect(Number.isFinite(v) && Math.abs(v) <= MAX_COORDINATE).toBe(true);
  };
  const isUnit = (values: readonly number[]) => expect(Math.abs(Math.hypot(...values) - 1)).toBeLessThan(1e-9);
  expect(Object.keys(state).sort()).toEqual(['cursor', 'head', 'liveStroke', 'ray', 'user']);
  expect(typeof state.user.name).toBe('string');
  expect(state.user.name.length).toBeGreaterThan(0);
  expect(Array.from(state.user.name).length).toBeLessThanOrEqual(NAME_MAX_LENGTH);
  expect(state.user.name).not.toMatch(/[\p{Cc}\p{Cf}]/u);
  expect(state.user.colour).toMatch(/^#[0-9a-f]{6}$/);
  expect(['edit', 'view']).toContain(state.user.role);
  expect(typeof state.user.inXr).toBe('boolean');
  if (state.cursor) {
    finite(state.cursor.point, 3);
    finite(state.cursor.normal, 3);
    isUnit(state.cursor.normal);
  }
  if (state.ray) {
    expect(state.user.inXr).toBe(true);
    finite(state.ray.origin, 3);
    finite(state.ray.direction, 3);
    isUnit(state.ray.direction);
    expect(state.ray.length > 0 && state.ray.length <= MAX_COORDINATE).toBe(true);
  }
  if (state.head) {
    finite(state.head.position, 3);
    finite(state.head.orientation, 4);
    isUnit(state.head.orientation);
  }
  if (state.liveStroke) {
    const s = state.liveStroke;
    expect(Number.isSafeInteger(s.id) && s.id >= 0).toBe(true);
    expect(s.colour).toMatch(/^#[0-9a-f]{6}$/);
    expect(s.radius > 0 && s.radius <= MAX_COORDINATE).toBe(true);
    expect(s.points.length % 3).toBe(0);
    expect(s.points.length).toBeLessThanOrEqual(3 * MAX_LIVE_POINTS);
    finite(s.points, s.points.length);
  }
}

describe('sanitizePresence', () => {
  it('keeps a valid state exactly, as it comes off the wire (JSON), sharing nothing with it', () => {
    const wire = JSON.parse(JSON.stringify(valid()));
    const state = sanitizePresence(wire)!;
    expect(state).toEqual(valid());
    wire.cursor.point[0] = 99;
    wire.liveStroke.points[0] = 99;
    wire.user.name = 'Mallory';
    expect(state).toEqual(valid());
  });

  it('is no participant without a valid user: empty (a fresh awareness), garbage, bad colour, blank name', () => {
    for (const value of [null, undefined, 0, 'x', [], {}, { user: null }, { user: [] }, { cursor: valid().cursor }])
      expect(sanitizePresence(value)).toBeNull();
    const user = valid().user;
    expect(sanitizePresence({ user: { ...user, colour: 'red' } })).toBeNull();
    expect(sanitizePresence({ user: { ...user, colour: '#3FA2E0; background:url(x)' } })).toBeNull();
    expect(sanitizePresence({ user: { ...user, colour: 7 } })).toBeNull();
    expect(sanitizePresence({ user: { ...user, name: ' \u202e\u0000 ' } })).toBeNull();
    expect(sanitizePresence({ user: { ...user, name: 42 } })).toBeNull();
  });

  it('reads own properties only: a user on the prototype, or under __proto__, is not one', () => {
    expect(sanitizePresence(Object.create({ user: valid().user }))).toBeNull();
    const proto = JSON.parse(`{"__proto__": {"user": ${JSON.stringify(valid().user)}}}`);
    expect(sanitizePresence(proto)).toBeNull();
    const polluting = JSON.parse(`{"user": ${JSON.stringify(valid().user)}, "__proto__": {"isAdmin": true}}`);
    const state = sanitizePresence(polluting)!;
    expect(state.user.name).toBe('Ana');
    expect(({} as Record<string, unknown>).isAdmin).toBeUndefined();
    expect(Object.getPrototypeOf(state)).toBe(Object.prototype);
  });

  it('cleans names: controls and bidirectional overrides removed, white space collapsed, cut by code points', () => {
    const named = (name: string) => sanitizePresence({ user: { ...valid().user, name } })!.user.name;
    expect(named('  Ana\n\tMaría  ')).toBe('Ana María');
    expect(named('evil\u202egpj.exe')).toBe('evilgpj.exe');
    expect(named('<img src=x onerror=alert(1)>')).toBe('<img src=x onerror=alert(1)>'.slice(0, NAME_MAX_LENGTH));
    const long = named('🪨'.repeat(1000));
    expect(Array.from(long)).toHaveLength(NAME_MAX_LENGTH);
    expect(long).toBe('🪨'.repeat(NAME_MAX_LENGTH));
    // A huge string is cut before any work on it.
    expect(named('a'.repeat(5_000_000))).toBe('a'.repeat(NAME_MAX_LENGTH));
  });

  it('shows anyone but an explicit editor as a viewer; inXr only when it is true', () => {
    const user = valid().user;
    expect(sanitizePresence({ user: { ...user, role: 'admin' } })!.user.role).toBe('view');
    expect(sanitizePresence({ user: { ...user, role: undefined } })!.user.role).toBe('view');
    expect(sanitizePresence({ user: { ...user, inXr: 'yes' } })!.user.inXr).toBe(false);
  });

  it('drops each bad field alone: NaN, infinity, huge or wrong-length vectors, zero normals; unit vectors made unit', () => {
    const base = valid();
    const with_ = (changes: Record<string, unknown>) => sanitizePresence({ ...base, ...changes })!;
    expect(with_({ cursor: { point: [Number.NaN, 0, 0], normal: [0, 0, 1] } }).cursor).toBeNull();
    expect(with_({ cursor: { point: [1e300, 0, 0], normal: [0, 0, 1] } }).cursor).toBeNull();
    expect(with_({ cursor: { point: [1, 2], normal: [0, 0, 1] } }).cursor).toBeNull();
    expect(with_({ cursor: { point: ['1', 2, 3], normal: [0, 0, 1] } }).cursor).toBeNull();
    expect(with_({ cursor: { point: [1, 2, 3], normal: [0, 0, 0] } }).cursor).toBeNull();
    expect(with_({ cursor: { point: [1, 2, 3], normal: [0, 0, 2] } }).cursor!.normal).toEqual([0, 0, 1]);
    expect(with_({ head: { position: [0, 0, 0], orientation: [0, 0, 0, 2] } }).head!.orientation).toEqual([0, 0, 0, 1]);
    expect(with_({ head: { position: [0, 0, 0], orientation: [0, 0, 0] } }).head).toBeNull();
    expect(with_({ ray: { ...base.ray, length: -1 } }).ray).toBeNull();
    expect(with_({ ray: { ...base.ray, length: Number.POSITIVE_INFINITY } }).ray).toBeNull();
    const state = with_({ cursor: 'here' });
    expect(state.cursor).toBeNull();
    expect(state.head).toEqual(base.head);
    // A ray shows only for a participant in XR.
    expect(sanitizePresence({ ...base, user: { ...base.user, inXr: false } })!.ray).toBeNull();
  });

  it('refuses a live stroke that is too long, ragged, non-finite or badly labelled', () => {
    const stroke = valid().liveStroke!;
    const live = (changes: Record<string, unknown>) =>
      sanitizePresence({ ...valid(), liveStroke: { ...stroke, ...changes } })!.liveStroke;
    expect(live({ points: new Array(3 * MAX_LIVE_POINTS).fill(1) })!.points).toHaveLength(3 * MAX_LIVE_POINTS);
    expect(live({ points: new Array(3 * MAX_LIVE_POINTS + 3).fill(1) })).toBeNull();
    expect(live({ points: [0, 0, 0, 1] })).toBeNull();
    expect(live({ points: [0, 0, Number.NaN] })).toBeNull();
    expect(live({ points: { length: 3, 0: 1, 1: 2, 2: 3 } })).toBeNull();
    expect(live({ id: -1 })).toBeNull();
    expect(live({ id: 1.5 })).toBeNull();
    expect(live({ colour: 'url(javascript:x)' })).toBeNull();
    expect(live({ radius: 0 })).toBeNull();
    // A sparse array of the right length is not a stroke (holes are not numbers).
    expect(live({ points: new Array(6) })).toBeNull();
  });

  it('never throws and returns only safe states, for any value (fuzzed)', () => {
    fc.assert(
      fc.property(fc.anything({ withNullPrototype: true, withObjectString: true, withSparseArray: true }), (value) => {
        const state = sanitizePresence(value);
        if (state) expectSafe(state);
      }),
      { numRuns: 2000 },
    );
  });

  it('returns only safe states for near-valid states with hostile leaves (fuzzed)', () => {
    const hostileNumber = fc.oneof(
      fc.double(),
      fc.constantFrom(Number.NaN, Number.POSITIVE_INFINITY, -0, 1e308, -1e13),
      fc.integer(),
    );
    const leaf = fc.oneof(hostileNumber, fc.string(), fc.constant(null), fc.boolean());
    const vector = fc.oneof(fc.array(hostileNumber, { maxLength: 5 }), fc.array(leaf, { maxLength: 5 }), leaf);
    const state = fc.record(
      {
        user: fc.oneof(
          fc.record(
            {
              name: fc.oneof(fc.string({ unit: 'binary', maxLength: 200 }), leaf),
              colour: fc.oneof(fc.constantFrom('#00ff00', '#ABCDEF', '#12345'), fc.string()),
              role: fc.oneof(fc.constantFrom('edit', 'view'), leaf),
              inXr: leaf,
            },
            { requiredKeys: [] },
          ),
          leaf,
        ),
        cursor: fc.oneof(fc.record({ point: vector, normal: vector }, { requiredKeys: [] }), leaf),
        ray: fc.oneof(fc.record({ origin: vector, direction: vector, length: hostileNumber }), leaf),
        head: fc.oneof(fc.record({ position: vector, orientation: vector }), leaf),
        liveStroke: fc.oneof(
          fc.record({
            id: hostileNumber,
            colour: fc.constantFrom('#ff0000', 'red'),
            radius: hostileNumber,
            points: fc.array(hostileNumber, { maxLength: 40 }),
          }),
          leaf,
        ),
      },
      { requiredKeys: [] },
    );
    fc.assert(
      fc.property(state, (value) => {
        const sanitized = sanitizePresence(value);
        if (sanitized) expectSafe(sanitized);
      }),
      { numRuns: 3000 },
    );
  });
});

describe('participant identity', () => {
  it('gives each client id one bright colour, the same on every client, far apart for neighbouring ids', () => {
    const hueOf = (hex: string) => {
      const [r, g, b] = [1, 3, 5].map((i) => Number.parseInt(hex.slice(i, i + 2), 16) / 255);
      const max = Math.max(r, g, b);
      const min = Math.min(r, g, b);
      const d = max - min;
      const h = max === r ? ((g - b) / d) % 6 : max === g ? (b - r) / d + 2 : (r - g) / d + 4;
      return (h * 60 + 360) % 360;
    };
    for (let id = 0; id < 200; id++) {
      const c = participantColour(id * 7919 + 1);
      expect(c).toMatch(/^#[0-9a-f]{6}$/);
      expect(participantColour(id * 7919 + 1)).toBe(c);
      // Bright: an additive display shows dark colours as transparent.
      expect(Math.max(...[1, 3, 5].map((i) => Number.parseInt(c.slice(i, i + 2), 16)))).toBeGreaterThanOrEqual(0xc0);
    }
    const a = hueOf(participantColour(1000));
    const b = hueOf(participantColour(1001));
    const apart = Math.abs(a - b);
    expect(Math.min(apart, 360 - apart)).toBeGreaterThan(60);
  });

  it('names a participant by the stored name, cleaned, else "Guest" and four digits of the client id', () => {
    expect(participantName(null, 123456789)).toBe('Guest 6789');
    expect(participantName('', 42)).toBe('Guest 0042');
    expect(participantName(' \u200b ', 42)).toBe('Guest 0042');
    expect(participantName('  Ana  ', 42)).toBe('Ana');
    expect(cleanName('a\u0007b')).toBe('ab');
  });

  it('lists the local participant first, then the others by name, with the one followed marked', () => {
    const user = (name: string, inXr = false) => ({ name, colour: '#ffffff', role: 'edit' as const, inXr });
    const remote = new Map<number, PresenceState>(
      [
        [3, 'Zoe'],
        [1, 'Bea'],
        [2, 'Bea'],
      ].map(([id, name]) => [
        id as number,
        { user: user(name as string, id === 3), cursor: null, ray: null, head: null, liveStroke: null },
      ]),
    );
    const rows = participantRows({ clientId: 9, user: user('Me') }, remote, 3);
    expect(rows.map((r) => [r.clientId, r.name, r.isLocal, r.following, r.inXr])).toEqual([
      [9, 'Me', true, false, false],
      [1, 'Bea', false, false, false],
      [2, 'Bea', false, false, false],
      [3, 'Zoe', false, true, true],
    ]);
  });
});

describe('LiveStrokeStream', () => {
  /** Input point i is (i, 2i, 3i): a kept point says which input it was. */
  const pushN = (stream: LiveStrokeStream, from: number, to: number) => {
    for (let i = from; i < to; i++) stream.push(i, 2 * i, 3 * i);
  };
  const inputsOf = (points: number[]) => points.filter((_, i) => i % 3 === 0);

  it('sends a start at once, then at most once per interval of the caller’s clock, and nothing when idle', () => {
    const stream = new LiveStrokeStream(16, 100);
    expect(stream.due(0)).toBe(false);
    stream.begin('#ff0000', 0.5);
    expect(stream.due(0)).toBe(true);
    expect(stream.take(0)).toEqual({ id: 0, colour: '#ff0000', radius: 0.5, points: [] });
    pushN(stream, 0, 3);
    expect(stream.due(50)).toBe(false);
    expect(stream.due(99.9)).toBe(false);
    expect(stream.due(100)).toBe(true);
    expect(inputsOf(stream.take(100)!.points)).toEqual([0, 1, 2]);
    // Nothing new: nothing due, however late.
    expect(stream.due(10_000)).toBe(false);
    // 60 samples a second for two seconds, polled every frame: at most 10 takes a second.
    let takes = 0;
    for (let frame = 0; frame < 120; frame++) {
      const now = 1000 + (frame * 1000) / 60;
      stream.push(frame, 0, 0);
      if (stream.due(now)) {
        stream.take(now);
        takes++;
      }
    }
    expect(takes).toBeLessThanOrEqual(2 * 10 + 1);
    expect(takes).toBeGreaterThanOrEqual(2 * 10 - 1);
  });

  it('sends the end at once, then the next stroke under a new id', () => {
    const stream = new LiveStrokeStream(16, 100);
    stream.begin('#ff0000', 1);
    pushN(stream, 0, 5);
    stream.take(0);
    pushN(stream, 5, 6);
    stream.end();
    expect(stream.due(1)).toBe(true);
    expect(stream.take(1)).toBeNull();
    expect(stream.due(500)).toBe(false);
    stream.begin('#00ff00', 2);
    expect(stream.take(2)).toMatchObject({ id: 1, colour: '#00ff00', points: [] });
  });

  it('keeps at most maxPoints, evenly spread, from the first point to the newest, in order', () => {
    for (const maxPoints of [2, 3, 16, 128]) {
      for (const total of [1, 2, 15, 16, 17, 100, 1000, 12345]) {
        const stream = new LiveStrokeStream(maxPoints, 0);
        stream.begin('#ffffff', 1);
        pushN(stream, 0, total);
        const points = stream.take(0)!.points;
        const inputs = inputsOf(points);
        expect(points.length % 3).toBe(0);
        expect(inputs.length).toBeLessThanOrEqual(maxPoints);
        expect(inputs[0]).toBe(0);
        expect(inputs[inputs.length - 1]).toBe(total - 1);
        for (let i = 1; i < inputs.length; i++) expect(inputs[i]).toBeGreaterThan(inputs[i - 1]);
        // Evenly spread: the kept points are every stride-th input (the newest point aside).
        const stride = inputs.length > 2 ? inputs[1] - inputs[0] : 1;
        for (let i = 1; i < inputs.length - 1; i++) expect(inputs[i]).toBe(i * stride);
        // And not too sparse: more than a third of the budget used once there is enough input.
        if (total >= maxPoints) expect(inputs.length).toBeGreaterThan(maxPoints / 3);
        for (let i = 0; i < points.length; i += 3)
          expect(points.slice(i, i + 3)).toEqual([points[i], 2 * points[i], 3 * points[i]]);
      }
    }
  });
});

describe('placementToSeeFrom (Follow in XR)', () => {
  /** A world forward's heading on the ground, as a unit 2D vector (x, z). */
  const ground = (v: Vector3) => new Vector3(v.x, 0, v.z).normalize();

  it('puts the participant’s head at the local head, facing the same way on the ground, the model upright', () => {
    const unitQuat = fc
      .tuple(
        fc.double({ min: -1, max: 1, noNaN: true }),
        fc.double({ min: -1, max: 1, noNaN: true }),
        fc.double({ min: -1, max: 1, noNaN: true }),
        fc.double({ min: -1, max: 1, noNaN: true }),
      )
      .filter((q) => Math.hypot(...q) > 0.1)
      .map((q) => new Quaternion(...q).normalize());
    const point = fc.tuple(
      fc.double({ min: -50, max: 50, noNaN: true }),
      fc.double({ min: -50, max: 50, noNaN: true }),
      fc.double({ min: -50, max: 50, noNaN: true }),
    );
    fc.assert(
      fc.property(
        point,
        unitQuat,
        point,
        unitQuat,
        fc.double({ min: 0.001, max: 10, noNaN: true }),
        (p, q, lp, lq, scale) => {
          const head = { position: p, orientation: q.toArray() as [number, number, number, number] };
          const local = { position: lp, orientation: lq.toArray() as [number, number, number, number] };
          const { position, yaw } = placementToSeeFrom(head, scale, local);
          // The placement as the Viewer has it: position, yaw, scale; the head in its frame.
          const placement = new Group();
          placement.position.fromArray(position);
          placement.rotation.y = yaw;
          placement.scale.setScalar(scale);
          const eye = new Object3D();
          eye.position.fromArray(p);
          eye.quaternion.copy(q);
          placement.add(eye);
          placement.updateMatrixWorld(true);
          expect(eye.getWorldPosition(new Vector3()).distanceTo(new Vector3(...lp))).toBeLessThan(
            1e-6 * (1 + 50 * scale),
          );
          const theirs = new Vector3(0, 0, -1).applyQuaternion(eye.getWorldQuaternion(new Quaternion()));
          const mine = new Vector3(0, 0, -1).applyQuaternion(lq);
          // Facing the same way wherever the heading is defined (not looking straight up or down).
          if (Math.hypot(theirs.x, theirs.z) > 0.1 && Math.hypot(mine.x, mine.z) > 0.1)
            expect(ground(theirs).dot(ground(mine))).toBeGreaterThan(1 - 1e-9);
        },
      ),
      { numRuns: 500 },
    );
  });

  it('takes the heading from the top of the picture when the participant looks straight down', () => {
    // Looking down, the picture's top towards +X.
    const down = new Quaternion().setFromAxisAngle(new Vector3(0, 1, 0), -Math.PI / 2);
    down.multiply(new Quaternion().setFromAxisAngle(new Vector3(1, 0, 0), -Math.PI / 2));
    const { yaw } = placementToSeeFrom(
      { position: [0, 0, 0], orientation: down.toArray() as [number, number, number, number] },
      1,
      { position: [0, 1.6, 0], orientation: [0, 0, 0, 1] },
    );
    // Turned so that their +X becomes my −Z (straight ahead).
    expect(
      new Vector3(1, 0, 0).applyAxisAngle(new Vector3(0, 1, 0), yaw).distanceTo(new Vector3(0, 0, -1)),
    ).toBeLessThan(1e-9);
  });
});
