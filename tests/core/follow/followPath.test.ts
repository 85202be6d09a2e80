import { describe, expect, it } from 'vitest';
import { followPath } from '../../../src/core/follow/followPath';
import { DEFAULT_FOLLOW } from '../../../src/core/follow/followSettings';
import { createRandom } from '../../../src/core/math/random';
import { texturedSheet } from '../../helpers/followFixtures';

// A 1 m sheet, 512² texture (≈ 2 mm texels), a dark sinusoidal line with a flat core 6 texels wide.
const SIZE = 1;
const TEXTURE = 512;
const TEXEL = SIZE / TEXTURE;
const lineY = (x: number) => 0.5 + 0.06 * Math.sin((2 * Math.PI * x) / 0.7);
const CORE = 3 * TEXEL;

function distanceToLine(x: number, y: number): number {
  // Nearest point of the sinusoid by dense search (exact enough at 0.05 mm).
  let best = Infinity;
  for (let s = x - 0.1; s <= x + 0.1; s += 0.00005) best = Math.min(best, Math.hypot(s - x, lineY(s) - y));
  return best;
}

const sheet = texturedSheet({
  size: SIZE,
  cells: 40,
  textureSize: TEXTURE,
  paint: (u, v, out) => {
    const d =
      Math.abs(v - lineY(u)) * Math.cos(Math.atan((0.06 * 2 * Math.PI * Math.cos((2 * Math.PI * u) / 0.7)) / 0.7));
    const dark = d < CORE ? 1 : d < CORE + 2 * TEXEL ? 1 - (d - CORE) / (2 * TEXEL) : 0;
    const speckle = 0.08 * Math.sin(u * 900) * Math.sin(v * 700);
    const rock = 0.65 + speckle;
    for (let c = 0; c < 3; c++) out[c] = rock * (1 - dark) + 0.08 * dark;
  },
});

/** A stroke along the line from x0 to x1 drifting `drift` (model units) slowly to one side, with tremor. */
function driftingStroke(x0: number, x1: number, drift: number, seed: number): Float64Array {
  const random = createRandom(seed);
  const phase = random() * Math.PI * 2;
  const points: number[] = [];
  for (let x = x0; x <= x1; x += 0.002) {
    const t = (x - x0) / (x1 - x0);
    const off = drift * Math.sin(Math.PI * t + phase) + 0.0008 * Math.sin(x * 400 + phase);
    points.push(x, lineY(x) + off, 0);
  }
  return Float64Array.from(points);
}

describe('followPath on a textured sheet with a dark line', () => {
  it('follows strokes drifting ±1 % of D to within a texel on average', async () => {
    const { surface, appearance, diagonal } = await sheet;
    for (const [seed, sign] of [
      [1, 1],
      [2, -1],
      [3, 1],
    ]) {
      const guide = driftingStroke(0.1, 0.9, sign * 0.01 * diagonal, seed);
      const result = followPath(
        { guide, pinned: false, settings: DEFAULT_FOLLOW, halfWidth: 0.02 * diagonal, modelDiagonal: diagonal },
        surface,
        appearance,
      );
      expect(result.found, result.reason ?? '').toBe(true);
      expect(result.contrast).toBeGreaterThan(0.6);
      let sum = 0;

      let max = 0;
      const n = result.points.length / 3;
      for (let i = 0; i < n; i++) {
        const d = distanceToLine(result.points[i * 3], result.points[i * 3 + 1]);
        sum += d;
        max = Math.max(max, d);
      }
      // The hand's stroke: mean distance ~ 0.64 × drift.
      let strokeSum = 0;
      for (let i = 0; i < guide.length; i += 3) strokeSum += distanceToLine(guide[i], guide[i + 1]);
      expect(strokeSum / (guide.length / 3)).toBeGreaterThan(3 * TEXEL);
      expect(sum / n).toBeLessThan(TEXEL);
      expect(max).toBeLessThan(3 * TEXEL);
    }
  });

  it('keeps the guide and says so where the corridor holds no feature', async () => {
    const { surface, appearance, diagonal } = await sheet;
    // Far from the line (y = 0.15): only speckle.
    const guide = Float64Array.from([0.1, 0.15, 0, 0.5, 0.16, 0, 0.9, 0.15, 0]);
    const result = followPath(
      { guide, pinned: false, settings: DEFAULT_FOLLOW, halfWidth: 0.02 * diagonal, modelDiagonal: diagonal },
      surface,
      appearance,
    );
    expect(result.found).toBe(false);
    expect(result.reason).toMatch(/no (clear )?feature/);
  });

  it('pins both ends on a span between two keys', async () => {
    const { surface, appearance, diagonal } = await sheet;
    const a = [0.2, lineY(0.2), 0];
    const b = [0.45, lineY(0.45), 0];
    const guide = Float64Array.from([...a, ...b]);
    const result = followPath(
      { guide, pinned: true, settings: DEFAULT_FOLLOW, halfWidth: 0.03 * diagonal, modelDiagonal: diagonal },
      surface,
      appearance,
    );
    expect(result.found).toBe(true);
    const n = result.points.length / 3;
    expect(Math.hypot(result.points[0] - a[0], result.points[1] - a[1])).toBeLessThan(1e-6);
    expect(Math.hypot(result.points[(n - 1) * 3] - b[0], result.points[(n - 1) * 3 + 1] - b[1])).toBeLessThan(1e-6);
    // In between, on the line, not on the chord (the sinusoid bows ~1 cm away from it).
    const mid = Math.floor(n / 2) * 3;
    expect(distanceToLine(result.points[mid], result.points[mid + 1])).toBeLessThan(TEXEL);
  });
});

describe('followPath with other measures', () => {
  const contactY = (x: number) => 0.45 + 0.04 * Math.cos((2 * Math.PI * x) / 0.9);
  // Two layers: light below the contact, darker above, with a soft 4-texel transition.
  const layers = texturedSheet({
    size: SIZE,
    cells: 20,
    textureSize: TEXTURE,
    paint: (u, v, out) => {
      const t = Math.min(1, Math.max(0, (v - contactY(u)) / (4 * TEXEL) + 0.5));
      const s = t * t * (3 - 2 * t);
      for (let c = 0; c < 3; c++) out[c] = 0.75 - 0.35 * s + 0.03 * Math.sin(u * 800 + c);
    },
  });

  it('gradient: follows the contact between two layers', async () => {
    const { surface, appearance, diagonal } = await layers;
    const guide: number[] = [];
    for (let x = 0.1; x <= 0.9; x += 0.01) guide.push(x, contactY(x) + 0.012 * Math.sin(x * 5), 0);
    const result = followPath(
      {
        guide: Float64Array.from(guide),
        pinned: false,
        settings: { measures: { gradient: 1 }, corridor: null },
        halfWidth: 0.02 * diagonal,
        modelDiagonal: diagonal,
      },
      surface,
      appearance,
    );
    expect(result.found, result.reason ?? '').toBe(true);
    let sum = 0;
    const n = result.points.length / 3;
    for (let i = 0; i < n; i++) sum += Math.abs(result.points[i * 3 + 1] - contactY(result.points[i * 3]));
    expect(sum / n).toBeLessThan(TEXEL);
  });

  it('valley: follows a groove in an untextured-looking surface by its shape', async () => {
    const grooveY = (x: number) => 0.5 + 0.05 * x;
    const grooved = await texturedSheet({
      size: SIZE,
      cells: 300,
      textureSize: 4,
      paint: (_u, _v, out) => out.fill(0.5),
      height: (x, y) => -0.006 * Math.exp(-(((y - grooveY(x)) / 0.01) ** 2)),
    });
    const guide: number[] = [];
    for (let x = 0.1; x <= 0.9; x += 0.01) guide.push(x, grooveY(x) + 0.015 * Math.sin(x * 7), 0);
    const settings = { measures: { valley: 1 }, corridor: null };
    const result = followPath(
      { guide: Float64Array.from(guide), pinned: false, settings, halfWidth: 0.03, modelDiagonal: grooved.diagonal },
      grooved.surface,
      grooved.appearance,
    );
    expect(result.found, result.reason ?? '').toBe(true);
    let sum = 0;
    const n = result.points.length / 3;
    for (let i = 0; i < n; i++) sum += Math.abs(result.points[i * 3 + 1] - grooveY(result.points[i * 3]));
    // The mesh is 3.3 mm per cell: within a cell of the groove's bottom on average.
    expect(sum / n).toBeLessThan(SIZE / 300);
    // Darkness on a uniform texture: flat, nothing followed.
    const flat = followPath(
      {
        guide: Float64Array.from(guide),
        pinned: false,
        settings: DEFAULT_FOLLOW,
        halfWidth: 0.03,
        modelDiagonal: grooved.diagonal,
      },
      grooved.surface,
      grooved.appearance,
    );
    expect(flat.found).toBe(false);
    expect(flat.reason).toMatch(/flat/);
  });
});

describe('followPath beside a hole', () => {
  it('never puts a point off the surface where the corridor is cut by a hole', async () => {
    const lineY = (x: number) => 0.5 + 0.02 * Math.sin(x * 6);
    // A slot just beside the line: lanes on that side stop at it.
    const holed = await texturedSheet({
      size: 1,
      cells: 100,
      textureSize: 256,
      paint: (u, v, out) => out.fill(Math.abs(v - lineY(u)) < 0.006 ? 0.1 : 0.7),
      hole: (x, y) => x > 0.45 && x < 0.55 && y > lineY(x) + 0.012 && y < lineY(x) + 0.2,
    });
    const guide: number[] = [];
    for (let x = 0.1; x <= 0.9; x += 0.01) guide.push(x, lineY(x) + 0.01 * Math.sin(x * 13), 0);
    const result = followPath(
      {
        guide: Float64Array.from(guide),
        pinned: false,
        settings: DEFAULT_FOLLOW,
        halfWidth: 0.04,
        modelDiagonal: holed.diagonal,
      },
      holed.surface,
      holed.appearance,
    );
    expect(result.found, result.reason ?? '').toBe(true);
    const p = { x: 0, y: 0, z: 0, nx: 0, ny: 0, nz: 1, mesh: 0, face: -1 };
    for (let i = 0; i < result.points.length; i += 3) {
      const [x, y, z] = [result.points[i], result.points[i + 1], result.points[i + 2]];
      expect(holed.surface.closestPoint(x, y, z, Infinity, p)).toBe(true);
      expect(Math.hypot(p.x - x, p.y - y, p.z - z), `point ${i / 3} at ${x}, ${y}`).toBeLessThan(1e-6);
      expect(Math.abs(y - lineY(x))).toBeLessThan(0.01);
    }
  });
});
