import * as encoding from 'lib0/encoding';
import { Group, Object3D, PerspectiveCamera, Quaternion, Ray, Vector3 } from 'three';
import { afterEach, describe, expect, it } from 'vitest';
import { applyAwarenessUpdate, removeAwarenessStates } from 'y-protocols/awareness';
import { PresencePublisher, type PresenceSources } from '../../../src/collab/presence/PresencePublisher';
import { RemotePresence } from '../../../src/collab/presence/RemotePresence';
import { MAX_PARTICIPANTS, participantColour } from '../../../src/core/collab/presence';
import type { Rgb } from '../../../src/core/document/records';
import { S, SampleBuffer } from '../../../src/core/document/samples';
import { destroyPeers, type LinkedPeer, linkedPeers } from './linkedAwareness';
import { testClock } from './testClock';

const FRAME_MS = 1000 / 60;

/** A's scene: the model's root under an XR-like placement (moved, turned, scaled 1 : 100) and a display pivot. */
function scene() {
  const placement = new Group();
  placement.position.set(0.4, 0.9, -1.2);
  placement.rotation.y = 0.7;
  placement.scale.setScalar(0.01);
  const pivot = new Group();
  pivot.position.set(-30, -5, 12);
  const root = new Object3D();
  placement.add(pivot);
  pivot.add(root);
  placement.updateMatrixWorld(true);
  const camera = new PerspectiveCamera();
  camera.position.set(0.1, 1.6, 0.3);
  camera.lookAt(0.4, 0.9, -1.2);
  camera.updateMatrixWorld(true);
  return { placement, root, camera };
}

interface Local {
  cursor: { pointModel: Vector3; normalModel: Vector3 } | null;
  ray: { ray: Ray; length: number } | null;
  live: SampleBuffer | null;
  brush: { color: Rgb; radius: number };
  inXr: boolean;
}

function sourcesOf(root: Object3D, camera: PerspectiveCamera, local: Local): PresenceSources {
  return {
    modelRoot: () => root,
    cursor: () => local.cursor,
    ray: () => local.ray,
    head: () => camera,
    liveStroke: () => local.live,
    brush: () => local.brush,
    inXr: () => local.inXr,
  };
}

function appendPoint(samples: SampleBuffer, x: number, y: number, z: number): void {
  const base = samples.appendSlot();
  samples.raw.fill(0, base, base + 19);
  samples.raw[base + S.px] = x;
  samples.raw[base + S.py] = y;
  samples.raw[base + S.pz] = z;
  samples.raw[base + S.nz] = 1;
}

let peers: LinkedPeer[] = [];
afterEach(() => destroyPeers(peers));

describe('PresencePublisher over linked awarenesses', () => {
  function setup(options: { inXr?: boolean } = {}) {
    peers = linkedPeers(101, 202);
    const [a, b] = peers;
    const { root, camera, placement } = scene();
    const local: Local = {
      cursor: null,
      ray: null,
      live: null,
      brush: { color: [1, 0, 0], radius: 0.05 },
      inXr: options.inXr ?? false,
    };
    const time = testClock();
    const publisher = new PresencePublisher(a.awareness, sourcesOf(root, camera, local), {
      name: 'Ana',
      role: 'edit',
      clock: time.now,
      schedule: time.schedule,
    });
    publisher.positionEpsilon = 1e-3;
    const remote = new RemotePresence(b.awareness);
    return { a, b, root, camera, placement, local, publisher, remote, time };
  }

  it('publishes who the participant is and their head in model space, then nothing while they keep still', () => {
    const { a, root, camera, publisher, remote, time } = setup();
    expect(publisher.tick(0)).toBe(true);
    const seen = remote.participants.get(101)!;
    expect(seen.user).toEqual({ name: 'Ana', colour: participantColour(101), role: 'edit', inXr: false });
    const headModel = root.worldToLocal(camera.getWorldPosition(new Vector3()));
    expect(new Vector3().fromArray(seen.head!.position).distanceTo(headModel)).toBeLessThan(1e-3);
    // The head looks where the camera looks, in model space.
    const lookModel = root
      .worldToLocal(new Vector3(0.4, 0.9, -1.2))
      .sub(headModel)
      .normalize();
    const forward = new Vector3(0, 0, -1).applyQuaternion(new Quaternion().fromArray(seen.head!.orientation));
    expect(forward.dot(lookModel)).toBeGreaterThan(0.9999);
    expect(seen.cursor).toBeNull();
    // Ten seconds of frames, nothing moving: not one more message.
    for (let i = 0; i < 600; i++) publisher.tick(time.advance(FRAME_MS));
    expect(a.sent).toHaveLength(1);
    expect(publisher.publishCount).toBe(1);
  });

  it('sends a moving cursor at most 15 times a second, the latest position last, and ignores moves under epsilon', () => {
    const { a, local, publisher, remote, time } = setup();
    const hit = { pointModel: new Vector3(), normalModel: new Vector3(0, 1, 0) };
    local.cursor = hit;
    publisher.tick(0);
    const before = a.sent.length;
    // Two seconds of a cursor moving every frame.
    for (let i = 1; i <= 120; i++) {
      hit.pointModel.set(i * 0.01, 0, 0);
      publisher.tick(time.advance(FRAME_MS));
    }
    const sent = a.sent.length - before;
    expect(sent).toBeLessThanOrEqual(2 * 15 + 1);
    // And no slower than every sixth frame (the interval ends between frames).
    expect(sent).toBeGreaterThanOrEqual(2 * 10);
    // Once the interval has passed the last position goes out.
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.cursor!.point[0]).toBeCloseTo(1.2, 6);
    // A tremor under the epsilon sends nothing; a move beyond it does.
    const settled = a.sent.length;
    hit.pointModel.x += 4e-4;
    publisher.tick(time.advance(100));
    expect(a.sent.length).toBe(settled);
    hit.pointModel.x += 2e-3;
    publisher.tick(time.advance(100));
    expect(a.sent.length).toBe(settled + 1);
    // Leaving the surface is a change too.
    local.cursor = null;
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.cursor).toBeNull();
  });

  it('streams a stroke being drawn before it ends, bounded in points, and clears it when it ends', () => {
    const { local, publisher, remote, time } = setup();
    publisher.tick(0);
    const samples = new SampleBuffer(16);
    local.live = samples;
    const seenPoints: number[] = [];
    for (let i = 0; i < 600; i++) {
      // Three samples a frame (gap filling adds points between frames).
      for (let k = 0; k < 3; k++) appendPoint(samples, 3 * i + k, 0, 1);
      publisher.tick(time.advance(FRAME_MS));
      const live = remote.participants.get(101)!.liveStroke;
      if (live) seenPoints.push(live.points.length / 3);
    }
    // Still drawing: B has the stroke in progress, up to its newest point, within the point budget.
    const live = remote.participants.get(101)!.liveStroke!;
    expect(remote.qaState()).toEqual([
      expect.objectContaining({
        clientId: 101,
        name: 'Ana',
        liveStroke: { id: live.id, points: live.points.length / 3 },
      }),
    ]);
    expect(live.colour).toBe('#ff0000');
    expect(live.radius).toBe(0.05);
    expect(live.points.length / 3).toBeLessThanOrEqual(128);
    expect(live.points[0]).toBe(0);
    expect(seenPoints.some((n) => n > 1 && n < 128)).toBe(true);
    expect(live.points[live.points.length - 3]).toBeGreaterThan(1700);
    // The stroke is committed: the tool lets go of its samples, and B's live line goes.
    local.live = null;
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.liveStroke).toBeNull();
    // The next stroke has a new id.
    const next = new SampleBuffer(16);
    appendPoint(next, 5, 5, 5);
    local.live = next;
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.liveStroke!.id).toBe(live.id + 1);
  });

  it('sends a change the rate held back once the interval is over, though no frame comes (on-demand rendering)', () => {
    const { a, local, publisher, remote, time } = setup();
    const hit = { pointModel: new Vector3(1, 2, 3), normalModel: new Vector3(0, 1, 0) };
    local.cursor = hit;
    publisher.tick(0);
    hit.pointModel.set(4, 5, 6);
    expect(publisher.tick(time.advance(10))).toBe(false);
    expect(time.pending()).toBe(1);
    // More held-back frames wait for the same trailing tick.
    publisher.tick(time.advance(10));
    expect(time.pending()).toBe(1);
    time.advance(60);
    expect(remote.participants.get(101)!.cursor!.point).toEqual([4, 5, 6]);
    // A stroke that ends right after a publish: its end still goes out.
    const samples = new SampleBuffer(4);
    appendPoint(samples, 0, 0, 0);
    local.live = samples;
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.liveStroke).not.toBeNull();
    local.live = null;
    publisher.tick(time.advance(5));
    time.advance(100);
    expect(remote.participants.get(101)!.liveStroke).toBeNull();
    // Nothing more to send: no timer left behind.
    const sent = a.sent.length;
    time.advance(1000);
    expect(time.pending()).toBe(0);
    expect(a.sent.length).toBe(sent);
  });

  it('publishes the XR ray in model space only in XR, its length in model units', () => {
    const { root, local, publisher, remote, time } = setup({ inXr: true });
    const worldRay = new Ray(new Vector3(0.2, 1.2, 0), new Vector3(0, -0.6, -0.8));
    local.ray = { ray: worldRay, length: 0.5 };
    publisher.tick(0);
    const seen = remote.participants.get(101)!;
    expect(seen.user.inXr).toBe(true);
    const origin = root.worldToLocal(worldRay.origin.clone());
    const end = root.worldToLocal(worldRay.at(0.5, new Vector3()));
    expect(new Vector3().fromArray(seen.ray!.origin).distanceTo(origin)).toBeLessThan(1e-3);
    // 0.5 m at 1 : 100 is 50 model units.
    expect(seen.ray!.length).toBeCloseTo(50, 3);
    const far = new Vector3().fromArray(seen.ray!.direction).multiplyScalar(seen.ray!.length).add(origin);
    expect(far.distanceTo(end)).toBeLessThan(1e-2);
    // Back on the desktop: no ray.
    local.inXr = false;
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.ray).toBeNull();
    expect(remote.participants.get(101)!.user.inXr).toBe(false);
  });

  it('sends a new name at once; on dispose the others see the participant go', () => {
    const { publisher, remote, time } = setup();
    const changes: number[][] = [];
    remote.subscribe((_, changed) => changes.push([...changed]));
    publisher.tick(0);
    publisher.setName('Ana B.');
    publisher.tick(time.advance(100));
    expect(remote.participants.get(101)!.user.name).toBe('Ana B.');
    publisher.dispose();
    expect(remote.participants.has(101)).toBe(false);
    expect(changes).toEqual([[101], [101], [101]]);
    expect(publisher.tick(time.advance(1000))).toBe(false);
  });

  it('keeps the wire short: positions rounded to the epsilon’s decimal, directions to four decimals', () => {
    const { a, local, publisher } = setup();
    local.cursor = { pointModel: new Vector3(1 / 3, 2 / 3, 1e6 + 1 / 7), normalModel: new Vector3(0, 0.6, 0.8) };
    publisher.tick(0);
    const state = a.awareness.getLocalState()!;
    expect(state.cursor.point).toEqual([0.333, 0.667, 1000000.143]);
    expect(JSON.stringify(state.head.orientation)).toMatch(/^\[(-?\d+(\.\d{1,4})?,){3}-?\d+(\.\d{1,4})?\]$/);
  });
});

describe('RemotePresence', () => {
  it('shows only sanitized remote participants: never the local client, never a hostile state', () => {
    peers = linkedPeers(1, 2, 3);
    const [a, b, c] = peers;
    const remote = new RemotePresence(a.awareness);
    a.awareness.setLocalState({ user: { name: 'Me', colour: '#ffffff', role: 'edit', inXr: false } });
    b.awareness.setLocalState({
      user: { name: 'Bea\u202e', colour: '#00ff00', role: 'admin', inXr: false },
      cursor: { point: [0, 0, 0], normal: [0, 0, 1] },
      liveStroke: { id: 0, colour: '#ff0000', radius: 1, points: new Array(30_000).fill(1) },
    });
    c.awareness.setLocalState({ user: { name: 7 }, cursor: { point: [Number.NaN] } });
    expect([...remote.participants.keys()]).toEqual([2]);
    const bea = remote.participants.get(2)!;
    expect(bea.user).toEqual({ name: 'Bea', colour: '#00ff00', role: 'view', inXr: false });
    expect(bea.liveStroke).toBeNull();
    // A participant whose state turns to garbage leaves the list.
    b.awareness.setLocalState({ user: null });
    expect(remote.participants.size).toBe(0);
    remote.dispose();
  });

  it('shows at most MAX_PARTICIPANTS from one update claiming a thousand clients; a real one gets in when a slot frees', () => {
    peers = linkedPeers(1, 2);
    const [a, b] = peers;
    const remote = new RemotePresence(a.awareness);
    // The awareness wire format, as a hostile client would write it: count, then client id, clock, JSON state.
    const forged = encoding.createEncoder();
    encoding.writeVarUint(forged, 1000);
    for (let id = 1000; id < 2000; id++) {
      encoding.writeVarUint(forged, id);
      encoding.writeVarUint(forged, 1);
      encoding.writeVarString(forged, JSON.stringify({ user: { name: `Bot ${id}`, colour: '#ffffff' } }));
    }
    applyAwarenessUpdate(a.awareness, encoding.toUint8Array(forged), 'remote');
    expect(remote.participants.size).toBe(MAX_PARTICIPANTS);
    b.awareness.setLocalState({ user: { name: 'Bea', colour: '#00ff00', role: 'edit', inXr: false } });
    expect(remote.participants.has(2)).toBe(false);
    removeAwarenessStates(a.awareness, [1000], 'timeout');
    b.awareness.setLocalState({ user: { name: 'Bea', colour: '#00ff00', role: 'edit', inXr: true } });
    expect(remote.participants.get(2)!.user.inXr).toBe(true);
    remote.dispose();
  });
});
