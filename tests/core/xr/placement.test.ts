import { describe, expect, it } from 'vitest';
import { OneEuroFilter } from '../../../src/core/math/oneEuro';
import { formatScaleRatio, initialPlacement, placementScale } from '../../../src/core/xr/placement';

describe('placement', () => {
  it('shows models up to 2 m at 1:1 and scales larger ones to a 1.5 m largest extent', () => {
    expect(placementScale([2, 1.16, 0.45])).toBe(1);
    expect(placementScale([2.016, 1.17, 0.48])).toBe(1); // the built-in rock, relief included
    expect(placementScale([2.2, 1, 1])).toBeCloseTo(1.5 / 2.2, 12);
    expect(placementScale([0.15, 0.15, 0.12])).toBe(1);
    const mars = placementScale([323, 280, 40]);
    expect(mars * 323).toBeCloseTo(1.5, 9);
    expect(formatScaleRatio(mars)).toBe('1 : 215');
    expect(formatScaleRatio(1)).toBe('1 : 1');
    expect(formatScaleRatio(2)).toBe('2 : 1');
    expect(formatScaleRatio(0.5)).toBe('1 : 2');
  });

  it('centres the model 1.2 m in front of the head, horizontally, facing the user', () => {
    const p = initialPlacement([1, 1, 1], [0, 1.6, 0], [0, -0.3, -1]);
    expect(p.position[0]).toBeCloseTo(0, 12);
    expect(p.position[2]).toBeCloseTo(-1.2, 12);
    expect(p.position[1]).toBeLessThan(1.6);
    expect(p.yaw).toBeCloseTo(0, 12);
    const side = initialPlacement([1, 1, 1], [1, 1.6, 2], [1, 0, 0]);
    expect(side.position[0]).toBeCloseTo(2.2, 12);
    expect(side.position[2]).toBeCloseTo(2, 12);
    // +Z (the model's front) turned by the yaw points back at the head (−X).
    expect(Math.sin(side.yaw)).toBeCloseTo(-1, 12);
    expect(initialPlacement([1, 1, 1], [0, 1.6, 0], [0, -1, 0]).position[2]).toBeCloseTo(-1.2, 12);
  });
});

describe('OneEuroFilter', () => {
  it('passes the first sample, converges on a constant, and follows a fast ramp with little lag', () => {
    const f = new OneEuroFilter(1, { minCutoffHz: 1, beta: 10 });
    const at = (nowMs: number) => ({ nowMs });
    expect(f.filter([5], at(0))[0]).toBe(5);
    for (let i = 1; i <= 120; i++) f.filter([1], at(i * 16.7));
    expect(f.value[0]).toBeCloseTo(1, 3);
    const slow = new OneEuroFilter(1, { minCutoffHz: 1, beta: 0 });
    const fast = new OneEuroFilter(1, { minCutoffHz: 1, beta: 10 });
    for (let i = 0; i <= 60; i++) {
      slow.filter([i * 0.02], at(i * 16.7));
      fast.filter([i * 0.02], at(i * 16.7));
    }
    const target = 60 * 0.02;
    expect(target - fast.value[0]).toBeLessThan((target - slow.value[0]) / 3);
  });
});
