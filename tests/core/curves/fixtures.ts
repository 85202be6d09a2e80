/** Shared inputs for the curve tests: key arrays on analytic surfaces and on the generated rock. */

import { writeKey } from '../../../src/core/curves/editKeys';
import { createRandom } from '../../../src/core/math/random';
import { createSurfacePoint, type SurfaceQuery } from '../../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';
import { rockSlabSurface, type TestSurface } from '../../helpers/surfaces';

/** Keys at the surface points closest to the given xyz triples. */
export function keysAt(surface: SurfaceQuery, xyz: readonly number[]): Float64Array {
  const count = xyz.length / 3;
  const keys = new Float64Array(count * KEY_STRIDE);
  const hit = createSurfacePoint();
  for (let k = 0; k < count; k++) {
    if (!surface.closestPoint(xyz[k * 3], xyz[k * 3 + 1], xyz[k * 3 + 2], Infinity, hit))
      throw new Error('keysAt: no closest point');
    writeKey(keys, k, hit);
  }
  return keys;
}

/** The distance from (x, y, z) to the surface. */
export function distanceToSurface(surface: SurfaceQuery, x: number, y: number, z: number): number {
  const hit = createSurfacePoint();
  if (!surface.closestPoint(x, y, z, Infinity, hit)) return Infinity;
  return Math.hypot(hit.x - x, hit.y - y, hit.z - z);
}

/** The largest distance of the polyline's points from the surface. */
export function worstDistanceToSurface(surface: SurfaceQuery, points: Float64Array): number {
  let worst = 0;
  for (let i = 0; i < points.length; i += 3)
    worst = Math.max(worst, distanceToSurface(surface, points[i], points[i + 1], points[i + 2]));
  return worst;
}

/**
 * `count` keys along a seeded wandering path over the rock's front face (+z), each the first hit of a ray
 * towards −z: a curve a user could have drawn or tapped. Closed paths go round an ellipse.
 */
export function rockKeys(rock: TestSurface, count: number, seed: number, closed = false): Float64Array {
  const random = createRandom(seed);
  const { min, max } = rock.bounds;
  const cx = (min[0] + max[0]) / 2;
  const cy = (min[1] + max[1]) / 2;
  const w = (max[0] - min[0]) * 0.35;
  const h = (max[1] - min[1]) * 0.3;
  const keys = new Float64Array(count * KEY_STRIDE);
  const hit = createSurfacePoint();
  for (let k = 0; k < count; k++) {
    const s = k / (closed ? count : Math.max(1, count - 1));
    const jitter = () => (random() - 0.5) * 0.02 * (max[0] - min[0]);
    const x = closed ? cx + w * Math.cos(2 * Math.PI * s) : cx - w + 2 * w * s;
    const y = closed ? cy + h * Math.sin(2 * Math.PI * s) : cy + h * Math.sin(3 * Math.PI * s);
    if (!rock.surface.raycast(x + jitter(), y + jitter(), max[2] + 1, 0, 0, -1, 10, hit))
      throw new Error('rockKeys: the ray missed the rock');
    writeKey(keys, k, hit);
  }
  return keys;
}

/**
 * The generated rock at half the default resolution (~24k triangles instead of ~96k): the same shape,
 * built in a third of the time, for tests that need a scanned-like surface but not its finest relief.
 */
export function coarseRock(): Promise<TestSurface> {
  return rockSlabSurface({ textureSize: 0, cellSizeM: 0.025 });
}
