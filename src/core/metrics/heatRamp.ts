/**
 * The deviation heat map's one colour ramp, shared by the 3D view (per-vertex colours of a curve) and the
 * panel's legend (a CSS gradient), so that a colour means the same distance in both. Five stops from
 * ColorBrewer's RdYlBu, reversed: blue on the stroke, yellow midway, red at the far end; it reads on the
 * rock's browns and greys and stays ordered for the common colour-vision deficiencies. Colours are sRGB 0..1.
 */

/** The ramp's stops: position 0..1 and sRGB colour 0..1. */
export const HEAT_STOPS: readonly { at: number; rgb: readonly [number, number, number] }[] = [
  { at: 0, rgb: [0x2c / 255, 0x7b / 255, 0xb6 / 255] },
  { at: 0.25, rgb: [0xab / 255, 0xd9 / 255, 0xe9 / 255] },
  { at: 0.5, rgb: [0xff / 255, 0xff / 255, 0xbf / 255] },
  { at: 0.75, rgb: [0xfd / 255, 0xae / 255, 0x61 / 255] },
  { at: 1, rgb: [0xd7 / 255, 0x19 / 255, 0x1c / 255] },
];

/**
 * The ramp's sRGB colour at `t` (clamped to 0..1; NaN counts as 0) into `out[offset..offset+2]`. No
 * allocation: it runs once per curve vertex.
 */
export function heatRampRgb(t: number, out: Float32Array | number[], offset = 0): void {
  const x = t > 0 ? (t < 1 ? t : 1) : 0;
  let i = 1;
  while (i < HEAT_STOPS.length - 1 && HEAT_STOPS[i].at < x) i++;
  const a = HEAT_STOPS[i - 1];
  const b = HEAT_STOPS[i];
  const f = (x - a.at) / (b.at - a.at);
  out[offset] = a.rgb[0] + (b.rgb[0] - a.rgb[0]) * f;
  out[offset + 1] = a.rgb[1] + (b.rgb[1] - a.rgb[1]) * f;
  out[offset + 2] = a.rgb[2] + (b.rgb[2] - a.rgb[2]) * f;
}

/**
 * sRGB colours (stride 3) of `distances` on the ramp from 0 to `max` (model units): 0 is the ramp's start,
 * `max` its end. A `max` of 0 (a curve exactly on its stroke) paints everything the start colour.
 */
export function heatColors(
  distances: ArrayLike<number>,
  max: number,
  out = new Float32Array(distances.length * 3),
): Float32Array {
  const scale = max > 0 ? 1 / max : 0;
  for (let i = 0; i < distances.length; i++) heatRampRgb(distances[i] * scale, out, i * 3);
  return out;
}

/** The ramp as a CSS `linear-gradient` to the right (the legend's bar). */
export function heatRampCss(): string {
  const stops = HEAT_STOPS.map(({ at, rgb }) => {
    const [r, g, b] = rgb.map((c) => Math.round(c * 255));
    return `rgb(${r}, ${g}, ${b}) ${at * 100}%`;
  });
  return `linear-gradient(to right, ${stops.join(', ')})`;
}
