import { expect, test } from '@playwright/test';
import { collectErrors, openApp, qaState } from './helpers';

test('the default model renders, with status, red cursor and no console errors', async ({ page }) => {
  const errors = collectErrors(page);
  const state = await openApp(page);
  expect(state.model?.name).toMatch(/Rock slab/);
  expect(state.model?.meshCount).toBe(1);
  expect(state.model?.bvhReady).toBe(true);
  const [w, h, d] = state.model!.bboxSize;
  expect(w).toBeGreaterThan(1.95);
  expect(h).toBeGreaterThan(1.1);
  expect(d).toBeGreaterThan(0.4);
  await expect(page.getByTestId('mode-banner')).toHaveText(/Freehand/);
  await expect(page.getByTestId('status-line')).toHaveText(/Rock slab.*1 mesh.*triangles.*m$/);

  const coverage = await page.evaluate(() => window.draw2vector!.coverage());
  expect(coverage).toBeGreaterThan(0.2);

  // The cursor follows the surface under the mouse and is red in freehand mode.
  const center = await page.evaluate(() => window.draw2vector!.modelToScreen([0, 0.58, 0.3]));
  const box = (await page.getByTestId('viewport').boundingBox())!;
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.waitForFunction(() => window.draw2vector!.state().cursor.visible);
  const s = await qaState(page);
  expect(s.cursor.color).toBe('red');
  const hit = await page.evaluate(
    ([x, y]) => window.draw2vector!.screenToSurface(x, y),
    [box.x + box.width / 2, box.y + box.height / 2],
  );
  expect(hit).not.toBeNull();
  expect(s.cursor.point![0]).toBeCloseTo(hit!.point[0], 4);
  expect(center?.inView).toBe(true);
  await page.screenshot({ path: 'test-results/default-model.png' });
  expect(errors).toEqual([]);
});

test('under a software renderer the view draws without MSAA (twice the frame rate); ?antialias=on|off overrides', async ({
  page,
}) => {
  const contextAntialias = () =>
    page
      .getByTestId('viewport')
      .evaluate((c) => (c as HTMLCanvasElement).getContext('webgl2')!.getContextAttributes()!.antialias);
  const state = await openApp(page, '?model=rock-slab-lite');
  expect(state.renderer.rendererName).not.toBe('');
  expect(state.renderer.software).toBe(/swiftshader|llvmpipe|softpipe/i.test(state.renderer.rendererName));
  expect(state.renderer.antialias).toBe(!state.renderer.software);
  expect(await contextAntialias()).toBe(state.renderer.antialias);
  for (const asked of ['on', 'off'] as const) {
    const s = await openApp(page, `?model=rock-slab-lite&antialias=${asked}`);
    expect(s.renderer.antialias).toBe(asked === 'on');
    expect(await contextAntialias()).toBe(asked === 'on');
    expect(await page.evaluate(() => window.draw2vector!.coverage())).toBeGreaterThan(0.05);
  }
});
