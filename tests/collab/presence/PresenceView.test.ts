import {
  type BufferAttribute,
  type EventDispatcher,
  Group,
  type Line,
  type Material,
  type Mesh,
  type MeshBasicMaterial,
  Object3D,
  PerspectiveCamera,
  Sprite,
  Vector3,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { afterEach, describe, expect, it } from 'vitest';
import { PresenceFollow } from '../../../src/collab/presence/follow';
import { PresencePublisher } from '../../../src/collab/presence/PresencePublisher';
import { RemotePresence } from '../../../src/collab/presence/RemotePresence';
import type { PresenceState } from '../../../src/core/collab/presence';
import { PresenceView } from '../../../src/scene/PresenceView';
import { destroyPeers, type LinkedPeer, linkedPeers } from './linkedAwareness';
import { testClock } from './testClock';

const CENTRE: [number, number, number] = [500_000, 4_000_000, 300];
const DIAGONAL = 20;

/** A model root as the Viewer holds it: under a placement and a pivot that re-centres it at a display scale. */
function modelRoot(placement: { position: Vector3; yaw: number; scale: number }, desktopScale = 1): Object3D {
  const place = new Group();
  place.position.copy(placement.position);
  place.rotation.y = placement.yaw;
  place.scale.setScalar(placement.scale);
  const pivot = new Group();
  pivot.scale.setScalar(desktopScale);
  pivot.position.set(-desktopScale * CENTRE[0], -desktopScale * CENTRE[1], -desktopScale * CENTRE[2]);
  const root = new Object3D();
  place.add(pivot);
  pivot.add(root);
  place.updateMatrixWorld(true);
  return root;
}

const user = (name: string, colour = '#33ccff') => ({ name, colour, role: 'edit' as const, inXr: false });
const state = (changes: Partial<PresenceState> = {}): PresenceState => ({
  user: user('Ana'),
  cursor: { point: [CENTRE[0] + 1, CENTRE[1], CENTRE[2] + 2], normal: [0, 1, 0] },
  ray: null,
  head: { position: [CENTRE[0], CENTRE[1] + 5, CENTRE[2] + 10], orientation: [0, 0, 0, 1] },
  liveStroke: null,
  ...changes,
});

function parts(view: PresenceView, id: number) {
  const group = view.participantObject(id)!;
  const [cursor, head, ray, stroke, label] = group.children as [Mesh, Mesh, Line, Line, Mesh];
  return { group, cursor, head, ray, stroke, label };
}

function worldOf(o: Object3D): Vector3 {
  o.updateWorldMatrix(true, false);
  return o.getWorldPosition(new Vector3());
}

let peers: LinkedPeer[] = [];
afterEach(() => destroyPeers(peers));

describe('PresenceView', () => {
  it('shows each participant in model space where the local model stands, relative to its centre', () => {
    let renders = 0;
    const view = new PresenceView(() => renders++);
    const root = modelRoot({ position: new Vector3(1, 0, -2), yaw: 0.4, scale: 0.05 });
    view.setModel(root, CENTRE, DIAGONAL);
    const participants = new Map([[7, state()]]);
    view.update(participants, [7]);
    view.frame();
    expect(view.count).toBe(1);
    expect(renders).toBe(2);
    const { cursor, head, ray, stroke, label } = parts(view, 7);
    expect(
      worldOf(cursor).distanceTo(root.localToWorld(new Vector3(CENTRE[0] + 1, CENTRE[1], CENTRE[2] + 2))),
    ).toBeLessThan(1e-6);
    // Float32 on the GPU: the local positions are small though the model sits far from the origin.
    expect(cursor.position.length()).toBeLessThan(DIAGONAL);
    expect(head.visible).toBe(true);
    expect(ray.visible).toBe(false);
    expect(stroke.visible).toBe(false);
    expect(label.visible).toBe(true);
    expect(label.position.equals(cursor.position)).toBe(true);
    expect((cursor.material as MeshBasicMaterial).color.getHexString()).toBe('33ccff');
    view.dispose();
  });

  it('reuses each participant’s objects across updates and after one leaves; keeps the label’s size on screen', () => {
    const view = new PresenceView(() => {});
    const root = modelRoot({ position: new Vector3(), yaw: 0, scale: 1 }, 0.1);
    view.setModel(root, CENTRE, DIAGONAL);
    const participants = new Map<number, PresenceState>([
      [1, state()],
      [2, state({ user: user('Bea', '#ff8800') })],
    ]);
    view.update(participants, [1, 2]);
    view.frame();
    const first = parts(view, 1);
    const strokeBuffer = (first.stroke.geometry.getAttribute('position') as BufferAttribute).array;
    participants.set(
      1,
      state({
        cursor: null,
        liveStroke: {
          id: 0,
          colour: '#ff0000',
          radius: 1,
          points: [CENTRE[0], CENTRE[1], CENTRE[2], CENTRE[0] + 1, CENTRE[1], CENTRE[2]],
        },
        ray: { origin: [CENTRE[0], CENTRE[1], CENTRE[2] + 3], direction: [0, 0, -1], length: 3 },
      }),
    );
    view.update(participants, [1]);
    const again = parts(view, 1);
    expect(again.group).toBe(first.group);
    expect(again.cursor).toBe(first.cursor);
    expect((again.stroke.geometry.getAttribute('position') as BufferAttribute).array).toBe(strokeBuffer);
    expect(again.stroke.visible).toBe(true);
    expect(again.stroke.geometry.drawRange.count).toBe(2);
    expect(Array.from(strokeBuffer.slice(0, 6))).toEqual([0, 0, 0, 1, 0, 0]);
    expect(again.ray.visible).toBe(true);
    const rayPositions = again.ray.geometry.getAttribute('position') as BufferAttribute;
    expect([rayPositions.getZ(0), rayPositions.getZ(1)]).toEqual([3, 0]);
    // Without a cursor the name stands over the head.
    expect(again.cursor.visible).toBe(false);
    expect(again.label.position.equals(again.head.position)).toBe(true);

    // Bea leaves: her objects go out of the scene, and the next participant gets them.
    const bea = parts(view, 2).group;
    participants.delete(2);
    view.update(participants, [2]);
    expect(view.count).toBe(1);
    expect(bea.parent).toBeNull();
    participants.set(3, state({ user: user('Cy') }));
    view.update(participants, [3]);
    expect(view.participantObject(3)).toBe(bea);
    expect(bea.parent).toBe(view.object);

    // Another model: the markers take its centre and size.
    const bigger = modelRoot({ position: new Vector3(), yaw: 0, scale: 1 }, 0.1);
    view.setModel(bigger, [CENTRE[0] + 10, CENTRE[1], CENTRE[2]], 2 * DIAGONAL);
    expect(parts(view, 3).cursor.position.x).toBeCloseTo(1 - 10, 9);
    expect(parts(view, 3).cursor.scale.x).toBeCloseTo(2 * first.cursor.scale.x, 9);
    view.setModel(root, CENTRE, DIAGONAL);

    // The label's world scale shrinks as the model grows: its size on screen stays.
    view.frame();
    const labelWorld = () => first.label.getWorldScale(new Vector3()).y;
    first.label.updateWorldMatrix(true, false);
    const before = labelWorld();
    root.parent!.scale.setScalar(0.5);
    view.setModel(root, CENTRE, DIAGONAL);
    view.frame();
    view.object.updateMatrixWorld(true);
    expect(labelWorld()).toBeCloseTo(before, 9);
    view.dispose();
  });

  it('frees every geometry, material and texture it made on dispose, pooled objects included', () => {
    const view = new PresenceView(() => {});
    view.setModel(modelRoot({ position: new Vector3(), yaw: 0, scale: 1 }), CENTRE, DIAGONAL);
    const participants = new Map([
      [1, state()],
      [2, state()],
    ]);
    view.update(participants, [1, 2]);
    const resources = new Set<EventDispatcher<{ dispose: object }>>();
    view.object.traverse((o) => {
      const m = o as Partial<Mesh>;
      // Sprites share three's one quad: it is not the view's to free.
      if (m.geometry && !(o instanceof Sprite)) resources.add(m.geometry);
      if (m.material) resources.add(m.material as Material);
    });
    participants.delete(2);
    view.update(participants, [2]);
    const disposed = new Set<unknown>();
    for (const r of resources) r.addEventListener('dispose', () => disposed.add(r));
    view.dispose();
    expect(resources.size).toBe(2 + 2 * 6);
    expect(disposed.size).toBe(resources.size);
    expect(view.object.children).toHaveLength(0);
  });

  it('draws what A does where B’s own model shows it: A in XR at 1 : 50, B on the desktop at another scale', async () => {
    peers = linkedPeers(11, 22);
    const [a, b] = peers;
    const rootA = modelRoot({ position: new Vector3(0.3, 0.8, -1), yaw: 1.1, scale: 0.02 });
    const rootB = modelRoot({ position: new Vector3(), yaw: 0, scale: 1 }, 0.07);
    const cameraA = new PerspectiveCamera();
    cameraA.position.set(0, 1.6, 0);
    cameraA.lookAt(0.3, 0.8, -1);
    const hit = {
      pointModel: new Vector3(CENTRE[0] + 2, CENTRE[1] - 1, CENTRE[2] + 0.5),
      normalModel: new Vector3(0, 1, 0),
    };
    const time = testClock();
    const publisher = new PresencePublisher(
      a.awareness,
      {
        modelRoot: () => rootA,
        cursor: () => hit,
        ray: () => null,
        head: () => cameraA,
        liveStroke: () => null,
        brush: () => ({ color: [1, 0, 0], radius: 0.1 }),
        inXr: () => true,
      },
      { name: 'Host', role: 'edit', clock: time.now, schedule: time.schedule },
    );
    publisher.positionEpsilon = 1e-4;
    const remote = new RemotePresence(b.awareness);
    const view = new PresenceView(() => {});
    view.setModel(rootB, CENTRE, DIAGONAL);
    remote.subscribe((participants, changed) => view.update(participants, changed));
    publisher.tick(0);
    view.frame();
    const { cursor, head } = parts(view, 11);
    expect(worldOf(cursor).distanceTo(rootB.localToWorld(hit.pointModel.clone()))).toBeLessThan(1e-5);
    const headModel = rootA.worldToLocal(cameraA.getWorldPosition(new Vector3()));
    expect(worldOf(head).distanceTo(rootB.localToWorld(headModel.clone()))).toBeLessThan(1e-4);

    // Follow: B's camera glides to A's head in B's world and looks at A's cursor, until B moves the camera.
    const camera = new PerspectiveCamera();
    camera.position.set(0, 0, 5);
    const controls = new OrbitControls(camera);
    let requests = 0;
    const follow = new PresenceFollow(
      camera,
      controls,
      () => remote.participants,
      () => rootB,
      () => requests++,
    );
    const changes: (number | null)[] = [];
    follow.onChange = (id) => changes.push(id);
    follow.start(11);
    const goal = rootB.localToWorld(headModel.clone());
    const start = camera.position.clone();
    follow.frame(0);
    const afterOne = camera.position.distanceTo(goal);
    expect(afterOne).toBeLessThan(start.distanceTo(goal));
    expect(afterOne).toBeGreaterThan(0.5 * start.distanceTo(goal)); // a glide, not a jump
    let moving = true;
    for (let i = 1; i <= 200 && moving; i++) moving = follow.frame((i * 1000) / 60);
    expect(moving).toBe(false);
    expect(camera.position.distanceTo(goal)).toBeLessThan(1e-3);
    expect(controls.target.distanceTo(rootB.localToWorld(hit.pointModel.clone()))).toBeLessThan(1e-3);
    const look = new Vector3(0, 0, -1).applyQuaternion(camera.quaternion);
    expect(look.dot(controls.target.clone().sub(camera.position).normalize())).toBeGreaterThan(0.9999);
    await Promise.resolve();
    expect(requests).toBeGreaterThan(1);
    // The user orbits: following stops, and the camera is theirs again.
    controls.dispatchEvent({ type: 'start' });
    expect(follow.following).toBeNull();
    hit.pointModel.x += 5;
    publisher.tick(time.advance(1000));
    const held = camera.position.clone();
    expect(follow.frame(2000)).toBe(false);
    expect(camera.position.equals(held)).toBe(true);
    // Following someone who leaves stops too.
    follow.start(11);
    publisher.dispose();
    expect(follow.frame(3000)).toBe(false);
    expect(follow.following).toBeNull();
    expect(changes).toEqual([11, null, 11, null]);
    follow.dispose();
    view.dispose();
    remote.dispose();
  });
});
