import { Group, Object3D, PerspectiveCamera, Scene, Vector3 } from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { afterEach, describe, expect, it } from 'vitest';
import { PresenceController } from '../../../src/collab/presence/PresenceController';
import type { ParticipantRow } from '../../../src/core/collab/presence';
import { S, SampleBuffer } from '../../../src/core/document/samples';
import { destroyPeers, type LinkedPeer, linkedPeers } from './linkedAwareness';
import { type TestClock, testClock } from './testClock';

const FRAME_MS = 1000 / 60;
const CENTRE: [number, number, number] = [10, 20, 30];

/** One participant's app as presence sees it: a scene, a model root under a placement, a camera, controls. */
function participant(time: TestClock, placementScale: number) {
  const scene = new Scene();
  const placement = new Group();
  placement.scale.setScalar(placementScale);
  const root = new Object3D();
  root.position.set(-CENTRE[0], -CENTRE[1], -CENTRE[2]);
  placement.add(root);
  scene.add(placement);
  scene.updateMatrixWorld(true);
  const camera = new PerspectiveCamera();
  camera.position.set(0, 0.5, 4);
  const controls = new OrbitControls(camera);
  const local = {
    cursor: null as { pointModel: Vector3; normalModel: Vector3 } | null,
    live: null as SampleBuffer | null,
    inXr: false,
  };
  let renders = 0;
  const presence = new PresenceController({
    scene,
    camera,
    controls,
    requestRender: () => renders++,
    modelRoot: () => root,
    cursor: () => local.cursor,
    xrPointer: () => null,
    liveStroke: () => local.live,
    brush: () => ({ color: [0, 1, 0], radius: 0.2 }),
    inXr: () => local.inXr,
    clock: time.now,
    schedule: time.schedule,
  });
  presence.setModel(root, CENTRE, 3);
  const rows: ParticipantRow[][] = [];
  presence.onRows = (r) => rows.push(r);
  return { scene, placement, root, camera, controls, local, presence, rows, renders: () => renders };
}

let peers: LinkedPeer[] = [];
afterEach(() => destroyPeers(peers));

describe('PresenceController: two participants in a room', () => {
  it('lists, shows and follows the other participant, streams a stroke in progress, and cleans up on leave', () => {
    peers = linkedPeers(31, 42);
    const [pa, pb] = peers;
    const time = testClock();
    const a = participant(time, 1);
    const b = participant(time, 0.25);
    const frame = () => {
      const now = time.advance(FRAME_MS);
      a.presence.frame(now);
      b.presence.frame(now);
    };
    a.presence.join(pa.awareness, 'edit');
    b.presence.join(pb.awareness, 'view');
    frame();
    const lastRows = (p: typeof a) => p.rows[p.rows.length - 1];
    expect(lastRows(b).map((r) => [r.clientId, r.role, r.isLocal])).toEqual([
      [42, 'view', true],
      [31, 'edit', false],
    ]);
    expect(lastRows(a).map((r) => r.clientId)).toEqual([31, 42]);
    expect(b.presence.view.count).toBe(1);
    expect(b.scene.children).toContain(b.presence.view.object);

    // A points at the model and draws: B sees the cursor and the stroke before it ends.
    a.local.cursor = { pointModel: new Vector3(11, 20, 30), normalModel: new Vector3(0, 1, 0) };
    const samples = new SampleBuffer(8);
    a.local.live = samples;
    for (let i = 0; i < 30; i++) {
      const base = samples.appendSlot();
      samples.raw[base + S.px] = 10 + i * 0.05;
      samples.raw[base + S.py] = 20;
      samples.raw[base + S.pz] = 30;
      frame();
    }
    const seen = b.presence.qaState().participants[0];
    expect(seen).toMatchObject({ clientId: 31, cursor: [11, 20, 30], hasHead: true });
    expect(seen.liveStroke!.points).toBeGreaterThan(10);
    const bView = b.presence.view.participantObject(31)!;
    const [cursor, , , stroke] = bView.children;
    expect(stroke.visible).toBe(true);
    cursor.updateWorldMatrix(true, false);
    // A's cursor, in B's world: B's model stands at 1 : 4.
    expect(cursor.getWorldPosition(new Vector3()).distanceTo(new Vector3(0.25, 0, 0))).toBeLessThan(1e-6);
    a.local.live = null;
    for (let i = 0; i < 10; i++) frame();
    expect(b.presence.qaState().participants[0].liveStroke).toBeNull();

    // B follows A: B's camera goes to A's head (in B's world) and looks at A's cursor; orbiting stops it.
    b.presence.follow(31);
    expect(lastRows(b)[1].following).toBe(true);
    for (let i = 0; i < 90; i++) frame();
    const aHeadInB = b.root.localToWorld(a.root.worldToLocal(a.camera.getWorldPosition(new Vector3())));
    expect(b.camera.position.distanceTo(aHeadInB)).toBeLessThan(1e-3);
    b.controls.dispatchEvent({ type: 'start' });
    expect(b.presence.following).toBeNull();
    expect(lastRows(b)[1].following).toBe(false);

    // A renames: B's list shows it.
    a.presence.rename('  Ana  ');
    time.advance(100);
    expect(lastRows(b)[1].name).toBe('Ana');
    expect(lastRows(a)[0].name).toBe('Ana');

    // A enters XR: Follow is off there, and A's own row says XR at once.
    a.local.inXr = true;
    frame();
    expect(lastRows(a)[0].inXr).toBe(true);
    a.presence.follow(42);
    expect(a.presence.following).toBeNull();

    // B in a headset "follows" A by seeing from A's place: the model moves (upright, same scale) so that A's head
    // comes to B's head.
    b.local.inXr = true;
    b.camera.position.set(0.3, 1.6, -0.2);
    b.camera.rotation.set(0, 0.8, 0);
    const seeFrom = b.presence.seeFromPlacement(31, b.placement)!;
    expect(seeFrom.scale).toBe(0.25);
    b.placement.position.copy(seeFrom.position);
    b.placement.quaternion.copy(seeFrom.quaternion);
    b.placement.updateMatrixWorld(true);
    const aHead = a.root.worldToLocal(a.camera.getWorldPosition(new Vector3()));
    expect(b.root.localToWorld(aHead).distanceTo(b.camera.getWorldPosition(new Vector3()))).toBeLessThan(1e-6);
    expect(b.presence.seeFromPlacement(999, b.placement)).toBeNull();
    b.local.inXr = false;

    // A leaves: B's scene and list lose A, and A's own view empties.
    a.presence.leave();
    expect(b.presence.view.count).toBe(0);
    expect(lastRows(b).map((r) => r.clientId)).toEqual([42]);
    expect(lastRows(a)).toEqual([]);
    expect(a.presence.qaState()).toEqual({ inRoom: false, following: null, shown: 0, participants: [] });
    a.presence.dispose();
    b.presence.dispose();
    expect(a.scene.children).not.toContain(a.presence.view.object);
    expect(time.pending()).toBe(0);
  });

  it('emits the list only when a row changes, not on every cursor update', () => {
    peers = linkedPeers(51, 62);
    const [pa, pb] = peers;
    const time = testClock();
    const a = participant(time, 1);
    const b = participant(time, 1);
    const frame = () => {
      const now = time.advance(FRAME_MS);
      a.presence.frame(now);
      b.presence.frame(now);
    };
    a.presence.join(pa.awareness, 'edit');
    b.presence.join(pb.awareness, 'edit');
    for (let i = 0; i < 5; i++) frame();
    const before = b.rows.length;
    expect(b.rows[before - 1].map((r) => r.clientId)).toEqual([62, 51]);
    // A's cursor moves every frame: B sees it move, and its list is not emitted again.
    for (let i = 0; i < 40; i++) {
      a.local.cursor = { pointModel: new Vector3(10 + i * 0.01, 20, 30), normalModel: new Vector3(0, 1, 0) };
      frame();
    }
    // The publisher sends at most 15 updates a second: the last move goes out within 1/15 s.
    time.advance(100);
    frame();
    expect(b.presence.qaState().participants[0].cursor![0]).toBeCloseTo(10.39, 6);
    expect(b.rows.length).toBe(before);
    // A rename is a change: one emission, with the new name.
    a.presence.rename('Bea');
    time.advance(100);
    frame();
    expect(b.rows.length).toBe(before + 1);
    expect(b.rows[before][1].name).toBe('Bea');
    a.presence.leave();
    b.presence.leave();
    a.presence.dispose();
    b.presence.dispose();
  });
});
