import { describe, expect, it } from 'vitest';
import { S, SampleBuffer } from '../../src/core/document/samples';
import { STAMP_FLOATS, srgbToLinear, writeStrokeStamps } from '../../src/core/paint/strokeStamps';

function line(points: [number, number, number][]): SampleBuffer {
  const b = new SampleBuffer(2);
  for (const [x, y, z] of points) {
    const o = b.appendSlot();
    b.raw.fill(0, o, o + 19);
    b.raw[o + S.px] = x;
    b.raw[o + S.py] = y;
    b.raw[o + S.pz] = z;
    b.raw[o + S.nz] = 1;
  }
  return b;
}

describe('writeStrokeStamps', () => {
  it('makes a dot for the first sample and a capsule per following pair', () => {
    const b = line([
      [0, 0, 0],
      [1, 0, 0],
      [1, 2, 0],
    ]);
    const out = new Float32Array(3 * STAMP_FLOATS);
    expect(writeStrokeStamps(b.raw, 0, 3, { color: [1, 0.5, 0], radius: 0.25 }, out)).toBe(3);
    expect([...out.subarray(0, 6)]).toEqual([0, 0, 0, 0, 0, 0]);
    expect([...out.subarray(STAMP_FLOATS, STAMP_FLOATS + 6)]).toEqual([0, 0, 0, 1, 0, 0]);
    expect([...out.subarray(2 * STAMP_FLOATS, 2 * STAMP_FLOATS + 6)]).toEqual([1, 0, 0, 1, 2, 0]);
    expect(out[6]).toBeCloseTo(0.25);
    expect(out[7]).toBe(1);
    expect(out[8]).toBeCloseTo(srgbToLinear(0.5), 6);
    expect(out[13]).toBe(1);
  });

  it('continues a stroke from the previous sample when written in pieces (live drawing)', () => {
    const b = line([
      [0, 0, 0],
      [1, 0, 0],
      [2, 0, 0],
    ]);
    const whole = new Float32Array(3 * STAMP_FLOATS);
    writeStrokeStamps(b.raw, 0, 3, { color: [0, 0, 0], radius: 1 }, whole);
    const pieces = new Float32Array(3 * STAMP_FLOATS);
    writeStrokeStamps(b.raw, 0, 1, { color: [0, 0, 0], radius: 1 }, pieces, 0);
    writeStrokeStamps(b.raw, 1, 3, { color: [0, 0, 0], radius: 1 }, pieces, 1);
    expect(pieces).toEqual(whole);
  });

  it('converts sRGB to linear at the standard breakpoints', () => {
    expect(srgbToLinear(0)).toBe(0);
    expect(srgbToLinear(1)).toBeCloseTo(1, 10);
    expect(srgbToLinear(0.5)).toBeCloseTo(0.214, 3);
  });
});
