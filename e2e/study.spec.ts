import { readFileSync } from 'node:fs';
import { expect, type Page, test } from '@playwright/test';
import { boundsDiagonal } from '../src/core/model/inspectMesh';
import { parseStudyResultsCsv } from '../src/core/study/resultsCsv';
import { scoreAttempt } from '../src/core/study/scores';
import { collectErrors, dragThrough, openApp, qaState, waitForVectorizer } from './helpers';

/**
 * Study mode on the built-in rock (issue 14, the paper's user study): the training task with a scripted mouse
 * path through the ten numbered dots (a 0.5 s limit asks to repeat, 600 s is done), a Task 1 attempt drawn along
 * the reference fault line and scored, the questionnaire, Export results read back with the core parser, and
 * the attempts restored after a reload.
 */

type Vec3 = [number, number, number];

async function study(page: Page) {
  const s = (await qaState(page)).study;
  expect(s, 'state().study').toBeTruthy();
  return s!;
}

/** Client positions of model points (all must be in view). */
async function screenOf(page: Page, points: Vec3[]): Promise<{ x: number; y: number }[]> {
  const screen = await page.evaluate((ps) => ps.map((p) => window.draw2vector!.modelToScreen(p)), points);
  for (const s of screen) expect(s?.inView, 'a study point is in view').toBe(true);
  return screen.map((s) => ({ x: s!.x, y: s!.y }));
}

/**
 * One stroke through `points` in small steps. With `holdMs` the button stays down that long at the first point,
 * so the stroke's own sample timestamps surely span more than that, however fast the machine.
 */
async function strokeThrough(page: Page, points: { x: number; y: number }[], steps: number, holdMs = 0): Promise<void> {
  const before = (await study(page)).attempts.length;
  await page.mouse.move(points[0].x, points[0].y);
  await page.mouse.down();
  if (holdMs > 0) {
    await page.waitForTimeout(holdMs);
    // A move in place: the held time is in the stroke's samples.
    await page.mouse.move(points[0].x + 0.5, points[0].y);
  }
  for (const p of points.slice(1)) await page.mouse.move(p.x, p.y, { steps });
  await page.mouse.up();
  await expect.poll(async () => (await study(page)).attempts.length, { timeout: 60_000 }).toBe(before + 1);
}

async function setNumber(page: Page, testId: string, value: string): Promise<void> {
  const input = page.getByTestId(testId);
  await input.fill(value);
  await input.press('Tab');
}

async function openStudy(page: Page): Promise<void> {
  await page.getByTestId('study-toggle').click();
  await expect(page.getByTestId('study-panel')).toBeVisible();
  await expect.poll(async () => (await study(page)).dots?.length ?? 0, { timeout: 60_000 }).toBe(10);
}

test('training, a Task 1 attempt, the questionnaire, export and restore', async ({ page }) => {
  test.setTimeout(300_000);
  const errors = collectErrors(page);
  await openApp(page);
  await openStudy(page);
  let s = await study(page);
  expect(s.task).toBe('training');
  expect(s.timeLimitMs).toBe(20_000);
  expect(s.deltaPctD).toBe(0.5);
  expect(s.copyOffset![0]).toBeLessThan(0); // the reference copy stands to the left
  await page.getByTestId('viewport').screenshot({ path: test.info().outputPath('study-training.png') });

  // (a) Training with a 0.5 s limit: the scripted stroke joins the ten dots but takes longer: repeat.
  await setNumber(page, 'study-time-limit', '0.5');
  await page.getByTestId('study-start').click();
  await expect.poll(async () => (await study(page)).active).toBe(true);
  const dots = await screenOf(page, (await study(page)).dots!);
  await strokeThrough(page, dots, 6, 700);
  s = await study(page);
  const first = s.attempts[0];
  expect(first).toMatchObject({ task: 'training', method: 'freehand', attempt: 1, done: false, dotsReached: 10 });
  expect(first.durationMs).toBeGreaterThan(500);
  expect(s.active).toBe(true); // training repeats until done
  await expect(page.getByTestId('study-status')).toContainText('repeat');

  // With 600 s the same path is done, and the training stops.
  await page.getByTestId('study-start').click(); // Stop: the settings unlock
  await setNumber(page, 'study-time-limit', '600');
  await page.getByTestId('study-start').click();
  await strokeThrough(page, dots, 6);
  s = await study(page);
  expect(s.attempts[1]).toMatchObject({
    task: 'training',
    attempt: 2,
    done: true,
    dotsReached: 10,
    timeLimitMs: 600_000,
  });
  expect(s.active).toBe(false);
  await expect(page.getByTestId('study-status')).toContainText('done in');

  // (b) Task 1: a stroke along the reference fault line, scored against it.
  await page.getByTestId('study-task').selectOption('task1');
  await expect.poll(async () => (await study(page)).reference?.kind).toBe('fault');
  await page.getByTestId('viewport').screenshot({ path: test.info().outputPath('study-task1.png') });
  s = await study(page);
  expect(s.reference!.closed).toBe(false);
  await page.getByTestId('study-start').click();
  const along = await screenOf(
    page,
    s.reference!.sample.filter((_, i) => i % 4 === 0),
  );
  await strokeThrough(page, along, 4);
  s = await study(page);
  const task1 = s.attempts[2];
  expect(task1).toMatchObject({ task: 'task1', method: 'freehand', attempt: 1, referenceKind: 'fault', curve: null });
  expect(task1.freehand!.coverage).toBeGreaterThan(0);
  expect(Number.isFinite(task1.freehand!.meanPctD)).toBe(true);
  expect(task1.freehand!.meanPctD).toBeLessThan(task1.freehand!.maxPctD + 1e-12);
  expect(task1.freehand!.bytes).toBeGreaterThan(0);
  // The same score, recomputed here with the core scorer from the stroke's samples and the full reference.
  const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), task1.strokeId!))!;
  const model = (await qaState(page)).model!;
  const D = boundsDiagonal({ min: model.bboxMin as Vec3, max: model.bboxMax as Vec3 });
  const again = scoreAttempt(
    Float64Array.from(samples.flatMap((q) => q.p)),
    Float64Array.from(s.reference!.points),
    D,
    {
      delta: s.deltaPctD / 100,
      referenceClosed: s.reference!.closed,
    },
  );
  expect(s.reference!.points.length / 3).toBe(task1.referencePoints);
  const close = (a: number, b: number) => Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b), 1e-300);
  for (const [name, mine, recorded] of [
    ['mean', again.meanPctD, task1.freehand!.meanPctD],
    ['max', again.maxPctD, task1.freehand!.maxPctD],
    ['coverage', again.coverage, task1.freehand!.coverage],
    ['smoothness', again.smoothness.meanDeg, task1.freehand!.smoothMeanDeg],
  ] as const)
    expect(close(mine, recorded), `${name}: ${mine} vs ${recorded}`).toBe(true);
  expect(again.pointCount).toBe(task1.freehand!.pointCount);
  expect(task1.durationMs).toBe(samples[samples.length - 1].t - samples[0].t);
  await expect(page.getByTestId('study-result-row')).toHaveCount(3);

  // The questionnaire after the task.
  await page.getByTestId('study-finish').click();
  await expect(page.getByTestId('study-questionnaire')).toBeVisible();
  await page.getByTestId('study-q-responsiveness-5').check();
  await page.getByTestId('study-q-editing-4').check();
  await page.getByTestId('study-q-detail-3').check();
  await page.getByTestId('study-q-note').fill('Dots, then the fault: fine, "quick"');
  await page.getByTestId('study-q-save').click();
  await expect(page.getByTestId('study-questionnaire')).toBeHidden();
  s = await study(page);
  expect(s.answers).toEqual([
    expect.objectContaining({ participant: 'P01', task: 'task1', responsiveness: 5, editing: 4, detail: 3 }),
  ]);

  // (c) Export results: the CSV reads back, with the core parser, as exactly what the QA handle holds.
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('study-export').click()]);
  expect(download.suggestedFilename()).toMatch(/^study-results-.*\.csv$/);
  const parsed = parseStudyResultsCsv(readFileSync((await download.path())!, 'utf8'));
  expect(parsed.attempts).toEqual(s.attempts);
  expect(parsed.answers).toEqual(s.answers);

  // (d) A reload (a crash) loses nothing: attempts and answers come back from the autosave.
  await page.reload();
  await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 120_000 });
  await expect.poll(async () => (await study(page)).attempts.length, { timeout: 30_000 }).toBe(3);
  const restored = await study(page);
  expect(restored.attempts).toEqual(s.attempts);
  expect(restored.answers).toEqual(s.answers);
  expect(restored.task).toBe('task1');
  await page.getByTestId('study-toggle').click();
  await expect(page.getByTestId('study-result-row')).toHaveCount(3);
  expect(errors).toEqual([]);
});

test('the study panel fits the side panel at 900, 1280 and 1400 px', async ({ page }) => {
  await openApp(page);
  await openStudy(page);
  for (const width of [900, 1280, 1400]) {
    await page.setViewportSize({ width, height: 800 });
    const fits = await page.getByTestId('study-panel').evaluate((panel) => {
      const box = panel.getBoundingClientRect();
      const inside = [...panel.querySelectorAll('input, select, button, table')].every((el) => {
        const r = el.getBoundingClientRect();
        return r.left >= box.left - 0.5 && r.right <= box.right + 0.5;
      });
      return { inside, scroll: panel.scrollWidth <= panel.clientWidth };
    });
    expect(fits, `at ${width} px`).toEqual({ inside: true, scroll: true });
  }
});

test('the faint overlay draws the reference on the drawable copy too, and only when asked', async ({ page }) => {
  await openApp(page);
  await openStudy(page);
  await page.getByTestId('study-task').selectOption('task1');
  await expect.poll(async () => (await study(page)).reference?.kind).toBe('fault');
  const sample = (await study(page)).reference!.sample.filter((_, i) => i % 6 === 3);
  const where = await screenOf(page, sample);
  const pixels = () => page.evaluate((ps) => ps.map((p) => window.draw2vector!.readPixel(p.x, p.y)), where);
  const off = await pixels();
  await page.getByTestId('study-faint').check();
  const on = await pixels();
  // Yellow over the rock: red and green rise where the line lies on the drawable copy.
  const yellower = on.filter((c, i) => c[0] + c[1] - (off[i][0] + off[i][1]) > 30).length;
  expect(yellower, `${yellower} of ${on.length} points turned yellow`).toBeGreaterThanOrEqual(Math.ceil(on.length / 2));
  await page.getByTestId('study-faint').uncheck();
  expect(await pixels()).toEqual(off);
});

test('a drawn curve as the reference (a copy, hidden meanwhile); two quick vectorized attempts both get their curve', async ({
  page,
}) => {
  test.setTimeout(180_000);
  const errors = collectErrors(page);
  await openApp(page);
  await waitForVectorizer(page);
  // A stroke across the front face, vectorized: the curve to make the reference.
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const across = [0.4, 0.47, 0.54, 0.61].map((f) => ({ x: box.x + f * box.width, y: box.y + 0.5 * box.height }));
  await dragThrough(page, across, 8);
  await expect.poll(async () => (await qaState(page)).strokes.length).toBe(1);
  const curveId = (await page.evaluate(() => window.draw2vector!.vectorizeStrokes()))[0];
  expect(curveId).toBeTruthy();
  const curve = (await qaState(page)).curves.find((c) => c.id === curveId)!;

  await openStudy(page);
  await page.getByTestId('study-task').selectOption('task1');
  await expect(page.getByTestId('study-use-selected')).toBeDisabled();
  // Selected after Study opened: the button follows the selection.
  await page.evaluate((id) => window.draw2vector!.selectCurve(id), curveId);
  await expect(page.getByTestId('study-use-selected')).toBeEnabled();
  await page.getByTestId('study-use-selected').click();
  let s = await study(page);
  expect(s.reference).toMatchObject({ kind: 'curve', curveId, pointCount: curve.pointCount, closed: curve.closed });
  expect(s.hiddenCurveIds).toEqual([curveId]);
  const points = s.reference!.points;
  expect(points.slice(0, 3 * 3)).toEqual(
    (await page.evaluate((id) => window.draw2vector!.curvePoints(id), curveId))!.slice(0, 9),
  );
  // The curve undone away: the reference is the copy still, never the built-in fault line.
  await page.evaluate(() => window.draw2vector!.undo());
  await expect.poll(async () => (await qaState(page)).curves.length).toBe(0);
  s = await study(page);
  expect(s.reference).toMatchObject({ kind: 'curve', pointCount: curve.pointCount });
  expect(s.reference!.points).toEqual(points);

  // Two strokes right after one another with "vectorize": the second waits for the first's vectorize.
  await page.getByTestId('study-method').selectOption('freehand-vectorize');
  await page.getByTestId('study-start').click();
  await expect.poll(async () => (await study(page)).active).toBe(true);
  // Locked while the task runs.
  await expect(page.getByTestId('study-method')).toBeDisabled();
  await expect(page.getByTestId('study-participant')).toBeDisabled();
  const along = await screenOf(
    page,
    s.reference!.sample.filter((_, i) => i % 8 === 0),
  );
  await dragThrough(page, along, 3);
  await dragThrough(
    page,
    along.map((p) => ({ x: p.x, y: p.y + 4 })),
    2,
  );
  await expect.poll(async () => (await study(page)).attempts.length, { timeout: 60_000 }).toBe(2);
  s = await study(page);
  const state = await qaState(page);
  expect(s.attempts.map((a) => a.attempt)).toEqual([1, 2]);
  for (const a of s.attempts) {
    expect(a).toMatchObject({ task: 'task1', method: 'freehand-vectorize', referenceKind: 'curve', note: null });
    expect(a.curve, `attempt ${a.attempt} has its curve`).not.toBeNull();
    expect(state.curves.find((c) => c.id === a.curveId)?.sourceStrokeId).toBe(a.strokeId);
  }
  expect(new Set(s.attempts.map((a) => a.strokeId)).size).toBe(2);
  // Study closed: the reference curve's view would show again (it is gone here; the list empties).
  await page.getByTestId('study-toggle').click();
  expect((await study(page)).hiddenCurveIds).toEqual([]);
  expect(errors).toEqual([]);
});
