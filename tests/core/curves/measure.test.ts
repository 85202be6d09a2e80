import { beforeAll, describe, expect, it } from 'vitest';
import { buildCurve } from '../../../src/core/curves/buildCurve';
import { curveLength, enclosedArea, selfIntersects } from '../../../src/core/curves/measure';
import { createRandom } from '../../../src/core/math/random';
import { PlaneSurface, SphereSurface, type Vec3 } from '../../../src/core/surface/analyticSurfaces';
import type { TestSurface } from '../../helpers/surfaces';
import { coarseRock, keysAt, rockKeys } from './fixtures';

/** n points of the circle of radius r around c in the plane spanned by unit vectors e1, e2 (closed: repeats). */
function circle(c: Vec3, e1: Vec3, e2: Vec3, r: number, n: number, repeat = true): Float64Array {
  const out = new Float64Array((n + (repeat ? 1 : 0)) * 3);
  for (let i = 0; i < out.length / 3; i++) {
    const a = ((i % n) / n) * 2 * Math.PI;
    for (let k = 0; k < 3; k++) out[i * 3 + k] = c[k] + r * (Math.cos(a) * e1[k] + Math.sin(a) * e2[k]);
  }
  return out;
}

const relative = (value: number, expected: number) => Math.abs(value - expected) / expected;

// A tilted plane and an orthonormal frame of it.
const normal: Vec3 = [0.3, -0.2, 0.93];
const nl = Math.hypot(...normal);
const n: Vec3 = [normal[0] / nl, normal[1] / nl, normal[2] / nl];
const e1Raw: Vec3 = [1 - n[0] * n[0], -n[0] * n[1], -n[0] * n[2]];
const e1l = Math.hypot(...e1Raw);
const e1: Vec3 = [e1Raw[0] / e1l, e1Raw[1] / e1l, e1Raw[2] / e1l];
const e2: Vec3 = [n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]];
const centre: Vec3 = [1, -2, 0.5];
const plane = new PlaneSurface({ point: centre, normal });

describe('curveLength', () => {
  it('of a circle on a plane is 2πr', () => {
    expect(relative(curveLength(circle(centre, e1, e2, 3, 1024)), 2 * Math.PI * 3)).toBeLessThan(1e-5);
    // Through buildCurve: 24 keys on the circle, Catmull-Rom with 4 points per span.
    const keys = keysAt(plane, Array.from(circle(centre, e1, e2, 3, 24, false)));
    const curve = buildCurve(keys, true, 'catmull-rom', plane, 10, { samplesPerSpan: 4 });
    expect(relative(curveLength(curve.points), 2 * Math.PI * 3)).toBeLessThan(1e-3);
  });

  it('of a great-circle arc on a sphere is Rθ', () => {
    const R = 2.5;
    const sphere = new SphereSurface({ center: [0.5, 0, -1], radius: R });
    for (const theta of [0.3, 1.2, 2.5]) {
      const a = [0.5 + R, 0, -1];
      const b = [0.5 + R * Math.cos(theta), R * Math.sin(theta) * 0.6, -1 + R * Math.sin(theta) * 0.8];
      const keys = keysAt(sphere, [...a, ...b]);
      const curve = buildCurve(keys, false, 'none', sphere, 2 * R);
      expect(relative(curveLength(curve.points), R * theta)).toBeLessThan(2e-4);
    }
    expect(curveLength(new Float64Array([1, 2, 3]))).toBe(0);
    expect(curveLength(new Float64Array(0))).toBe(0);
  });
});

describe('enclosedArea', () => {
  it('of a circle on a plane is πr² (within 0.5%)', () => {
    for (const count of [64, 256]) {
      const result = enclosedArea(circle(centre, e1, e2, 2, count), plane);
      expect(result.error).toBeUndefined();
      // The inscribed polygon's area is exact; against the circle the error is the polygon's, (2π/n)²/6.
      const polygon = (count / 2) * 4 * Math.sin((2 * Math.PI) / count);
      expect(relative(result.area, polygon)).toBeLessThan(1e-9);
      expect(relative(result.area, Math.PI * 4)).toBeLessThan(0.005);
      expect(result.method).toMatch(/grid/);
    }
    // Either direction, with or without the repeated first point.
    const reversed = circle(centre, e2, e1, 2, 256, false);
    expect(relative(enclosedArea(reversed, plane).area, Math.PI * 4)).toBeLessThan(0.005);
  });

  it('of a square on a plane is its side squared', () => {
    const corner = (u: number, v: number) => [0, 1, 2].map((k) => centre[k] + u * e1[k] + v * e2[k]);
    const square = new Float64Array([...corner(0, 0), ...corner(1.5, 0), ...corner(1.5, 1.5), ...corner(0, 1.5)]);
    expect(relative(enclosedArea(square, plane).area, 2.25)).toBeLessThan(1e-9);
    // Densely sampled, and an L shape (concave) of 3 squares.
    const l = new Float64Array([
      ...corner(0, 0),
      ...corner(2, 0),
      ...corner(2, 1),
      ...corner(1, 1),
      ...corner(1, 2),
      ...corner(0, 2),
    ]);
    expect(relative(enclosedArea(l, plane, { resolution: 7 }).area, 3)).toBeLessThan(1e-9);
  });

  it('of a spherical cap is 2πR²(1 − cos θ) (within 1%)', () => {
    const R = 3;
    const c: Vec3 = [0.2, -0.4, 1];
    const sphere = new SphereSurface({ center: c, radius: R });
    for (const theta of [0.3, 0.8, 1.1]) {
      // The cap around the axis n: its rim is the circle at angle θ from the axis.
      const rimCentre: Vec3 = [0, 1, 2].map((k) => c[k] + R * Math.cos(theta) * n[k]) as unknown as Vec3;
      const rim = circle(rimCentre, e1, e2, R * Math.sin(theta), 256);
      const exact = 2 * Math.PI * R * R * (1 - Math.cos(theta));
      const result = enclosedArea(rim, sphere);
      expect(result.error).toBeUndefined();
      expect(relative(result.area, exact)).toBeLessThan(0.01);
      // The rim laid by buildCurve (segments follow great circles between smoothed points).
      const keys = keysAt(sphere, Array.from(circle(rimCentre, e1, e2, R * Math.sin(theta), 16, false)));
      const laid = buildCurve(keys, true, 'catmull-rom', sphere, 2 * R, { samplesPerSpan: 3 });
      expect(relative(enclosedArea(laid.points, sphere).area, exact)).toBeLessThan(0.01);
    }
  });

  it('refuses degenerate and self-crossing loops with a message, never NaN', () => {
    const cases: Float64Array[] = [
      new Float64Array(0),
      new Float64Array([0, 0, 0, 1, 0, 0]),
      new Float64Array([0, 0, 0, 1, 0, 0, 2, 0, 0]), // collinear
      new Float64Array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]), // one point
      new Float64Array([0, 0, 0, 1, 0, 0, Number.NaN, 1, 0]),
      // A figure eight: its two lobes cancel in the vector area, and it crosses itself.
      new Float64Array([0, 0, 0, 1, 1, 0, 2, 0, 0, 2, 1, 0, 1, 0, 0, 0, 1, 0]),
      // A bow tie with unequal lobes.
      new Float64Array([0, 0, 0, 3, 2, 0, 3, 0, 0, 0, 1, 0]),
    ];
    const flat = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });
    for (const loop of cases) {
      const result = enclosedArea(loop, flat);
      expect(result.area).toBe(0);
      expect(Number.isNaN(result.projectedArea)).toBe(false);
      expect(result.error).toMatch(/./);
    }
    expect(selfIntersects(new Float64Array([0, 0, 3, 2, 3, 0, 0, 1]))).toBe(true);
    expect(selfIntersects(new Float64Array([0, 0, 1, 0, 1, 1, 0, 1]))).toBe(false);
  });

  it('rejects a loop with no surface under it', () => {
    const empty = {
      closestPoint: () => false,
      raycast: () => false,
      sectionPath: () => false,
    };
    const result = enclosedArea(circle(centre, e1, e2, 1, 32), empty);
    expect(result.area).toBe(0);
    expect(result.error).toMatch(/surface/);
  });

  describe('on the rock', () => {
    let rock: TestSurface;
    beforeAll(async () => {
      rock = await coarseRock();
    }, 120_000);

    it('is a little above the projected area and converges with the grid', () => {
      const random = createRandom(9);
      for (let trial = 0; trial < 3; trial++) {
        const keys = rockKeys(rock, 20 + Math.floor(random() * 20), 900 + trial, true);
        const curve = buildCurve(keys, true, 'catmull-rom', rock.surface, rock.diagonal);
        const coarse = enclosedArea(curve.points, rock.surface, { resolution: 32 });
        const fine = enclosedArea(curve.points, rock.surface, { resolution: 96 });
        expect(fine.error).toBeUndefined();
        expect(fine.area).toBeGreaterThan(fine.projectedArea);
        expect(fine.area).toBeLessThan(fine.projectedArea * 1.2);
        expect(relative(coarse.area, fine.area)).toBeLessThan(0.01);
      }
    });
  });
});
