import { expect, type Page } from '@playwright/test';
import type { QAState } from '../src/qa/qaHandle';

/** Collects console errors and uncaught exceptions of a page, for "no console errors" checks. */
export function collectErrors(page: Page): string[] {
  const errors: string[] = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  return errors;
}

export async function qaState(page: Page): Promise<QAState> {
  return page.evaluate(() => window.draw2vector!.state());
}

/** Opens the app and waits until its first load (default model or ?model=) has settled. */
export async function openApp(page: Page, query = ''): Promise<QAState> {
  await page.goto(`/${query}`);
  await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 120_000 });
  return qaState(page);
}

/** Waits for the next successful load after `previousCount`, or fails with the error it showed. */
export async function waitForLoad(page: Page, previousCount: number, timeout = 150_000): Promise<QAState> {
  await page.waitForFunction(
    (n) => {
      const s = window.draw2vector!.state();
      return !s.loading && (s.loadCount > n || s.messages.some((m) => m.level === 'error'));
    },
    previousCount,
    { timeout },
  );
  const state = await qaState(page);
  expect(state.loadCount, `load failed: ${JSON.stringify(state.messages)}`).toBeGreaterThan(previousCount);
  return state;
}

/** Waits until a load has finished (failed or not) and returns the error messages shown since `sinceLog`. */
export async function waitForLoadError(page: Page, sinceLog: number): Promise<string[]> {
  await page.waitForFunction(
    (n) => {
      const s = window.draw2vector!.state();
      return !s.loading && s.messages.slice(n).some((m) => m.level === 'error');
    },
    sinceLog,
    { timeout: 120_000 },
  );
  const state = await qaState(page);
  return state.messages
    .slice(sinceLog)
    .filter((m) => m.level === 'error')
    .map((m) => m.text);
}

/** Waits until the vectorize worker holds the current model's surface (`state().vectorizer.ready`). */
export async function waitForVectorizer(page: Page, timeout = 60_000): Promise<void> {
  await page.waitForFunction(() => window.draw2vector!.state().vectorizer.ready, null, { timeout });
}

/** Drags the mouse with the button down through client positions, `steps` moves per segment. */
export async function dragThrough(page: Page, points: { x: number; y: number }[], steps: number): Promise<void> {
  await page.mouse.move(points[0].x, points[0].y);
  await page.mouse.down();
  for (const p of points.slice(1)) await page.mouse.move(p.x, p.y, { steps });
  await page.mouse.up();
}
