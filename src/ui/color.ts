import type { Rgb } from '../core/document/records';

/** "#rrggbb" (a colour input's value) → sRGB 0..1. */
export function hexToRgb(hex: string): Rgb {
  const n = Number.parseInt(hex.slice(1), 16);
  return [((n >> 16) & 255) / 255, ((n >> 8) & 255) / 255, (n & 255) / 255];
}

/** sRGB 0..1 → "#rrggbb". */
export function rgbToHex(c: Rgb): string {
  return `#${c
    .map((x) =>
      Math.round(x * 255)
        .toString(16)
        .padStart(2, '0'),
    )
    .join('')}`;
}
