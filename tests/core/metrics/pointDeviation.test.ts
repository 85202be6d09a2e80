import { describe, expect, it } from 'vitest';
import { curveToFreehandOnSurface, freehandOnSurface } from '../../../src/core/metrics';
import {
  curvePointDistances,
  distanceRange,
  distancesToFreehandOnSurface,
} from '../../../src/core/metrics/pointDeviation';
import { PlaneSurface, SphereSurface } from '../../../src/core/surface/analyticSurfaces';

const flat = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });
const down = (n: number) => new Float64Array(n * 3).map((_, i) => (i % 3 === 2 ? -1 : 0));

describe('per-vertex distance from the freehand stroke on the surface', () => {
  it('is each vertex’s offset from a straight stroke on a plane, exactly', () => {
    // The stroke runs along x from 0 to 1 on z = 0; the curve's vertices stand off it by known amounts.
    const stroke = new Float64Array([0, 0, 0, 0.5, 0, 0, 1, 0, 0]);
    const curve = new Float64Array([0, 0.01, 0, 0.25, -0.02, 0, 0.5, 0, 0, 0.75, 0.03, 0, 1.2, 0, 0]);
    const d = distancesToFreehandOnSurface(curve, { points: stroke, rayDirections: down(3) }, flat, false, 2);
    expect([...d]).toHaveLength(5);
    expect(d[0]).toBeCloseTo(0.01, 12);
    expect(d[1]).toBeCloseTo(0.02, 12);
    expect(d[2]).toBeCloseTo(0, 12);
    expect(d[3]).toBeCloseTo(0.03, 12);
    // Beyond the stroke's end: the distance to its last point.
    expect(d[4]).toBeCloseTo(0.2, 12);
  });

  it('measures a closed outline to its closing segment too', () => {
    const square = new Float64Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]);
    // A vertex just inside the closing side (x = 0, from (0, 1) back to (0, 0)).
    const curve = new Float64Array([0.05, 0.5, 0]);
    const freehand = { points: square, rayDirections: down(4) };
    expect(distancesToFreehandOnSurface(curve, freehand, flat, true, 1.5)[0]).toBeCloseTo(0.05, 12);
    // Open, the nearest part of the stroke is the side x = 1 … y = 1 corner: farther.
    expect(distancesToFreehandOnSurface(curve, freehand, flat, false, 1.5)[0]).toBeCloseTo(0.5, 12);
  });

  it('agrees vertex by vertex with the metrics’ on-surface deviation (its mean and max)', () => {
    const sphere = new SphereSurface({ center: [0, 0, 0], radius: 1 });
    const at = (deg: number[]) =>
      new Float64Array(deg.flatMap((a) => [Math.cos((a * Math.PI) / 180), Math.sin((a * Math.PI) / 180), 0]));
    const points = at([0, 60, 120]);
    const freehand = { points, rayDirections: points.map((v) => -v) };
    // A curve a little above the equator (latitude 1°), on the sphere.
    const lat = Math.PI / 180;
    const curve = at(Array.from({ length: 25 }, (_, i) => i * 5)).map((v, i) =>
      i % 3 === 2 ? Math.sin(lat) : v * Math.cos(lat),
    );
    const D = 2 * Math.sqrt(3);
    const distances = curvePointDistances(curve, freehandOnSurface(freehand, sphere, false, D));
    const stats = curveToFreehandOnSurface(curve, freehand, sphere, false, D);
    const range = distanceRange(distances);
    expect(range.max).toBeCloseTo(stats.max, 12);
    expect(range.mean).toBeCloseTo(stats.mean, 12);
    // Every vertex is about 1° of arc (2 sin 0.5°) from the equator's laid arcs.
    expect(range.min).toBeCloseTo(2 * Math.sin(lat / 2), 3);
  });
});

describe('distanceRange', () => {
  it('gives min, max and mean, and zeros for no distances', () => {
    expect(distanceRange([3, 1, 2])).toEqual({ min: 1, max: 3, mean: 2 });
    expect(distanceRange(new Float64Array(0))).toEqual({ min: 0, max: 0, mean: 0 });
  });
});
