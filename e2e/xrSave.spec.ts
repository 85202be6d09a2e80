import { expect, test } from '@playwright/test';
import { qaState } from './helpers';
import { drawAcross, storedSessions } from './persistence';
import { enterXr, openXrApp, pressPanelItem } from './xrHelpers';

/**
 * Saving from inside an immersive session (emulated HoloLens 2): the panel's Save keeps the session file in
 * IndexedDB (a headset has no Downloads folder at hand); ending the session saves again and offers Export all.
 */

// It draws its stroke on the desktop first: the desktop layout's size, not the XR project's small canvas.
test.use({ viewport: { width: 900, height: 640 } });

test('Save on the XR panel keeps the drawing in IndexedDB; leaving XR saves and offers the export', async ({
  page,
}) => {
  await openXrApp(page, 'hololens2');
  await drawAcross(page, 0.5, 1);
  await enterXr(page, 'ar');
  await pressPanelItem(page, 'right', 'save-drawing');
  await expect.poll(async () => (await storedSessions(page)).length).toBe(1);
  const [saved] = await storedSessions(page);
  const session = JSON.parse(saved.text);
  expect(session.format).toBe('draw2vector-session');
  expect(session.document.records.filter((r: { typeName: string }) => r.typeName === 'stroke')).toHaveLength(1);
  expect(session.model.libraryId).toBe('rock-slab-lite');

  // Start over needs a second press: the first only arms it.
  await pressPanelItem(page, 'right', 'start-over');
  expect((await qaState(page)).strokes).toHaveLength(1);

  await pressPanelItem(page, 'right', 'exit-xr');
  await page.waitForFunction(() => !window.draw2vector!.state().xr.presenting);
  await expect.poll(async () => (await storedSessions(page)).length).toBe(2);
  await expect(page.getByTestId('offer-export-all')).toBeVisible();
  expect((await qaState(page)).strokes).toHaveLength(1);
});
