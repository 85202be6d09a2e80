import { beforeAll, describe, expect, it } from 'vitest';
import { type BuiltCurve, buildCurve, rebuildAround } from '../../../src/core/curves/buildCurve';
import { replaceKey } from '../../../src/core/curves/editKeys';
import { createRandom } from '../../../src/core/math/random';
import { PlaneSurface, SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import { createSurfacePoint, type SurfaceQuery } from '../../../src/core/surface/SurfaceQuery';
import { catmullRomAt } from '../../../src/core/vectorize/catmullRom';
import { DEFAULT_SETTINGS, type Smoothing } from '../../../src/core/vectorize/options';
import { projectPath } from '../../../src/core/vectorize/projectPath';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';
import { resolveSettings, smoothKeys } from '../../../src/core/vectorize/vectorizeStroke';
import { rockSlabSurface, type TestSurface } from '../../helpers/surfaces';
import { keysAt, rockKeys, worstDistanceToSurface } from './fixtures';

const SMOOTHINGS: Smoothing[] = ['catmull-rom', 'chaikin', 'none'];

/** Checks the structure every built curve must have, and returns the worst key-to-point distance. */
function checkStructure(curve: BuiltCurve, keys: Float64Array, closed: boolean): number {
  const count = keys.length / KEY_STRIDE;
  const n = curve.points.length / 3;
  expect(curve.keyIndex.length).toBe(count);
  expect(curve.keyIndex[0]).toBe(0);
  for (let k = 1; k < count; k++) expect(curve.keyIndex[k]).toBeGreaterThan(curve.keyIndex[k - 1]);
  for (const v of curve.points) expect(Number.isFinite(v)).toBe(true);
  if (closed) {
    expect(curve.closed).toBe(true);
    expect(Array.from(curve.points.subarray(n * 3 - 3))).toEqual(Array.from(curve.points.subarray(0, 3)));
    expect(curve.keyIndex[count - 1]).toBeLessThan(n - 1);
  } else if (count > 1) expect(curve.keyIndex[count - 1]).toBe(n - 1);
  let worst = 0;
  for (let k = 0; k < count; k++) {
    const p = curve.keyIndex[k] * 3;
    const b = k * KEY_STRIDE;
    worst = Math.max(
      worst,
      Math.hypot(curve.points[p] - keys[b], curve.points[p + 1] - keys[b + 1], curve.points[p + 2] - keys[b + 2]),
    );
  }
  return worst;
}

function planeKeys(surface: SurfaceQuery, count: number, seed: number): Float64Array {
  const random = createRandom(seed);
  const xyz: number[] = [];
  for (let k = 0; k < count; k++) xyz.push(k * 0.7 + random() * 0.3, Math.sin(k) * 2 + random(), random() * 3);
  return keysAt(surface, xyz);
}

describe('buildCurve on analytic surfaces', () => {
  const plane = new PlaneSurface({ point: [1, 2, 3], normal: [0.2, -0.3, 1] });
  const sphere = new SphereSurface({ center: [0.5, -1, 2], radius: 3 });
  const D = 10;

  for (const smoothing of SMOOTHINGS)
    for (const closed of [false, true])
      it(`keeps every point on a plane and a sphere (${smoothing}, ${closed ? 'closed' : 'open'})`, () => {
        const keys = planeKeys(plane, 9, 11);
        const onPlane = buildCurve(keys, closed, smoothing, plane, D);
        expect(worstDistanceToSurface(plane, onPlane.points)).toBeLessThanOrEqual(1e-4 * D);
        const keyError = checkStructure(onPlane, keys, closed);
        if (smoothing !== 'chaikin') expect(keyError).toBeLessThanOrEqual(1e-9 * D);

        const random = createRandom(5);
        const xyz: number[] = [];
        for (let k = 0; k < 12; k++) {
          const a = (k / 12) * 2 * Math.PI;
          xyz.push(0.5 + Math.cos(a) * 2, -1 + Math.sin(a) * 2 + random() * 0.3, 4 + random());
        }
        const sKeys = keysAt(sphere, xyz);
        const onSphere = buildCurve(sKeys, closed, smoothing, sphere, D);
        expect(worstDistanceToSurface(sphere, onSphere.points)).toBeLessThanOrEqual(1e-4 * D);
        const sphereKeyError = checkStructure(onSphere, sKeys, closed);
        if (smoothing !== 'chaikin') expect(sphereKeyError).toBeLessThanOrEqual(1e-9 * D);
      });

  it('gives one point for one key, and lays fewer than 3 keys open even when asked to close', () => {
    const one = planeKeys(plane, 1, 3);
    const single = buildCurve(one, true, 'catmull-rom', plane, D);
    expect(single.points.length).toBe(3);
    expect(Array.from(single.keyIndex)).toEqual([0]);
    expect(single.closed).toBe(false);
    const two = buildCurve(planeKeys(plane, 2, 3), true, 'catmull-rom', plane, D);
    expect(two.closed).toBe(false);
    expect(two.keyIndex[1]).toBe(two.points.length / 3 - 1);
  });

  it('places keys at k · (samplesPerSpan + 1) on a plane, where projection adds no points', () => {
    const keys = planeKeys(plane, 6, 8);
    const curve = buildCurve(keys, false, 'catmull-rom', plane, D, { samplesPerSpan: 3 });
    expect(Array.from(curve.keyIndex)).toEqual([0, 4, 8, 12, 16, 20]);
  });

  it('Chaikin keeps its open ends on the end keys and puts the others at the nearest cut corner', () => {
    const keys = planeKeys(plane, 7, 21);
    const curve = buildCurve(keys, false, 'chaikin', plane, D);
    const n = curve.points.length / 3;
    expect(curve.keyIndex[0]).toBe(0);
    expect(curve.keyIndex[6]).toBe(n - 1);
    for (let k = 1; k < 6; k++) {
      // Nearer to its own key than any other curve vertex is, within a small window.
      const p = curve.keyIndex[k];
      const d = (i: number) =>
        Math.hypot(
          curve.points[i * 3] - keys[k * KEY_STRIDE],
          curve.points[i * 3 + 1] - keys[k * KEY_STRIDE + 1],
          curve.points[i * 3 + 2] - keys[k * KEY_STRIDE + 2],
        );
      for (let i = 0; i < n; i++) expect(d(p)).toBeLessThanOrEqual(d(i) + 1e-12);
    }
  });

  it('rejects bad input', () => {
    expect(() => buildCurve(new Float64Array(0), false, 'none', plane, D)).toThrow();
    expect(() => buildCurve(planeKeys(plane, 3, 1), false, 'none', plane, 0)).toThrow();
    expect(() => buildCurve(planeKeys(plane, 3, 1), false, 'none', plane, D, { samplesPerSpan: -1 })).toThrow();
  });
});

describe('buildCurve on the rock', () => {
  let rock: TestSurface;
  beforeAll(async () => {
    rock = await rockSlabSurface();
  }, 120_000);

  for (const count of [10, 50, 200])
    for (const closed of [false, true])
      it(`${count} keys, ${closed ? 'closed' : 'open'}: on the surface, keys exact`, () => {
        const keys = rockKeys(rock, count, 100 + count, closed);
        const curve = buildCurve(keys, closed, 'catmull-rom', rock.surface, rock.diagonal);
        expect(worstDistanceToSurface(rock.surface, curve.points)).toBeLessThanOrEqual(1e-4 * rock.diagonal);
        expect(checkStructure(curve, keys, closed)).toBeLessThanOrEqual(1e-9 * rock.diagonal);
      });

  it('lays the same polyline as one projectPath call over the whole smoothed curve', () => {
    for (const closed of [false, true]) {
      const keys = rockKeys(rock, 40, 7, closed);
      const curve = buildCurve(keys, closed, 'catmull-rom', rock.surface, rock.diagonal);
      const s = resolveSettings({});
      const smoothed = smoothKeys(keys, closed, s);
      const whole = projectPath(
        smoothed,
        rock.surface,
        () => false,
        DEFAULT_SETTINGS.tolerance * rock.diagonal,
        catmullRomAt(keys, KEY_STRIDE, closed, s.catmullRomKind, s.samplesPerSpan),
      );
      expect(Array.from(curve.points)).toEqual(Array.from(whole.points));
    }
  });

  it('rebuildAround gives exactly what a full rebuild gives after a key moves', () => {
    const hit = createSurfacePoint();
    for (const smoothing of SMOOTHINGS)
      for (const closed of [false, true]) {
        const keys = rockKeys(rock, 30, 3, closed);
        const before = buildCurve(keys, closed, smoothing, rock.surface, rock.diagonal);
        for (const changed of [0, 1, 14, 28, 29]) {
          const b = changed * KEY_STRIDE;
          rock.surface.raycast(keys[b] + 0.03, keys[b + 1] - 0.02, keys[b + 2] + 1, 0, 0, -1, 10, hit);
          const moved = replaceKey(keys, changed, hit);
          const local = rebuildAround(before, moved, changed, closed, smoothing, rock.surface, rock.diagonal);
          const full = buildCurve(moved, closed, smoothing, rock.surface, rock.diagonal);
          expect(Array.from(local.points)).toEqual(Array.from(full.points));
          expect(Array.from(local.keyIndex)).toEqual(Array.from(full.keyIndex));
        }
      }
  });
});
