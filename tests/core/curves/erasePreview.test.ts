import { describe, expect, it } from 'vitest';
import { buildCurve } from '../../../src/core/curves/buildCurve';
import { eraseFromCurve } from '../../../src/core/curves/eraseCurve';
import { ErasePreview } from '../../../src/core/curves/erasePreview';
import { createRandom } from '../../../src/core/math/random';
import { PlaneSurface } from '../../../src/core/surface/analyticSurfaces';
import { keysAt } from './fixtures';

const plane = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });

function curve(id: string, xyz: number[], closed: boolean) {
  const keys = keysAt(plane, xyz);
  return { id, keys, ...buildCurve(keys, closed, 'catmull-rom', plane, 20) };
}

/** Same polylines, point for point, to 1e-9. */
function expectSamePolylines(actual: number[][], expected: number[][]): void {
  expect(actual.length).toBe(expected.length);
  for (let k = 0; k < actual.length; k++) {
    expect(actual[k].length).toBe(expected[k].length);
    for (let i = 0; i < actual[k].length; i++) expect(actual[k][i]).toBeCloseTo(expected[k][i], 9);
  }
}

/** The eraser's first n points of a stroke, xyz. */
const upTo = (stroke: number[], n: number) => new Float64Array(stroke.slice(0, n * 3));

describe('ErasePreview (what the eraser will leave, while it is drawn)', () => {
  it('fed point by point, it leaves exactly what the committed cut leaves (a plane: cut ends agree)', () => {
    const line = curve('a', Array.from({ length: 11 }, (_, k) => [k, 0, 0]).flat(), false);
    const circle = curve(
      'b',
      Array.from({ length: 12 }, (_, k) => [
        3 + 2 * Math.cos((k * Math.PI) / 6),
        5 + 2 * Math.sin((k * Math.PI) / 6),
        0,
      ]).flat(),
      true,
    );
    // A wavy eraser stroke across both curves, 40 points, radius 0.3.
    const stroke: number[] = [];
    for (let i = 0; i < 40; i++) stroke.push(2 + 0.05 * i + 0.2 * Math.sin(i), -1 + (9 / 39) * i, 0);
    const preview = new ErasePreview(0.3);
    const grew = new Set<string>();
    for (let n = 1; n <= 40; n++) for (const id of preview.update([line, circle], upTo(stroke, n))) grew.add(id);
    expect([...grew].sort()).toEqual(['a', 'b']);
    for (const c of [line, circle]) {
      const committed = eraseFromCurve(c, new Float64Array(stroke), 0.3, plane)!.pieces.map((p) =>
        Array.from(p.points),
      );
      expectSamePolylines(
        preview.kept(c.id)!.map((p) => Array.from(p)),
        committed,
      );
    }
  });

  it('agrees with the committed cut whatever the batches the points come in (seeded)', () => {
    const random = createRandom(7);
    const line = curve('a', Array.from({ length: 21 }, (_, k) => [k * 0.5, Math.sin(k), 0]).flat(), false);
    for (let trial = 0; trial < 20; trial++) {
      const stroke: number[] = [];
      for (let i = 0; i < 30; i++) stroke.push(random() * 10, random() * 3 - 1.5, 0);
      const preview = new ErasePreview(0.2);
      for (let n = 0; n < 30; ) {
        n = Math.min(30, n + 1 + Math.floor(random() * 5));
        preview.update([line], upTo(stroke, n));
      }
      const cut = eraseFromCurve(line, new Float64Array(stroke), 0.2, plane);
      const kept = preview.kept('a');
      if (!cut) {
        expect(kept).toBeNull();
        continue;
      }
      const committed = cut.pieces.map((p) => Array.from(p.points));
      const shown = kept!.map((p) => Array.from(p));
      expectSamePolylines(shown, committed);
    }
  });

  it('an untouched curve has no preview; a one-point eraser erases a ball', () => {
    const line = curve('a', [0, 0, 0, 10, 0, 0], false);
    const preview = new ErasePreview(1);
    expect(preview.update([line], new Float64Array([5, 5, 0]))).toEqual([]);
    expect(preview.kept('a')).toBeNull();
    const ball = new ErasePreview(1);
    expect(ball.update([line], new Float64Array([5, 0, 0]))).toEqual(['a']);
    const [left, right] = ball.kept('a')!;
    expect(left.at(-3)).toBeCloseTo(4, 9);
    expect(right[0]).toBeCloseTo(6, 9);
  });
});
