import { expect, type Page, test } from '@playwright/test';
import type { QASample, QAState } from '../src/qa/qaHandle';
import { cubeObj } from '../tests/helpers/fixtures';
import { collectErrors, dragThrough, openApp, qaState, waitForLoad, waitForVectorizer } from './helpers';

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
const samplesOf = async (page: Page, id: string) =>
  (await page.evaluate((strokeId) => window.draw2vector!.strokeSamples(strokeId), id))!;
const diagonalOf = (s: QAState) => Math.hypot(...s.model!.bboxSize);
const distance = (a: Vec3, b: Vec3) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

/** The default tolerance of the vectorizer, as a fraction of the model diagonal (options.ts). */
const TOLERANCE = 0.0028;

/** Draws a gentle S across the rock's front face (z = 0.24) and returns its stroke id. */
async function drawS(page: Page): Promise<string> {
  const path: Vec3[] = [
    [-0.7, 0.7, 0.24],
    [-0.35, 0.45, 0.24],
    [0, 0.55, 0.24],
    [0.35, 0.75, 0.24],
    [0.7, 0.5, 0.24],
  ];
  const points = [];
  for (const p of path) points.push(await screenOf(page, p));
  await dragThrough(page, points, 15);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  return (await qaState(page)).strokes[0].id;
}

/** Distance from a point to the polyline through a stroke's samples (model space). */
function distanceToStroke(p: Vec3, samples: QASample[]): number {
  let best = Infinity;
  for (let i = 1; i < samples.length; i++) {
    const a = samples[i - 1].p;
    const b = samples[i].p;
    const ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    const len2 = ab[0] ** 2 + ab[1] ** 2 + ab[2] ** 2;
    const t = len2 > 0 ? Math.min(1, Math.max(0, (ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / len2)) : 0;
    best = Math.min(best, Math.hypot(ap[0] - ab[0] * t, ap[1] - ab[1] * t, ap[2] - ab[2] * t));
  }
  return best;
}

test.describe('vectorizing a drawn stroke in the worker', () => {
  test('a mouse stroke on the default rock becomes a few keys and a curve on the surface', async ({ page }) => {
    const errors = collectErrors(page);
    const opened = await openApp(page);
    await waitForVectorizer(page);
    const id = await drawS(page);
    const samples = await samplesOf(page, id);
    const drawn = await qaState(page);
    const D = diagonalOf(opened);

    const v = (await page.evaluate((strokeId) => window.draw2vector!.vectorize(strokeId), id))!;
    expect(v).not.toBeNull();
    expect(v.closed).toBe(false);
    expect(typeof v.workerMs).toBe('number');
    expect(Number.isFinite(v.workerMs)).toBe(true);
    expect(v.keys).toHaveLength(v.keyCount * 3);
    expect(v.curve).toHaveLength(v.curvePointCount * 3);
    expect(v.keyCount).toBeGreaterThanOrEqual(2);
    expect(v.keyCount, `${v.keyCount} keys for ${samples.length} samples`).toBeLessThanOrEqual(0.25 * samples.length);
    expect(v.curvePointCount).toBeGreaterThanOrEqual(v.keyCount);

    // Every curve vertex (and key) lies on the surface, measured on the main thread's own BVH.
    const off = await page.evaluate(
      ({ curve, keys }) => {
        const qa = window.draw2vector!;
        const d = (a: number[]) => {
          const out: number[] = [];
          for (let i = 0; i < a.length; i += 3) out.push(qa.surfaceDistance(a[i], a[i + 1], a[i + 2]) ?? Infinity);
          return out;
        };
        return { curve: d(curve), keys: d(keys) };
      },
      { curve: v.curve, keys: v.keys },
    );
    expect(Math.max(...off.curve), 'largest curve vertex distance to the surface').toBeLessThanOrEqual(1e-4 * D);
    expect(Math.max(...off.keys), 'largest key distance to the surface').toBeLessThanOrEqual(1e-4 * D);

    // It starts where the pen went down and ends where it came up, and follows the stroke in between.
    const at = (a: number[], i: number): Vec3 => [a[3 * i], a[3 * i + 1], a[3 * i + 2]];
    expect(distance(at(v.curve, 0), samples[0].p)).toBeLessThanOrEqual(TOLERANCE * D);
    expect(distance(at(v.curve, v.curvePointCount - 1), samples[samples.length - 1].p)).toBeLessThanOrEqual(
      TOLERANCE * D,
    );
    let worst = 0;
    for (let i = 0; i < v.curvePointCount; i++) worst = Math.max(worst, distanceToStroke(at(v.curve, i), samples));
    expect(worst, 'largest curve distance to the stroke').toBeLessThanOrEqual(2 * TOLERANCE * D);

    test.info().annotations.push({
      type: 'vectorized',
      description: `${samples.length} samples → ${v.keyCount} keys, ${v.curvePointCount} curve points in ${v.workerMs.toFixed(1)} ms; off surface ≤ ${Math.max(...off.curve).toExponential(1)}, from stroke ≤ ${(worst / D).toExponential(2)} D`,
    });

    // It ran in the vectorize worker; the document is untouched.
    expect(page.workers().some((w) => w.url().includes('vectorize.worker'))).toBe(true);
    const after = await qaState(page);
    expect(after.strokes).toEqual(drawn.strokes);
    expect(await samplesOf(page, id)).toEqual(samples);
    expect(after.messages.filter((m) => m.level === 'error')).toEqual([]);
    expect(errors).toEqual([]);
  });

  test('a newer job for the same stroke supersedes the older; bad input rejects and changes nothing', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    const id = await drawS(page);
    const before = await qaState(page);
    const samplesBefore = await samplesOf(page, id);

    // Two calls without awaiting the first: the first resolves null, the second to the curve.
    const [first, second] = await page.evaluate((strokeId) => {
      const qa = window.draw2vector!;
      const a = qa.vectorize(strokeId);
      const b = qa.vectorize(strokeId, { tolerance: 0.002 });
      return Promise.all([a, b]);
    }, id);
    expect(first).toBeNull();
    expect(second).not.toBeNull();
    expect(second!.keyCount).toBeGreaterThanOrEqual(2);
    // A later job for the same stroke runs normally again.
    const third = await page.evaluate((strokeId) => window.draw2vector!.vectorize(strokeId), id);
    expect(third?.keyCount).toBeGreaterThanOrEqual(2);

    // Unknown stroke and a bad setting: rejected with a message naming the stroke.
    const rejection = (strokeId: string, settings?: Record<string, unknown>) =>
      page.evaluate(
        ([s, o]) =>
          window.draw2vector!.vectorize(s as string, o as Record<string, number>).then(
            () => null,
            (e: Error) => e.message,
          ),
        [strokeId, settings] as const,
      );
    const unknown = await rejection('stroke:nope');
    expect(unknown).toContain('stroke:nope');
    expect(unknown).toMatch(/no such stroke/);
    const badSetting = await rejection(id, { tolerance: -1 });
    expect(badSetting).toContain(id);
    expect(badSetting).toContain('tolerance');

    // Nothing drawn changed.
    const after = await qaState(page);
    expect(after.strokes).toEqual(before.strokes);
    expect(await samplesOf(page, id)).toEqual(samplesBefore);
    expect(after.vectorizer.ready).toBe(true);
    expect(errors).toEqual([]);
  });

  test('another model gets its own surface in the worker; its strokes vectorize against it', async ({ page }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    const rockStroke = await drawS(page);

    const before = await qaState(page);
    await page
      .getByTestId('file-input')
      .setInputFiles({ name: 'cube.obj', mimeType: 'text/plain', buffer: Buffer.from(cubeObj({ scale: 3 })) });
    const cube = await waitForLoad(page, before.loadCount);
    expect(cube.model?.name).toBe('cube.obj');
    await waitForVectorizer(page);

    // The rock's stroke belongs to the rock's drawing, not this one.
    const gone = await page.evaluate(
      (id) =>
        window.draw2vector!.vectorize(id).then(
          () => null,
          (e: Error) => e.message,
        ),
      rockStroke,
    );
    expect(gone).toContain(rockStroke);

    const box = (await page.getByTestId('viewport').boundingBox())!;
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    await dragThrough(
      page,
      [
        { x: cx - 60, y: cy + 10 },
        { x: cx, y: cy - 15 },
        { x: cx + 60, y: cy + 10 },
      ],
      15,
    );
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const id = (await qaState(page)).strokes[0].id;
    const v = (await page.evaluate((strokeId) => window.draw2vector!.vectorize(strokeId), id))!;
    expect(v.keyCount).toBeGreaterThanOrEqual(2);
    const D = diagonalOf(cube);
    const worst = await page.evaluate((curve) => {
      let max = 0;
      for (let i = 0; i < curve.length; i += 3)
        max = Math.max(max, window.draw2vector!.surfaceDistance(curve[i], curve[i + 1], curve[i + 2]) ?? Infinity);
      return max;
    }, v.curve);
    expect(worst).toBeLessThanOrEqual(1e-4 * D);
    expect(errors).toEqual([]);
  });
});
