import { expect, type Page, test } from '@playwright/test';
import { collectErrors, qaState } from './helpers';
import { enterXr, frames, openXrApp, press, pressPanelItem, type Vec3, xrState } from './xrHelpers';

/**
 * Study mode through the XR 3D panel (emulated HoloLens 2, select events alone): the Study row starts the
 * training, one air-tap stroke through the ten dots is an attempt, scored, and its status shows on the panel.
 */

async function panelLabel(page: Page, id: string): Promise<string> {
  const item = (await xrState(page)).panel.items.find((i) => i.id === id);
  expect(item, `panel item ${id}`).toBeTruthy();
  return item!.label;
}

/** The right hand 15 cm in front of a model point (model +z, the front face), aiming at it. */
async function aimAt(page: Page, p: Vec3, n: number): Promise<void> {
  const [target, origin] = (await page.evaluate(
    (q) => [window.draw2vector!.modelToWorld(q), window.draw2vector!.modelToWorld([q[0], q[1], q[2] + 0.15])],
    p,
  )) as [Vec3, Vec3];
  await page.evaluate(
    ({ origin, target, n }) => {
      const e = window.__xrEmulator!;
      const d = [target[0] - origin[0], target[1] - origin[1], target[2] - origin[2]];
      const l = Math.hypot(d[0], d[1], d[2]);
      // −Z towards d, level roll (as xrHelpers.lookRotation, inlined for the page).
      const [x, y, z] = [d[0] / l, d[1] / l, d[2] / l];
      const yaw = Math.atan2(-x, -z);
      const pitch = Math.asin(y);
      const cy = Math.cos(yaw / 2);
      const sy = Math.sin(yaw / 2);
      const cp = Math.cos(pitch / 2);
      const sp = Math.sin(pitch / 2);
      e.setPose(
        'right',
        { x: origin[0], y: origin[1], z: origin[2] },
        { x: cy * sp, y: sy * cp, z: -sy * sp, w: cy * cp },
      );
      return e.nextFrame(n);
    },
    { origin, target, n },
  );
}

test('hololens2: one training attempt through the 3D panel', async ({ page }) => {
  test.setTimeout(360_000);
  const errors = collectErrors(page);
  await openXrApp(page, 'hololens2');
  await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
  await enterXr(page, 'ar');
  await page.waitForFunction(() => window.draw2vector!.state().xr.sources.length === 2);
  expect(await panelLabel(page, 'study-task')).toBe('Training');
  // The method steps through its values on the panel, like the task; back to Freehand for the training.
  expect(await panelLabel(page, 'study-method')).toBe('Freehand');
  await pressPanelItem(page, 'right', 'study-method');
  await expect.poll(async () => (await qaState(page)).study?.method).toBe('freehand-vectorize');
  await frames(page, 2);
  expect(await panelLabel(page, 'study-method')).toBe('Vectorize');
  for (let i = 0; i < 3; i++) await pressPanelItem(page, 'right', 'study-method');
  await expect.poll(async () => (await qaState(page)).study?.method).toBe('freehand');

  // Start on the panel: study mode opens (the reference copy beside the model) and the training runs.
  await pressPanelItem(page, 'right', 'study-start');
  await expect.poll(async () => (await qaState(page)).study?.dots?.length ?? 0, { timeout: 60_000 }).toBe(10);
  await expect.poll(async () => (await qaState(page)).study?.active).toBe(true);
  await frames(page, 2);
  expect(await panelLabel(page, 'study-start')).toBe('Stop');
  const dots = (await qaState(page)).study!.dots!;

  // One stroke through the dots: aimed at dot 1, pressed, swept through the others, released.
  await aimAt(page, dots[0], 6);
  await press(page, 'right', 1, 2);
  for (let i = 1; i < dots.length; i++) {
    for (let k = 1; k <= 3; k++) {
      const t = k / 3;
      const a = dots[i - 1];
      const b = dots[i];
      await aimAt(page, [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])], 1);
    }
  }
  await press(page, 'right', 0, 3);
  await expect.poll(async () => (await qaState(page)).study?.attempts.length, { timeout: 60_000 }).toBe(1);
  const study = (await qaState(page)).study!;
  const attempt = study.attempts[0];
  expect(attempt).toMatchObject({ task: 'training', method: 'freehand', attempt: 1, referenceKind: 'dots' });
  expect(attempt.strokeId).toBe((await qaState(page)).strokes[0].id);
  expect(attempt.dotsReached).toBeGreaterThan(0);
  expect(attempt.freehand!.pointCount).toBeGreaterThan(10);
  for (const [name, v] of Object.entries(attempt.freehand!)) expect(Number.isFinite(v), `freehand.${name}`).toBe(true);
  // The duration is the stroke's own sample-timestamp span.
  const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), attempt.strokeId!))!;
  expect(attempt.durationMs).toBeGreaterThan(0);
  expect(attempt.durationMs).toBe(samples[samples.length - 1].t - samples[0].t);
  // The panel's narrow label shows the short status; the full line is in the QA state.
  await frames(page, 2);
  expect(study.status).toMatch(/^Attempt 1: /);
  const seconds = `${(attempt.durationMs / 1000).toFixed(1)} s`;
  expect(study.shortStatus).toBe(attempt.done ? `1: done ${seconds}` : `1: ${seconds} repeat`);
  expect(await panelLabel(page, 'study-status')).toBe(study.shortStatus);

  // Finish on the panel ends the task; the questionnaire waits on the page.
  await pressPanelItem(page, 'right', 'study-finish');
  await expect.poll(async () => (await qaState(page)).study?.questionnaireOpen).toBe(true);
  expect((await qaState(page)).study!.active).toBe(false);
  expect(errors).toEqual([]);
});
