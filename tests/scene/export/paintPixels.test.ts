import { describe, expect, it } from 'vitest';
import {
  linearToSrgbByte,
  paintOverColour,
  paintToColour,
  resampleBilinear,
  srgbByteToLinear,
} from '../../../src/scene/export/paintPixels';

const srgbToLinear = (c: number) => (c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4);
const linearToSrgb = (c: number) => (c <= 0.0031308 ? c * 12.92 : 1.055 * c ** (1 / 2.4) - 0.055);

describe('paint pixels', () => {
  it('converts between linear light and sRGB bytes like the sRGB transfer function', () => {
    for (let b = 0; b < 256; b++) {
      expect(srgbByteToLinear(b)).toBeCloseTo(srgbToLinear(b / 255), 6);
      expect(linearToSrgbByte(srgbToLinear(b / 255))).toBe(b);
    }
  });

  it('un-premultiplies paint and encodes it as sRGB; unpainted texels stay transparent black', () => {
    // Linear red 0.5 at alpha 0.5, premultiplied: 0.25 → 64/255.
    const paint = new Uint8Array([64, 0, 0, 128, 0, 0, 0, 0]);
    const colour = paintToColour(paint);
    expect(colour[0]).toBe(Math.round(linearToSrgb(64 / 128) * 255));
    expect([...colour.subarray(1, 4)]).toEqual([0, 0, 128]);
    expect([...colour.subarray(4)]).toEqual([0, 0, 0, 0]);
  });

  it('blends paint over a base in linear light, as the app material does', () => {
    const base = new Uint8Array([200, 100, 30, 255, 10, 20, 30, 255]);
    // Texel 0: half-covering linear green; texel 1: no paint.
    const paint = new Uint8Array([0, 100, 0, 128, 0, 0, 0, 0]);
    const out = paintOverColour(paint, base);
    const a = 128 / 255;
    const expected = [0, 1, 2].map((c) =>
      Math.round(linearToSrgb(paint[c] / 255 + srgbToLinear(base[c] / 255) * (1 - a)) * 255),
    );
    expect([...out.subarray(0, 3)]).toEqual(expected);
    expect(out[3]).toBe(255);
    expect([...out.subarray(4)]).toEqual([10, 20, 30, 255]);
  });

  it('resamples bilinearly at texel centres, and returns the same pixels at the same size', () => {
    const src = { width: 2, height: 1, pixels: new Uint8Array([0, 0, 0, 0, 200, 100, 40, 255]) };
    expect(resampleBilinear(src, 2, 1)).toBe(src.pixels);
    const up = resampleBilinear(src, 4, 2);
    // Columns at 0.25, 0.75 (source centres 0 and 1 clamp), 0.5 between: 1/4 and 3/4 of the way.
    expect([...up.subarray(0, 4)]).toEqual([0, 0, 0, 0]);
    expect([...up.subarray(4, 8)]).toEqual([50, 25, 10, 64]);
    expect([...up.subarray(8, 12)]).toEqual([150, 75, 30, 191]);
    expect([...up.subarray(12, 16)]).toEqual([200, 100, 40, 255]);
    expect([...up.subarray(16, 32)]).toEqual([...up.subarray(0, 16)]);
  });
});
