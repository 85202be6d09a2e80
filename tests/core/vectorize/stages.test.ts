import { describe, expect, it } from 'vitest';
import { createRandom } from '../../../src/core/math/random';
import { catmullRomAlpha, evaluateSpan, spanCount } from '../../../src/core/vectorize/catmullRom';
import { BAND, bandSlot, fitKeys, solveEnvelope } from '../../../src/core/vectorize/fitKeys';
import { joinSamples } from '../../../src/core/vectorize/joinSamples';
import { pathWalk } from '../../../src/core/vectorize/pathWalk';
import { segmentDist2, simplify } from '../../../src/core/vectorize/simplify';

function polyline(...xy: number[]): Float64Array {
  const out = new Float64Array((xy.length / 2) * 3);
  for (let i = 0; i < xy.length / 2; i++) {
    out[i * 3] = xy[i * 2];
    out[i * 3 + 1] = xy[i * 2 + 1];
  }
  return out;
}

/** Distance from point i of `p` to the polyline `poly` (brute force). */
function distanceToPolyline(p: Float64Array, i: number, poly: Float64Array, closed = false): number {
  const pair = new Float64Array(9);
  pair.set(p.subarray(i * 3, i * 3 + 3));
  let best = Infinity;
  const n = poly.length / 3;
  for (let j = 0; j < (closed ? n : n - 1); j++) {
    pair.set(poly.subarray(j * 3, j * 3 + 3), 3);
    pair.set(poly.subarray(((j + 1) % n) * 3, ((j + 1) % n) * 3 + 3), 6);
    best = Math.min(best, segmentDist2(pair, 0, 1, 2));
  }
  return Math.sqrt(best);
}

/** A wobbly noisy stroke in the xy plane: `turns` of a circle (closed when 1) or an S-curve. */
function noisyStroke(seed: number, n: number, closed: boolean, noise: number): Float64Array {
  const random = createRandom(seed);
  const out = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) {
    const s = i / (closed ? n : n - 1);
    const x = closed ? Math.cos(2 * Math.PI * s) : s * 4;
    const y = closed ? Math.sin(2 * Math.PI * s) : Math.sin(s * 5);
    out[i * 3] = x + (random() - 0.5) * 2 * noise;
    out[i * 3 + 1] = y + (random() - 0.5) * 2 * noise;
  }
  return out;
}

describe('joinSamples (a)', () => {
  it('drops repeated points, keeps the last sample, and measures arc length', () => {
    const joined = joinSamples(polyline(0, 0, 0, 0, 1, 0, 1, 0, 1.0000001, 0, 2, 0), 1e-3, 0.01);
    expect(Array.from(joined.sourceIndex)).toEqual([0, 2, 5]);
    expect(Array.from(joined.arcLength)).toEqual([0, 1, 2]);
    expect(joined.closed).toBe(false);
  });

  it('closes a stroke that ends where it started, and not a short scribble', () => {
    const loop = noisyStroke(1, 100, true, 0);
    const joined = joinSamples(loop, 1e-6, 0.1);
    expect(joined.closed).toBe(true);
    expect(joined.length).toBeCloseTo(2 * Math.PI, 2);
    expect(joinSamples(polyline(0, 0, 0.05, 0, 0.05, 0.05, 0, 0.04), 1e-6, 0.1).closed).toBe(false);
    expect(joinSamples(polyline(0, 0, 1, 0, 2, 0, 3, 0), 1e-6, 0.1).closed).toBe(false);
  });
});

describe('pathWalk (b)', () => {
  it('merges collinear segments and keeps the corners of an L', () => {
    const l = polyline(0, 0, 1, 0, 2, 0, 3, 0, 3, 1, 3, 2, 3, 3);
    expect(Array.from(pathWalk(l, false, (10 * Math.PI) / 180, 0))).toEqual([0, 3, 6]);
  });

  it('ignores wiggles shorter than the minimum run', () => {
    const wiggly = polyline(0, 0, 1, 0.01, 2, -0.01, 3, 0.01, 4, 0);
    expect(Array.from(pathWalk(wiggly, false, (5 * Math.PI) / 180, 0.5))).toEqual([0, 4]);
  });
});

describe('simplify (c)', () => {
  it('keeps every stroke point within tolerance of the simplified polyline', () => {
    for (const seed of [1, 2, 3]) {
      const stroke = noisyStroke(seed, 400, false, 0.01);
      const all = Int32Array.from({ length: 400 }, (_, i) => i);
      const tolerance = 0.05;
      const kept = simplify(stroke, false, all, tolerance);
      expect(kept[0]).toBe(0);
      expect(kept[kept.length - 1]).toBe(399);
      expect(kept.length).toBeLessThan(40);
      const simplified = new Float64Array(kept.length * 3);
      kept.forEach((k, i) => {
        simplified.set(stroke.subarray(k * 3, k * 3 + 3), i * 3);
      });
      for (let i = 0; i < 400; i++)
        expect(distanceToPolyline(stroke, i, simplified)).toBeLessThanOrEqual(tolerance + 1e-12);
    }
  });
});

describe('fitKeys (c)', () => {
  for (const closed of [false, true]) {
    it(`${closed ? 'closed' : 'open'}: the curve stays within tolerance of the stroke, the stroke within 2× of the curve, with few keys`, () => {
      for (const seed of [4, 5, 6]) {
        const stroke = joinSamples(noisyStroke(seed, 500, closed, 0.004), 1e-9, closed ? 0.2 : 1e-9);
        expect(stroke.closed).toBe(closed);
        const n = stroke.points.length / 3;
        const tolerance = 0.02;
        const initial = simplify(stroke.points, closed, pathWalk(stroke.points, closed, 0.2, tolerance), tolerance);
        const fitted = fitKeys(stroke, initial, { kind: 'centripetal', tolerance });
        const count = fitted.strokeIndex.length;
        expect(count).toBeLessThan(n / 10);
        // Dense samples of the fitted curve.
        const spans = spanCount(count, closed);
        const dense = new Float64Array((spans * 16 + 1) * 3);
        for (let s = 0; s < spans; s++)
          for (let j = 0; j < 16; j++)
            evaluateSpan(
              fitted.positions,
              3,
              count,
              closed,
              catmullRomAlpha('centripetal'),
              s,
              j / 16,
              dense,
              (s * 16 + j) * 3,
            );
        evaluateSpan(fitted.positions, 3, count, closed, 0.5, spans - 1, 1, dense, spans * 16 * 3);
        // Checked at 8 points per span inside the fitter; at 16 the bound may be exceeded by a hair.
        for (let i = 0; i < n; i++)
          expect(distanceToPolyline(stroke.points, i, dense)).toBeLessThan(2 * tolerance * 1.05);
        for (let i = 0; i < dense.length / 3; i++)
          expect(distanceToPolyline(dense, i, stroke.points, closed)).toBeLessThan(tolerance * 1.05);
      }
    });
  }

  it('follows the local average of a noisy stroke: the curve is closer to the truth than the samples', () => {
    const noise = 0.01;
    const raw = noisyStroke(7, 2000, false, noise);
    const stroke = joinSamples(raw, 1e-9, 1e-9);
    // Above the noise, as the default tolerance is above hand tremor.
    const tolerance = 1.2 * noise;
    const initial = simplify(stroke.points, false, pathWalk(stroke.points, false, 0.2, tolerance), tolerance);
    const fitted = fitKeys(stroke, initial, { kind: 'centripetal', tolerance });
    const count = fitted.strokeIndex.length;
    const truthError = (x: number, y: number) => Math.abs(y - Math.sin((x / 4) * 5));
    let curveError = 0;
    let samples = 0;
    const p = new Float64Array(3);
    for (let s = 0; s < count - 1; s++)
      for (let j = 0; j < 8; j++, samples++) {
        evaluateSpan(fitted.positions, 3, count, false, 0.5, s, j / 8, p, 0);
        curveError += truthError(p[0], p[1]);
      }
    let rawError = 0;
    for (let i = 0; i < 2000; i++) rawError += truthError(raw[i * 3], raw[i * 3 + 1]);
    expect(curveError / samples).toBeLessThan((rawError / 2000) * 0.9);
  });
});

describe("solveEnvelope (the fit's direct solver)", () => {
  /** Dense Gaussian elimination with partial pivoting, one right-hand side: the oracle. */
  function denseSolve(a: number[][], b: number[]): number[] {
    const m = b.length;
    const A = a.map((row, i) => [...row, b[i]]);
    for (let c = 0; c < m; c++) {
      let p = c;
      for (let r = c + 1; r < m; r++) if (Math.abs(A[r][c]) > Math.abs(A[p][c])) p = r;
      [A[c], A[p]] = [A[p], A[c]];
      for (let r = c + 1; r < m; r++) {
        const f = A[r][c] / A[c][c];
        for (let k = c; k <= m; k++) A[r][k] -= f * A[c][k];
      }
    }
    const x = new Array<number>(m).fill(0);
    for (let r = m - 1; r >= 0; r--) {
      let v = A[r][m];
      for (let k = r + 1; k < m; k++) v -= A[r][k] * x[k];
      x[r] = v / A[r][r];
    }
    return x;
  }

  it('solves banded and cyclic-banded normal equations as a dense solver does', () => {
    const random = createRandom(99);
    for (const closed of [false, true]) {
      for (let count = closed ? 3 : 2; count <= 24; count++) {
        // Normal equations as the fitter builds them: weights of four neighbouring keys per sample.
        const band = new Float64Array(count * BAND);
        const dense = Array.from({ length: count }, () => new Array<number>(count).fill(0));
        for (let sample = 0; sample < 6 * count; sample++) {
          const s = Math.floor(random() * count);
          const keys = [s - 1, s, s + 1, s + 2].map((k) =>
            closed ? ((k % count) + count) % count : Math.min(Math.max(k, 0), count - 1),
          );
          const w = keys.map(() => random() - 0.3);
          for (let a = 0; a < 4; a++)
            for (let b = 0; b < 4; b++) {
              band[keys[a] * BAND + bandSlot(keys[a], keys[b], count)] += w[a] * w[b];
              dense[keys[a]][keys[b]] += w[a] * w[b];
            }
        }
        for (let k = 0; k < count; k++) {
          band[k * BAND + 3] += 1e-3;
          dense[k][k] += 1e-3;
        }
        const rhs = Float64Array.from({ length: count * 3 }, () => random() - 0.5);
        const solution = new Float64Array(count * 3);
        expect(solveEnvelope(band, count, rhs, solution), `${closed} ${count}`).toBe(true);
        for (let c = 0; c < 3; c++) {
          const expected = denseSolve(
            dense,
            Array.from({ length: count }, (_, k) => rhs[k * 3 + c]),
          );
          for (let k = 0; k < count; k++) expect(solution[k * 3 + c]).toBeCloseTo(expected[k], 8);
        }
      }
    }
  });

  it('refuses a matrix that is not positive definite', () => {
    const band = new Float64Array(4 * BAND);
    for (let k = 0; k < 4; k++) band[k * BAND + 3] = k === 2 ? -1 : 1;
    const solution = new Float64Array(12).fill(7);
    expect(solveEnvelope(band, 4, new Float64Array(12).fill(1), solution)).toBe(false);
    expect(Array.from(solution)).toEqual(new Array(12).fill(7));
  });
});
