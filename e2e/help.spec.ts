import { expect, type Page, test } from '@playwright/test';
import { SHORTCUTS } from '../src/ui/shortcuts';
import { dragThrough, openApp, qaState, waitForVectorizer } from './helpers';

/**
 * Every visible control of the page without a tooltip: its own `title`, or (for a control inside a label)
 * the label's. Buttons that only close something (×) carry an aria-label and a title too.
 */
async function controlsWithoutTooltip(page: Page): Promise<string[]> {
  return page.evaluate(() => {
    const missing: string[] = [];
    const controls = document.querySelectorAll<HTMLElement>(
      'button, select, textarea, summary, input:not([type="hidden"]), [role="button"]',
    );
    for (const el of Array.from(controls)) {
      const box = el.getBoundingClientRect();
      if (box.width === 0 || box.height === 0 || el.closest('[hidden]')) continue;
      const label = el.closest('label');
      const tip = el.title || label?.title || '';
      if (tip.trim() === '')
        missing.push(
          `${el.tagName.toLowerCase()}${el.dataset.testid ? `[${el.dataset.testid}]` : ''} "${(el.textContent ?? '').trim().slice(0, 30)}"`,
        );
    }
    return missing;
  });
}

test('the ? key and the ? button open the help, which lists every shortcut; Escape and × close it', async ({
  page,
}) => {
  await openApp(page);
  // A stroke, so that an undo behind the help would show.
  const screen = async (p: [number, number, number]) =>
    (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
  await dragThrough(page, [await screen([-0.5, 0.6, 0.24]), await screen([0.5, 0.5, 0.24])], 8);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const overlay = page.getByTestId('help-overlay');
  await expect(overlay).toBeHidden();
  await page.keyboard.press('?');
  await expect(overlay).toBeVisible();
  const rows = overlay.getByTestId('help-row');
  await expect(rows).toHaveCount(SHORTCUTS.length);
  for (const s of SHORTCUTS) await expect(overlay).toContainText(s.action);
  // Behind the help, drawing keys rest, undo included.
  await page.keyboard.press('v');
  expect((await qaState(page)).mode).toBe('freehand');
  await page.keyboard.press('Control+z');
  expect((await qaState(page)).strokes.length).toBe(1);
  await page.keyboard.press('?');
  await expect(overlay).toBeHidden();
  await page.keyboard.press('?');
  await expect(overlay).toBeVisible();
  await page.keyboard.press('Escape');
  await expect(overlay).toBeHidden();
  await page.getByTestId('help-toggle').click();
  await expect(overlay).toBeVisible();
  await page.getByTestId('help-close').click();
  await expect(overlay).toBeHidden();
});

test('the single keys of the help do what their rows say', async ({ page }) => {
  await openApp(page);
  await page.locator('[data-testid="viewport"]').focus();
  const tool = async () => (await qaState(page)).mode;
  const listed = new Set(SHORTCUTS.map((s) => s.keys));
  for (const [key, mode] of [
    ['V', 'vector'],
    ['E', 'eraser'],
    ['B', 'freehand'],
  ] as const) {
    expect(listed.has(key)).toBe(true);
    await page.keyboard.press(key.toLowerCase());
    expect(await tool()).toBe(mode);
  }
  expect(listed.has('Shift+F')).toBe(true);
  const follow = async () => (await qaState(page)).follow.enabled;
  const before = await follow();
  await page.keyboard.press('Shift+F');
  expect(await follow()).toBe(!before);
  await page.keyboard.press('Shift+F');
  expect(await follow()).toBe(before);
  expect(listed.has('S')).toBe(true);
  const snap = (await qaState(page)).snapToKeys;
  await page.keyboard.press('s');
  expect((await qaState(page)).snapToKeys).toBe(!snap);
});

test('every visible control has a tooltip, with a curve selected and the drawing menu open', async ({ page }) => {
  await openApp(page);
  await waitForVectorizer(page);
  for (const tool of ['freehand', 'vector', 'eraser'] as const) {
    await page.evaluate((t) => window.draw2vector!.setTool(t), tool);
    expect(await controlsWithoutTooltip(page), tool).toEqual([]);
  }
  await page.evaluate(() => window.draw2vector!.setTool('freehand'));
  const screen = async (p: [number, number, number]) =>
    (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
  await dragThrough(page, [await screen([-0.5, 0.6, 0.24]), await screen([0.5, 0.5, 0.24])], 12);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
  const curveId = (await qaState(page)).curves[0].id;
  await page.evaluate(() => window.draw2vector!.setTool('vector'));
  await page.evaluate((id) => window.draw2vector!.selectCurve(id), curveId);
  expect(await controlsWithoutTooltip(page), 'curve selected').toEqual([]);
  await page.locator('[data-testid="file-menu"] > summary').click();
  expect(await controlsWithoutTooltip(page), 'drawing menu').toEqual([]);
});
