import { describe, expect, it } from 'vitest';
import { createRandom } from '../../../src/core/math/random';
import {
  distancesToPolyline,
  PolylineDistanceIndex,
  pointSegmentDistanceSq,
} from '../../../src/core/metrics/polylineDistance';

/** The O(n·m) oracle: every query against every segment. */
function bruteForce(queries: Float64Array, polyline: Float64Array, closed: boolean): Float64Array {
  const n = polyline.length / 3;
  const segs: number[][] = [];
  if (n === 1) segs.push([0, 0]);
  for (let i = 0; i + 1 < n; i++) segs.push([i, i + 1]);
  if (closed && n > 2) segs.push([n - 1, 0]);
  const out = new Float64Array(queries.length / 3);
  for (let q = 0; q < out.length; q++) {
    let best = Number.POSITIVE_INFINITY;
    for (const [i, j] of segs) {
      const d = pointSegmentDistanceSq(
        queries[3 * q],
        queries[3 * q + 1],
        queries[3 * q + 2],
        polyline[3 * i],
        polyline[3 * i + 1],
        polyline[3 * i + 2],
        polyline[3 * j],
        polyline[3 * j + 1],
        polyline[3 * j + 2],
      );
      if (d < best) best = d;
    }
    out[q] = Math.sqrt(best);
  }
  return out;
}

/** A random walk of n points with steps of about `step` (a hand-drawn-like polyline). */
function randomWalk(seed: number, n: number, step: number): Float64Array {
  const random = createRandom(seed);
  const out = new Float64Array(3 * n);
  for (let i = 1; i < n; i++) {
    for (let k = 0; k < 3; k++) out[3 * i + k] = out[3 * i - 3 + k] + (random() - 0.5) * 2 * step;
  }
  return out;
}

function randomPoints(seed: number, n: number, scale: number): Float64Array {
  const random = createRandom(seed);
  const out = new Float64Array(3 * n);
  for (let i = 0; i < out.length; i++) out[i] = (random() - 0.5) * scale;
  return out;
}

describe('pointSegmentDistanceSq', () => {
  it('measures to the interior, the ends and a degenerate segment', () => {
    expect(pointSegmentDistanceSq(1, 2, 0, 0, 0, 0, 4, 0, 0)).toBe(4);
    expect(pointSegmentDistanceSq(-3, 4, 0, 0, 0, 0, 4, 0, 0)).toBe(25);
    expect(pointSegmentDistanceSq(7, 0, 4, 0, 0, 0, 4, 0, 0)).toBe(25);
    expect(pointSegmentDistanceSq(1, 1, 1, 2, 2, 2, 2, 2, 2)).toBe(3);
  });
});

describe('PolylineDistanceIndex', () => {
  it('handles a single point and a closing segment', () => {
    expect(new PolylineDistanceIndex(new Float64Array([1, 1, 1])).distance(1, 1, 4)).toBe(3);
    const square = new Float64Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]);
    expect(new PolylineDistanceIndex(square, false).distance(-0.5, 0.5, 0)).toBeCloseTo(Math.hypot(0.5, 0.5), 14);
    expect(new PolylineDistanceIndex(square, true).distance(-0.5, 0.5, 0)).toBe(0.5);
    expect(() => new PolylineDistanceIndex(new Float64Array(0))).toThrow();
  });

  it('agrees with the brute-force oracle on random data, open and closed', () => {
    for (const [seed, closed] of [
      [1, false],
      [2, true],
    ] as const) {
      const polyline = randomWalk(seed, 3000, 0.01);
      // Queries near the walk, far from it, and on its own vertices.
      const near = randomWalk(seed + 10, 1000, 0.01);
      const far = randomPoints(seed + 20, 300, 10);
      const queries = new Float64Array([...near, ...far, ...polyline.subarray(0, 600)]);
      const fast = distancesToPolyline(queries, polyline, closed);
      const slow = bruteForce(queries, polyline, closed);
      for (let i = 0; i < fast.length; i++) expect(fast[i]).toBeCloseTo(slow[i], 14);
    }
    const scattered = randomPoints(3, 500, 1);
    const queries = randomPoints(4, 500, 2);
    const fast = distancesToPolyline(queries, scattered);
    const slow = bruteForce(queries, scattered, false);
    for (let i = 0; i < fast.length; i++) expect(fast[i]).toBeCloseTo(slow[i], 14);
  });

  it('answers 10k × 10k well below brute-force time', () => {
    const polyline = randomWalk(5, 10_000, 0.002);
    const queries = randomWalk(6, 10_000, 0.002);
    const start = performance.now();
    const d = distancesToPolyline(queries, polyline);
    const ms = performance.now() - start;
    expect(d.length).toBe(10_000);
    // Brute force is 10⁸ segment tests (about a second); the index needs a few tens of milliseconds.
    expect(ms).toBeLessThan(1000);
    // Spot-check against the oracle.
    const sample = queries.subarray(0, 300);
    const slow = bruteForce(sample, polyline, false);
    for (let i = 0; i < 100; i++) expect(d[i]).toBeCloseTo(slow[i], 14);
  });
});
