import { expect, type Page, test } from '@playwright/test';
import type { QACurve, QAState } from '../src/qa/qaHandle';
import { collectErrors, dragThrough, openApp, qaState, waitForVectorizer } from './helpers';

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
const diagonalOf = (s: QAState) => Math.hypot(...s.model!.bboxSize);
const curveOf = async (page: Page, id: string): Promise<QACurve> =>
  (await qaState(page)).curves.find((c) => c.id === id)!;
const keyAt = (c: QACurve, k: number): Vec3 => [c.keys[k * 3], c.keys[k * 3 + 1], c.keys[k * 3 + 2]];

/** Largest distance from a curve's dense points to the surface (main-thread BVH), model units. */
async function offSurface(page: Page, id: string): Promise<number> {
  return page.evaluate((curveId) => {
    const qa = window.draw2vector!;
    const p = qa.curvePoints(curveId)!;
    let worst = 0;
    for (let i = 0; i < p.length; i += 3) worst = Math.max(worst, qa.surfaceDistance(p[i], p[i + 1], p[i + 2]) ?? 1e9);
    return worst;
  }, id);
}

/** A gentle arc across the rock's front face (z ≈ 0.24 m), drawn with the mouse. */
async function drawArc(page: Page): Promise<void> {
  const path: Vec3[] = [
    [-0.7, 0.55, 0.24],
    [-0.35, 0.7, 0.24],
    [0, 0.75, 0.24],
    [0.35, 0.7, 0.24],
    [0.7, 0.55, 0.24],
  ];
  const points = [];
  for (const p of path) points.push(await screenOf(page, p));
  await dragThrough(page, points, 12);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
}

test.describe('vector mode: vectorize, edit, erase, Tapline', () => {
  test('draw → vectorize → drag a key → undo → redo → insert → delete → erase paint → closed Tapline with its area', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    const opened = await openApp(page);
    const D = diagonalOf(opened);
    await waitForVectorizer(page);
    await drawArc(page);

    // Vectorize through the button; the bitmap is hidden so that the curve shows alone.
    await page.getByTestId('bitmap-policy').selectOption('hide');
    await expect(page.getByTestId('vectorize-status')).toContainText('1 stroke to vectorize');
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    let state = await qaState(page);
    const curve = state.curves[0];
    expect(curve.sourceStrokeId).toBe(state.strokes[0].id);
    expect(curve.keyCount).toBeGreaterThanOrEqual(2);
    expect(curve.closed).toBe(false);
    expect(await offSurface(page, curve.id)).toBeLessThan(1e-4 * D);
    expect(state.history.undo).toBe(2); // the stroke, then the vectorize step (curve + hidden bitmap)
    // The curve's line shows in its colour (the stroke's red) where the hidden paint was.
    const mid = curve.keys.length >= 6 ? keyAt(curve, Math.floor(curve.keyCount / 2)) : keyAt(curve, 0);
    const midScreen = await screenOf(page, mid);
    const px = await page.evaluate(({ x, y }) => window.draw2vector!.readPixel(x, y), midScreen);
    expect(px[0], `pixel ${px}`).toBeGreaterThan(150);
    expect(px[1]).toBeLessThan(110);

    // Vector mode: the cursor turns green; tap the curve to select it, its keys become handles.
    await page.getByTestId('tool-vector').click();
    expect((await qaState(page)).mode).toBe('vector');
    await page.mouse.move(midScreen.x + 3, midScreen.y + 40);
    await expect.poll(async () => (await qaState(page)).cursor.color).toBe('green');
    await page.mouse.click(midScreen.x, midScreen.y);
    expect((await qaState(page)).selection).toEqual({ curveId: curve.id, key: null });

    // Drag the middle key 8 cm up along the surface: the curve follows, stays on the surface, one undo step.
    const k = Math.floor(curve.keyCount / 2);
    const before = keyAt(curve, k);
    const from = await screenOf(page, before);
    const to = await screenOf(page, [before[0], before[1] + 0.08, before[2]]);
    const undoBefore = (await qaState(page)).history.undo;
    await dragThrough(page, [from, to], 8);
    let edited = await curveOf(page, curve.id);
    expect(edited.keys[k * 3 + 1] - before[1]).toBeGreaterThan(0.05);
    expect(await offSurface(page, curve.id)).toBeLessThan(1e-4 * D);
    expect(await page.evaluate(() => window.draw2vector!.surfaceDistance(0, 0, 0))).not.toBeNull();
    state = await qaState(page);
    expect(state.history.undo).toBe(undoBefore + 1);
    expect(state.selection).toEqual({ curveId: curve.id, key: k });

    // Undo puts the key back exactly; redo moves it again.
    await page.getByTestId('undo').click();
    expect(keyAt(await curveOf(page, curve.id), k)).toEqual(before);
    await page.keyboard.press('Control+Shift+Z');
    edited = await curveOf(page, curve.id);
    expect(edited.keys[k * 3 + 1] - before[1]).toBeGreaterThan(0.05);

    // Insert a key point by tapping the selected curve between two handles.
    const a = keyAt(edited, 0);
    const b = keyAt(edited, 1);
    const between: Vec3 = [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2];
    const onCurve = await page.evaluate(
      ({ id, p }) => {
        const pts = window.draw2vector!.curvePoints(id)!;
        let best = 0;
        let bestD = Infinity;
        for (let i = 0; i < pts.length; i += 3) {
          const d = Math.hypot(pts[i] - p[0], pts[i + 1] - p[1], pts[i + 2] - p[2]);
          if (d < bestD) {
            bestD = d;
            best = i;
          }
        }
        return [pts[best], pts[best + 1], pts[best + 2]] as [number, number, number];
      },
      { id: curve.id, p: between },
    );
    const tap = await screenOf(page, onCurve);
    await page.mouse.click(tap.x, tap.y);
    const inserted = await curveOf(page, curve.id);
    expect(inserted.keyCount).toBe(edited.keyCount + 1);
    expect((await qaState(page)).selection).toEqual({ curveId: curve.id, key: 1 });
    expect(await offSurface(page, curve.id)).toBeLessThan(1e-4 * D);

    // Delete the selected key point with the Delete key.
    await page.keyboard.press('Delete');
    expect((await curveOf(page, curve.id)).keyCount).toBe(edited.keyCount);

    // Eraser on the paint: show the bitmap again, erase across its middle; paint elsewhere stays.
    await page.evaluate(() => window.draw2vector!.selectCurve(null));
    await page.getByTestId('undo').click(); // the delete
    await page.getByTestId('undo').click(); // the insert
    await page.getByTestId('undo').click(); // the drag
    await page.getByTestId('undo').click(); // the vectorize: the paint shows again, no curve
    state = await qaState(page);
    expect(state.curves).toHaveLength(0);
    expect(state.strokes).toHaveLength(1);
    const paintedBefore = (await page.evaluate(() => window.draw2vector!.paintedTexels(0)))!.count;
    expect(paintedBefore).toBeGreaterThan(0);
    await page.getByTestId('tool-eraser').click();
    await page.evaluate(() => window.draw2vector!.setEraserRadius(0.03));
    const e1 = await screenOf(page, [0, 0.9, 0.24]);
    const e2 = await screenOf(page, [0, 0.55, 0.24]);
    await dragThrough(page, [e1, e2], 10);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 2);
    const paintedAfter = (await page.evaluate(() => window.draw2vector!.paintedTexels(0)))!.count;
    expect(paintedAfter).toBeLessThan(paintedBefore * 0.97);
    expect(paintedAfter).toBeGreaterThan(paintedBefore * 0.6);
    await page.getByTestId('undo').click();
    expect((await page.evaluate(() => window.draw2vector!.paintedTexels(0)))!.count).toBe(paintedBefore);
    await page.getByTestId('redo').click();
    expect((await page.evaluate(() => window.draw2vector!.paintedTexels(0)))!.count).toBe(paintedAfter);

    // Tapline a closed square (20 cm sides) on the front face and read its area: ≈ 0.04 m².
    await page.getByTestId('tool-vector').click();
    const corners: Vec3[] = [
      [-0.6, 0.15, 0.24],
      [-0.4, 0.15, 0.24],
      [-0.4, 0.35, 0.24],
      [-0.6, 0.35, 0.24],
    ];
    for (const c of corners) {
      const p = await screenOf(page, c);
      await page.mouse.click(p.x, p.y);
    }
    expect((await qaState(page)).draftKeys).toBe(4);
    const first = await screenOf(page, corners[0]);
    await page.mouse.click(first.x, first.y);
    state = await qaState(page);
    expect(state.draftKeys).toBe(0);
    const square = state.curves.find((c) => c.closed)!;
    expect(square.keyCount).toBe(4);
    expect(square.smoothing).toBe('none');
    expect(square.length).toBeGreaterThan(0.78);
    // The area is measured in the vectorize worker: null until it answers.
    await expect.poll(async () => (await curveOf(page, square.id)).area).not.toBeNull();
    const area = (await curveOf(page, square.id)).area!;
    expect(area).toBeGreaterThan(0.036);
    expect(area).toBeLessThan(0.046);
    await expect(page.getByTestId('curve-measure')).toContainText(/area \d+\.\d+ m²/);
    expect(await offSurface(page, square.id)).toBeLessThan(1e-4 * D);

    expect(errors).toEqual([]);
  });

  test('Shift+V vectorizes; scaling the model keeps the curve exact in model space and drawn on its keys', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    await drawArc(page);
    await page.locator('canvas').first().focus();
    await page.keyboard.press('Shift+V');
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    const [curve] = (await qaState(page)).curves;
    const points = await page.evaluate((id) => window.draw2vector!.curvePoints(id), curve.id);
    // Hide the paint so the pixel under a key is the curve's own.
    await page.evaluate(() => window.draw2vector!.undo());
    await page.getByTestId('bitmap-policy').selectOption('hide');
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    const [again] = (await qaState(page)).curves;
    expect(await page.evaluate((id) => window.draw2vector!.curvePoints(id), again.id)).toEqual(points);

    for (const scale of [2, 0.5]) {
      await page.evaluate((s) => window.draw2vector!.setModelScale(s), scale);
      const state = await qaState(page);
      expect(state.modelScale).toBeCloseTo(scale, 9);
      expect(await page.evaluate((id) => window.draw2vector!.curvePoints(id), again.id)).toEqual(points);
      const k = keyAt(again, Math.floor(again.keyCount / 2));
      const at = await screenOf(page, k);
      expect(at.inView).toBe(true);
      // The cursor's picker follows the scale: the surface under the key's pixel is at the key.
      const under = await page.evaluate(({ x, y }) => window.draw2vector!.screenToSurface(x, y), at);
      expect(Math.hypot(under!.point[0] - k[0], under!.point[1] - k[1], under!.point[2] - k[2])).toBeLessThan(0.01);
      const px = await page.evaluate(({ x, y }) => window.draw2vector!.readPixel(x, y), at);
      expect(px[0], `pixel ${px} at scale ${scale}`).toBeGreaterThan(150);
      expect(px[1]).toBeLessThan(110);
    }
    await expect(page.getByTestId('model-scale-label')).toHaveText('0.50×');
    await page.evaluate(() => window.draw2vector!.setModelScale(1));

    // The hidden paint comes back with one button, and goes again.
    expect((await qaState(page)).strokes[0].visible).toBe(false);
    await page.getByTestId('vectorized-show').click();
    expect((await qaState(page)).strokes[0].visible).toBe(true);
    await page.getByTestId('vectorized-hide').click();
    expect((await qaState(page)).strokes[0].visible).toBe(false);

    // The eraser across the curve's middle splits it into two new curves (one undo step with its paint stroke).
    await page.getByTestId('tool-eraser').click();
    await expect.poll(async () => (await qaState(page)).mode).toBe('eraser');
    await page.evaluate(() => window.draw2vector!.setEraserRadius(0.03));
    const mid = keyAt(again, Math.floor(again.keyCount / 2));
    const kept = keyAt(again, 0);
    const red = async (p: Vec3) => {
      const at = await screenOf(page, p);
      const px = await page.evaluate(({ x, y }) => window.draw2vector!.readPixel(x, y), at);
      return px[0] > 150 && px[1] < 110;
    };
    expect(await red(mid)).toBe(true);
    const from = await screenOf(page, [mid[0], mid[1] + 0.12, mid[2]]);
    const to = await screenOf(page, [mid[0], mid[1] - 0.12, mid[2]]);
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    await page.mouse.move(to.x, to.y, { steps: 10 });
    // While the eraser is still down, the curve already shows cut where it passed (the document is not
    // changed until the stroke ends): its middle is gone, its first key still drawn.
    await expect.poll(() => red(mid)).toBe(false);
    expect(await red(kept)).toBe(true);
    expect((await qaState(page)).curves.map((c) => c.id)).toEqual([again.id]);
    await page.mouse.up();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 2);
    expect(await red(mid)).toBe(false);
    const pieces = (await qaState(page)).curves;
    expect(pieces.map((c) => c.id)).not.toContain(again.id);
    expect(pieces.every((c) => !c.closed && c.sourceStrokeId === null)).toBe(true);
    const total = pieces.reduce((sum, c) => sum + c.length, 0);
    expect(total).toBeLessThan(again.length - 0.05);
    expect(total).toBeGreaterThan(again.length - 0.12);
    await page.getByTestId('undo').click();
    expect((await qaState(page)).curves.map((c) => c.id)).toEqual([again.id]);
    expect(errors).toEqual([]);
  });

  test('Tapline lines join exactly at a key point (snapping); S turns snapping off', async ({ page }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await page.getByTestId('tool-vector').click();
    await expect(page.getByTestId('snap-keys')).toBeChecked();
    const tap = async (p: Vec3) => {
      const at = await screenOf(page, p);
      await page.mouse.click(at.x, at.y);
    };
    /** A two-point Tapline, finished with Enter and deselected with Escape; returns its id. */
    const line = async (from: Vec3, to: Vec3): Promise<string> => {
      const before = (await qaState(page)).curves.map((c) => c.id);
      await tap(from);
      await tap(to);
      await page.keyboard.press('Enter');
      await page.keyboard.press('Escape');
      const state = await qaState(page);
      expect(state.selection).toBeNull();
      return state.curves.find((c) => !before.includes(c.id))!.id;
    };
    const a = await line([-0.6, 0.2, 0.24], [-0.3, 0.3, 0.24]);
    const aEnd = keyAt(await curveOf(page, a), 1);
    // Ending 5 mm beside A's end (within the pick tolerance of ~9 px): the key is A's, exactly.
    const b = await line([0.2, 0.5, 0.24], [aEnd[0] + 0.005, aEnd[1], 0.24]);
    expect(keyAt(await curveOf(page, b), 1)).toEqual(aEnd);

    await page.keyboard.press('s');
    await expect(page.getByTestId('snap-keys')).not.toBeChecked();
    expect((await qaState(page)).snapToKeys).toBe(false);
    const c = await line([0.2, 0.1, 0.24], [aEnd[0] + 0.005, aEnd[1], 0.24]);
    const cEnd = keyAt(await curveOf(page, c), 1);
    expect(Math.hypot(cEnd[0] - aEnd[0], cEnd[1] - aEnd[1], cEnd[2] - aEnd[2])).toBeGreaterThan(0.003);
    await page.getByTestId('snap-keys').check();
    expect((await qaState(page)).snapToKeys).toBe(true);
    expect(errors).toEqual([]);
  });
});
