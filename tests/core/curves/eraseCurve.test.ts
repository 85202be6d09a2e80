import { beforeAll, describe, expect, it } from 'vitest';
import { buildCurve } from '../../../src/core/curves/buildCurve';
import { type CurvePiece, type ErasableCurve, eraseFromCurve } from '../../../src/core/curves/eraseCurve';
import { curveLength } from '../../../src/core/curves/measure';
import { createRandom } from '../../../src/core/math/random';
import { PlaneSurface, SphereSurface } from '../../../src/core/surface/analyticSurfaces';
import type { SurfaceQuery } from '../../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';
import type { TestSurface } from '../../helpers/surfaces';
import { coarseRock, keysAt, rockKeys, worstDistanceToSurface } from './fixtures';

const plane = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });

function curveOn(surface: SurfaceQuery, xyz: number[], closed: boolean): ErasableCurve {
  const keys = keysAt(surface, xyz);
  const built = buildCurve(keys, closed, 'catmull-rom', surface, 20);
  return { keys, points: built.points, keyIndex: built.keyIndex, closed: built.closed };
}

/** A straight open curve along x from 0 to 10 with keys every unit. */
const line = (): ErasableCurve => curveOn(plane, Array.from({ length: 11 }, (_, k) => [k, 0, 0]).flat(), false);

/** Distance from (x, y, z) to a polyline. */
function distanceTo(line: Float64Array, x: number, y: number, z: number): number {
  let best = Infinity;
  const m = line.length / 3;
  for (let j = 0; j < Math.max(1, m - 1); j++) {
    const e = j * 3;
    const f = m === 1 ? e : e + 3;
    const ex = line[f] - line[e];
    const ey = line[f + 1] - line[e + 1];
    const ez = line[f + 2] - line[e + 2];
    const len2 = ex * ex + ey * ey + ez * ez;
    let t = len2 > 0 ? ((x - line[e]) * ex + (y - line[e + 1]) * ey + (z - line[e + 2]) * ez) / len2 : 0;
    t = Math.max(0, Math.min(1, t));
    best = Math.min(best, Math.hypot(line[e] + t * ex - x, line[e + 1] + t * ey - y, line[e + 2] + t * ez - z));
  }
  return best;
}

/** The invariants every piece keeps; `scale` is the size of the scene. */
function checkPiece(
  piece: CurvePiece,
  original: ErasableCurve,
  eraser: Float64Array,
  radius: number,
  surface: SurfaceQuery,
  scale: number,
  /** How far a cut point may move putting a chord point onto the surface (the chord's sagitta). */
  sagitta = 1e-9 * scale,
): void {
  const n = piece.points.length / 3;
  expect(n).toBeGreaterThanOrEqual(2);
  expect(piece.closed).toBe(false);
  expect(worstDistanceToSurface(surface, piece.points)).toBeLessThanOrEqual(1e-9 * scale);
  // Keys: exact at their points, starting and ending the piece.
  const count = piece.keys.length / KEY_STRIDE;
  expect(piece.keyIndex.length).toBe(count);
  expect(piece.keyIndex[0]).toBe(0);
  expect(piece.keyIndex[count - 1]).toBe(n - 1);
  for (let k = 0; k < count; k++) {
    if (k > 0) expect(piece.keyIndex[k]).toBeGreaterThan(piece.keyIndex[k - 1]);
    const p = piece.keyIndex[k] * 3;
    // Exact up to the rounding of projecting a key that already lies on the surface.
    for (let c = 0; c < 3; c++)
      expect(Math.abs(piece.points[p + c] - piece.keys[k * KEY_STRIDE + c])).toBeLessThanOrEqual(1e-12 * scale);
  }
  // Interior points are original points; the ends lie on the original polyline, up to the sagitta of
  // putting a chord point back onto a curved surface.
  const originals = new Set<string>();
  for (let i = 0; i < original.points.length; i += 3) originals.add(original.points.subarray(i, i + 3).join(','));
  for (let i = 1; i < n - 1; i++) expect(originals.has(piece.points.subarray(i * 3, i * 3 + 3).join(','))).toBe(true);
  for (const i of [0, n - 1])
    expect(
      distanceTo(original.points, piece.points[i * 3], piece.points[i * 3 + 1], piece.points[i * 3 + 2]),
    ).toBeLessThan(sagitta);
  // Nothing left within the eraser's reach (the cut points sit on its edge, up to that sagitta).
  for (let i = 0; i < n; i++)
    expect(distanceTo(eraser, piece.points[i * 3], piece.points[i * 3 + 1], piece.points[i * 3 + 2])).toBeGreaterThan(
      i === 0 || i === n - 1 ? radius - sagitta : radius * (1 - 1e-9),
    );
}

describe('eraseFromCurve on a plane', () => {
  it('erasing the middle leaves two pieces with cut keys at the eraser edge', () => {
    const curve = line();
    const eraser = new Float64Array([5, -1, 0, 5, 1, 0]);
    const result = eraseFromCurve(curve, eraser, 0.5, plane);
    expect(result?.pieces.length).toBe(2);
    const [a, b] = result!.pieces;
    for (const piece of result!.pieces) checkPiece(piece, curve, eraser, 0.5, plane, 10);
    const keyXs = (p: CurvePiece) =>
      Array.from({ length: p.keys.length / KEY_STRIDE }, (_, k) => p.keys[k * KEY_STRIDE]);
    expect(keyXs(a).map((x) => +x.toFixed(9))).toEqual([0, 1, 2, 3, 4, 4.5]);
    expect(keyXs(b).map((x) => +x.toFixed(9))).toEqual([5.5, 6, 7, 8, 9, 10]);
    expect(curveLength(a.points)).toBeCloseTo(4.5, 9);
    expect(curveLength(b.points)).toBeCloseTo(4.5, 9);
  });

  it('erasing an end leaves one piece that keeps the other end', () => {
    const curve = line();
    const eraser = new Float64Array([10.2, 0.1, 0]);
    const result = eraseFromCurve(curve, eraser, 0.7, plane);
    expect(result?.pieces.length).toBe(1);
    const piece = result!.pieces[0];
    checkPiece(piece, curve, eraser, 0.7, plane, 10);
    expect(Array.from(piece.points.subarray(0, 3))).toEqual([0, 0, 0]);
    const end = 10.2 - Math.sqrt(0.49 - 0.01);
    expect(piece.points[piece.points.length - 3]).toBeCloseTo(end, 9);
  });

  it('erases along the whole capsule between far-apart eraser samples', () => {
    const curve = line();
    // Both eraser points are 3 away from the curve; the segment between them crosses it at x = 2.
    const eraser = new Float64Array([0, -3, 0, 4, 3, 0]);
    const result = eraseFromCurve(curve, eraser, 0.25, plane);
    expect(result?.pieces.length).toBe(2);
    for (const piece of result!.pieces) checkPiece(piece, curve, eraser, 0.25, plane, 10);
  });

  it('cuts a closed curve once into one open piece starting after the cut', () => {
    const xyz = Array.from({ length: 12 }, (_, k) => [
      3 * Math.cos((k / 12) * 2 * Math.PI),
      3 * Math.sin((k / 12) * 2 * Math.PI),
      0,
    ]).flat();
    const curve = curveOn(plane, xyz, true);
    for (const angle of [0, 1, Math.PI]) {
      const eraser = new Float64Array([3.5 * Math.cos(angle), 3.5 * Math.sin(angle), 0]);
      const result = eraseFromCurve(curve, eraser, 0.8, plane);
      expect(result?.pieces.length).toBe(1);
      const piece = result!.pieces[0];
      checkPiece(piece, curve, eraser, 0.8, plane, 10);
      // It starts just after the cut (counter-clockwise) and ends just before it.
      const start = Math.atan2(piece.points[1], piece.points[0]);
      const n = piece.points.length / 3;
      const end = Math.atan2(piece.points[n * 3 - 2], piece.points[n * 3 - 3]);
      const wrap = (a: number) => (((a % (2 * Math.PI)) + 3 * Math.PI) % (2 * Math.PI)) - Math.PI;
      expect(wrap(start - angle)).toBeGreaterThan(0.1);
      expect(wrap(start - angle)).toBeLessThan(0.3);
      expect(wrap(end - angle)).toBeLessThan(-0.1);
      expect(wrap(end - angle)).toBeGreaterThan(-0.3);
      expect(curveLength(piece.points)).toBeGreaterThan(curveLength(curve.points) - 2);
    }
  });

  it('cuts a closed curve twice into two pieces', () => {
    const xyz = Array.from({ length: 8 }, (_, k) => [
      2 * Math.cos((k / 8) * 2 * Math.PI),
      2 * Math.sin((k / 8) * 2 * Math.PI),
      0,
    ]).flat();
    const curve = curveOn(plane, xyz, true);
    const eraser = new Float64Array([0, -3, 0, 0, 3, 0]);
    const result = eraseFromCurve(curve, eraser, 0.3, plane);
    expect(result?.pieces.length).toBe(2);
    for (const piece of result!.pieces) checkPiece(piece, curve, eraser, 0.3, plane, 10);
  });

  it('erasing everything leaves no piece; missing leaves the curve untouched (null)', () => {
    const curve = line();
    expect(eraseFromCurve(curve, new Float64Array([-1, 0, 0, 11, 0, 0]), 0.1, plane)).toEqual({ pieces: [] });
    expect(eraseFromCurve(curve, new Float64Array([0, 5, 0, 10, 5, 0]), 1, plane)).toBeNull();
    expect(eraseFromCurve(curve, new Float64Array(0), 1, plane)).toBeNull();
    // Grazing at exactly the radius erases nothing.
    expect(eraseFromCurve(curve, new Float64Array([5, 1, 0]), 1, plane)).toBeNull();
    const dot: ErasableCurve = {
      keys: keysAt(plane, [1, 1, 0]),
      points: new Float64Array([1, 1, 0]),
      keyIndex: new Int32Array([0]),
      closed: false,
    };
    expect(eraseFromCurve(dot, new Float64Array([1.2, 1, 0]), 0.5, plane)).toEqual({ pieces: [] });
    expect(eraseFromCurve(dot, new Float64Array([3, 1, 0]), 0.5, plane)).toBeNull();
    expect(() => eraseFromCurve(curve, new Float64Array([5, 0, 0]), Number.NaN, plane)).toThrow(RangeError);
  });

  it('drops slivers shorter than 1% of the radius', () => {
    const curve = line();
    // Leaves [10 − 0.001, 10] at the end: 0.2% of the radius.
    const result = eraseFromCurve(curve, new Float64Array([10 - 0.501, 0, 0]), 0.5, plane);
    expect(result?.pieces.length).toBe(1);
    expect(curveLength(result!.pieces[0].points)).toBeCloseTo(10 - 1.001, 9);
  });
});

describe('eraseFromCurve on curved surfaces', () => {
  it('keeps pieces on a sphere', () => {
    const sphere = new SphereSurface({ center: [0, 0, 0], radius: 2 });
    const xyz = Array.from({ length: 10 }, (_, k) => [Math.cos(k * 0.6), Math.sin(k * 0.6), 1.2]).flat();
    const curve = curveOn(sphere, xyz, false);
    const eraser = keysAt(sphere, [0.2, -0.3, 2, 1, 1, 1.5, 1.4, 1, 1]).filter((_, i) => i % KEY_STRIDE < 3);
    const result = eraseFromCurve(curve, eraser, 0.15, sphere);
    expect(result).not.toBeNull();
    expect(result!.pieces.length).toBeGreaterThanOrEqual(2);
    let longest = 0;
    for (let i = 3; i < curve.points.length; i += 3)
      longest = Math.max(longest, curveLength(curve.points.subarray(i - 3, i + 3)));
    for (const piece of result!.pieces) checkPiece(piece, curve, eraser, 0.15, sphere, 2, longest ** 2 / (8 * 2));
  });

  describe('on the rock', () => {
    let rock: TestSurface;
    beforeAll(async () => {
      rock = await coarseRock();
    }, 120_000);

    it('seeded eraser strokes: pieces on the surface, inside the original, clear of the eraser', () => {
      const random = createRandom(42);
      for (let trial = 0; trial < 12; trial++) {
        const closed = trial % 2 === 1;
        const keys = rockKeys(rock, 12 + trial, 300 + trial, closed);
        const built = buildCurve(keys, closed, 'catmull-rom', rock.surface, rock.diagonal);
        const curve: ErasableCurve = { keys, points: built.points, keyIndex: built.keyIndex, closed };
        // An eraser stroke: a few samples of the curve itself, pushed sideways, with far-apart samples.
        const n = built.points.length / 3;
        const eraser: number[] = [];
        let i = Math.floor(random() * n);
        for (let s = 0; s < 4; s++) {
          eraser.push(...built.points.subarray(i * 3, i * 3 + 3));
          eraser[eraser.length - 2] += (random() - 0.5) * 0.05;
          i = Math.min(n - 1, i + Math.floor(random() * n * 0.2));
        }
        const radius = 0.01 + random() * 0.03;
        const result = eraseFromCurve(curve, new Float64Array(eraser), radius, rock.surface);
        expect(result).not.toBeNull();
        for (const piece of result!.pieces)
          checkPiece(piece, curve, new Float64Array(eraser), radius, rock.surface, rock.diagonal);
      }
    });
  });
});
