import { describe, expect, it } from 'vitest';
import { keyIndexOf } from '../../../src/core/curves/keyIndex';

/** Keys (stride 8) at the given x on the line y = z = 0. */
function keysAt(xs: number[]): Float64Array {
  const keys = new Float64Array(xs.length * 8);
  xs.forEach((x, k) => {
    keys.set([x, 0, 0, 0, 0, 1, 0, 0], k * 8);
  });
  return keys;
}

describe('keyIndexOf', () => {
  it('finds each key on the polyline walking forward, non-decreasing', () => {
    const points = Float64Array.from([0, 0, 0, 0.5, 0, 0, 1, 0, 0, 1.5, 0, 0, 2, 0, 0]);
    expect([...keyIndexOf(keysAt([0, 1, 2]), points, 1e-9)]).toEqual([0, 2, 4]);
  });

  it('takes the first pass of a curve that comes back through a key (a loop), not a later one', () => {
    // Out along x and back: x = 1 is passed at index 2 and again at 6.
    const xs = [0, 0.5, 1, 1.5, 2, 1.5, 1, 0.5, 0];
    const points = Float64Array.from(xs.flatMap((x, i) => [x, i > 4 ? 1e-12 : 0, 0]));
    expect([...keyIndexOf(keysAt([0, 1, 2, 1, 0]), points, 1e-9)]).toEqual([0, 2, 4, 6, 8]);
  });

  it('falls back to the nearest later point when a key is off the polyline', () => {
    const points = Float64Array.from([0, 0, 0, 1, 0, 0, 2, 0, 0]);
    expect([...keyIndexOf(keysAt([0, 1.2, 2]), points, 1e-9)]).toEqual([0, 1, 2]);
  });
});
