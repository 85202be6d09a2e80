import { describe, expect, it } from 'vitest';
import { distancesToPolyline } from '../../../src/core/metrics/polylineDistance';
import { rockSlabTruthTraces } from '../../../src/core/model/rockSlabTruth';
import {
  bandOutline,
  dotsAlong,
  frontFaceTest,
  longestRun,
  polylineLength,
  rockStudyLayout,
  TRAINING_DOT_COUNT,
  zigzagDots,
} from '../../../src/core/study/tasks';

const line = (x0: number, x1: number, y: number, n: number): Float64Array => {
  const out = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) out.set([x0 + ((x1 - x0) * i) / (n - 1), y, 0], i * 3);
  return out;
};

describe('study task geometry', () => {
  it('longestRun keeps the longest stretch, wrapping round a closed loop', () => {
    // x = 0..9; keep x ≤ 2 or x ≥ 7: open → 0,1,2 (3 points); closed → 7,8,9,0,1,2 (6 points).
    const p = line(0, 9, 0, 10);
    const keep = (x: number) => x <= 2 || x >= 7;
    expect([...longestRun(p, false, keep)].filter((_, i) => i % 3 === 0)).toEqual([0, 1, 2]);
    expect([...longestRun(p, true, keep)].filter((_, i) => i % 3 === 0)).toEqual([7, 8, 9, 0, 1, 2]);
    expect(longestRun(p, false, () => false).length).toBe(0);
  });

  it('zigzag dots alternate between two lines at even arc-length steps, whichever way the second runs', () => {
    const a = line(0, 1, 0, 11);
    const b = line(1, 0, 1, 5); // reversed on purpose
    const dots = zigzagDots(a, b, 4, 0, 1);
    expect([...dots]).toEqual(
      [0, 0, 0, 1 / 3, 1, 0, 2 / 3, 0, 0, 1, 1, 0].map((v, i) => (i % 3 === 0 ? expect.closeTo(v, 12) : v)),
    );
    expect(dotsAlong(line(0, 2, 0, 3), 3)).toEqual(Float64Array.from([0, 0, 0, 1, 0, 0, 2, 0, 0]));
  });

  it('bandOutline closes the band between two contacts with straight crossings', () => {
    const outline = bandOutline(line(0, 1, 0, 3), line(0, 1, 0.1, 3), 0.02);
    // Perimeter: 1 + 0.1 + 1 + 0.1 (the closing segment back to the first point included).
    const closedLength =
      polylineLength(outline) + Math.hypot(outline[0] - outline.at(-3)!, outline[1] - outline.at(-2)!);
    expect(closedLength).toBeCloseTo(2.2, 12);
    expect(outline.slice(0, 3)).toEqual(Float64Array.from([0, 0, 0]));
  });
});

describe("the rock's built-in references", () => {
  const bounds = {
    min: [-1, 0, -0.2256] as [number, number, number],
    max: [1, 1.16, 0.2267] as [number, number, number],
  };
  const traces = rockSlabTruthTraces({}, { spacingM: 0.003 });
  const layout = rockStudyLayout(traces, bounds, 0.003)!;

  it('Task 1 is an open stretch of the true fault trace, on the front face', () => {
    const fault = traces.find((t) => t.kind === 'fault')!;
    expect(layout.fault.closed).toBe(false);
    const front = frontFaceTest(bounds);
    for (let i = 0; i < layout.fault.points.length; i += 3)
      expect(front(layout.fault.points[i], layout.fault.points[i + 1], layout.fault.points[i + 2])).toBe(true);
    expect(Math.max(...distancesToPolyline(layout.fault.points, fault.points, true))).toBe(0);
    // It crosses the face from near the bottom to near the top (the slab is 1.16 m high).
    expect(polylineLength(layout.fault.points)).toBeGreaterThan(1);
  });

  it('Task 2 is a closed outline whose long sides are two adjacent footwall contacts', () => {
    expect(layout.outline.closed).toBe(true);
    const contacts = traces.filter((t) => t.kind === 'contact' && t.wall === 'footwall');
    const near = distancesToPolyline(layout.outline.points, Float64Array.from(contacts.flatMap((c) => [...c.points])));
    // All but the two short crossings lie on contacts.
    const onContacts = near.filter((d) => d < 1e-9).length;
    expect(onContacts / near.length).toBeGreaterThan(0.85);
  });

  it('ten training dots, deterministic, on the front face', () => {
    expect(layout.dots.length).toBe(3 * TRAINING_DOT_COUNT);
    const again = rockStudyLayout(rockSlabTruthTraces({}, { spacingM: 0.003 }), bounds, 0.003)!;
    expect(again.dots).toEqual(layout.dots);
    const front = frontFaceTest(bounds);
    for (let i = 0; i < layout.dots.length; i += 3)
      expect(front(layout.dots[i], layout.dots[i + 1], layout.dots[i + 2])).toBe(true);
  });

  it('no layout without a fault trace', () => {
    expect(rockStudyLayout([], bounds, 0.003)).toBeNull();
  });
});
