import { describe, expect, it } from 'vitest';
import { buildCurve, rebuildAround } from '../../../src/core/curves/buildCurve';
import { keyIndexOf } from '../../../src/core/curves/keyIndex';
import { DEFAULT_FOLLOW } from '../../../src/core/follow/followSettings';
import { followStroke } from '../../../src/core/follow/followStroke';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';
import type { BvhSurfaceQuery } from '../../../src/scene/surface/BvhSurfaceQuery';
import { VectorizeService } from '../../../src/workers/vectorizeJob';
import { texturedSheet } from '../../helpers/followFixtures';

const TEXTURE = 512;
const TEXEL = 1 / TEXTURE;
const lineY = (x: number) => 0.5 + 0.08 * Math.sin((2 * Math.PI * x) / 0.8);
const sheet = texturedSheet({
  size: 1,
  cells: 40,
  textureSize: TEXTURE,
  paint: (u, v, out) => {
    const d = Math.abs(v - lineY(u));
    const dark = d < 3 * TEXEL ? 1 : d < 5 * TEXEL ? 1 - (d - 3 * TEXEL) / (2 * TEXEL) : 0;
    out.fill(0.7 * (1 - dark) + 0.1 * dark);
  },
});

/** Mean distance (in y) of a polyline's points from the line. */
function meanOff(points: Float64Array): number {
  let sum = 0;
  for (let i = 0; i < points.length; i += 3) sum += Math.abs(points[i + 1] - lineY(points[i]));
  return sum / (points.length / 3);
}

function wobblyStroke(): Float64Array {
  const p: number[] = [];
  for (let x = 0.1; x <= 0.9; x += 0.003) p.push(x, lineY(x) + 0.012 * Math.sin(x * 9) + 0.001 * Math.sin(x * 300), 0);
  return Float64Array.from(p);
}

describe('followStroke (Vectorize with Follow)', () => {
  it('puts an editable curve on the feature: keys on it at the tolerance, spans along it', async () => {
    const { surface, appearance, diagonal } = await sheet;
    const input = { points: wobblyStroke(), rayDirections: null, normals: null };
    const context = { settings: DEFAULT_FOLLOW, appearance, halfWidth: 0.02 * diagonal };
    const { curve, outcome } = followStroke(input, surface, {}, diagonal, context);
    expect(outcome.followed, outcome.reason ?? '').toBe(true);
    expect(meanOff(input.points)).toBeGreaterThan(4 * TEXEL);
    expect(meanOff(curve.curve)).toBeLessThan(TEXEL);
    const keyCount = curve.keys.length / KEY_STRIDE;
    expect(keyCount).toBeGreaterThan(3);
    expect(keyCount).toBeLessThan(40);
    // Keys are curve vertices, so the record's keyIndex is exact.
    const keyIndex = keyIndexOf(curve.keys, curve.curve, 1e-9);
    for (let k = 0; k < keyCount; k++) expect(curve.keys[k * KEY_STRIDE]).toBe(curve.curve[keyIndex[k] * 3]);

    // Rebuilt as a `follow` curve from its keys, it stays on the feature; moving one key re-follows its spans.
    const follow = { ...context };
    const built = buildCurve(curve.keys, false, 'follow', surface, diagonal, { follow });
    expect(meanOff(built.points)).toBeLessThan(TEXEL);
    const moved = curve.keys.slice();
    const k = Math.floor(keyCount / 2);
    moved[k * KEY_STRIDE + 1] += 0.004; // 2 texels off the line
    const again = rebuildAround(built, moved, k, false, 'follow', surface, diagonal, { follow });
    const full = buildCurve(moved, false, 'follow', surface, diagonal, { follow });
    expect(Array.from(again.points)).toEqual(Array.from(full.points));
    // Without a look the spans are surface lines between the keys (the keys are unchanged).
    const plain = buildCurve(curve.keys, false, 'follow', surface, diagonal);
    expect(plain.keyIndex.length).toBe(keyCount);
  });

  it('keeps the ordinary vectorized curve where the corridor is flat, and says so', async () => {
    const { surface, appearance, diagonal } = await sheet;
    const points = Float64Array.from([0.1, 0.1, 0, 0.5, 0.12, 0, 0.9, 0.1, 0]);
    const { outcome, curve } = followStroke({ points, rayDirections: null, normals: null }, surface, {}, diagonal, {
      settings: DEFAULT_FOLLOW,
      appearance,
      halfWidth: 0.02 * diagonal,
    });
    expect(outcome.followed).toBe(false);
    expect(outcome.reason).toMatch(/flat/);
    expect(curve.keys.length).toBeGreaterThan(0);
  });

  it('runs in the vectorize worker once the model look is sent', async () => {
    const { surface, diagonal, image, uvs } = await sheet;
    const service = new VectorizeService<BvhSurfaceQuery>((payload) => payload);
    service.handle({ kind: 'surface', modelKey: 'm', payload: surface });
    service.handle({ kind: 'appearance', modelKey: 'm', looks: [{ uvs, image, colors: null }] });
    const { result } = service.handle({
      kind: 'vectorize',
      modelKey: 'm',
      strokeKey: 's',
      input: { points: wobblyStroke(), rayDirections: null, normals: null },
      settings: {},
      modelDiagonal: diagonal,
      follow: { settings: DEFAULT_FOLLOW, halfWidth: 0.02 * diagonal },
    });
    expect(result.kind === 'curve' && result.follow?.followed).toBe(true);
    if (result.kind === 'curve') expect(meanOff(result.curve.curve)).toBeLessThan(TEXEL);
  });
});

describe('followStroke on a closed outline', () => {
  it('follows a dark ring round and keeps the curve closed', async () => {
    const R = 0.2;
    const ring = await texturedSheet({
      size: 1,
      cells: 40,
      textureSize: 512,
      paint: (u, v, out) => out.fill(Math.abs(Math.hypot(u - 0.5, v - 0.5) - R) < 0.005 ? 0.1 : 0.7),
    });
    const points: number[] = [];
    for (let a = 0; a <= 2 * Math.PI + 1e-9; a += 0.02) {
      const r = R + 0.008 * Math.sin(3 * a + 1);
      points.push(0.5 + r * Math.cos(a), 0.5 + r * Math.sin(a), 0);
    }
    const input = { points: Float64Array.from(points), rayDirections: null, normals: null };
    const context = { settings: DEFAULT_FOLLOW, appearance: ring.appearance, halfWidth: 0.02 * ring.diagonal };
    const { curve, outcome } = followStroke(input, ring.surface, {}, ring.diagonal, context);
    expect(outcome.followed, outcome.reason ?? '').toBe(true);
    expect(curve.closed).toBe(true);
    const c = curve.curve;
    // Closed: the last point repeats the first; every point on the ring.
    expect(Array.from(c.subarray(c.length - 3))).toEqual(Array.from(c.subarray(0, 3)));
    let worst = 0;
    for (let i = 0; i < c.length; i += 3) worst = Math.max(worst, Math.abs(Math.hypot(c[i] - 0.5, c[i + 1] - 0.5) - R));
    expect(worst).toBeLessThan(2 / 512);
    expect(curve.keys.length / KEY_STRIDE).toBeGreaterThanOrEqual(3);
  });
});
