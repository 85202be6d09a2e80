import { describe, expect, it } from 'vitest';
import { evaluateSpan, sampleCatmullRom, spanWeights } from '../../../src/core/vectorize/catmullRom';
import { chaikin } from '../../../src/core/vectorize/chaikin';
import type { CatmullRomKind } from '../../../src/core/vectorize/options';

const kinds: CatmullRomKind[] = ['centripetal', 'uniform', 'chordal'];
const zigzag = Float64Array.from([0, 0, 0, 1, 0.2, 0, 2, -0.1, 0.3, 3.5, 0.4, 0.1, 4, 2, 0]);

describe('Catmull-Rom', () => {
  for (const kind of kinds) {
    it(`${kind}: passes through every key, open and closed`, () => {
      for (const closed of [false, true]) {
        const curve = sampleCatmullRom(zigzag, 3, closed, kind, 3);
        const count = zigzag.length / 3;
        const spans = closed ? count : count - 1;
        expect(curve.length / 3).toBe(spans * 4 + 1);
        for (let k = 0; k < count; k++) {
          expect(Array.from(curve.subarray(k * 12, k * 12 + 3))).toEqual(Array.from(zigzag.subarray(k * 3, k * 3 + 3)));
        }
        const lastExpected = closed ? zigzag.subarray(0, 3) : zigzag.subarray(zigzag.length - 3);
        expect(Array.from(curve.subarray(curve.length - 3))).toEqual(Array.from(lastExpected));
      }
    });

    it(`${kind}: weights sum to 1 and reproduce straight lines exactly`, () => {
      const line = Float64Array.from([0, 0, 0, 1, 1, 1, 3, 3, 3, 3.5, 3.5, 3.5]);
      const keys = new Int32Array(4);
      const w = new Float64Array(4);
      const out = new Float64Array(3);
      for (let s = 0; s < 3; s++) {
        for (const u of [0, 0.25, 0.5, 0.9, 1]) {
          spanWeights(line, 3, 4, false, kind === 'uniform' ? 0 : kind === 'chordal' ? 1 : 0.5, s, u, keys, w);
          expect(w[0] + w[1] + w[2] + w[3]).toBeCloseTo(1, 12);
          evaluateSpan(line, 3, 4, false, 0.5, s, u, out, 0);
          expect(out[0]).toBeCloseTo(out[1], 12);
          expect(out[1]).toBeCloseTo(out[2], 12);
        }
      }
    });
  }

  it('uniform Catmull-Rom matches the textbook matrix form at mid-span', () => {
    const p = Float64Array.from([0, 0, 0, 1, 2, 0, 3, 3, 0, 4, 0, 0]);
    const out = new Float64Array(3);
    evaluateSpan(p, 3, 4, false, 0, 1, 0.5, out, 0);
    // 0.5·(2P1 + (−P0 + P2)u + (2P0 − 5P1 + 4P2 − P3)u² + (−P0 + 3P1 − 3P2 + P3)u³) at u = ½
    const expected = (i: number) =>
      0.5 *
      (2 * p[3 + i] +
        (-p[i] + p[6 + i]) * 0.5 +
        (2 * p[i] - 5 * p[3 + i] + 4 * p[6 + i] - p[9 + i]) * 0.25 +
        (-p[i] + 3 * p[3 + i] - 3 * p[6 + i] + p[9 + i]) * 0.125);
    expect(out[0]).toBeCloseTo(expected(0), 12);
    expect(out[1]).toBeCloseTo(expected(1), 12);
  });

  it('centripetal has no cusp where uniform loops (Yuksel et al.: close keys with a sharp turn)', () => {
    const keys = Float64Array.from([0, 0, 0, 1, 0, 0, 1.05, 0.02, 0, 0, 1, 0]);
    const loops = (kind: CatmullRomKind) => {
      const c = sampleCatmullRom(keys, 3, false, kind, 40);
      // x must not overshoot beyond the keys' range on the short middle span for a cusp-free curve
      let maxX = -Infinity;
      for (let i = 0; i < c.length / 3; i++) maxX = Math.max(maxX, c[i * 3]);
      return maxX;
    };
    expect(loops('centripetal')).toBeLessThan(1.1);
    expect(loops('uniform')).toBeGreaterThan(loops('centripetal'));
  });
});

describe('Chaikin', () => {
  it('one round cuts every corner at ¼ and ¾ and keeps open ends', () => {
    const square = Float64Array.from([0, 0, 0, 4, 0, 0, 4, 4, 0]);
    expect(Array.from(chaikin(square, false, 1))).toEqual([0, 0, 0, 3, 0, 0, 4, 1, 0, 4, 4, 0]);
  });

  it('closed polygons stay closed, repeat the first point, and shrink inside the keys', () => {
    const square = Float64Array.from([0, 0, 0, 4, 0, 0, 4, 4, 0, 0, 4, 0]);
    const c = chaikin(square, true, 3);
    const n = c.length / 3;
    expect(n).toBe(4 * 8 + 1);
    expect(Array.from(c.subarray(0, 3))).toEqual(Array.from(c.subarray(c.length - 3)));
    for (let i = 0; i < n; i++) {
      expect(c[i * 3]).toBeGreaterThanOrEqual(0);
      expect(c[i * 3]).toBeLessThanOrEqual(4);
      // Corners are cut: no point near a square corner.
      const corner = Math.min(Math.hypot(c[i * 3] - 4, c[i * 3 + 1] - 4), Math.hypot(c[i * 3], c[i * 3 + 1]));
      expect(corner).toBeGreaterThan(0.5);
    }
  });
});
