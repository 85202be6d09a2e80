import { DoubleSide, Matrix3, Matrix4, PlaneGeometry, Ray, SphereGeometry, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { createRandom } from '../../../src/core/math/random';
import { loadModel } from '../../../src/scene/loading/loadModel';
import { SurfaceHit, SurfacePicker } from '../../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../../src/scene/projection/SurfaceProjector';
import { nodeServices } from '../../helpers/nodeServices';
import { bvhMesh, expectFiniteHit, rootOf } from './helpers';

/**
 * A 2 × 2 m plane (local XY, 40 × 40 cells, UV = ((x + 1) / 2, (y + 1) / 2)) placed with a rotation
 * and translation, under a model root that is itself moved, so world, local and model differ.
 */
function tiltedPlane() {
  const mesh = bvhMesh(new PlaneGeometry(2, 2, 40, 40));
  mesh.rotation.set(0.3, -0.5, 0.2);
  mesh.position.set(0.4, 1.2, -0.7);
  const root = rootOf(mesh);
  root.position.set(10, -3, 2);
  root.rotation.set(0, 0.4, 0.1);
  root.updateMatrixWorld(true);
  const center = new Vector3().setFromMatrixPosition(mesh.matrixWorld);
  const normal = new Vector3(0, 0, 1).applyMatrix3(new Matrix3().getNormalMatrix(mesh.matrixWorld)).normalize();
  const tangentU = new Vector3(1, 0, 0).transformDirection(mesh.matrixWorld);
  const tangentV = new Vector3().crossVectors(normal, tangentU);
  const project = (p: Vector3) => p.clone().addScaledVector(normal, -normal.dot(p.clone().sub(center)));
  return { mesh, root, center, normal, tangentU, tangentV, project };
}

describe('SurfaceProjector mimicry', () => {
  it('follows the pen tip’s in-plane motion exactly on a plane (closed form)', () => {
    const { mesh, root, center, normal, tangentU, tangentV, project } = tiltedPlane();
    const projector = new SurfaceProjector([mesh], root);
    const random = createRandom(101);
    const modelInverse = new Matrix4().copy(root.matrixWorld).invert();
    const localInverse = new Matrix4().copy(mesh.matrixWorld).invert();

    // First point by ray from 2 m in front of the plane.
    const start = center.clone().addScaledVector(tangentU, 0.1).addScaledVector(tangentV, -0.2);
    const eye = center.clone().addScaledVector(normal, 2).addScaledVector(tangentU, 0.3);
    const ray = new Ray(eye, start.clone().sub(eye).normalize());
    const hit = new SurfaceHit();
    const pen = start.clone().addScaledVector(normal, 0.05);
    expect(projector.beginStroke('mimicry', ray, hit, pen)).toBe(true);
    expect(hit.pointWorld.distanceTo(start)).toBeLessThan(1e-9);
    const q0 = hit.pointWorld.clone();
    const p0 = pen.clone();

    let prevQ = q0.clone();
    let prevPen = p0.clone();
    let travelled = 0;
    let below = 0;
    for (let i = 0; i < 400; i++) {
      // A drifting pen: 0–2 cm per frame in any direction, also towards and away from the plane.
      const step = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).multiplyScalar(0.04);
      pen.add(step);
      if (project(pen).distanceTo(center) > 0.75) pen.sub(step).sub(step); // stay over the plane
      expect(projector.continueStroke(null, hit, pen)).toBe(true);
      expectFiniteHit(hit);

      const expected = project(q0.clone().add(pen).sub(p0)); // closed form: no drift accumulates
      expect(hit.pointWorld.distanceTo(expected)).toBeLessThan(1e-6);
      const r = prevQ.clone().add(pen).sub(prevPen);
      expect(hit.pointWorld.distanceTo(project(r))).toBeLessThan(1e-6);
      expect(hit.distance).toBeCloseTo(Math.abs(normal.dot(r.clone().sub(center))), 9);
      // Normal: the plane's, turned towards the pen tip.
      const side = Math.sign(normal.dot(pen.clone().sub(expected)));
      if (side < 0) below++;
      expect(hit.normalWorld.distanceTo(normal.clone().multiplyScalar(side))).toBeLessThan(1e-9);
      expect(
        hit.normalModel.distanceTo(normal.clone().transformDirection(modelInverse).multiplyScalar(side)),
      ).toBeLessThan(1e-9);
      expect(hit.pointModel.distanceTo(expected.clone().applyMatrix4(modelInverse))).toBeLessThan(1e-6);
      const local = expected.clone().applyMatrix4(localInverse);
      expect(hit.hasUV).toBe(true);
      expect(hit.uv.x).toBeCloseTo((local.x + 1) / 2, 6);
      expect(hit.uv.y).toBeCloseTo((local.y + 1) / 2, 6);
      expect(hit.meshIndex).toBe(0);
      expect(hit.faceIndex).toBeGreaterThanOrEqual(0);
      expect(projector.penTipWorld.distanceTo(pen)).toBe(0);

      travelled += hit.pointWorld.distanceTo(prevQ);
      prevQ = hit.pointWorld.clone();
      prevPen = pen.clone();
    }
    expect(travelled).toBeGreaterThan(2);
    expect(below).toBeGreaterThan(0); // the pen crossed the plane: the normal followed it
  });

  it('uses a virtual pen tip at the first hit’s depth along the mouse ray', () => {
    const { mesh, root, center, normal, tangentU, tangentV, project } = tiltedPlane();
    const projector = new SurfaceProjector([mesh], root);
    const random = createRandom(7);
    const eye = center.clone().addScaledVector(normal, 1.5).addScaledVector(tangentV, 0.2);
    const target = center.clone().addScaledVector(tangentU, -0.1);
    const ray = new Ray(eye, target.clone().sub(eye).normalize());
    const hit = new SurfaceHit();
    expect(projector.beginStroke('mimicry', ray, hit)).toBe(true);
    const d0 = hit.distance;
    expect(d0).toBeCloseTo(eye.distanceTo(target), 9);
    const q0 = hit.pointWorld.clone();
    const p0 = q0.clone(); // the virtual pen tip at the start is the first hit
    const direction = ray.direction.clone();
    for (let i = 0; i < 200; i++) {
      // The mouse sweeps: the ray turns a little each frame; its length is not unit on purpose.
      direction.add(new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).multiplyScalar(0.01)).normalize();
      ray.direction.copy(direction).multiplyScalar(0.5 + random());
      const pen = eye.clone().addScaledVector(direction, d0);
      expect(projector.continueStroke(ray, hit)).toBe(true);
      expect(projector.penTipWorld.distanceTo(pen)).toBeLessThan(1e-12);
      expect(hit.pointWorld.distanceTo(project(q0.clone().add(pen).sub(p0)))).toBeLessThan(1e-6);
      expect(hit.normalWorld.dot(normal)).toBeCloseTo(1, 9); // faces the eye, which is in front
    }
  });

  it('projects radially onto a finely tessellated sphere (within the tessellation error)', () => {
    const R = 1.5;
    const c = new Vector3(0.3, -0.2, 0.5);
    const mesh = bvhMesh(new SphereGeometry(1, 256, 128));
    mesh.position.copy(c);
    mesh.scale.setScalar(R); // a uniform scale: local and world distances differ by R
    mesh.rotation.set(0.7, 0.2, -0.4);
    const root = rootOf(mesh);
    const projector = new SurfaceProjector([mesh], root);
    const alpha = Math.PI / 128; // angular size of a cell, ≥ every triangle's angular circumradius
    const sagitta = R * (1 - Math.cos(alpha));
    const random = createRandom(2024);

    // A seeded smooth pen path 3–8 cm above the sphere, about 1 cm per frame.
    const u = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).normalize();
    const velocity = new Vector3();
    let height = 0.05;
    const penAt = () => c.clone().addScaledVector(u, R + height);
    const hit = new SurfaceHit();
    const ray = new Ray(c.clone().addScaledVector(u, 3 * R), u.clone().negate());
    const pen = penAt();
    expect(projector.beginStroke('mimicry', ray, hit, pen)).toBe(true);
    let prevQ = hit.pointWorld.clone();
    let prevPen = pen.clone();
    let worst = 0;
    let worstUnprojected = 0;
    let travelled = 0;
    for (let i = 0; i < 1500; i++) {
      velocity.add(new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).multiplyScalar(0.004));
      velocity.addScaledVector(u, -velocity.dot(u)).setLength(0.01 / R); // tangent, 1 cm per frame
      u.add(velocity).normalize();
      height = Math.min(0.08, Math.max(0.03, height + (random() - 0.5) * 0.004));
      pen.copy(penAt());
      expect(projector.continueStroke(null, hit, pen)).toBe(true);
      const r = prevQ.clone().add(pen).sub(prevPen);
      const radial = r.clone().sub(c);
      const expected = c.clone().addScaledVector(radial, R / radial.length());
      const delta = Math.abs(radial.length() - R);
      const bound = sagitta + (delta + sagitta) * Math.tan(alpha);
      const error = hit.pointWorld.distanceTo(expected);
      expect(hit.distance).toBeCloseTo(r.distanceTo(hit.pointWorld), 9); // world units, not local
      expect(error).toBeLessThanOrEqual(bound);
      worst = Math.max(worst, error / bound);
      worstUnprojected = Math.max(worstUnprojected, r.distanceTo(expected) / bound);
      // On the polyhedron: between the inscribed radius and the sphere.
      const rq = hit.pointWorld.distanceTo(c);
      expect(rq).toBeLessThanOrEqual(R + 1e-6);
      expect(rq).toBeGreaterThanOrEqual(R - sagitta - 1e-6);
      // The face normal is nearly radial and faces the pen (outwards).
      expect(hit.normalWorld.dot(hit.pointWorld.clone().sub(c).normalize())).toBeGreaterThan(Math.cos(alpha));
      expect(hit.hasUV).toBe(true);
      travelled += hit.pointWorld.distanceTo(prevQ);
      prevQ = hit.pointWorld.clone();
      prevPen = pen.clone();
    }
    expect(travelled).toBeGreaterThan(10);
    expect(worst).toBeLessThanOrEqual(1);
    // The test can tell: not projecting at all would miss the bound many times over.
    expect(worstUnprojected).toBeGreaterThan(3);
  });
});

describe('SurfaceProjector spraycan', () => {
  it('returns SurfacePicker’s hit for the same rays, and closest points agree with the picker’s faces', async () => {
    const model = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.04, textureSize: 0 } },
      nodeServices(),
    );
    for (const m of model.meshes) (m.material as { side: number }).side = DoubleSide;
    model.root.position.set(0.2, -0.5, 0.1);
    model.root.updateMatrixWorld(true);
    const projector = new SurfaceProjector(model.meshes, model.root);
    const picker = new SurfacePicker(model.meshes, model.root);
    const random = createRandom(33);
    const hit = new SurfaceHit();
    const expected = new SurfaceHit();
    const near = new SurfaceHit();
    const ray = new Ray();
    let hits = 0;
    let misses = 0;
    let started = false;
    for (let i = 0; i < 400; i++) {
      const origin = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5)
        .setLength(2.4)
        .add(model.root.position);
      const target = new Vector3((random() - 0.5) * 2.4, random() * 1.4 - 0.1, (random() - 0.5) * 0.7).add(
        model.root.position,
      );
      ray.set(origin, target.sub(origin).normalize());
      const found = picker.pick(ray, expected);
      const got: boolean = started ? projector.continueStroke(ray, hit) : projector.beginStroke('spraycan', ray, hit);
      if (!started) started = got;
      expect(got).toBe(found);
      if (!found) {
        misses++;
        continue;
      }
      hits++;
      expect(hit.meshIndex).toBe(expected.meshIndex);
      expect(hit.faceIndex).toBe(expected.faceIndex);
      expect(hit.distance).toBe(expected.distance);
      expect(hit.pointWorld.equals(expected.pointWorld)).toBe(true);
      expect(hit.pointModel.equals(expected.pointModel)).toBe(true);
      expect(hit.normalWorld.equals(expected.normalWorld)).toBe(true);
      expect(hit.normalModel.equals(expected.normalModel)).toBe(true);
      expect(hit.uv.equals(expected.uv)).toBe(true);
      expect(hit.hasUV).toBe(expected.hasUV);

      // Our own face attributes (closest point, barycentric UV, geometric normal) against
      // three-mesh-bvh's raycast results at the same point.
      expect(projector.closestPoint(expected.pointWorld, near)).toBe(true);
      expect(near.distance).toBeLessThan(1e-6);
      expect(near.faceIndex).toBe(expected.faceIndex);
      expect(near.pointModel.distanceTo(expected.pointModel)).toBeLessThan(1e-6);
      expect(near.uv.distanceTo(expected.uv)).toBeLessThan(1e-6);
      expect(Math.abs(near.normalWorld.dot(expected.normalWorld))).toBeCloseTo(1, 9);
      expect(Math.abs(near.normalModel.dot(expected.normalModel))).toBeCloseTo(1, 9);
      projector.faceAlong(near, ray.direction.clone().negate());
      expect(near.normalWorld.distanceTo(expected.normalWorld)).toBeLessThan(1e-9);
    }
    expect(hits).toBeGreaterThan(150);
    expect(misses).toBeGreaterThan(10);
  });
});

describe('SurfaceProjector bad input', () => {
  const sentinel = () => {
    const h = new SurfaceHit();
    h.meshIndex = 42;
    h.faceIndex = 43;
    h.distance = 44;
    h.pointWorld.set(1, 2, 3);
    h.normalWorld.set(0, 1, 0);
    return h;
  };
  const untouched = (h: SurfaceHit) => {
    expect(h.meshIndex).toBe(42);
    expect(h.faceIndex).toBe(43);
    expect(h.distance).toBe(44);
    expect(h.pointWorld.toArray()).toEqual([1, 2, 3]);
    expect(h.normalWorld.toArray()).toEqual([0, 1, 0]);
    expect(h.pointModel.toArray()).toEqual([0, 0, 0]);
  };

  it('returns false for rays that miss or are not finite, and before a stroke', () => {
    const { mesh, root, center, normal } = tiltedPlane();
    const projector = new SurfaceProjector([mesh], root);
    const hit = sentinel();
    const eye = center.clone().addScaledVector(normal, 2);
    const away = new Ray(eye, normal.clone());
    expect(projector.continueStroke(away, hit)).toBe(false); // no stroke yet
    for (const method of ['spraycan', 'mimicry'] as const) {
      expect(projector.beginStroke(method, away, hit)).toBe(false);
      expect(projector.strokeActive).toBe(false);
      expect(projector.beginStroke(method, new Ray(new Vector3(Number.NaN, 0, 0), normal.clone().negate()), hit)).toBe(
        false,
      );
      expect(projector.beginStroke(method, new Ray(eye, new Vector3(0, Number.POSITIVE_INFINITY, 0)), hit)).toBe(false);
      expect(projector.beginStroke(method, new Ray(eye, new Vector3(0, 0, 0)), hit)).toBe(false);
      expect(projector.beginStroke(method, null, hit)).toBe(false);
    }
    expect(projector.pick(new Ray(eye, new Vector3(Number.NaN, Number.NaN, Number.NaN)), hit)).toBe(false);
    expect(projector.closestPoint(new Vector3(0, Number.NaN, 0), hit)).toBe(false);
    expect(projector.closestPoint(center, hit, Number.NaN)).toBe(false);
    untouched(hit);

    // Spraycan in a stroke: a miss pauses (false), the next hit resumes.
    const toward = new Ray(eye, normal.clone().negate());
    expect(projector.beginStroke('spraycan', toward, hit)).toBe(true);
    const paused = sentinel();
    expect(projector.continueStroke(away, paused)).toBe(false);
    expect(projector.continueStroke(null, paused)).toBe(false);
    untouched(paused);
    expect(projector.continueStroke(toward, hit)).toBe(true);
    projector.endStroke();
    expect(projector.continueStroke(toward, hit)).toBe(false);
  });

  it('mimicry: NaN or overflowing pen tips return false without writing, and the stroke continues', () => {
    const { mesh, root, center, normal, tangentU, project } = tiltedPlane();
    const projector = new SurfaceProjector([mesh], root);
    const eye = center.clone().addScaledVector(normal, 2);
    const hit = new SurfaceHit();
    const pen = center.clone().addScaledVector(normal, 0.05);
    expect(projector.beginStroke('mimicry', new Ray(eye, normal.clone().negate()), hit, pen)).toBe(true);
    expect(
      projector.beginStroke('mimicry', new Ray(eye, normal.clone().negate()), hit, new Vector3(Number.NaN, 0, 0)),
    ).toBe(false);
    expect(projector.beginStroke('mimicry', new Ray(eye, normal.clone().negate()), hit, pen)).toBe(true);
    const bad = sentinel();
    for (const tip of [
      new Vector3(Number.NaN, 0, 0),
      new Vector3(0, Number.POSITIVE_INFINITY, 0),
      new Vector3(1e308, 1e308, 1e308), // q + Δp overflows to Infinity
      null, // a pen-tip stroke needs its pen tip
    ]) {
      expect(projector.continueStroke(null, bad, tip)).toBe(false);
      expect(projector.continueStroke(new Ray(eye, new Vector3(Number.NaN, 0, 0)), bad, pen)).toBe(false);
    }
    untouched(bad);
    // The bad frames left the state alone: the next good pen tip continues from the last sample.
    pen.addScaledVector(tangentU, 0.1);
    expect(projector.continueStroke(null, hit, pen)).toBe(true);
    expect(hit.pointWorld.distanceTo(project(center.clone().addScaledVector(tangentU, 0.1)))).toBeLessThan(1e-9);
    expectFiniteHit(hit);

    // A mouse stroke (no pen tip) needs its ray.
    expect(projector.beginStroke('mimicry', new Ray(eye, normal.clone().negate()), hit)).toBe(true);
    expect(projector.continueStroke(null, bad)).toBe(false);
    untouched(bad);
  });

  it('mimicry keeps projecting a far pen tip, unless maxJump says it is too far', () => {
    const { mesh, root, center, normal, tangentU, project } = tiltedPlane();
    const projector = new SurfaceProjector([mesh], root);
    const eye = center.clone().addScaledVector(normal, 2);
    const down = new Ray(eye, normal.clone().negate());
    const hit = new SurfaceHit();
    const pen = center.clone().addScaledVector(normal, 0.05);
    expect(projector.beginStroke('mimicry', down, hit, pen.clone())).toBe(true);
    // Half a metre off the surface: still the closest point (that is the method).
    pen.addScaledVector(normal, 0.5).addScaledVector(tangentU, 0.05);
    expect(projector.continueStroke(null, hit, pen)).toBe(true);
    expect(hit.distance).toBeCloseTo(0.5, 9);
    expect(hit.pointWorld.distanceTo(project(center.clone().addScaledVector(tangentU, 0.05)))).toBeLessThan(1e-9);

    projector.maxJump = 0.1;
    expect(projector.beginStroke('mimicry', down, hit, center.clone().addScaledVector(normal, 0.05))).toBe(true);
    const lifted = center.clone().addScaledVector(normal, 0.25).addScaledVector(tangentU, 0.05);
    const bad = sentinel();
    expect(projector.continueStroke(null, bad, lifted)).toBe(false);
    untouched(bad);
    // Back within reach: the pen's offset to the stroke was kept, so the stroke resumes under it.
    const back = center.clone().addScaledVector(normal, 0.08).addScaledVector(tangentU, 0.07);
    expect(projector.continueStroke(null, hit, back)).toBe(true);
    expect(hit.pointWorld.distanceTo(project(back))).toBeLessThan(1e-9);
    expect(hit.distance).toBeCloseTo(0.03, 9);

    // A pen-tip-only start (no ray): the closest point, within maxJump.
    expect(projector.beginStroke('mimicry', null, hit, center.clone().addScaledVector(normal, 0.2))).toBe(false);
    expect(projector.beginStroke('mimicry', null, hit, center.clone().addScaledVector(normal, -0.04))).toBe(true);
    expect(hit.pointWorld.distanceTo(center)).toBeLessThan(1e-9);
    expect(hit.normalWorld.dot(normal)).toBeCloseTo(-1, 9); // faces the pen tip, behind the plane
  });
});
