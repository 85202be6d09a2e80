import { expect, type Page, test } from '@playwright/test';
import { cubeObj } from '../tests/helpers/fixtures';
import { encodePng } from '../tests/helpers/png';
import { collectErrors, openApp, qaState, waitForLoad } from './helpers';
import { requireSharedModels, sharedModelPath } from './sharedModels';

const payload = (name: string, content: string | Uint8Array) => ({
  name,
  mimeType: 'application/octet-stream',
  buffer: Buffer.from(content),
});

async function viewportCenter(page: Page): Promise<[number, number]> {
  const box = (await page.getByTestId('viewport').boundingBox())!;
  return [box.x + box.width / 2, box.y + box.height / 2];
}

async function project(page: Page, p: [number, number, number]) {
  return (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
}

test('OBJ with its MTL and texture, chosen together in the file picker, loads textured', async ({ page }) => {
  const errors = collectErrors(page);
  const before = await openApp(page);
  const w = 8;
  const red = new Uint8Array(w * w * 4);
  for (let i = 0; i < w * w; i++) red.set([220, 30, 30, 255], 4 * i);
  const mtl = 'newmtl rock\nKd 1 1 1\nmap_Kd textures/red.png\n';
  await page
    .getByTestId('file-input')
    .setInputFiles([
      payload('cube.obj', cubeObj({ mtllib: 'cube.mtl', scale: 3 })),
      payload('cube.mtl', mtl),
      payload('red.png', encodePng(w, w, red)),
    ]);
  const s = await waitForLoad(page, before.loadCount);
  expect(s.model?.name).toBe('cube.obj');
  expect(s.model?.textureCount).toBe(1);
  await page.waitForTimeout(50);
  const [r, g, b] = await page.evaluate(([x, y]) => window.draw2vector!.readPixel(x, y), await viewportCenter(page));
  expect(r).toBeGreaterThan(g + 60);
  expect(r).toBeGreaterThan(b + 60);
  expect(s.messages.filter((m) => m.level !== 'info')).toEqual([]);
  expect(errors).toEqual([]);
});

test('a file dropped on the page opens, with a progress bar while it loads', async ({ page }) => {
  requireSharedModels();
  const before = await openApp(page);
  // Record whether the progress bar showed, without racing the load.
  await page.evaluate(() => {
    const bar = document.querySelector('[data-testid="progress"]') as HTMLElement;
    (window as unknown as { sawProgress: boolean }).sawProgress = false;
    new MutationObserver(() => {
      if (!bar.hidden) (window as unknown as { sawProgress: boolean }).sawProgress = true;
    }).observe(bar, { attributes: true });
  });
  const bytes = (await import('node:fs')).readFileSync(
    sharedModelPath('mars-landform-terrain/mars_terrain_lod3_merged.glb'),
  );
  const dataTransfer = await page.evaluateHandle(
    (data) => {
      const dt = new DataTransfer();
      dt.items.add(new File([new Uint8Array(data)], 'mars_terrain_lod3_merged.glb', { type: 'model/gltf-binary' }));
      return dt;
    },
    [...bytes],
  );
  await page.dispatchEvent('[data-testid="viewport"]', 'dragenter', { dataTransfer });
  await expect(page.getByTestId('drop-overlay')).toBeVisible();
  await page.dispatchEvent('[data-testid="viewport"]', 'drop', { dataTransfer });
  const s = await waitForLoad(page, before.loadCount);
  expect(s.model?.meshCount).toBe(64);
  await expect(page.getByTestId('drop-overlay')).toBeHidden();
  await expect(page.getByTestId('progress')).toBeHidden();
  expect(await page.evaluate(() => (window as unknown as { sawProgress: boolean }).sawProgress)).toBe(true);
});

test('mouse orbit, pan and zoom move the view; "Frame model" brings it back', async ({ page }) => {
  const errors = collectErrors(page);
  await openApp(page);
  const center = await viewportCenter(page);
  const point: [number, number, number] = [0.6, 0.9, 0.25];
  const start = await project(page, point);

  // Orbit: left drag that starts off the model (on the model, a left drag draws).
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const background = [box.x + 30, box.y + 30] as const;
  expect(await page.evaluate(([x, y]) => window.draw2vector!.screenToSurface(x, y), background)).toBeNull();
  await page.mouse.move(background[0], background[1]);
  await page.mouse.down();
  await page.mouse.move(background[0] + 120, background[1] + 30, { steps: 6 });
  await page.mouse.up();
  const orbited = await project(page, point);
  expect(Math.hypot(orbited.x - start.x, orbited.y - start.y)).toBeGreaterThan(20);
  expect((await qaState(page)).strokes).toEqual([]);

  // Alt + left drag orbits over the model too, and draws nothing.
  await page.getByTestId('frame-model').click();
  await page.keyboard.down('Alt');
  await page.mouse.move(center[0], center[1]);
  await page.mouse.down();
  await page.mouse.move(center[0] - 100, center[1], { steps: 5 });
  await page.mouse.up();
  await page.keyboard.up('Alt');
  const altOrbited = await project(page, point);
  expect(Math.abs(altOrbited.x - start.x)).toBeGreaterThan(20);
  expect((await qaState(page)).strokes).toEqual([]);

  // Pan: right drag moves the whole picture, the model centre included.
  await page.getByTestId('frame-model').click();
  const c0 = await project(page, [0, 0.58, 0]);
  await page.mouse.move(center[0], center[1]);
  await page.mouse.down({ button: 'right' });
  await page.mouse.move(center[0] + 80, center[1] + 40, { steps: 5 });
  await page.mouse.up({ button: 'right' });
  const c1 = await project(page, [0, 0.58, 0]);
  expect(c1.x - c0.x).toBeGreaterThan(40);
  expect(c1.y - c0.y).toBeGreaterThan(20);

  // Zoom: the wheel brings two points further apart on screen.
  await page.getByTestId('frame-model').click();
  const a0 = await project(page, [-0.8, 0.58, 0.23]);
  const b0 = await project(page, [0.8, 0.58, 0.23]);
  await page.mouse.move(center[0], center[1]);
  await page.mouse.wheel(0, -400);
  await expect
    .poll(async () => (await project(page, [0.8, 0.58, 0.23])).x - (await project(page, [-0.8, 0.58, 0.23])).x)
    .toBeGreaterThan((b0.x - a0.x) * 1.15);

  await page.getByTestId('frame-model').click();
  const back = await project(page, point);
  expect(Math.abs(back.x - start.x)).toBeLessThan(1);
  expect(Math.abs(back.y - start.y)).toBeLessThan(1);
  expect(errors).toEqual([]);
});

test('touch: one finger orbits, two fingers pinch-zoom', async ({ browser }) => {
  const context = await browser.newContext({ hasTouch: true, viewport: { width: 900, height: 640 } });
  const page = await context.newPage();
  await openApp(page);
  const cdp = await context.newCDPSession(page);
  const center = await viewportCenter(page);
  const touch = (type: 'touchStart' | 'touchMove' | 'touchEnd', points: [number, number][]) =>
    cdp.send('Input.dispatchTouchEvent', { type, touchPoints: points.map(([x, y], id) => ({ x, y, id })) });
  const point: [number, number, number] = [0.6, 0.9, 0.25];
  const start = await project(page, point);
  // Gestures start off the model: one finger on the model draws.
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const top = box.y + 25;
  await touch('touchStart', [[center[0], top]]);
  for (let i = 1; i <= 6; i++) await touch('touchMove', [[center[0] + i * 20, top]]);
  await touch('touchEnd', []);
  const orbited = await project(page, point);
  expect(Math.abs(orbited.x - start.x)).toBeGreaterThan(20);

  await page.getByTestId('frame-model').click();
  const spread = async () => (await project(page, [0.8, 0.58, 0.23])).x - (await project(page, [-0.8, 0.58, 0.23])).x;
  const s0 = await spread();
  const low = box.y + box.height - 40;
  await touch('touchStart', [
    [center[0] - 30, low],
    [center[0] + 30, low],
  ]);
  for (let i = 1; i <= 6; i++)
    await touch('touchMove', [
      [center[0] - 30 - i * 20, low],
      [center[0] + 30 + i * 20, low],
    ]);
  await touch('touchEnd', []);
  expect(await spread()).toBeGreaterThan(s0 * 1.15);
  const s = await qaState(page);
  expect(s.messages.filter((m) => m.level === 'error')).toEqual([]);
  expect(s.strokes).toEqual([]);
  await context.close();
});
