import { describe, expect, it } from 'vitest';
import { S, SampleBuffer } from '../../src/core/document/samples';
import {
  isEraseStamp,
  STAMP_FLOATS,
  STAMP_OPACITY,
  STAMP_RADIUS,
  srgbToLinear,
  stampOpacity,
  writeStrokeStamps,
} from '../../src/core/paint/strokeStamps';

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

  it('encodes erase stamps as a negated opacity, in the same 14 floats', () => {
    expect(STAMP_FLOATS).toBe(14);
    const b = line([
      [0, 0, 0],
      [1, 0, 0],
    ]);
    const paint = new Float32Array(2 * STAMP_FLOATS);
    const erase = new Float32Array(2 * STAMP_FLOATS);
    writeStrokeStamps(b.raw, 0, 2, { color: [1, 1, 1], radius: 0.5, opacity: 0.75 }, paint);
    writeStrokeStamps(b.raw, 0, 2, { color: [1, 1, 1], radius: 0.5, opacity: 0.75, erase: true }, erase);
    for (let i = 0; i < 2; i++) {
      expect(isEraseStamp(paint, i)).toBe(false);
      expect(isEraseStamp(erase, i)).toBe(true);
      expect(paint[i * STAMP_FLOATS + STAMP_OPACITY]).toBeCloseTo(0.75);
      expect(erase[i * STAMP_FLOATS + STAMP_OPACITY]).toBeCloseTo(-0.75);
      expect(stampOpacity(erase, i)).toBeCloseTo(0.75);
      expect(erase[i * STAMP_FLOATS + STAMP_RADIUS]).toBeCloseTo(0.5);
    }
    // Everything but the opacity is the same: the same capsule, normal test and colour slots.
    const differs = [...paint].map((x, k) => (x !== erase[k] ? k % STAMP_FLOATS : -1)).filter((k) => k >= 0);
    expect(differs).toEqual([STAMP_OPACITY, STAMP_OPACITY]);
  });

  it('erases at full strength by default and never encodes an opacity outside 0..1', () => {
    const b = line([[0, 0, 0]]);
    const out = new Float32Array(STAMP_FLOATS);
    writeStrokeStamps(b.raw, 0, 1, { color: [0, 0, 0], radius: 1, erase: true }, out);
    expect(out[STAMP_OPACITY]).toBe(-1);
    writeStrokeStamps(b.raw, 0, 1, { color: [0, 0, 0], radius: 1, opacity: 3, erase: true }, out);
    expect(out[STAMP_OPACITY]).toBe(-1);
    writeStrokeStamps(b.raw, 0, 1, { color: [0, 0, 0], radius: 1, opacity: -2 }, out);
    expect(out[STAMP_OPACITY]).toBe(0);
    expect(isEraseStamp(out, 0)).toBe(false);
    writeStrokeStamps(b.raw, 0, 1, { color: [0, 0, 0], radius: 1, erase: false }, out);
    expect(out[STAMP_OPACITY]).toBe(1);
  });
});
