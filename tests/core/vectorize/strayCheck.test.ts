import { describe, expect, it } from 'vitest';
import { SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import { keyVertices, strayedSpans, strayTarget, worstStray } from '../../../src/core/vectorize/strayCheck';
import type { StrokeInput } from '../../../src/core/vectorize/types';

function polyline(...xy: number[]): Float64Array {
  const out = new Float64Array((xy.length / 2) * 3);
  for (let i = 0; i < xy.length / 2; i++) {
    out[i * 3] = xy[i * 2];
    out[i * 3 + 1] = xy[i * 2 + 1];
  }
  return out;
}

describe('strayedSpans', () => {
  // Samples 0..10 along x; keys at samples 0, 5 and 10; the laid curve follows the stroke except for one
  // vertex of the second span, 0.3 to its side.
  const samples = polyline(0, 0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 6, 0, 7, 0, 8, 0, 9, 0, 10, 0);
  const curve = polyline(0, 0, 2.5, 0.1, 5, 0, 6, 0.05, 7.5, 0.3, 9, 0, 10, 0);
  const keyVertex = Int32Array.from([0, 2, 6]);
  const keySample = Int32Array.from([0, 5, 10]);

  it('finds the span whose vertex stands beyond the bound, with its distance and nearest segment', () => {
    const strays = strayedSpans(curve, keyVertex, keySample, samples, false, 0.2);
    expect(strays).toHaveLength(1);
    const [s] = strays;
    expect(s.span).toBe(1);
    expect(s.distance).toBeCloseTo(0.3, 12);
    expect([s.x, s.y, s.z]).toEqual([7.5, 0.3, 0]);
    expect(s.segment).toBe(7);
    expect(s.sample).toBe(7);
    expect(worstStray(strays)).toBe(s.distance);
  });

  it('finds none when every vertex is within the bound', () => {
    expect(strayedSpans(curve, keyVertex, keySample, samples, false, 0.31)).toEqual([]);
    expect(worstStray([])).toBe(0);
  });

  it('measures a vertex against its own span’s samples, not the stroke elsewhere', () => {
    // A stroke that comes back over itself: the second span's vertex is near the first leg only.
    const back = polyline(0, 0, 2.5, 0, 5, 0, 7.5, 0, 10, 0, 10, 1, 7.5, 1, 5, 1, 2.5, 1, 0, 1);
    // Keys at samples 0, 4, 5 and 9; the last span's middle vertex lies on the first leg, 0.98 from its own.
    const laid = polyline(0, 0, 5, 0.01, 10, 0, 10, 1, 2.5, 0.02, 0, 1);
    const strays = strayedSpans(laid, Int32Array.from([0, 2, 3, 5]), Int32Array.from([0, 4, 5, 9]), back, false, 0.2);
    expect(strays.map((s) => s.span)).toEqual([2]);
    expect(strays[0].distance).toBeCloseTo(0.98, 12);
  });

  it('wraps a closed loop’s span across its first sample', () => {
    // The unit square's corners and midpoints, counter-clockwise from (0, 0); keys at samples 2, 5 and 7.
    const square = polyline(0, 0, 0.5, 0, 1, 0, 1, 0.5, 1, 1, 0.5, 1, 0, 1, 0, 0.5);
    // Last span: from the key at sample 7 (0, 0.5) across sample 0 to the key at sample 2, bulging below y = 0.
    const loop = polyline(1, 0, 1, 1, 0.5, 1, 0, 0.5, 0.5, -0.4, 1, 0);
    const strays = strayedSpans(loop, Int32Array.from([0, 2, 3]), Int32Array.from([2, 5, 7]), square, true, 0.2);
    expect(strays.map((s) => s.span)).toEqual([2]);
    expect(strays[0].distance).toBeCloseTo(0.4, 12);
    expect([0, 1]).toContain(strays[0].segment); // both segments meet under the vertex
  });
});

describe('keyVertices', () => {
  it('reads every perKey-th smoothed point’s vertex', () => {
    expect(Array.from(keyVertices(Int32Array.from([0, 3, 5, 9, 12]), 2, 3))).toEqual([0, 5, 12]);
  });
});

describe('strayTarget', () => {
  it('puts the key on the stroke’s chord as laid onto the surface, not under it', () => {
    // Two samples on the unit sphere's equator 60° apart: their chord passes 1 − cos 30° ≈ 0.13 inside.
    const sphere = new SphereSurface({ center: [0, 0, 0], radius: 1 });
    const b = (60 * Math.PI) / 180;
    const points = Float64Array.from([1, 0, 0, Math.cos(b), Math.sin(b), 0]);
    const input: StrokeInput = { points, rayDirections: points.map((v) => -v), normals: null };
    // The curve strayed at latitude 10°, longitude 30°.
    const lat = (10 * Math.PI) / 180;
    const lon = (30 * Math.PI) / 180;
    const stray = {
      span: 0,
      segment: 0,
      sample: 0,
      x: Math.cos(lat) * Math.cos(lon),
      y: Math.cos(lat) * Math.sin(lon),
      z: Math.sin(lat),
      distance: 0.2,
    };
    const out = new Float64Array(3);
    strayTarget(stray, input, sphere, 0.01, out);
    expect(Math.hypot(out[0], out[1], out[2])).toBeCloseTo(1, 9); // on the sphere
    expect(Math.abs(out[2])).toBeLessThan(1e-9); // on the equator's arc between the samples
    const at = (Math.atan2(out[1], out[0]) * 180) / Math.PI;
    expect(Math.abs(at - 30)).toBeLessThanOrEqual(1); // the arc's vertex nearest to the stray (2° steps)
  });
});
