import { readFileSync } from 'node:fs';
import { expect, type Page, test } from '@playwright/test';
import { parseStudyResultsCsv } from '../src/core/study/resultsCsv';
import { collectErrors, openApp, qaState } from './helpers';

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
