/**
 * The PaintEngine on a real GPU: Chromium with software WebGL (SwiftShader) runs
 * gpu/paintEngineHarness.ts, served by Vite's dev server, and these tests read the layer back.
 * A 1 × 1 plane (UV = xy + 0.5, normal +Z), brush radius 0.1 unless said: paint lands at the UV
 * of its model point, covers the brush and nothing beyond; a frame's batch leaves three able to render;
 * erase stamps remove paint only where
 * their brush covers; mixed paint/erase stamps of one call apply in order; context loss is survived.
 * Skipped where no Chromium exists (like the browser benches).
 */
import { existsSync } from 'node:fs';
import { type Browser, chromium, type Page } from '@playwright/test';
import { createServer, type ViteDevServer } from 'vite';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { HarnessStamp, PaintHarness } from './gpu/paintEngineHarness';

const executablePath = process.env.CHROMIUM_PATH ?? (existsSync('/usr/bin/chromium') ? '/usr/bin/chromium' : undefined);
const hasChromium = Boolean(executablePath) || existsSync(chromium.executablePath());

type Win = { paintHarness?: PaintHarness };

describe.skipIf(!hasChromium)('PaintEngine on the GPU', () => {
  let server: ViteDevServer;
  let browser: Browser;
  let base: string;

  beforeAll(async () => {
    server = await createServer({
      root: process.cwd(),
      configFile: false,
      appType: 'mpa',
      logLevel: 'error',
      server: { host: '127.0.0.1', port: 0, strictPort: false, hmr: false },
      // Plain ESM from node_modules: no dependency discovery, so no optimizer reload mid-test.
      optimizeDeps: { noDiscovery: true, include: [] },
    });
    await server.listen();
    base = server.resolvedUrls!.local[0];
    browser = await chromium.launch({
      executablePath,
      args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    });
  }, 120_000);

  afterAll(async () => {
    await browser?.close();
    await server?.close();
  });

  // Both ways of drawing the triangles near the stamps: runs of the mesh's own index
  // (WEBGL_multi_draw, the default), and copied indices uploaded per change (the fallback).
  for (const mode of ['ranges', 'copied indices'] as const)
    describe(`triangles drawn as ${mode}`, () => {
      let page: Page;
      beforeAll(async () => {
        page = await browser.newPage();
        const pageErrors: string[] = [];
        page.on('pageerror', (e) => pageErrors.push(String(e)));
        await page.goto(`${base}tests/scene/painting/gpu/paintEngine.html${mode === 'ranges' ? '' : '?copy=1'}`);
        await page
          .waitForFunction(() => (window as Win).paintHarness !== undefined, null, { timeout: 60_000 })
          .catch((error) => {
            throw new Error(`harness did not start: ${pageErrors.join(' | ') || error}`);
          });
        expect(await page.evaluate(() => (window as Win).paintHarness!.drawsRanges)).toBe(mode === 'ranges');
      }, 120_000);
      afterAll(() => page?.close());
      paintTests(() => page);
    });
});

/** The checks, on the harness page `getPage()` (set by the enclosing beforeAll). */
function paintTests(getPage: () => Page): void {
  let page: Page;
  beforeAll(() => {
    page = getPage();
  });

  const stamp = (stamps: HarnessStamp[]) => page.evaluate((s) => (window as Win).paintHarness!.stamp(s), stamps);
  const alphas = (points: [number, number][]) => page.evaluate((p) => (window as Win).paintHarness!.alphas(p), points);
  const clear = () => page.evaluate(() => (window as Win).paintHarness!.clear());
  /** Points on the x axis and across it. */
  const along = (xs: number[], y = 0): [number, number][] => xs.map((x) => [x, y]);

  it('links and compiles what a replay draws with in the background, then paints and composites with it', async () => {
    // First on a fresh page: nothing has drawn yet, so every program starts here.
    await page.evaluate(() => (window as Win).paintHarness!.prepareReplay());
    // Once ready, it stays ready: nothing is linked again.
    expect(await page.evaluate(() => (window as Win).paintHarness!.prepareReplay())).toBe(0);
    // The surface was captured in the background too: the first stamp compiles no program of three's.
    const programs = await page.evaluate(() => (window as Win).paintHarness!.programCount());
    await stamp([{ a: [-0.2, 0, 0], b: [0.2, 0, 0], radius: 0.05 }]);
    expect(await page.evaluate(() => (window as Win).paintHarness!.programCount())).toBe(programs);
    expect(Math.min(...(await alphas(along([-0.1, 0, 0.1]))))).toBeGreaterThan(200);
    const shown = await page.evaluate(() => (window as Win).paintHarness!.displayTexel(0, 0));
    expect(shown[3]).toBeGreaterThan(200);
    await clear();
  });

  it('during a sliced replay a frame only starts a new display program; the replay finishes it when the GPU caught up', async () => {
    await clear();
    const run = await page.evaluate(() => (window as Win).paintHarness!.deferredLink());
    // Not even once its link is done: finishing it (status, uniform locations) waits for all queued stamps.
    // Held for the replay, a frame asks for no other frame (flush true): frames would keep the GPU busy.
    expect(run).toEqual({
      linkStarted: true,
      flushes: [true, true, true],
      finished: [false, false, true],
      shownAlpha: expect.any(Number),
    });
    expect(run.shownAlpha).toBeGreaterThan(200);
  });

  it('says the GPU is idle once a fence after the last frame passed with no frame since, and re-arms after a frame', async () => {
    const quiet = await page.evaluate(() => (window as Win).paintHarness!.idleProbe(false));
    expect(quiet.asks).toBeGreaterThan(1);
    const rendered = await page.evaluate(() => (window as Win).paintHarness!.idleProbe(true));
    expect(rendered.rearmedAfterRender).toBe(true);
    expect(rendered.asks).toBeGreaterThan(2);
  });

  it('paints a capsule at the UV of its model points, within the brush radius only', async () => {
    await clear();
    await stamp([{ a: [-0.3, 0, 0], b: [0.3, 0, 0], radius: 0.1, color: [0, 1, 0] }]);
    // Inside (|y| < 0.07 or within 0.07 of an end), outside (beyond 0.13).
    expect(await alphas([...along([-0.3, 0, 0.3]), [0, 0.07], [0, -0.07], [-0.37, 0], [0.37, 0]])).toEqual(
      Array(7).fill(255),
    );
    expect(
      await alphas([
        [0, 0.13],
        [0, -0.13],
        [-0.43, 0],
        [0.43, 0],
        [0.4, 0.1],
      ]),
    ).toEqual(Array(5).fill(0));
    const rgba = await page.evaluate(() => (window as Win).paintHarness!.texel(0, 0));
    expect(rgba).toEqual([0, 255, 0, 255]);
    // The display texture composites it (the plane is one UV island: no dilation in play).
    const shown = await page.evaluate(() =>
      [0, 0.13, 0.3].map((x) => (window as Win).paintHarness!.displayTexel(x, 0)),
    );
    expect(shown).toEqual([
      [0, 255, 0, 255],
      [0, 255, 0, 255],
      [0, 255, 0, 255],
    ]);
    expect(await page.evaluate(() => (window as Win).paintHarness!.displayTexel(0, 0.2))).toEqual([0, 0, 0, 0]);
  });

  it("a frame's batch (stamps + composite) gives three its GL state back: the plane renders with its paint", async () => {
    await clear();
    const rgba = await page.evaluate(
      (points) =>
        (window as Win).paintHarness!.batchThenRender(
          [{ a: [-0.3, 0, 0], b: [0.3, 0, 0], radius: 0.1, color: [0, 1, 0] }],
          points,
        ),
      [
        [0, 0],
        [0.25, 0.02],
        [0, 0.3],
        [-0.45, -0.4],
      ] as [number, number][],
    );
    // Painted green on the stroke; the plane's own white elsewhere (the blue clear colour nowhere).
    expect(rgba).toEqual([
      [0, 255, 0, 255],
      [0, 255, 0, 255],
      [255, 255, 255, 255],
      [255, 255, 255, 255],
    ]);
  });

  it('does not paint faces turned away from the brush', async () => {
    await clear();
    await stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.1, normal: [0, 0, -1] }]);
    expect(await alphas([[0, 0]])).toEqual([0]);
  });

  it('an erase stamp removes paint where its brush covers, and only there', async () => {
    await clear();
    await stamp([{ a: [-0.3, 0, 0], b: [0.3, 0, 0], radius: 0.1 }]);
    await stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.05, erase: true }]);
    expect(
      await alphas([
        [0, 0],
        [0.03, 0],
        [0, -0.03],
      ]),
    ).toEqual([0, 0, 0]);
    // Paint the eraser did not reach stays whole.
    expect(
      await alphas([
        [0.08, 0],
        [-0.2, 0],
        [0, 0.08],
        [0.3, 0],
      ]),
    ).toEqual(Array(4).fill(255));
  });

  it('erase keeps the normal test: a brush on the far side erases nothing', async () => {
    await clear();
    await stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.1 }]);
    await stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.1, erase: true, normal: [0, 0, -1] }]);
    expect(await alphas([[0, 0]])).toEqual([255]);
  });

  it('a partial erase (opacity 0.5) halves the paint, colour and alpha alike (premultiplied)', async () => {
    await clear();
    await stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.1, color: [1, 1, 1] }]);
    await stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.1, erase: true, opacity: 0.5 }]);
    const [r, , , a] = await page.evaluate(() => (window as Win).paintHarness!.texel(0, 0));
    expect(a).toBeGreaterThanOrEqual(126);
    expect(a).toBeLessThanOrEqual(129);
    expect(Math.abs(r - a)).toBeLessThanOrEqual(1);
  });

  it('paint and erase stamps mixed in one call apply in order', async () => {
    await clear();
    await stamp([
      { a: [-0.3, 0, 0], b: [0.3, 0, 0], radius: 0.1 },
      { a: [-0.2, 0, 0], b: [-0.2, 0, 0], radius: 0.05, erase: true },
      { a: [0.2, 0, 0], b: [0.2, 0, 0], radius: 0.05, erase: true },
      // Painted again after the erase: stays painted.
      { a: [0.2, 0, 0], b: [0.2, 0, 0], radius: 0.03 },
    ]);
    expect(
      await alphas([
        [-0.2, 0],
        [0.2, 0],
        [0.235, 0],
        [0, 0],
      ]),
    ).toEqual([0, 255, 0, 255]);
  });

  it('draws more stamps than fit one draw (batches of 16) and erases across batches', async () => {
    await clear();
    const dots: HarnessStamp[] = [];
    for (let i = 0; i < 40; i++)
      dots.push({ a: [-0.39 + i * 0.02, 0.2, 0], b: [-0.39 + i * 0.02, 0.2, 0], radius: 0.02 });
    await stamp(dots);
    expect(await alphas(along([-0.39, -0.1, 0, 0.39], 0.2))).toEqual(Array(4).fill(255));
    await stamp(dots.map((d) => ({ ...d, radius: 0.04, erase: true })));
    expect(await alphas(along([-0.39, -0.1, 0, 0.39], 0.2))).toEqual(Array(4).fill(0));
  });

  it('keeps painting after the WebGL context is lost and restored', async () => {
    await page.evaluate(() => (window as Win).paintHarness!.loseAndRestoreContext());
    await clear();
    await stamp([{ a: [0, -0.2, 0], b: [0, -0.2, 0], radius: 0.1 }]);
    expect(
      await alphas([
        [0, -0.2],
        [0, 0.2],
      ]),
    ).toEqual([255, 0]);
    await stamp([{ a: [0, -0.2, 0], b: [0, -0.2, 0], radius: 0.05, erase: true }]);
    expect(
      await alphas([
        [0, -0.2],
        [0.08, -0.2],
      ]),
    ).toEqual([0, 255]);
    expect(await page.evaluate(() => (window as Win).paintHarness!.errors)).toEqual([]);
  });
}
