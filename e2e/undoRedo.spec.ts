import { expect, type Page, test } from '@playwright/test';
import { collectErrors, openApp, qaState } from './helpers';

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;

async function drag(page: Page, from: Vec3, to: Vec3) {
  const a = await screenOf(page, from);
  const b = await screenOf(page, to);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move(b.x, b.y, { steps: 12 });
  await page.mouse.up();
}

/** Paint alpha of the active layer at the surface point under a model point's screen position. */
async function paintAt(page: Page, p: Vec3): Promise<number> {
  const s = await screenOf(page, p);
  const hit = (await page.evaluate(([x, y]) => window.draw2vector!.screenToSurface(x, y), [s.x, s.y]))!;
  const state = await qaState(page);
  const texel = await page.evaluate(
    ([mesh, u, v, layer]) => window.draw2vector!.readPaint(mesh as number, u as number, v as number, layer as string),
    [hit.meshIndex, hit.uv![0], hit.uv![1], state.activeLayerId!],
  );
  return texel![3];
}

const first: [Vec3, Vec3] = [
  [-0.7, 0.4, 0.24],
  [-0.2, 0.4, 0.24],
];
const second: [Vec3, Vec3] = [
  [0.2, 0.8, 0.24],
  [0.7, 0.8, 0.24],
];
const mid = (s: [Vec3, Vec3]): Vec3 => [(s[0][0] + s[1][0]) / 2, (s[0][1] + s[1][1]) / 2, 0.24];

test('undo and redo: one step per stroke, by keyboard and buttons; paint follows; a new stroke clears redo', async ({
  page,
}) => {
  const errors = collectErrors(page);
  await openApp(page);
  const undo = page.getByTestId('undo');
  const redo = page.getByTestId('redo');
  await expect(undo).toBeDisabled();

  await drag(page, ...first);
  await drag(page, ...second);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 2);
  expect((await qaState(page)).history).toMatchObject({ undo: 2, redo: 0 });
  expect(await paintAt(page, mid(second))).toBeGreaterThan(200);

  // Ctrl+Z removes the last stroke and its paint; the first stays.
  await page.keyboard.press('Control+z');
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  expect(await paintAt(page, mid(second))).toBe(0);
  expect(await paintAt(page, mid(first))).toBeGreaterThan(200);
  await expect(redo).toBeEnabled();

  // Ctrl+Shift+Z brings it back, paint included.
  await page.keyboard.press('Control+Shift+z');
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 2);
  expect(await paintAt(page, mid(second))).toBeGreaterThan(200);

  // The buttons: undo twice → empty; Ctrl+Y redoes one.
  await undo.click();
  await undo.click();
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 0);
  expect(await paintAt(page, mid(first))).toBe(0);
  await expect(undo).toBeDisabled();
  await page.keyboard.press('Control+y');
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  expect(await paintAt(page, mid(first))).toBeGreaterThan(200);

  // Clearing the layer is one step too.
  await page.getByTestId('clear-layer').click();
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 0);
  await page.keyboard.press('Control+z');
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  expect(await paintAt(page, mid(first))).toBeGreaterThan(200);

  // A new stroke forks history: nothing to redo (the undone clear and first stroke are gone for good).
  await page.keyboard.press('Control+z');
  await page.waitForFunction(() => window.draw2vector!.state().history.redo === 2);
  expect((await qaState(page)).strokes.length).toBe(0);
  await drag(page, ...second);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  expect((await qaState(page)).history.redo).toBe(0);
  await expect(redo).toBeDisabled();
  expect(errors).toEqual([]);
});
