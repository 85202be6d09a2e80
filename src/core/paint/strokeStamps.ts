import { S, SAMPLE_STRIDE } from '../document/samples';

/**
 * How a stroke becomes paint: one capsule stamp per pair of consecutive samples (the first
 * sample is a dot), in model space. Live drawing and repainting from the document both go
 * through this, so a repaint reproduces the live strokes exactly.
 *
 * Stamp layout ({@link STAMP_FLOATS} floats): ax ay az, bx by bz, radius, r g b (linear), opacity,
 * nx ny nz (the surface normal of the later sample, which keeps paint off far-side walls).
 */
export const STAMP_FLOATS = 14;

export interface StampStyle {
  /** sRGB 0..1, as the user picked it. */
  color: readonly [number, number, number];
  /** Brush sphere radius, model units. */
  radius: number;
  /** @default 1 */
  opacity?: number;
}

/** sRGB transfer function → linear light (what the GPU blends in). */
export function srgbToLinear(c: number): number {
  return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
}

/**
 * Writes the stamps of samples [from, to) into `out` starting at stamp index `outStart`, and
 * returns how many were written. The stamp of sample i spans sample i−1 → i (a dot for i = 0).
 * Allocation-free; `out` must have room for `to − from` stamps.
 */
export function writeStrokeStamps(
  samples: ArrayLike<number>,
  from: number,
  to: number,
  style: StampStyle,
  out: Float32Array | Float64Array,
  outStart = 0,
): number {
  const r = srgbToLinear(style.color[0]);
  const g = srgbToLinear(style.color[1]);
  const b = srgbToLinear(style.color[2]);
  const opacity = style.opacity ?? 1;
  let n = 0;
  for (let i = from; i < to; i++) {
    const cur = i * SAMPLE_STRIDE;
    const prev = i > 0 ? cur - SAMPLE_STRIDE : cur;
    const o = (outStart + n) * STAMP_FLOATS;
    out[o] = samples[prev + S.px];
    out[o + 1] = samples[prev + S.py];
    out[o + 2] = samples[prev + S.pz];
    out[o + 3] = samples[cur + S.px];
    out[o + 4] = samples[cur + S.py];
    out[o + 5] = samples[cur + S.pz];
    out[o + 6] = style.radius;
    out[o + 7] = r;
    out[o + 8] = g;
    out[o + 9] = b;
    out[o + 10] = opacity;
    out[o + 11] = samples[cur + S.nx];
    out[o + 12] = samples[cur + S.ny];
    out[o + 13] = samples[cur + S.nz];
    n++;
  }
  return n;
}
