import { describe, expect, it } from 'vitest';
import { curveToFreehandOnSurface, deviationStats, freehandOnSurface } from '../../../src/core/metrics';
import { SphereSurface } from '../../../src/core/surface/analyticSurfaces';

/** Points on the unit sphere's equator at the given longitudes (degrees), xyz stride 3. */
function equator(...degrees: number[]): Float64Array {
  const out = new Float64Array(degrees.length * 3);
  degrees.forEach((d, i) => {
    out[i * 3] = Math.cos((d * Math.PI) / 180);
    out[i * 3 + 1] = Math.sin((d * Math.PI) / 180);
  });
  return out;
}

describe('curve → freehand as laid on the surface', () => {
  // Samples 60° apart on the unit sphere's equator, rays towards the centre: each chord passes
  // 1 − cos 30° inside the sphere at its middle; laid on the surface, it is the equator's arc (in steps of
  // at most 2°, whose own chords sag by 1 − cos 1°).
  const sphere = new SphereSurface({ center: [0, 0, 0], radius: 1 });
  const points = equator(0, 60, 120);
  const freehand = { points, rayDirections: points.map((v) => -v) };
  const curve = equator(...Array.from({ length: 121 }, (_, i) => i)); // the equator, every degree

  it('lays every chord along the surface', () => {
    const laid = freehandOnSurface(freehand, sphere, false, 2 * Math.sqrt(3));
    expect(laid.length / 3).toBeGreaterThan(60);
    for (let i = 0; i < laid.length; i += 3) {
      expect(Math.hypot(laid[i], laid[i + 1], laid[i + 2])).toBeCloseTo(1, 12);
      expect(laid[i + 2]).toBeCloseTo(0, 12);
    }
  });

  it('does not charge a curve on the surface with the chords’ sag', () => {
    const D = 2 * Math.sqrt(3); // the sphere's bounding-box diagonal
    const straight = deviationStats(curve, points, D);
    const onSurface = curveToFreehandOnSurface(curve, freehand, sphere, false, D);
    expect(straight.max).toBeCloseTo(1 - Math.cos(Math.PI / 6), 12); // the curve's vertex at 30° (and 90°)
    expect(onSurface.max).toBeLessThanOrEqual(1 - Math.cos(Math.PI / 180) + 1e-12);
    expect(onSurface.maxPctD).toBeCloseTo((onSurface.max / D) * 100, 12);
  });

  it('closes a closed stroke along the surface', () => {
    // Three samples 120° apart around the equator, closed: the laid loop is the whole equator.
    const loop = equator(0, 120, 240);
    const around = equator(...Array.from({ length: 360 }, (_, i) => i));
    const closed = curveToFreehandOnSurface(around, { points: loop, rayDirections: null }, sphere, true, 1);
    expect(closed.max).toBeLessThanOrEqual(1 - Math.cos(Math.PI / 180) + 1e-12);
    // Open, the arc back from 240° to 0° is missing: the curve's vertex at 300° is far from the stroke.
    const open = curveToFreehandOnSurface(around, { points: loop, rayDirections: null }, sphere, false, 1);
    expect(open.max).toBeGreaterThan(0.4);
  });
});
