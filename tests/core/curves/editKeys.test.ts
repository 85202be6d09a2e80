import { describe, expect, it } from 'vitest';
import { buildCurve } from '../../../src/core/curves/buildCurve';
import {
  insertKey,
  keyCount,
  nearestKey,
  nearestOnCurve,
  removeKey,
  replaceKey,
  spanOfSegment,
} from '../../../src/core/curves/editKeys';
import { createRandom } from '../../../src/core/math/random';
import { SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import { createSurfacePoint, type SurfacePoint } from '../../../src/core/surface/SurfaceQuery';
import { K, KEY_STRIDE } from '../../../src/core/vectorize/types';
import { keysAt, worstDistanceToSurface } from './fixtures';

function point(x: number, y: number, z: number): SurfacePoint {
  return { x, y, z, nx: 0, ny: 0, nz: 1, mesh: 2, face: 17 };
}

function xs(keys: Float64Array): number[] {
  return Array.from({ length: keyCount(keys) }, (_, k) => keys[k * KEY_STRIDE + K.x]);
}

describe('key edits', () => {
  const keys = new Float64Array(3 * KEY_STRIDE);
  for (let k = 0; k < 3; k++) keys[k * KEY_STRIDE] = k;
  const frozen = keys.slice();

  it('inserts, removes and replaces into new arrays, leaving the input alone', () => {
    expect(xs(insertKey(keys, 0, point(-1, 0, 0)))).toEqual([-1, 0, 1, 2]);
    expect(xs(insertKey(keys, 2, point(1.5, 0, 0)))).toEqual([0, 1, 1.5, 2]);
    const appended = insertKey(keys, 3, point(3, 4, 5));
    expect(xs(appended)).toEqual([0, 1, 2, 3]);
    expect(Array.from(appended.subarray(3 * KEY_STRIDE))).toEqual([3, 4, 5, 0, 0, 1, 2, 17]);
    expect(xs(removeKey(keys, 1))).toEqual([0, 2]);
    expect(xs(removeKey(keys, 0))).toEqual([1, 2]);
    const replaced = replaceKey(keys, 2, point(9, 8, 7));
    expect(Array.from(replaced.subarray(2 * KEY_STRIDE))).toEqual([9, 8, 7, 0, 0, 1, 2, 17]);
    expect(Array.from(keys)).toEqual(Array.from(frozen));
  });

  it('refuses indices outside the keys', () => {
    expect(() => insertKey(keys, 4, point(0, 0, 0))).toThrow(RangeError);
    expect(() => insertKey(keys, -1, point(0, 0, 0))).toThrow(RangeError);
    expect(() => removeKey(keys, 3)).toThrow(RangeError);
    expect(() => replaceKey(keys, 1.5, point(0, 0, 0))).toThrow(RangeError);
  });

  it('finds the nearest key', () => {
    const near = nearestKey(keys, 1.2, 0.1, 0);
    expect(near.index).toBe(1);
    expect(near.distance).toBeCloseTo(Math.hypot(0.2, 0.1), 12);
    expect(nearestKey(keys, 10, 0, 0).index).toBe(2);
    expect(nearestKey(new Float64Array(0), 0, 0, 0)).toEqual({ index: -1, distance: Infinity });
  });
});

describe('nearestOnCurve', () => {
  const sphere = new SphereSurface({ center: [0, 0, 0], radius: 2 });
  const random = createRandom(77);
  const xyz: number[] = [];
  for (let k = 0; k < 9; k++) {
    const a = (k / 9) * 2 * Math.PI;
    xyz.push(Math.cos(a), Math.sin(a), 1.5 + 0.3 * random());
  }
  const keys = keysAt(sphere, xyz);

  for (const closed of [false, true])
    it(`picks the key span of a point on each segment (${closed ? 'closed' : 'open'})`, () => {
      const curve = buildCurve(keys, closed, 'catmull-rom', sphere, 4);
      const n = curve.points.length / 3;
      const spans = closed ? 9 : 8;
      for (let s = 0; s < spans; s++) {
        const from = curve.keyIndex[s];
        const to = s + 1 < 9 ? curve.keyIndex[s + 1] : n - 1;
        // A click a little above the middle of the span's polyline.
        const i = Math.floor((from + to) / 2);
        const px = (curve.points[i * 3] + curve.points[i * 3 + 3]) / 2;
        const py = (curve.points[i * 3 + 1] + curve.points[i * 3 + 4]) / 2;
        const pz = (curve.points[i * 3 + 2] + curve.points[i * 3 + 5]) / 2;
        const hit = nearestOnCurve(curve.points, curve.keyIndex, closed, px * 1.001, py * 1.001, pz * 1.001);
        expect(hit.span).toBe(s);
        expect(hit.pointIndex).toBe(i);
        expect(hit.t).toBeCloseTo(0.5, 2);
        expect(hit.distance).toBeLessThan(0.003);

        // Inserting the clicked point there puts the new key between the span's two keys.
        const on = createSurfacePoint();
        sphere.closestPoint(hit.x, hit.y, hit.z, Infinity, on);
        const inserted = insertKey(keys, hit.span + 1, on);
        const rebuilt = buildCurve(inserted, closed, 'catmull-rom', sphere, 4);
        expect(worstDistanceToSurface(sphere, rebuilt.points)).toBeLessThan(1e-9);
        const q = rebuilt.keyIndex[s + 1] * 3;
        const gap = Math.hypot(rebuilt.points[q] - on.x, rebuilt.points[q + 1] - on.y, rebuilt.points[q + 2] - on.z);
        expect(gap).toBeLessThan(1e-12);
      }
    });

  it('handles key points themselves, one-point curves and empty ones', () => {
    const curve = buildCurve(keys, false, 'catmull-rom', sphere, 4);
    const last = curve.keyIndex[8];
    // The last key belongs to the last span of an open curve.
    expect(spanOfSegment(curve.keyIndex, false, last)).toBe(7);
    expect(spanOfSegment(curve.keyIndex, true, last)).toBe(8);
    const k3 = curve.keyIndex[3] * 3;
    const atKey = nearestOnCurve(curve.points, curve.keyIndex, false, ...xyzOf(curve.points, k3));
    expect(atKey.distance).toBe(0);
    expect([2, 3]).toContain(atKey.span);
    const one = nearestOnCurve(new Float64Array([1, 2, 3]), new Int32Array([0]), false, 1, 2, 4);
    expect(one).toMatchObject({ span: 0, pointIndex: 0, t: 0, distance: 1, x: 1, y: 2, z: 3 });
    expect(nearestOnCurve(new Float64Array(0), new Int32Array(0), false, 0, 0, 0).span).toBe(-1);
  });
});

function xyzOf(points: Float64Array, o: number): [number, number, number] {
  return [points[o], points[o + 1], points[o + 2]];
}
