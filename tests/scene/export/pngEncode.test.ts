import { describe, expect, it } from 'vitest';
import { encodePng, encodePngFast } from '../../../src/scene/export/pngEncode';
import { decodePng } from './pngDecode';

/** Pixels with smooth areas, noise and hard edges, so that every filter has rows it wins. */
function testImage(width: number, height: number): Uint8Array {
  const pixels = new Uint8Array(width * height * 4);
  let seed = 7;
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const o = (y * width + x) * 4;
      seed = (seed * 1103515245 + 12345) >>> 0;
      pixels[o] = x * 3;
      pixels[o + 1] = y % 16 < 8 ? (x + y) & 255 : seed >>> 24;
      pixels[o + 2] = x < width / 2 ? 255 : 0;
      pixels[o + 3] = (x * y) & 255;
    }
  }
  return pixels;
}

describe('encodePng', () => {
  it('writes exactly the given RGBA bytes, top row first', () => {
    const pixels = testImage(37, 23);
    const png = encodePng(37, 23, pixels);
    const decoded = decodePng(png);
    expect([decoded.width, decoded.height]).toEqual([37, 23]);
    expect(Buffer.from(decoded.pixels).equals(Buffer.from(pixels))).toBe(true);
  });

  it('flips rows given bottom up (render-target order): their row 0 becomes the image bottom', () => {
    const pixels = new Uint8Array(2 * 3 * 4);
    pixels.set([255, 0, 0, 255], 0); // row 0, x 0
    pixels.set([0, 0, 255, 128], (2 * 2 + 1) * 4); // row 2, x 1
    const decoded = decodePng(encodePng(2, 3, pixels, { bottomUp: true }));
    expect([...decoded.pixels.subarray((2 * 2 + 0) * 4, (2 * 2 + 1) * 4)]).toEqual([255, 0, 0, 255]);
    expect([...decoded.pixels.subarray(4, 8)]).toEqual([0, 0, 255, 128]);
  });

  it('keeps the colour of faint, transparent pixels (no premultiplication)', () => {
    const pixels = new Uint8Array([200, 100, 50, 1, 0, 0, 0, 0]);
    expect([...decodePng(encodePng(2, 1, pixels)).pixels]).toEqual([...pixels]);
  });

  it('takes the pure path in Node (no OffscreenCanvas)', async () => {
    const pixels = testImage(8, 8).map((v, i) => (i % 4 === 3 ? 255 : v));
    expect([...decodePng(await encodePngFast(8, 8, pixels, { bottomUp: true })).pixels]).toEqual([
      ...decodePng(encodePng(8, 8, pixels, { bottomUp: true })).pixels,
    ]);
  });

  it('refuses pixels that do not match the size', () => {
    expect(() => encodePng(4, 4, new Uint8Array(10))).toThrow(/4 × 4|64 bytes/);
    expect(() => encodePng(0, 4, new Uint8Array(0))).toThrow(/positive integers/);
  });
});
