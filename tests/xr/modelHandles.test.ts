import { Box3, Group, Quaternion, Ray, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { closestRaySegment, createHandleHit, HANDLE_COLORS, ModelHandles } from '../../src/xr/handles/ModelHandles';

const UP = new Vector3(0, 1, 0);

/** A placement group holding a model whose box (in the group's frame) is 2 × 1 × 4 units, off-centre. */
function setup(options: ConstructorParameters<typeof ModelHandles>[2] = {}) {
  const scene = new Group();
  const target = new Group();
  target.position.set(0.1, 1.2, -1.2);
  target.quaternion.setFromAxisAngle(UP, 0.4);
  target.scale.setScalar(0.25);
  scene.add(target);
  scene.updateMatrixWorld(true);
  const localBox = new Box3(new Vector3(-1, 0, -2), new Vector3(1, 1, 2)).translate(new Vector3(0.5, 0.2, 0.1));
  const handles = new ModelHandles(target, (out) => out.copy(localBox), options);
  let changes = 0;
  handles.onChange = () => changes++;
  const toWorld = (local: Vector3) => local.clone().applyMatrix4(target.matrixWorld);
  const toLocal = (world: Vector3) => world.clone().applyMatrix4(target.matrixWorld.clone().invert());
  const centre = () => toWorld(localBox.getCenter(new Vector3()));
  return { scene, target, handles, localBox, toWorld, toLocal, centre, changes: () => changes };
}

const EYE = new Vector3(0, 1.6, 0);

function rayTo(origin: Vector3, target: Vector3): Ray {
  return new Ray(origin.clone(), target.clone().sub(origin).normalize());
}

function distanceToRay(ray: Ray, p: Vector3): number {
  return Math.sqrt(ray.distanceSqToPoint(p));
}

function worldScale(o: Group): number {
  return new Vector3().setFromMatrixScale(o.matrixWorld).x;
}

describe('ModelHandles layout', () => {
  it('puts the grab bar under the footprint centre and the scale handles on the top corners', () => {
    const { handles, localBox, toWorld } = setup();
    const list = handles.handles();
    expect(list.map((h) => h.kind)).toEqual(['grab', 'scale', 'scale', 'scale', 'scale']);
    const bottom = toWorld(
      new Vector3(localBox.getCenter(new Vector3()).x, localBox.min.y, localBox.getCenter(new Vector3()).z),
    );
    const bar = new Vector3(...list[0].position);
    expect(bar.x).toBeCloseTo(bottom.x, 9);
    expect(bar.z).toBeCloseTo(bottom.z, 9);
    expect(bar.y).toBeLessThan(bottom.y);
    const corners = [0, 1, 2, 3].map((i) =>
      toWorld(
        new Vector3(i & 1 ? localBox.max.x : localBox.min.x, localBox.max.y, i & 2 ? localBox.max.z : localBox.min.z),
      ),
    );
    for (let i = 0; i < 4; i++) expect(new Vector3(...list[i + 1].position).distanceTo(corners[i])).toBeLessThan(1e-9);
    // Sizes in world units: not scaled with the model.
    expect(handles.object.children.every((c) => c.scale.x === 1)).toBe(true);
  });

  it('hits the bar and a corner along a ray, nearest first, and misses elsewhere', () => {
    const { handles } = setup();
    const hit = createHandleHit();
    const list = handles.handles();
    expect(handles.hitTest(rayTo(EYE, new Vector3(...list[0].position)), hit)).toBe(true);
    expect(hit.kind).toBe('grab');
    expect(hit.handle).toBe(0);
    for (let i = 1; i < 5; i++) {
      // Aim slightly off the centre: the angular margin catches it.
      const aim = new Vector3(...list[i].position).add(new Vector3(0.01, 0.005, 0));
      expect(handles.hitTest(rayTo(EYE, aim), hit)).toBe(true);
      expect(hit.kind).toBe('scale');
      expect(hit.handle).toBe(i);
      expect(hit.distance).toBeCloseTo(EYE.distanceTo(new Vector3(...list[i].position)), 1);
    }
    expect(handles.hitTest(new Ray(EYE.clone(), new Vector3(0, 0, 1)), hit)).toBe(false);
    handles.setVisible(false);
    expect(handles.hitTest(rayTo(EYE, new Vector3(...list[0].position)), hit)).toBe(false);
  });
});

describe('ModelHandles ray drag', () => {
  it('grab: the held point stays on the ray, the model turns with the ray yaw and stays upright', () => {
    const { target, handles, toWorld, toLocal, changes } = setup();
    const hit = createHandleHit();
    const bar = new Vector3(...handles.handles()[0].position);
    const ray0 = rayTo(EYE, bar);
    expect(handles.hitTest(ray0, hit)).toBe(true);
    const held = toLocal(hit.point);
    const q0 = target.quaternion.clone();
    expect(handles.beginRayDrag(1, 'grab', ray0.origin, ray0.direction, hit.point)).toBe(true);
    const yaws = [0.3, -0.5, 1.2, 2.9];
    for (const yaw of yaws) {
      // The hand moves and turns: the ray turns about the vertical and tilts up a little.
      const origin = EYE.clone().add(new Vector3(0.05, -0.1, 0.02));
      const dir = ray0.direction.clone().applyAxisAngle(UP, yaw);
      dir.y += 0.1;
      dir.normalize();
      const ray = new Ray(origin, dir);
      handles.updateRayDrag(1, origin, dir);
      const p = toWorld(held);
      expect(distanceToRay(ray, p)).toBeLessThan(1e-9);
      expect(p.distanceTo(origin)).toBeCloseTo(hit.distance, 9);
      // Upright: the model's up is the world's up, and it turned by the ray's yaw.
      expect(UP.clone().applyQuaternion(target.quaternion).angleTo(UP)).toBeLessThan(1e-9);
      const turned = new Quaternion().setFromAxisAngle(UP, yaw).multiply(q0);
      expect(target.quaternion.angleTo(turned)).toBeLessThan(1e-7);
      expect(worldScale(target)).toBeCloseTo(0.25, 12);
    }
    expect(changes()).toBe(yaws.length);
    // The handles followed.
    const barNow = new Vector3(...handles.handles()[0].position);
    expect(barNow.distanceTo(bar)).toBeGreaterThan(0.01);
    handles.endDrag(1);
    handles.updateRayDrag(1, EYE, ray0.direction);
    expect(changes()).toBe(yaws.length);
  });

  it('scale: about the box centre by the distance ratio, clamped to the limits', () => {
    const { target, handles, centre, toWorld, localBox } = setup({ minScale: 0.05, maxScale: 0.6 });
    const hit = createHandleHit();
    const corner = new Vector3(...handles.handles()[2].position);
    const ray0 = rayTo(EYE, corner);
    expect(handles.hitTest(ray0, hit)).toBe(true);
    expect(hit.kind).toBe('scale');
    const c0 = centre();
    const r0 = hit.point.distanceTo(c0);
    expect(handles.beginRayDrag(4, 'scale', ray0.origin, ray0.direction, hit.point)).toBe(true);
    // A second drag meanwhile is refused.
    expect(handles.beginRayDrag(5, 'grab', ray0.origin, ray0.direction, hit.point)).toBe(false);
    // Move the ray's end point outward from the centre by 1.5× (keep the same distance along the ray).
    const end = c0.clone().add(hit.point.clone().sub(c0).multiplyScalar(1.5));
    const origin = end.clone().sub(ray0.direction.clone().multiplyScalar(hit.distance));
    handles.updateRayDrag(4, origin, ray0.direction);
    expect(worldScale(target)).toBeCloseTo(0.25 * 1.5, 9);
    expect(centre().distanceTo(c0)).toBeLessThan(1e-9);
    // The model's own corner moved outward with the same ratio.
    const cornerLocal = new Vector3(localBox.max.x, localBox.max.y, localBox.min.z);
    expect(toWorld(cornerLocal).sub(c0).length()).toBeCloseTo(corner.clone().sub(c0).length() * 1.5, 9);
    // Far out: clamped at maxScale; at the centre: clamped at minScale.
    const far = c0.clone().add(hit.point.clone().sub(c0).multiplyScalar(100));
    handles.updateRayDrag(4, far.clone().sub(ray0.direction.clone().multiplyScalar(hit.distance)), ray0.direction);
    expect(worldScale(target)).toBeCloseTo(0.6, 12);
    handles.updateRayDrag(4, c0.clone().sub(ray0.direction.clone().multiplyScalar(hit.distance)), ray0.direction);
    expect(worldScale(target)).toBeCloseTo(0.05, 12);
    expect(centre().distanceTo(c0)).toBeLessThan(1e-9);
    expect(r0).toBeGreaterThan(0);
    handles.endDrag(4);
  });

  it('highlights the hovered handle and the dragged one', () => {
    const { handles } = setup();
    const materials = handles.object.children.map(
      (c) => (c as unknown as { material: { color: { getHex(): number } } }).material,
    );
    handles.setHover(1, 3);
    expect(materials[3].color.getHex()).toBe(HANDLE_COLORS.hover);
    handles.setHover(1, null);
    expect(materials[3].color.getHex()).toBe(HANDLE_COLORS.scale);
    const hit = createHandleHit();
    const ray = rayTo(EYE, new Vector3(...handles.handles()[0].position));
    handles.hitTest(ray, hit);
    handles.beginRayDrag(1, 'grab', ray.origin, ray.direction, hit.point);
    expect(materials[0].color.getHex()).toBe(HANDLE_COLORS.drag);
    handles.endDrag(1);
    expect(materials[0].color.getHex()).toBe(HANDLE_COLORS.grab);
  });
});

describe('ModelHandles direct grab', () => {
  it('one hand: the target follows the grip rigidly', () => {
    const { target, handles, toWorld, toLocal } = setup();
    const grip0 = new Vector3(0.2, 1.1, -0.9);
    const gq0 = new Quaternion().setFromAxisAngle(new Vector3(1, 0, 0), 0.3);
    const probeLocal = toLocal(new Vector3(0.3, 1.3, -1.1));
    // The probe's pose relative to the grip at the start.
    const rel0 = toWorld(probeLocal).sub(grip0).applyQuaternion(gq0.clone().invert());
    expect(handles.beginDirectGrab(2, grip0, gq0)).toBe(true);
    const grip = new Vector3(-0.1, 1.4, -0.7);
    const gq = new Quaternion().setFromAxisAngle(new Vector3(0.2, 1, 0.3).normalize(), 1.1).multiply(gq0);
    handles.updateDirectGrab(2, grip, gq);
    const rel = toWorld(probeLocal).sub(grip).applyQuaternion(gq.clone().invert());
    expect(rel.distanceTo(rel0)).toBeLessThan(1e-9);
    expect(worldScale(target)).toBeCloseTo(0.25, 9);
    handles.endDrag(2);
  });

  it('two hands: scale by the distance ratio, follow the midpoint, turn about the vertical', () => {
    const { target, handles, toWorld, toLocal, changes } = setup({ minScale: 0.01, maxScale: 10 });
    const q = new Quaternion();
    const a0 = new Vector3(-0.2, 1.2, -1);
    const b0 = new Vector3(0.2, 1.2, -1);
    const mid0 = a0.clone().add(b0).multiplyScalar(0.5);
    const midLocal = toLocal(mid0);
    const q0 = target.quaternion.clone();
    expect(handles.beginDirectGrab(10, a0, q)).toBe(true);
    expect(handles.beginDirectGrab(11, b0, q)).toBe(true);
    expect(handles.beginDirectGrab(12, b0, q)).toBe(false); // no third hand
    // Hands apart to twice the distance, turned by 0.5 rad about the vertical, midpoint moved.
    const mid = new Vector3(0.1, 1.3, -0.8);
    const half = new Vector3(0.4, 0, 0).applyAxisAngle(UP, 0.5);
    const a = mid.clone().sub(half);
    const b = mid.clone().add(half);
    handles.updateDirectGrab(10, a, q);
    handles.updateDirectGrab(11, b, q);
    expect(worldScale(target)).toBeCloseTo(0.5, 9);
    // The point that was between the hands is between them still.
    expect(toWorld(midLocal).distanceTo(mid)).toBeLessThan(1e-9);
    expect(target.quaternion.angleTo(new Quaternion().setFromAxisAngle(UP, 0.5).multiply(q0))).toBeLessThan(1e-7);
    expect(UP.clone().applyQuaternion(target.quaternion).angleTo(UP)).toBeLessThan(1e-9);
    expect(changes()).toBe(2);
    // One hand lets go: the other carries on alone from here, without a jump.
    handles.endDrag(10);
    const before = target.matrixWorld.clone();
    handles.updateDirectGrab(11, b, q);
    for (let i = 0; i < 16; i++) expect(target.matrixWorld.elements[i]).toBeCloseTo(before.elements[i], 12);
    handles.updateDirectGrab(11, b.clone().add(new Vector3(0, 0.1, 0)), q);
    expect(target.position.y).toBeCloseTo(before.elements[13] + 0.1, 9);
    expect(worldScale(target)).toBeCloseTo(0.5, 9);
    handles.endDrag(11);
    expect(handles.isDragging()).toBe(false);
  });

  it('writes the placement through a transformed parent', () => {
    const { scene, target, handles, toWorld, toLocal } = setup();
    // Re-parent under a moved, turned, scaled holder, keeping the world placement.
    const holder = new Group();
    holder.position.set(1, 0, 2);
    holder.rotation.y = -0.7;
    holder.scale.setScalar(2);
    scene.add(holder);
    scene.updateMatrixWorld(true);
    holder.attach(target);
    scene.updateMatrixWorld(true);
    const hit = createHandleHit();
    const ray0 = rayTo(EYE, new Vector3(...handles.handles()[0].position));
    expect(handles.hitTest(ray0, hit)).toBe(true);
    const held = toLocal(hit.point);
    handles.beginRayDrag(1, 'grab', ray0.origin, ray0.direction, hit.point);
    const dir = ray0.direction.clone().applyAxisAngle(UP, 0.4);
    handles.updateRayDrag(1, EYE, dir);
    expect(distanceToRay(new Ray(EYE, dir), toWorld(held))).toBeLessThan(1e-9);
    expect(worldScale(target)).toBeCloseTo(0.25, 9);
  });
});

describe('ModelHandles details', () => {
  it('closestRaySegment agrees with three’s Ray.distanceSqToSegment', () => {
    let seed = 7;
    const rnd = () => {
      seed = (seed * 16807) % 2147483647;
      return seed / 2147483647 - 0.5;
    };
    const out = { t: 0, distanceSq: 0 };
    const onRay = new Vector3();
    for (let i = 0; i < 500; i++) {
      const ray = new Ray(new Vector3(rnd(), rnd(), rnd()), new Vector3(rnd(), rnd(), rnd()).normalize());
      const centre = new Vector3(rnd(), rnd(), rnd()).multiplyScalar(2);
      const axis = new Vector3(rnd(), rnd(), rnd()).normalize();
      const half = Math.abs(rnd()) + 0.01;
      closestRaySegment(ray, centre, axis, half, out);
      const a = centre.clone().addScaledVector(axis, -half);
      const b = centre.clone().addScaledVector(axis, half);
      const expected = ray.distanceSqToSegment(a, b, onRay);
      expect(out.distanceSq).toBeCloseTo(expected, 9);
      expect(ray.at(out.t, new Vector3()).distanceTo(onRay)).toBeLessThan(1e-6);
    }
  });

  it('a world-space box: axis-aligned handles, and the same drags', () => {
    const target = new Group();
    target.position.set(0, 1, -1);
    target.rotation.y = 0.8;
    target.updateMatrixWorld(true);
    const localBox = new Box3(new Vector3(-0.2, 0, -0.2), new Vector3(0.2, 0.3, 0.2));
    const handles = new ModelHandles(target, (out) => out.copy(localBox).applyMatrix4(target.matrixWorld), {
      boxSpace: 'world',
    });
    const world = localBox.clone().applyMatrix4(target.matrixWorld);
    const corner = new Vector3(...handles.handles()[1].position);
    expect(corner.distanceTo(new Vector3(world.min.x, world.max.y, world.min.z))).toBeLessThan(1e-9);
    const hit = createHandleHit();
    const ray0 = rayTo(EYE, new Vector3(...handles.handles()[0].position));
    expect(handles.hitTest(ray0, hit)).toBe(true);
    const before = target.position.clone();
    handles.beginRayDrag(1, 'grab', ray0.origin, ray0.direction, hit.point);
    handles.updateRayDrag(1, ray0.origin.clone().add(new Vector3(0.1, 0, 0)), ray0.direction);
    expect(
      target.position
        .clone()
        .sub(before)
        .distanceTo(new Vector3(0.1, 0, 0)),
    ).toBeLessThan(1e-9);
  });
});
