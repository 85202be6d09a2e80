import { describe, expect, it } from 'vitest';
import { coverage, scoreAttempt, trainingResult } from '../../../src/core/study/scores';

const line = (x0: number, x1: number, y: number, n: number): Float64Array => {
  const out = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) out.set([x0 + ((x1 - x0) * i) / (n - 1), y, 0], i * 3);
  return out;
};

describe('study scores against closed-form references', () => {
  it('a parallel line 1 cm away from a 1 m reference: deviation 1 cm, coverage by δ', () => {
    const reference = line(0, 1, 0, 2);
    const attempt = line(0, 1, 0.01, 11);
    const D = 2;
    const score = scoreAttempt(attempt, reference, D, { delta: 0.01 });
    // 1 cm of D = 2 m is 0.5 %.
    expect(score.meanPctD).toBeCloseTo(0.5, 9);
    expect(score.maxPctD).toBeCloseTo(0.5, 9);
    // δ = 2 cm: all covered; δ = 0.5 cm: nothing.
    expect(score.coverage).toBeCloseTo(1, 9);
    expect(scoreAttempt(attempt, reference, D, { delta: 0.0025 }).coverage).toBe(0);
    expect(score.smoothness.meanDeg).toBeCloseTo(0, 9);
    expect(score.pointCount).toBe(11);
  });

  it('an attempt over the first 60 % of the reference covers 60 % of its length', () => {
    const reference = line(0, 1, 0, 5);
    const attempt = line(0, 0.6, 0, 7);
    // Pieces of δ/4 = 1 mm: exact to a piece at the attempt's end (within δ beyond it counts too).
    expect(coverage(reference, attempt, 0.004)).toBeCloseTo(0.604, 3);
  });

  it('a circle of radius 0.1 against a concentric reference of radius 0.11: 1 cm everywhere, closed both', () => {
    const ring = (r: number, n: number) => {
      const out = new Float64Array(n * 3);
      for (let i = 0; i < n; i++)
        out.set([r * Math.cos((2 * Math.PI * i) / n), r * Math.sin((2 * Math.PI * i) / n), 0], i * 3);
      return out;
    };
    const score = scoreAttempt(ring(0.1, 720), ring(0.11, 720), 1, {
      delta: 0.0105,
      referenceClosed: true,
      attemptClosed: true,
    });
    expect(score.meanPctD).toBeCloseTo(1, 2);
    expect(score.maxPctD).toBeCloseTo(1, 2);
    expect(score.coverage).toBeCloseTo(1, 9);
    // 720 vertices round a circle: 0.5° turn at each.
    expect(score.smoothness.meanDeg).toBeCloseTo(0.5, 6);
  });
});

describe('the training task', () => {
  // Ten dots 10 cm apart on a line; the stroke runs through them at 1 m/s (60 Hz).
  const dots = line(0, 0.9, 0, 10);
  const stroke = (xs: number[], dtMs: number) => {
    const points = new Float64Array(xs.length * 3);
    const times = new Float64Array(xs.length);
    xs.forEach((x, i) => {
      points.set([x, 0.002, 0], i * 3);
      times[i] = i * dtMs;
    });
    return { points, times };
  };
  const through = (from: number, to: number, step: number) => {
    const xs: number[] = [];
    for (let x = from; step > 0 ? x <= to + 1e-12 : x >= to - 1e-12; x += step) xs.push(x);
    return xs;
  };

  it('is done when one stroke passes the dots in order within the time limit', () => {
    const { points, times } = stroke(through(-0.05, 0.95, 0.01), 10);
    const result = trainingResult(points, times, dots, 0.005, 20_000);
    expect(result).toEqual({ done: true, reached: 10, durationMs: 1000, reason: null });
  });

  it('asks again when it took too long, and says by how much', () => {
    const { points, times } = stroke(through(-0.05, 0.95, 0.01), 10);
    const result = trainingResult(points, times, dots, 0.005, 500);
    expect(result.done).toBe(false);
    expect(result.reason).toBe('it took 1.0 s, over the 0.5 s limit');
  });

  it('counts the dots in order only: backwards reaches only dot 1, at the end', () => {
    const { points, times } = stroke(through(0.95, -0.05, -0.01), 10);
    const result = trainingResult(points, times, dots, 0.005, 20_000);
    expect(result.done).toBe(false);
    expect(result.reached).toBe(1);
    expect(result.reason).toBe('dot 2 of 10 was not reached in order');
  });

  it('a fast stroke with samples 5 cm apart still passes each dot between samples', () => {
    const { points, times } = stroke(through(-0.025, 0.925, 0.05), 10);
    expect(trainingResult(points, times, dots, 0.003, 20_000).done).toBe(true);
  });
});
