import { describe, expect, it } from 'vitest';
import { HEAT_STOPS, heatColors, heatRampCss, heatRampRgb } from '../../../src/core/metrics/heatRamp';

const at = (t: number) => {
  const out = new Float32Array(3);
  heatRampRgb(t, out);
  return [...out];
};
const near = (a: number[], b: readonly number[]) => {
  for (let i = 0; i < a.length; i++) expect(a[i]).toBeCloseTo(b[i], 6);
};

describe('the heat map ramp', () => {
  it('passes through its stops and blends linearly between them', () => {
    for (const stop of HEAT_STOPS) near(at(stop.at), stop.rgb);
    const [a, b] = HEAT_STOPS;
    near(
      at((a.at + b.at) / 2),
      a.rgb.map((c, i) => (c + b.rgb[i]) / 2),
    );
  });

  it('clamps outside 0..1 and reads NaN as 0', () => {
    near(at(-3), HEAT_STOPS[0].rgb);
    near(at(Number.NaN), HEAT_STOPS[0].rgb);
    near(at(7), HEAT_STOPS[HEAT_STOPS.length - 1].rgb);
  });

  it('runs from blue (near) to red (far)', () => {
    const [r0, , b0] = at(0);
    const [r1, , b1] = at(1);
    expect(b0).toBeGreaterThan(r0);
    expect(r1).toBeGreaterThan(b1);
  });

  it('colours distances on 0..max, and everything the start colour when max is 0', () => {
    const c = heatColors([0, 1, 2], 2);
    near([...c.subarray(0, 3)], HEAT_STOPS[0].rgb);
    near([...c.subarray(3, 6)], HEAT_STOPS[2].rgb);
    near([...c.subarray(6, 9)], HEAT_STOPS[4].rgb);
    const flat = heatColors([0, 0], 0);
    near([...flat.subarray(3, 6)], HEAT_STOPS[0].rgb);
  });

  it('writes the same stops as the legend’s CSS gradient', () => {
    const css = heatRampCss();
    expect(css.startsWith('linear-gradient(to right, ')).toBe(true);
    expect(css).toContain('rgb(44, 123, 182) 0%');
    expect(css).toContain('rgb(215, 25, 28) 100%');
    expect(css.match(/rgb\(/g)).toHaveLength(HEAT_STOPS.length);
  });
});
