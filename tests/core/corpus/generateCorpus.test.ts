import { describe, expect, it } from 'vitest';
import {
  CLOSED_FRACTION,
  generateCorpus,
  generateStroke,
  polylineLength,
  type SimulatedStroke,
  TRUTH_LENGTH_MAX_FRACTION,
  TRUTH_LENGTH_MIN_FRACTION,
} from '../../../src/core/corpus/generateCorpus';
import {
  DRIFT_RMS_FRACTION,
  MINIMUM_JERK_PEAK_RATIO,
  minimumJerkProgress,
  NOISE_SIGMA_FRACTION,
  SAMPLE_RATE_HZ,
  TREMOR_AMPLITUDE_MAX_FRACTION,
  TREMOR_AMPLITUDE_MIN_FRACTION,
} from '../../../src/core/corpus/handModel';
import { boundsDiagonal } from '../../../src/core/model/inspectMesh';
import { PlaneSurface, SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import type { StrokeInput } from '../../../src/core/vectorize/types';

// The study rock's footprint as a flat rectangle in z = 0, and a sphere off the origin.
const plane = new PlaneSurface({
  point: [0, 0, 0],
  normal: [0, 0, 1],
  rectangle: { uAxis: [1, 0, 0], halfU: 1, halfV: 0.58 },
});
const planeBounds = plane.bounds()!;
const planeD = boundsDiagonal(planeBounds);
const sphere = new SphereSurface({ center: [0.3, -0.2, 1], radius: 0.5 });
const sphereBounds = sphere.bounds();
const sphereD = boundsDiagonal(sphereBounds);

const planeCorpus = generateCorpus({ seed: 7, surface: plane, bounds: planeBounds, modelDiagonal: planeD, count: 200 });
const sphereCorpus = generateCorpus({
  seed: 11,
  surface: sphere,
  bounds: sphereBounds,
  modelDiagonal: sphereD,
  count: 200,
});

function rmsDifference(strokes: SimulatedStroke[], a: (s: SimulatedStroke) => Float64Array, b: typeof a): number {
  let sum = 0;
  let n = 0;
  for (const s of strokes) {
    const p = a(s);
    const q = b(s);
    for (let i = 0; i < p.length; i += 3) {
      sum += (p[i] - q[i]) ** 2 + (p[i + 1] - q[i + 1]) ** 2 + (p[i + 2] - q[i + 2]) ** 2;
      n++;
    }
  }
  return Math.sqrt(sum / n);
}

describe('generateCorpus', () => {
  it('is deterministic for a seed, and stroke i does not depend on the count', () => {
    const options = { seed: 7, surface: plane, bounds: planeBounds, modelDiagonal: planeD, count: 5 };
    const again = generateCorpus(options);
    expect(again).toEqual(planeCorpus.slice(0, 5));
    expect(generateStroke(options, 3)).toEqual(planeCorpus[3]);
    const other = generateCorpus({ ...options, seed: 8 });
    expect(other[0].truth).not.toEqual(again[0].truth);
    expect(again.map((s) => s.id)).toEqual(['sim-0000', 'sim-0001', 'sim-0002', 'sim-0003', 'sim-0004']);
  });

  it('splits about 60/40 into open fault lines and closed outlines', () => {
    for (const corpus of [planeCorpus, sphereCorpus]) {
      const closed = corpus.filter((s) => s.closed).length / corpus.length;
      expect(Math.abs(closed - CLOSED_FRACTION)).toBeLessThan(0.1);
    }
  });

  it('draws truth curves 15–60% of D long, closed ones back to their start', () => {
    for (const [corpus, D] of [
      [planeCorpus, planeD],
      [sphereCorpus, sphereD],
    ] as const) {
      for (const s of corpus) {
        // The samples are chords of the truth polyline: a hair shorter than it.
        const length = polylineLength(s.truth, false) / D;
        expect(length).toBeGreaterThan(TRUTH_LENGTH_MIN_FRACTION * 0.98);
        expect(length).toBeLessThanOrEqual(TRUTH_LENGTH_MAX_FRACTION * 1.001);
        const n = s.timesMs.length;
        const gap = (p: Float64Array) => Math.hypot(p[0] - p[3 * n - 3], p[1] - p[3 * n - 2], p[2] - p[3 * n - 1]) / D;
        if (s.closed) {
          expect(gap(s.truth)).toBeLessThan(1e-12);
          // Within the vectorizer's default closing distance (2% of D).
          expect(gap(s.freehand.points)).toBeLessThan(0.02);
        }
      }
    }
  });

  it('samples at 60 Hz with a slow–fast–slow hand', () => {
    expect(minimumJerkProgress(0)).toBe(0);
    expect(minimumJerkProgress(0.5)).toBe(0.5);
    expect(minimumJerkProgress(1)).toBe(1);
    for (const s of planeCorpus) {
      const n = s.timesMs.length;
      expect(s.truth.length).toBe(3 * n);
      expect(s.intended.length).toBe(3 * n);
      expect(s.freehand.points.length).toBe(3 * n);
      expect(s.freehand.normals.length).toBe(3 * n);
      expect(s.freehand.rayDirections.length).toBe(3 * n);
      expect(s.timesMs[0]).toBe(0);
      let worst = 0;
      for (let i = 1; i < n; i++)
        worst = Math.max(worst, Math.abs(s.timesMs[i] - s.timesMs[i - 1] - 1000 / SAMPLE_RATE_HZ));
      expect(worst).toBeLessThan(1e-9);
    }
    // Truth steps: short at both ends, longest in the middle.
    const s = planeCorpus.find((x) => x.timesMs.length > 100)!;
    const step = (i: number) =>
      Math.hypot(s.truth[3 * i + 3] - s.truth[3 * i], s.truth[3 * i + 4] - s.truth[3 * i + 1]);
    const n = s.timesMs.length;
    const mid = step(Math.floor(n / 2));
    expect(step(0)).toBeLessThan(0.01 * mid);
    expect(step(n - 2)).toBeLessThan(0.01 * mid);
    // Mean speed within 0.2–0.6 m/s scaled by D / 2.36 m; the peak is 1.875 × the mean (minimum jerk).
    const peak = (mid * SAMPLE_RATE_HZ * 2.36) / planeD;
    expect(peak / MINIMUM_JERK_PEAK_RATIO).toBeGreaterThan(0.19);
    expect(peak / MINIMUM_JERK_PEAK_RATIO).toBeLessThan(0.61);
  });

  it('puts every point on the surface, with surface normals and inward rays', () => {
    let offPlane = 0;
    let outside = 0;
    let wrongRay = 0;
    for (const s of planeCorpus) {
      for (const p of [s.truth, s.intended, s.freehand.points]) {
        for (let i = 0; i < p.length; i += 3) {
          offPlane = Math.max(offPlane, Math.abs(p[i + 2]));
          if (Math.abs(p[i]) > 1 || Math.abs(p[i + 1]) > 0.58) outside++;
        }
      }
      const r = s.freehand.rayDirections;
      for (let i = 0; i < r.length; i += 3) if (r[i] !== 0 || r[i + 1] !== 0 || r[i + 2] !== -1) wrongRay++;
    }
    expect([offPlane, outside, wrongRay]).toEqual([0, 0, 0]);

    let radiusError = 0;
    let normalError = 0;
    let rayError = 0;
    for (const s of sphereCorpus) {
      for (const p of [s.truth, s.intended, s.freehand.points]) {
        for (let i = 0; i < p.length; i += 3) {
          radiusError = Math.max(radiusError, Math.abs(Math.hypot(p[i] - 0.3, p[i + 1] + 0.2, p[i + 2] - 1) - 0.5));
        }
      }
      const { points, normals, rayDirections } = s.freehand;
      const t = s.truth;
      for (let i = 0; i < points.length; i += 3) {
        normalError = Math.max(
          normalError,
          Math.hypot(
            0.3 + 0.5 * normals[i] - points[i],
            -0.2 + 0.5 * normals[i + 1] - points[i + 1],
            1 + 0.5 * normals[i + 2] - points[i + 2],
          ),
        );
        // The ray is the negated normal at the truth point.
        rayError = Math.max(
          rayError,
          Math.hypot(
            0.3 - 0.5 * rayDirections[i] - t[i],
            -0.2 - 0.5 * rayDirections[i + 1] - t[i + 1],
            1 - 0.5 * rayDirections[i + 2] - t[i + 2],
          ),
        );
      }
    }
    expect(radiusError).toBeLessThan(1e-12);
    expect(normalError).toBeLessThan(1e-12);
    expect(rayError).toBeLessThan(1e-12);
    // The freehand stroke is what the vectorizer takes.
    const input: StrokeInput = planeCorpus[0].freehand;
    expect(input.points.length).toBeGreaterThan(0);
  });

  it('perturbs by the documented noise levels', () => {
    // On the plane z = 0 projection drops the z part: in-plane RMS is √(2/3) of the 3D drift RMS.
    const drift =
      rmsDifference(
        planeCorpus,
        (s) => s.intended,
        (s) => s.truth,
      ) / planeD;
    expect(drift / (DRIFT_RMS_FRACTION * Math.sqrt(2 / 3))).toBeGreaterThan(0.85);
    expect(drift / (DRIFT_RMS_FRACTION * Math.sqrt(2 / 3))).toBeLessThan(1.15);
    // Tremor (sinusoid of peak A per axis, A uniform in [a, b]: E[A²/2] = (a² + ab + b²)/6) plus white noise.
    const a = TREMOR_AMPLITUDE_MIN_FRACTION;
    const b = TREMOR_AMPLITUDE_MAX_FRACTION;
    const perAxis = (a * a + a * b + b * b) / 6 + NOISE_SIGMA_FRACTION ** 2;
    const expected = Math.sqrt(2 * perAxis);
    const measured =
      rmsDifference(
        planeCorpus,
        (s) => s.freehand.points,
        (s) => s.intended,
      ) / planeD;
    expect(measured / expected).toBeGreaterThan(0.95);
    expect(measured / expected).toBeLessThan(1.05);
    // On the sphere the tangential share is about the same (2 of 3 axes on average).
    const sphereMeasured =
      rmsDifference(
        sphereCorpus,
        (s) => s.freehand.points,
        (s) => s.intended,
      ) / sphereD;
    expect(sphereMeasured / expected).toBeGreaterThan(0.9);
    expect(sphereMeasured / expected).toBeLessThan(1.1);
    const sphereDrift =
      rmsDifference(
        sphereCorpus,
        (s) => s.intended,
        (s) => s.truth,
      ) / sphereD;
    expect(sphereDrift / (DRIFT_RMS_FRACTION * Math.sqrt(2 / 3))).toBeGreaterThan(0.85);
    expect(sphereDrift / (DRIFT_RMS_FRACTION * Math.sqrt(2 / 3))).toBeLessThan(1.15);
  });

  it('gives up with an error on a surface that cannot carry strokes', () => {
    // A 3 × 3 cm tile of a model whose diagonal says 1 m: no 15 cm line or loop fits on it.
    const tile = new PlaneSurface({
      point: [0, 0, 0],
      normal: [0, 0, 1],
      rectangle: { uAxis: [1, 0, 0], halfU: 0.015, halfV: 0.015 },
    });
    const options = { seed: 1, surface: tile, bounds: tile.bounds()!, modelDiagonal: 1, count: 1 };
    expect(() => generateStroke(options, 0)).toThrow(/could not fit/);
    expect(() => generateStroke({ ...options, closedFraction: 1 }, 0)).toThrow(/could not fit/);
  });
});
