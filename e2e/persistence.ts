import { type BrowserContext, chromium, expect, type Page, test } from '@playwright/test';
import { dragThrough, qaState } from './helpers';

/**
 * Helpers of the save-and-restore specs: persistent browser profiles (the default contexts of Playwright are
 * incognito-like and lose IndexedDB when they close), strokes drawn across the view, and waits on the autosave.
 */

/** A browser with a profile on disk, launched like the configured project (same Chromium, flags, base URL). */
export async function launchProfile(userDataDir: string): Promise<BrowserContext> {
  const use = test.info().project.use;
  return chromium.launchPersistentContext(userDataDir, {
    executablePath: use.launchOptions?.executablePath,
    args: use.launchOptions?.args,
    baseURL: use.baseURL,
    viewport: use.viewport ?? { width: 900, height: 640 },
    acceptDownloads: true,
  });
}

/** Opens the app at `query` and waits for its first load, the autosave's restore and the restored paint. */
export async function openAndWait(page: Page, query = ''): Promise<void> {
  await page.goto(`/${query}`);
  await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 120_000 });
  await page.evaluate(() => window.draw2vector!.whenPainted());
}

/**
 * Draws a horizontal stroke across the model at `row` (0..1 of the canvas height), between `from` and `to` of its
 * width (30 % to 70 %), and waits until the document has `expected` strokes. Both ends must hit the model.
 */
export async function drawAcross(page: Page, row: number, expected: number, from = 0.3, to = 0.7): Promise<void> {
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const y = box.y + box.height * row;
  const points = [0, 0.25, 0.5, 0.75, 1].map((f) => ({ x: box.x + box.width * (from + (to - from) * f), y }));
  for (const p of [points[0], points[points.length - 1]]) {
    const hit = await page.evaluate(([x, yy]) => window.draw2vector!.screenToSurface(x, yy), [p.x, p.y]);
    expect(hit, `the stroke at row ${row} must start and end on the model`).not.toBeNull();
  }
  await dragThrough(page, points, 6);
  await page.waitForFunction((n) => window.draw2vector!.state().strokes.length === n, expected);
}

/** Waits until every committed change is on disk (`savedRevision === revision`, nothing pending). */
export async function waitForSaved(page: Page): Promise<void> {
  await page.waitForFunction(() => {
    const a = window.draw2vector!.state().autosave;
    return a.revision > 0 && a.savedRevision === a.revision && a.pending === 0 && a.lastError === null;
  });
}

/** Stroke ids and sample counts of the open drawing, for comparing before and after a restore. */
export async function strokeSummary(page: Page): Promise<{ id: string; sampleCount: number }[]> {
  return (await qaState(page)).strokes.map((s) => ({ id: s.id, sampleCount: s.sampleCount }));
}

/** Opens the Drawing menu (its buttons are inside a <details>). */
export async function openDrawingMenu(page: Page): Promise<void> {
  const menu = page.getByTestId('file-menu');
  if (!(await menu.evaluate((d) => (d as HTMLDetailsElement).open))) await menu.locator('summary').click();
}

/** The session files saved into IndexedDB (`sessions` store), as {name, text}. */
export async function storedSessions(page: Page): Promise<{ name: string; text: string }[]> {
  return page.evaluate(
    () =>
      new Promise<{ name: string; text: string }[]>((resolve, reject) => {
        const open = indexedDB.open('draw2vector');
        open.onerror = () => reject(open.error);
        open.onsuccess = () => {
          const db = open.result;
          const request = db.transaction('sessions').objectStore('sessions').getAll();
          request.onsuccess = () => {
            resolve(request.result.map((s: { name: string; text: string }) => ({ name: s.name, text: s.text })));
            db.close();
          };
          request.onerror = () => reject(request.error);
        };
      }),
  );
}
