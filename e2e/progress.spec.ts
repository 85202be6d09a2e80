import { type Download, expect, test } from '@playwright/test';
import { cubeObj } from '../tests/helpers/fixtures';
import { dragThrough, openApp, qaState } from './helpers';

test('a model load held by the network can be cancelled: the open model and its drawing stay', async ({ page }) => {
  const first = await openApp(page);
  let release: () => void = () => {};
  const held = new Promise<void>((resolve) => {
    release = resolve;
  });
  // The server answers only when the test says so: the load sits in its "Reading" stage meanwhile.
  await page.route('**/held/cube.obj', async (route) => {
    await held;
    await route.fulfill({ status: 200, contentType: 'text/plain', body: cubeObj() });
  });
  await page.getByTestId('url-input').fill('/held/cube.obj');
  await page.getByTestId('url-load').click();
  await expect(page.getByTestId('progress')).toBeVisible();
  await page.getByTestId('progress-cancel').click();
  await expect(page.getByTestId('progress')).toBeHidden();
  await expect(page.getByTestId('messages')).toContainText(`Loading cancelled: ${first.model!.name} stays open.`);
  release();
  // The late answer is dropped once it has loaded: still the first model, loaded once.
  await expect.poll(async () => (await qaState(page)).loadsDropped, { timeout: 60_000 }).toBe(1);
  const after = await qaState(page);
  expect(after.model!.name).toBe(first.model!.name);
  expect(after.loadCount).toBe(first.loadCount);
  expect(after.loading).toBe(false);
});

test('Export all can be cancelled from its progress bar: nothing is downloaded', async ({ page }) => {
  await openApp(page);
  const screen = async (p: [number, number, number]) =>
    (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
  await dragThrough(page, [await screen([-0.5, 0.6, 0.24]), await screen([0.5, 0.5, 0.24])], 10);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const downloads: Download[] = [];
  page.on('download', (d) => downloads.push(d));
  await page.locator('[data-testid="file-menu"] > summary').click();
  await page.getByTestId('export-zip').click();
  await page.getByTestId('progress-cancel').click();
  await expect(page.getByTestId('messages')).toContainText('Export cancelled: nothing was downloaded.');
  // One export runs at a time: CSV clicks are ignored until the cancelled ZIP has finished in its workers.
  // The first file to arrive is then the CSV's: the ZIP never was delivered.
  await expect
    .poll(
      async () => {
        if (downloads.length === 0) await page.getByTestId('export-csv').click();
        return downloads.length;
      },
      { timeout: 120_000, intervals: [500] },
    )
    .toBeGreaterThan(0);
  expect(downloads[0].suggestedFilename()).toMatch(/strokes\.csv$|curves\.csv$/);
  expect(downloads.some((d) => d.suggestedFilename().endsWith('.zip'))).toBe(false);
});
