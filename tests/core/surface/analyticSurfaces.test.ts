import { describe, expect, it } from 'vitest';
import { PlaneSurface, SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import { createSurfacePoint } from '../../../src/core/surface/SurfaceQuery';

describe('PlaneSurface', () => {
  const plane = new PlaneSurface({ point: [1, 2, 3], normal: [0, 0, 2] });
  const rect = new PlaneSurface({
    point: [0, 0, 0],
    normal: [0, 1, 0],
    rectangle: { uAxis: [1, 0, 0], halfU: 2, halfV: 1 },
  });

  it('projects onto the plane with its unit normal, face −1, mesh 0', () => {
    const p = createSurfacePoint();
    p.mesh = 7;
    expect(plane.closestPoint(5, -4, 10, Number.POSITIVE_INFINITY, p)).toBe(true);
    expect(p).toEqual({ x: 5, y: -4, z: 3, nx: 0, ny: 0, nz: 1, mesh: 0, face: -1 });
    expect(plane.closestPoint(5, -4, 10, 6.9, p)).toBe(false);
    expect(plane.closestPoint(5, -4, 10, 7, p)).toBe(true);
  });

  it('clamps to the rectangle and reports its bounds', () => {
    const p = createSurfacePoint();
    // v = n × u = (0,1,0) × (1,0,0) = (0,0,−1): z ∈ [−1, 1], x ∈ [−2, 2].
    expect(rect.closestPoint(3, 4, -5, Number.POSITIVE_INFINITY, p)).toBe(true);
    expect([p.x, p.y, p.z]).toEqual([2, 0, -1]);
    expect(rect.closestPoint(3, 4, -5, Math.hypot(1, 4, 4) - 1e-9, p)).toBe(false);
    expect(rect.bounds()).toEqual({ min: [-2, 0, -1], max: [2, 0, 1] });
    expect(plane.bounds()).toBeNull();
  });

  it('raycasts both faces, within far and the rectangle', () => {
    const p = createSurfacePoint();
    expect(plane.raycast(0, 0, 10, 0, 0, -1, 100, p)).toBe(true);
    expect([p.x, p.y, p.z]).toEqual([0, 0, 3]);
    expect(plane.raycast(0, 0, -10, 0, 0, 1, 100, p)).toBe(true);
    expect(p.z).toBe(3);
    expect(plane.raycast(0, 0, -10, 0, 0, 1, 12, p)).toBe(false);
    expect(plane.raycast(0, 0, -10, 0, 0, -1, 100, p)).toBe(false);
    expect(plane.raycast(0, 0, -10, 1, 0, 0, 100, p)).toBe(false);
    const s = Math.SQRT1_2;
    expect(rect.raycast(1, 1, 0.5, s, -s, 0, 10, p)).toBe(true);
    expect(p.x).toBeCloseTo(2, 12);
    expect(p.y).toBe(0);
    expect(p.z).toBe(0.5);
    expect(rect.raycast(1.5, 1, 0.5, s, -s, 0, 10, p)).toBe(false);
  });

  it('lays a span straight: nothing appended', () => {
    const a = createSurfacePoint();
    const b = createSurfacePoint();
    plane.closestPoint(0, 0, 0, Number.POSITIVE_INFINITY, a);
    plane.closestPoint(4, 0, 0, Number.POSITIVE_INFINITY, b);
    const out: number[] = [];
    expect(plane.sectionPath(a, b, 0, 1, 0, out)).toBe(true);
    expect(out).toEqual([]);
  });
});

describe('SphereSurface', () => {
  const sphere = new SphereSurface({ center: [1, -1, 2], radius: 3 });

  it('projects radially with outward normals', () => {
    const p = createSurfacePoint();
    expect(sphere.closestPoint(1, 3, 2, Number.POSITIVE_INFINITY, p)).toBe(true);
    expect(p).toEqual({ x: 1, y: 2, z: 2, nx: 0, ny: 1, nz: 0, mesh: 0, face: -1 });
    expect(sphere.closestPoint(1, 0, 2, 2, p)).toBe(true);
    expect([p.y, p.ny]).toEqual([2, 1]);
    expect(sphere.closestPoint(1, 0, 2, 1.9, p)).toBe(false);
    expect(sphere.closestPoint(1, -1, 2, 3, p)).toBe(true);
    expect(Math.hypot(p.x - 1, p.y + 1, p.z - 2)).toBe(3);
    expect(sphere.bounds()).toEqual({ min: [-2, -4, -1], max: [4, 2, 5] });
  });

  it('raycasts the near side from outside, the far side from inside', () => {
    const p = createSurfacePoint();
    expect(sphere.raycast(1, -1, 10, 0, 0, -1, 100, p)).toBe(true);
    expect([p.x, p.y, p.z, p.nz]).toEqual([1, -1, 5, 1]);
    expect(sphere.raycast(1, -1, 2, 0, 0, -1, 100, p)).toBe(true);
    expect([p.z, p.nz]).toEqual([-1, -1]);
    expect(sphere.raycast(1, -1, 10, 0, 0, -1, 4.9, p)).toBe(false);
    expect(sphere.raycast(1, -1, 10, 0, 0, 1, 100, p)).toBe(false);
    expect(sphere.raycast(5, -1, 10, 0, 0, -1, 100, p)).toBe(false);
  });

  it('sections along the shorter great-circle arc, at most 2° apart, ends excluded', () => {
    const unit = new SphereSurface({ center: [0, 0, 0], radius: 1 });
    const a = createSurfacePoint();
    const b = createSurfacePoint();
    unit.closestPoint(1, 0, 0, Number.POSITIVE_INFINITY, a);
    unit.closestPoint(0, 1, 0, Number.POSITIVE_INFINITY, b);
    const out: number[] = [];
    expect(unit.sectionPath(a, b, 0, 0, 1, out)).toBe(true);
    // 90° in steps of 2°: 44 points between.
    expect(out.length).toBe(44 * 3);
    for (let i = 0; i < 44; i++) {
      const angle = (Math.atan2(out[3 * i + 1], out[3 * i]) * 180) / Math.PI;
      expect(angle).toBeCloseTo(2 * (i + 1), 9);
      expect(out[3 * i + 2]).toBeCloseTo(0, 12);
      expect(Math.hypot(out[3 * i], out[3 * i + 1], out[3 * i + 2])).toBeCloseTo(1, 12);
    }
    // The other way round goes backwards, not the long way.
    const back: number[] = [];
    expect(unit.sectionPath(b, a, 0, 0, -1, back)).toBe(true);
    expect(back.length).toBe(44 * 3);
    expect(back[0]).toBeCloseTo(Math.sin((2 * Math.PI) / 180), 12);
  });

  it('sections along a small circle when the plane misses the centre', () => {
    const a = createSurfacePoint();
    const b = createSurfacePoint();
    // Two points 2 above the centre, a quarter turn apart: their section by the plane z = 4 is a small circle.
    const r = 3;
    const z = 2;
    const rho = Math.sqrt(r * r - z * z);
    sphere.closestPoint(1 + rho, -1, 2 + z, Number.POSITIVE_INFINITY, a);
    sphere.closestPoint(1, -1 + rho, 2 + z, Number.POSITIVE_INFINITY, b);
    const out: number[] = [];
    const custom = new SphereSurface({ center: [1, -1, 2], radius: 3, sectionStepDeg: 10 });
    expect(custom.sectionPath(a, b, 0, 0, 1, out)).toBe(true);
    expect(out.length).toBe(8 * 3);
    for (let i = 0; i < out.length; i += 3) {
      expect(out[i + 2]).toBeCloseTo(4, 12);
      expect(Math.hypot(out[i] - 1, out[i + 1] + 1)).toBeCloseTo(rho, 12);
    }
  });

  it('appends nothing for a span shorter than a step and fails on a tangent plane', () => {
    const unit = new SphereSurface({ center: [0, 0, 0], radius: 1 });
    const a = createSurfacePoint();
    const b = createSurfacePoint();
    unit.closestPoint(1, 0, 0, Number.POSITIVE_INFINITY, a);
    unit.closestPoint(1, 0.01, 0, Number.POSITIVE_INFINITY, b);
    const out: number[] = [];
    expect(unit.sectionPath(a, b, 0, 0, 1, out)).toBe(true);
    expect(out).toEqual([]);
    // The plane x = 1 only touches the sphere at a.
    expect(unit.sectionPath(a, b, 1, 0, 0, out)).toBe(false);
    expect(out).toEqual([]);
  });
});
