import { S, SAMPLE_STRIDE } from '../document/samples';

/**
 * How a stroke becomes paint: one capsule stamp per pair of consecutive samples (the first
 * sample is a dot), in model space. Live drawing and repainting from the document both go
 * through this, so a repaint reproduces the live strokes exactly.
 *
 * Stamp layout ({@link STAMP_FLOATS} floats): ax ay az, bx by bz, radius, r g b (linear), opacity,
 * nx ny nz (the surface normal of the later sample, which keeps paint off far-side walls).
 *
 * Erase stamps store their opacity negated: −opacity, in [−1, 0). Where an erase stamp's brush
 * covers the layer, its paint is removed (alpha × (1 − coverage × opacity)); its colour is
 * ignored. An erase stamp of opacity 0 reads as a paint stamp of opacity 0: both change nothing.
 * Paint and erase stamps may be mixed in one buffer; they apply in order.
 */
export const STAMP_FLOATS = 14;
/** Offsets within a stamp. */
export const STAMP_RADIUS = 6;
export const STAMP_OPACITY = 10;

export interface StampStyle {
  /** sRGB 0..1, as the user picked it. */
  color: readonly [number, number, number];
  /** Brush sphere radius, model units. */
  radius: number;
  /** 0..1. @default 1 */
  opacity?: number;
  /** Remove paint under the brush instead of adding it (see {@link STAMP_FLOATS}). @default false */
  erase?: boolean;
}

/** Whether stamp i of a buffer erases. */
export function isEraseStamp(stamps: ArrayLike<number>, i: number): boolean {
  return stamps[i * STAMP_FLOATS + STAMP_OPACITY] < 0;
}

/** A stamp's opacity (for an erase stamp, how much of the paint it removes), 0..1. */
export function stampOpacity(stamps: ArrayLike<number>, i: number): number {
  return Math.abs(stamps[i * STAMP_FLOATS + STAMP_OPACITY]);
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
  const opacity = Math.min(1, Math.max(0, style.opacity ?? 1));
  const encodedOpacity = style.erase ? -opacity : opacity;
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
    out[o + STAMP_RADIUS] = style.radius;
    out[o + 7] = r;
    out[o + 8] = g;
    out[o + 9] = b;
    out[o + STAMP_OPACITY] = encodedOpacity;
    out[o + 11] = samples[cur + S.nx];
    out[o + 12] = samples[cur + S.ny];
    out[o + 13] = samples[cur + S.nz];
    n++;
  }
  return n;
}
