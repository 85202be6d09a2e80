/**
 * Pixel arithmetic of the texture exports, pure (no three.js, no DOM) so Node tests run it.
 *
 * Images here are RGBA8, row-major, in **UV layout**: row 0 is the texel row at v = 0 (row k covers
 * v ∈ [k/h, (k+1)/h]), as the paint engine's render targets read back. Two encodings meet:
 * - **paint**: the paint engine's texels, premultiplied, linear light (the brush colour was converted from sRGB);
 * - **colour**: straight (not premultiplied) alpha, sRGB-encoded, what PNG files and glTF base-colour textures hold.
 */

/** An RGBA8 image in UV layout (row 0 at v = 0). */
export interface UvImage {
  width: number;
  height: number;
  pixels: Uint8Array;
}

/** sRGB byte → linear 0..1. */
const SRGB_TO_LINEAR = new Float32Array(256);
for (let i = 0; i < 256; i++) {
  const c = i / 255;
  SRGB_TO_LINEAR[i] = c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
}

/** Linear 0..1 → sRGB byte, tabulated in this many steps (fine enough: 8-bit sRGB steps are wider everywhere). */
const LINEAR_STEPS = 8192;
const LINEAR_TO_SRGB = new Uint8Array(LINEAR_STEPS + 1);
for (let i = 0; i <= LINEAR_STEPS; i++) {
  const c = i / LINEAR_STEPS;
  const s = c <= 0.0031308 ? c * 12.92 : 1.055 * c ** (1 / 2.4) - 0.055;
  LINEAR_TO_SRGB[i] = Math.round(Math.min(1, Math.max(0, s)) * 255);
}

/** sRGB byte of a linear value 0..1 (clamped). */
export function linearToSrgbByte(linear: number): number {
  const i = Math.round(linear * LINEAR_STEPS);
  return LINEAR_TO_SRGB[i < 0 ? 0 : i > LINEAR_STEPS ? LINEAR_STEPS : i];
}

/** Linear 0..1 of an sRGB byte. */
export function srgbByteToLinear(byte: number): number {
  return SRGB_TO_LINEAR[byte];
}

/** Paint texels (premultiplied linear) as colour (straight sRGB); unpainted texels stay (0, 0, 0, 0). */
export function paintToColour(paint: Uint8Array): Uint8Array {
  const out = new Uint8Array(paint.length);
  for (let i = 0; i < paint.length; i += 4) {
    const a = paint[i + 3];
    if (a === 0) continue;
    out[i] = linearToSrgbByte(paint[i] / a);
    out[i + 1] = linearToSrgbByte(paint[i + 1] / a);
    out[i + 2] = linearToSrgbByte(paint[i + 2] / a);
    out[i + 3] = a;
  }
  return out;
}

/**
 * Paint (premultiplied linear) "over" a base colour image (straight sRGB) of the same size, blended in linear
 * light as the app's material does (colour = base × (1 − paint alpha) + paint); the result is straight sRGB.
 */
export function paintOverColour(paint: Uint8Array, base: Uint8Array): Uint8Array {
  if (paint.length !== base.length)
    throw new Error(`paint (${paint.length / 4} texels) and base (${base.length / 4} texels) differ in size`);
  const out = new Uint8Array(base.length);
  for (let i = 0; i < base.length; i += 4) {
    const pa = paint[i + 3] / 255;
    const ba = base[i + 3] / 255;
    if (pa === 0) {
      out[i] = base[i];
      out[i + 1] = base[i + 1];
      out[i + 2] = base[i + 2];
      out[i + 3] = base[i + 3];
      continue;
    }
    const a = pa + ba * (1 - pa);
    const keep = (ba * (1 - pa)) / a;
    for (let c = 0; c < 3; c++) {
      const linear = paint[i + c] / 255 / a + SRGB_TO_LINEAR[base[i + c]] * keep;
      out[i + c] = linearToSrgbByte(linear);
    }
    out[i + 3] = Math.round(a * 255);
  }
  return out;
}

/** An image of one colour (straight sRGB bytes). */
export function solidImage(width: number, height: number, rgba: readonly [number, number, number, number]): UvImage {
  const pixels = new Uint8Array(width * height * 4);
  for (let i = 0; i < pixels.length; i += 4) pixels.set(rgba, i);
  return { width, height, pixels };
}

/**
 * Resamples an image to `width × height` by bilinear filtering at texel centres, clamped at the edges (what
 * the GPU's linear filter does). Meant for premultiplied texels, which filter without dark fringes. The same
 * size returns the pixels themselves.
 */
export function resampleBilinear(src: UvImage, width: number, height: number): Uint8Array {
  if (src.width === width && src.height === height) return src.pixels;
  const out = new Uint8Array(width * height * 4);
  const sx = src.width / width;
  const sy = src.height / height;
  const w = src.width;
  const p = src.pixels;
  for (let y = 0; y < height; y++) {
    const fy = Math.min(src.height - 1, Math.max(0, (y + 0.5) * sy - 0.5));
    const y0 = Math.floor(fy);
    const y1 = Math.min(src.height - 1, y0 + 1);
    const ty = fy - y0;
    for (let x = 0; x < width; x++) {
      const fx = Math.min(w - 1, Math.max(0, (x + 0.5) * sx - 0.5));
      const x0 = Math.floor(fx);
      const x1 = Math.min(w - 1, x0 + 1);
      const tx = fx - x0;
      const a = (y0 * w + x0) * 4;
      const b = (y0 * w + x1) * 4;
      const c = (y1 * w + x0) * 4;
      const d = (y1 * w + x1) * 4;
      const o = (y * width + x) * 4;
      for (let k = 0; k < 4; k++) {
        const top = p[a + k] + (p[b + k] - p[a + k]) * tx;
        const bottom = p[c + k] + (p[d + k] - p[c + k]) * tx;
        out[o + k] = Math.round(top + (bottom - top) * ty);
      }
    }
  }
  return out;
}

/** Whether any texel has alpha > 0. */
export function hasPaint(pixels: Uint8Array): boolean {
  for (let i = 3; i < pixels.length; i += 4) if (pixels[i] !== 0) return true;
  return false;
}
