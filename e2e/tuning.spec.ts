import { expect, type Page, test } from '@playwright/test';
import { collectErrors, dragThrough, openApp, qaState, waitForLoad, waitForVectorizer } from './helpers';

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
const tuning = async (page: Page) => (await qaState(page)).tuning;
const colorsOf = (page: Page, id: string) =>
  page.evaluate((curveId) => window.draw2vector!.curveColors(curveId, 7), id);

/** Draws a wavy stroke across the rock's front face (z = 0.24), slowly enough for a dense stroke. */
async function drawWave(page: Page): Promise<void> {
  const path: Vec3[] = [
    [-0.7, 0.6, 0.24],
    [-0.45, 0.75, 0.24],
    [-0.2, 0.5, 0.24],
    [0.05, 0.72, 0.24],
    [0.3, 0.45, 0.24],
    [0.55, 0.7, 0.24],
  ];
  const points = [];
  for (const p of path) points.push(await screenOf(page, p));
  await dragThrough(page, points, 18);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
}

/** Types a tolerance (% of D) and waits until its preview has come back from the worker. */
async function setTolerance(page: Page, pct: string): Promise<void> {
  await page.getByTestId('tuning-tolerance').fill(pct);
  await page.getByTestId('tuning-tolerance').press('Enter');
  await page.waitForFunction((p) => {
    const t = window.draw2vector!.state().tuning;
    return !t.pending && t.preview !== null && Math.abs(t.settings.tolerancePct - Number(p)) < 1e-9;
  }, pct);
}

test.describe('live tuning of selected curves', () => {
  test('a tolerance change previews new keys with a heat map; Accept is one undo step', async ({ page }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    await drawWave(page);
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    const original = (await qaState(page)).curves[0];
    expect(original.sourceStrokeId).not.toBeNull();

    // Nothing selected: no tuning section.
    await expect(page.getByTestId('tuning-panel')).toBeHidden();
    await page.evaluate((id) => window.draw2vector!.selectCurve(id), original.id);
    await expect(page.getByTestId('tuning-panel')).toBeVisible();
    await expect(page.getByTestId('tuning-warning')).toContainText('key edits');
    let t = await tuning(page);
    expect(t.active).toBe(true);
    expect(t.curveIds).toEqual([original.id]);
    expect(t.excluded).toEqual([]);
    expect(t.preview).toBeNull();
    // Every control says what it does.
    for (const id of [
      'tuning-tolerance-slider',
      'tuning-tolerance',
      'tuning-smoothing',
      'tuning-kind',
      'tuning-samples',
      'tuning-follow',
      'heatmap-toggle',
      'tuning-accept',
      'tuning-discard',
    ]) {
      const title = await page
        .getByTestId(id)
        .evaluate((el) => el.getAttribute('title') ?? el.closest('[title]')?.getAttribute('title') ?? '');
      expect(title.length, `${id} has a tooltip`).toBeGreaterThan(10);
    }

    // A looser tolerance: fewer keys in the preview; the document is untouched.
    await setTolerance(page, '1');
    t = await tuning(page);
    const loose = t.preview![0];
    expect(loose.curveId).toBe(original.id);
    expect(loose.keyCount).toBeLessThan(original.keyCount);
    expect((await qaState(page)).curves[0].keyCount).toBe(original.keyCount);
    expect(t.heatmap).not.toBeNull();
    expect(t.heatmap!.curveId).toBe(original.id);
    expect(t.heatmap!.units).toBe('m');
    expect(t.heatmap!.max).toBeCloseTo(loose.maxDistance, 9);
    await expect(page.getByTestId('heatmap-legend')).toBeVisible();
    const looseLegend = await page.getByTestId('heatmap-tick-2').textContent();
    expect(looseLegend).toMatch(/mm|cm/);
    await expect(page.getByTestId('heatmap-tick-0')).toHaveText('0.0 mm');
    const looseColors = (await colorsOf(page, original.id))!;
    expect(looseColors).toHaveLength(7);
    // A ramp, not the curve's own colour: the samples differ from each other.
    expect(new Set(looseColors.map((c) => c.join())).size).toBeGreaterThan(1);

    // A tight tolerance: more keys, nearer the stroke; the heat map and its legend change.
    await setTolerance(page, '0.05');
    t = await tuning(page);
    const tight = t.preview![0];
    expect(tight.keyCount).toBeGreaterThan(loose.keyCount);
    expect(tight.maxDistance).toBeLessThan(loose.maxDistance);
    expect(t.heatmap!.max).toBeCloseTo(tight.maxDistance, 9);
    await expect(page.getByTestId('heatmap-tick-2')).not.toHaveText(looseLegend!);
    const tightColors = (await colorsOf(page, original.id))!;
    expect(tightColors).not.toEqual(looseColors);

    // The trade-off curve: 10 tolerances, computed in the worker once tuning started, a job per tolerance.
    await page.waitForFunction(() => {
      const t = window.draw2vector!.state().tuning;
      return !t.tradeoffPending && t.tradeoff?.length === 10;
    });
    t = await tuning(page);
    expect(t.tradeoff).toHaveLength(10);
    expect(t.tradeoff![0].tolerance).toBeCloseTo(0.0005, 12);
    expect(t.tradeoff![9].reductionPct).toBeGreaterThan(t.tradeoff![0].reductionPct);
    expect(t.tradeoff![9].maxPctD).toBeGreaterThan(t.tradeoff![0].maxPctD);

    // A bad value is refused with a message; the preview stays.
    await page.getByTestId('tuning-tolerance').fill('9');
    await page.getByTestId('tuning-tolerance').press('Enter');
    await expect(page.getByTestId('tuning-error')).toContainText('between 0.01 % and 5 % of the model diagonal');
    t = await tuning(page);
    expect(t.settings.tolerancePct).toBe(0.05);
    expect(t.preview![0].keyCount).toBe(tight.keyCount);

    // Pictures to look at: the view with the heat map, and the section with its legend and chart (once drawn).
    await page.screenshot({ path: test.info().outputPath('tuning-preview.png') });
    // Tall enough for the whole section to be in view.
    await page.setViewportSize({ width: 1280, height: 1500 });
    await page.getByTestId('tuning-panel').scrollIntoViewIfNeeded();
    await page.waitForFunction(() => {
      const canvas = document.querySelector<HTMLCanvasElement>('[data-testid="tradeoff-chart"]')!;
      const pixels = canvas.getContext('2d')?.getImageData(0, 0, canvas.width, canvas.height).data;
      return !!pixels?.some((v, i) => i % 4 === 3 && v > 0);
    });
    await page.getByTestId('tuning-panel').screenshot({ path: test.info().outputPath('tuning-panel.png') });
    await page.setViewportSize({ width: 900, height: 640 });

    // Accept: the curve takes the preview's keys, in one undo step.
    const undoBefore = (await qaState(page)).history.undo;
    await page.getByTestId('tuning-accept').click();
    await page.waitForFunction((n) => window.draw2vector!.state().curves[0].keyCount === n, tight.keyCount);
    let state = await qaState(page);
    expect(state.history.undo).toBe(undoBefore + 1);
    expect(state.tuning.preview).toBeNull();
    expect(state.curves[0].pointCount).toBe(tight.pointCount);
    expect(state.curves[0].keys).not.toEqual(original.keys);
    expect(state.curves[0].smoothing).toBe('catmull-rom');

    // Undo restores the old curve.
    expect(await page.evaluate(() => window.draw2vector!.undo())).toBe(true);
    state = await qaState(page);
    expect(state.curves[0].keyCount).toBe(original.keyCount);
    expect(state.curves[0].keys).toEqual(original.keys);

    // Discard drops a preview without touching the curve; so does Escape (it deselects).
    await setTolerance(page, '2');
    await page.getByTestId('tuning-discard').click();
    expect((await tuning(page)).preview).toBeNull();
    expect((await colorsOf(page, original.id))!).toHaveLength(1); // its own colour again
    await setTolerance(page, '3');
    await page.keyboard.press('Escape');
    await page.waitForFunction(() => window.draw2vector!.state().tuning.preview === null);
    expect((await qaState(page)).curves[0].keyCount).toBe(original.keyCount);
    expect(errors).toEqual([]);
  });

  test('a Tapline curve in the selection is excluded, with a note; the heat map toggle colours the rest', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    await drawWave(page);
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    const vectorized = (await qaState(page)).curves[0].id;

    await page.getByTestId('tool-vector').click();
    for (const p of [
      [-0.6, 0.2, 0.24],
      [-0.2, 0.25, 0.24],
      [0.2, 0.15, 0.24],
    ] as Vec3[]) {
      const at = await screenOf(page, p);
      await page.mouse.click(at.x, at.y);
    }
    await page.keyboard.press('Enter');
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 2);
    const state = await qaState(page);
    const tapline = state.curves.find((c) => c.id !== vectorized)!;
    expect(tapline.sourceStrokeId).toBeNull();

    // The Tapline curve alone: nothing to tune, and the note says why.
    await page.evaluate((id) => window.draw2vector!.selectCurve(id), tapline.id);
    await expect(page.getByTestId('tuning-panel')).toBeVisible();
    await expect(page.getByTestId('tuning-excluded')).toContainText('Tapline');
    let t = await tuning(page);
    expect(t.curveIds).toEqual([]);
    expect(t.excluded).toEqual([
      { curveId: tapline.id, reason: 'no freehand stroke (drawn with Tapline, or left by the eraser)' },
    ]);
    await expect(page.getByTestId('tuning-tolerance')).toBeDisabled();

    // With the vectorized curve beside it, only that one is tuned.
    await page.evaluate((id) => window.draw2vector!.toggleCurveInSelection(id), vectorized);
    t = await tuning(page);
    expect(t.curveIds).toEqual([vectorized]);
    expect(t.excluded.map((e) => e.curveId)).toEqual([tapline.id]);

    // The heat map toggle colours the vectorized curve as it is (no preview); the Tapline keeps its colour.
    await page.getByTestId('heatmap-toggle').check();
    await page.waitForFunction(() => window.draw2vector!.state().tuning.heatmap !== null);
    t = await tuning(page);
    expect(t.preview).toBeNull();
    expect(t.heatmap!.curveId).toBe(vectorized);
    expect((await colorsOf(page, vectorized))!).toHaveLength(7);
    expect((await colorsOf(page, tapline.id))!).toHaveLength(1);
    await setTolerance(page, '0.5');
    t = await tuning(page);
    expect(t.preview!.map((p) => p.curveId)).toEqual([vectorized]);
    await page.getByTestId('heatmap-toggle').uncheck();
    await page.getByTestId('tuning-discard').click();
    expect((await colorsOf(page, vectorized))!).toHaveLength(1);
    expect(errors).toEqual([]);
  });

  test('an answer made from an older record of the curve never lands; another model drops the tuning', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    await drawWave(page);
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    const original = (await qaState(page)).curves[0];
    await page.evaluate((id) => window.draw2vector!.selectCurve(id), original.id);
    await setTolerance(page, '1');
    await page.getByTestId('tuning-accept').click();
    await page.waitForFunction((n) => window.draw2vector!.state().curves[0].keyCount !== n, original.keyCount);

    // Another tolerance asked, and the curve undone before the worker answers (one task: nothing answers between).
    await page.evaluate(() => {
      const input = document.querySelector<HTMLInputElement>('[data-testid="tuning-tolerance"]')!;
      input.value = '0.2';
      input.dispatchEvent(new Event('change'));
      window.draw2vector!.undo();
    });
    await page.waitForFunction(() => !window.draw2vector!.state().tuning.pending);
    let t = await tuning(page);
    expect(t.preview).toBeNull();
    expect(t.stale).toMatch(/changed while it was re-vectorized/);
    await expect(page.getByTestId('tuning-status')).toContainText('changed while it was re-vectorized');
    await expect(page.getByTestId('tuning-accept')).toBeDisabled();
    let state = await qaState(page);
    expect(state.curves[0].keys).toEqual(original.keys);
    // The curve as it is now tunes as usual.
    await setTolerance(page, '0.3');
    t = await tuning(page);
    expect(t.stale).toBeNull();
    expect(t.preview![0].curveId).toBe(original.id);

    // A drag step waiting for its debounce and a preview: another model drops both, nothing lands there.
    await page.evaluate(() => {
      const slider = document.querySelector<HTMLInputElement>('[data-testid="tuning-tolerance-slider"]')!;
      slider.value = String(Number(slider.max) / 2);
      slider.dispatchEvent(new Event('input'));
    });
    expect((await tuning(page)).pending).toBe(true);
    const loads = (await qaState(page)).loadCount;
    await page.getByTestId('library-select').selectOption('rock-slab-lite');
    await waitForLoad(page, loads);
    t = await tuning(page);
    expect(t.active).toBe(false);
    expect(t.pending).toBe(false);
    expect(t.preview).toBeNull();
    expect(t.tradeoff).toBeNull();
    expect(t.tradeoffPending).toBe(false);
    await expect(page.getByTestId('tuning-panel')).toBeHidden();
    state = await qaState(page);
    expect(state.curves).toEqual([]);
    expect(errors).toEqual([]);
  });
});
