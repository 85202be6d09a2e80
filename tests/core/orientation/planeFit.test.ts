import { describe, expect, it } from 'vitest';
import { createRandom } from '../../../src/core/math/random';
import {
  fitPlane,
  orientationOfNormal,
  symmetricEigen3,
  Y_UP_AXES,
  Z_UP_AXES,
} from '../../../src/core/orientation/planeFit';

const rad = (deg: number) => (deg * Math.PI) / 180;
/** |a − b| on the circle, degrees. */
const azimuthDifference = (a: number, b: number) => Math.abs(((a - b + 540) % 360) - 180);

/** Upward unit normal of a plane dipping `dip` towards `dipDirection`, in east-north-up components. */
function enuNormal(dip: number, dipDirection: number): [number, number, number] {
  return [
    Math.sin(rad(dip)) * Math.sin(rad(dipDirection)),
    Math.sin(rad(dip)) * Math.cos(rad(dipDirection)),
    Math.cos(rad(dip)),
  ];
}

/** A wavy trace on the plane through `origin` with normal `n` (an arc: not straight), with optional noise. */
function traceOnPlane(
  origin: [number, number, number],
  n: [number, number, number],
  noise = 0,
  seed = 1,
): Float64Array {
  const helper: [number, number, number] = Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
  const u = normalize(cross(n, helper));
  const v = cross(n, u);
  const random = createRandom(seed);
  const count = 200;
  const out = new Float64Array(3 * count);
  for (let i = 0; i < count; i++) {
    const t = i / (count - 1);
    const a = 2 * t - 1;
    const b = 0.4 * Math.sin(3 * a);
    for (let k = 0; k < 3; k++) out[3 * i + k] = origin[k] + a * u[k] + b * v[k] + noise * (random() - 0.5);
  }
  return out;
}

describe('fitPlane', () => {
  for (const [dip, dipDirection] of [
    [60, 98],
    [30, 0],
    [45, 225],
    [89, 310],
    [10, 170],
  ] as const) {
    it(`finds dip ${dip}° towards ${dipDirection}° in Y-up (glTF) and Z-up axes`, () => {
      const [e, nN, u] = enuNormal(dip, dipDirection);
      // glTF: east +X, north −Z, up +Y.
      const yUp = fitPlane(traceOnPlane([0.3, 0.5, 0.2], [e, u, -nN]), Y_UP_AXES);
      expect(yUp.undefinedReason).toBeNull();
      expect(yUp.dip).toBeCloseTo(dip, 6);
      expect(azimuthDifference(yUp.dipDirection, dipDirection)).toBeLessThan(1e-6);
      const zUp = fitPlane(traceOnPlane([1, 2, 3], [e, nN, u]), Z_UP_AXES);
      expect(zUp.dip).toBeCloseTo(dip, 6);
      expect(azimuthDifference(zUp.dipDirection, dipDirection)).toBeLessThan(1e-6);
    });
  }

  it('stays within a degree with millimetre noise on a metre-long trace, and exact at UTM coordinates', () => {
    const n = enuNormal(60, 98);
    const noisy = fitPlane(traceOnPlane([0, 0, 0], n, 0.002, 7), Z_UP_AXES);
    expect(Math.abs(noisy.dip - 60)).toBeLessThan(1);
    expect(Math.abs(noisy.dipDirection - 98)).toBeLessThan(1);
    const far = fitPlane(traceOnPlane([500_000, 5_000_000, 300], n), Z_UP_AXES);
    expect(far.dip).toBeCloseTo(60, 5);
    expect(far.dipDirection).toBeCloseTo(98, 5);
  });

  it('refuses a straight trace: it does not pick out one plane', () => {
    const line = new Float64Array(300);
    for (let i = 0; i < 100; i++) line.set([i * 0.01, 0.5 * i * 0.01, 2], 3 * i);
    const fit = fitPlane(line, Z_UP_AXES);
    expect(fit.undefinedReason).toMatch(/nearly straight/);
    expect(fit.linearity).toBeGreaterThan(0.99);
  });

  it('refuses a trace that lies in the surface it was drawn on', () => {
    // A curvy trace on a flat, vertical face facing east: the fit is the face itself.
    const faceNormal: [number, number, number] = [1, 0, 0];
    const fit = fitPlane(traceOnPlane([0, 0, 0], faceNormal), Z_UP_AXES, { surfaceNormal: faceNormal });
    expect(fit.undefinedReason).toMatch(/surface's own plane/);
    // The same trace against a face at 40° from it is a structure.
    const other = fitPlane(traceOnPlane([0, 0, 0], faceNormal), Z_UP_AXES, {
      surfaceNormal: [Math.cos(rad(40)), Math.sin(rad(40)), 0],
    });
    expect(other.undefinedReason).toBeNull();
    expect(other.dip).toBeCloseTo(90, 6);
  });

  it('refuses fewer than three points and non-finite coordinates', () => {
    expect(() => fitPlane([0, 0, 0, 1, 1, 1], Z_UP_AXES)).toThrow(/at least 3 points/);
    expect(() => fitPlane([0, 0, 0, 1, 1, 1, Number.NaN, 0, 0], Z_UP_AXES)).toThrow(/point 2 is not finite/);
  });
});

describe('orientationOfNormal and the eigen solver', () => {
  it('a horizontal plane dips 0°; a normal pointing down is turned up', () => {
    expect(orientationOfNormal([0, 0, 1], Z_UP_AXES)).toEqual({ dip: 0, dipDirection: 0 });
    const down = orientationOfNormal([-0.5, 0, -Math.sqrt(0.75)], Z_UP_AXES);
    expect(down.dip).toBeCloseTo(30, 9);
    expect(down.dipDirection).toBeCloseTo(90, 9);
  });

  it('diagonalizes a symmetric matrix: A v = λ v, values descending', () => {
    const m = [4, 1, -2, 3, 0.5, 1] as const;
    const { values, vectors } = symmetricEigen3(m);
    expect(values[0]).toBeGreaterThanOrEqual(values[1]);
    expect(values[1]).toBeGreaterThanOrEqual(values[2]);
    const A = [
      [4, 1, -2],
      [1, 3, 0.5],
      [-2, 0.5, 1],
    ];
    vectors.forEach((v, i) => {
      for (let r = 0; r < 3; r++) {
        const av = A[r][0] * v[0] + A[r][1] * v[1] + A[r][2] * v[2];
        expect(av).toBeCloseTo(values[i] * v[r], 10);
      }
    });
  });
});

function cross(a: number[], b: number[]): [number, number, number] {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}
function normalize(v: number[]): [number, number, number] {
  const l = Math.hypot(v[0], v[1], v[2]);
  return [v[0] / l, v[1] / l, v[2] / l];
}
