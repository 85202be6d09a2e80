import { BufferAttribute, BufferGeometry, Matrix4, PlaneGeometry, Ray, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { S, SAMPLE_STRIDE, SampleBuffer } from '../../../src/core/document/samples';
import { SurfaceHit } from '../../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../../src/scene/projection/SurfaceProjector';
import { writeSample } from '../../../src/scene/projection/writeSample';
import { bvhMesh, rootOf } from './helpers';

function fields(buffer: SampleBuffer, i: number): number[] {
  return Array.from(buffer.raw.subarray(i * SAMPLE_STRIDE, (i + 1) * SAMPLE_STRIDE));
}

describe('writeSample', () => {
  it('writes every field of a projected hit, with the ray in model space', () => {
    const mesh = bvhMesh(new PlaneGeometry(2, 2, 8, 8));
    mesh.rotation.x = -0.4;
    const root = rootOf(mesh);
    root.position.set(3, 1, -2);
    root.rotation.set(0.2, 0.5, 0);
    root.updateMatrixWorld(true);
    const projector = new SurfaceProjector([mesh], root);
    const modelInverse = new Matrix4().copy(root.matrixWorld).invert();

    const origin = new Vector3(0.1, 0.2, 2).applyMatrix4(root.matrixWorld);
    const target = new Vector3(0.15, 0.1, 0).applyMatrix4(mesh.matrixWorld);
    const ray = new Ray(origin, target.clone().sub(origin).multiplyScalar(3)); // not unit on purpose
    const hit = new SurfaceHit();
    expect(projector.pick(ray, hit)).toBe(true);
    const o = new Vector3();
    const d = new Vector3();
    projector.rayToModel(ray, o, d);
    expect(o.distanceTo(origin.clone().applyMatrix4(modelInverse))).toBeLessThan(1e-12);
    expect(d.length()).toBeCloseTo(1, 12);
    // The model-space ray passes through the model-space hit point, at the hit's distance (no scale).
    expect(o.clone().addScaledVector(d, hit.distance).distanceTo(hit.pointModel)).toBeLessThan(1e-9);

    const buffer = new SampleBuffer(1); // grows on the second write
    expect(writeSample(buffer, hit, o, d.clone().multiplyScalar(2), 16.5, 0.75, false)).toBe(0);
    expect(writeSample(buffer, hit, o, d, 33, Number.NaN, true)).toBe(SAMPLE_STRIDE);
    expect(writeSample(buffer, hit, o, d, 50, 7, false)).toBe(2 * SAMPLE_STRIDE);
    expect(buffer.length).toBe(3);

    const s = fields(buffer, 0);
    for (const value of s) expect(Number.isFinite(value)).toBe(true);
    expect([s[S.px], s[S.py], s[S.pz]]).toEqual(hit.pointModel.toArray());
    expect([s[S.nx], s[S.ny], s[S.nz]]).toEqual(hit.normalModel.toArray());
    expect([s[S.u], s[S.v]]).toEqual(hit.uv.toArray());
    expect([s[S.ox], s[S.oy], s[S.oz]]).toEqual(o.toArray());
    expect(s[S.dx]).toBeCloseTo(d.x, 12); // stored unit length
    expect(s[S.dy]).toBeCloseTo(d.y, 12);
    expect(s[S.dz]).toBeCloseTo(d.z, 12);
    expect(s[S.t]).toBe(16.5);
    expect(s[S.pressure]).toBe(0.75);
    expect(s[S.mesh]).toBe(0);
    expect(s[S.face]).toBe(hit.faceIndex);
    expect(s[S.filled]).toBe(0);
    // The normal faces the pointer, in model space too.
    expect(s[S.nx] * s[S.dx] + s[S.ny] * s[S.dy] + s[S.nz] * s[S.dz]).toBeLessThan(0);

    expect(buffer.get(1, S.pressure)).toBe(0.5); // not reported
    expect(buffer.get(1, S.filled)).toBe(1);
    expect(buffer.get(1, S.t)).toBe(33);
    expect(buffer.get(2, S.pressure)).toBe(1); // clamped
    expect(fields(buffer, 1).slice(0, 6)).toEqual(s.slice(0, 6)); // survived the growth
  });

  it('writes NaN UVs, and only those, when the mesh has no UV attribute', () => {
    const plane = new PlaneGeometry(1, 1, 4, 4);
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', plane.getAttribute('position'));
    geometry.setIndex(new BufferAttribute(new Uint32Array(plane.index!.array), 1));
    const mesh = bvhMesh(geometry);
    const projector = new SurfaceProjector([mesh], rootOf(mesh));
    const hit = new SurfaceHit();
    expect(projector.beginStroke('mimicry', new Ray(new Vector3(0.1, 0.1, 1), new Vector3(0, 0, -1)), hit)).toBe(true);
    expect(projector.continueStroke(new Ray(new Vector3(0.2, 0.1, 1), new Vector3(0, 0, -1)), hit)).toBe(true);
    expect(hit.hasUV).toBe(false);
    const buffer = new SampleBuffer();
    writeSample(buffer, hit, new Vector3(0.2, 0.1, 1), new Vector3(0, 0, -1), 0, 0.5, false);
    const s = fields(buffer, 0);
    s.forEach((value, field) => {
      expect(Number.isNaN(value)).toBe(field === S.u || field === S.v);
    });
    expect(new Vector3(s[S.px], s[S.py], s[S.pz]).distanceTo(new Vector3(0.2, 0.1, 0))).toBeLessThan(1e-9);
    expect(new Vector3(s[S.nx], s[S.ny], s[S.nz]).distanceTo(new Vector3(0, 0, 1))).toBeLessThan(1e-9);
    expect(s[S.face]).toBeGreaterThanOrEqual(0);
  });
});
