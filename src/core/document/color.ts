import type { Rgb } from './records';

/** The colour as 0..255 bytes (channels clamped to 0..1, NaN as 0, rounded): what `#rrggbb` writes. */
export function rgbBytes(color: readonly [number, number, number]): [r: number, g: number, b: number] {
  const byte = (c: number) => Math.round(Math.min(1, Math.max(0, Number.isFinite(c) ? c : 0)) * 255);
  return [byte(color[0]), byte(color[1]), byte(color[2])];
}

/** `#rrggbb` (lower case) of an sRGB colour with channels 0..1. */
export function rgbToHex(color: readonly [number, number, number]): string {
  return `#${rgbBytes(color)
    .map((b) => b.toString(16).padStart(2, '0'))
    .join('')}`;
}

/** The sRGB colour (channels 0..1) of `#rrggbb`; throws on anything else. */
export function hexToRgb(hex: string): Rgb {
  if (!/^#[0-9a-fA-F]{6}$/.test(hex)) throw new Error(`"${hex}" is not a colour of the form #rrggbb`);
  const channel = (i: number) => Number.parseInt(hex.slice(1 + 2 * i, 3 + 2 * i), 16) / 255;
  return [channel(0), channel(1), channel(2)];
}
