import { expect, test } from '@playwright/test';
import { encodeToKTX2 } from 'ktx2-encoder';
import { generateRockSlab, rockSlabTriangleCount } from '../src/core/model/rockSlab';
import { APP_CSP_HEADER, APP_CSP_META } from '../src/core/security/contentSecurityPolicy';
import { buildGlb } from '../tests/helpers/glb';
import { watchCsp } from './cspWatch';
import { openApp, waitForLoad } from './helpers';
import { openDrawingMenu } from './persistence';
import { requireSharedModels, sharedModelPath } from './sharedModels';

// The policy is a property of the production build and its server, so these tests always open the build that
// `vite preview` serves for the XR project (playwright.config.ts starts it for every run), or a deployed host.
test.use({ baseURL: process.env.E2E_BASE_URL ?? `http://127.0.0.1:${process.env.E2E_XR_PORT ?? 4174}` });

const HOSTILE_NAME = '<img src=x onerror=alert(1)>../../evil.glb';

/** The light rock with a flat green KTX2 (Basis) texture, as in compressedGltf.spec.ts. */
async function ktx2Rock(): Promise<Buffer> {
  const w = 32;
  const rgba = new Uint8Array(w * w * 4);
  for (let i = 0; i < w * w; i++) rgba.set([40, 190, 70, 255], 4 * i);
  const ktx2 = await encodeToKTX2(new Uint8Array(1), {
    isUASTC: false,
    generateMipmap: true,
    isSetKTX2SRGBTransferFunc: true,
    imageDecoder: async () => ({ data: rgba, width: w, height: w }),
  });
  const r = generateRockSlab({ cellSizeM: 0.05, textureSize: 0 });
  return Buffer.from(
    buildGlb([
      {
        positions: r.positions,
        normals: r.normals,
        uvs: r.uvs,
        index: r.index,
        texture: { mimeType: 'image/ktx2', bytes: ktx2 },
      },
    ]),
  );
}

test('the policy is in force: sent as a header and a <meta>, eval throws, an injected script does not run, ?model=javascript: is refused', async ({
  page,
}) => {
  const csp = await watchCsp(page);
  // A ?model= that is not http(s) is refused before any fetch, naming it; the default model opens instead.
  const response = await page.goto(`/?model=${encodeURIComponent('javascript:alert(1)')}`);
  const header = response?.headers()['content-security-policy'];
  if (!process.env.E2E_BASE_URL) expect(header).toBe(APP_CSP_HEADER);
  await expect(page.locator('meta[http-equiv="Content-Security-Policy"]')).toHaveAttribute('content', APP_CSP_META);
  await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 120_000 });
  expect(await csp.violations()).toEqual([]);
  const { messages, model } = await page.evaluate(() => window.draw2vector!.state());
  expect(messages.map((m) => m.text)).toContainEqual(
    expect.stringMatching(/^javascript:alert\(1\): the app only downloads models from http: and https: addresses/),
  );
  expect(model?.name).toMatch(/Rock slab/);

  // Playwright's and DevTools' own evaluations may eval despite the policy: ask for the page's rules.
  const cdp = await page.context().newCDPSession(page);
  const { result } = await cdp.send('Runtime.evaluate', {
    expression: "(() => { try { return 'ran: ' + eval('1'); } catch (e) { return e.name + ': ' + e.message; } })()",
    returnByValue: true,
    allowUnsafeEvalBlockedByCSP: false,
  });
  const evalResult = String(result.value);
  expect(evalResult).toMatch(/^EvalError: .*Content Security Policy/);
  await page.evaluate(() => {
    const s = document.createElement('script');
    s.textContent = 'window.__ran = 1';
    document.head.append(s);
  });
  expect(await page.evaluate(() => window.__ran)).toBeUndefined();
  // The watcher saw both refusals (so its silence elsewhere means something); the inline script is refused by
  // the header's policy and by the <meta> copy, each reporting it.
  const refusals = async () => (await csp.violations()).filter((v) => v.startsWith('event:'));
  await expect
    .poll(refusals)
    .toEqual(
      expect.arrayContaining([
        expect.stringMatching(/^event: script-src blocked eval/),
        expect.stringMatching(/^event: script-src-elem blocked inline/),
      ]),
    );
  for (const v of await refusals())
    expect(v).toMatch(/^event: (script-src blocked eval|script-src-elem blocked inline)/);
});

test('a Draco scan, a KTX2 texture and a UV-less scan (xatlas) load with no CSP violation in the page or its workers', async ({
  page,
}) => {
  requireSharedModels();
  const csp = await watchCsp(page);
  let s = await openApp(page);
  const input = page.getByTestId('file-input');

  await input.setInputFiles(
    sharedModelPath('smithsonian-usnm-1145291/USNM_1145291-150k-2048-medium-100k-2048_draco.glb'),
  );
  s = await waitForLoad(page, s.loadCount);
  expect(s.model?.triangleCount).toBe(100_000);

  // The KTX2 model under a hostile name: shown as text, and every download gets a safe name.
  await input.setInputFiles({ name: HOSTILE_NAME, mimeType: 'model/gltf-binary', buffer: await ktx2Rock() });
  s = await waitForLoad(page, s.loadCount);
  expect(s.model?.compressedTextureCount).toBe(1);
  expect(s.model?.triangleCount).toBe(rockSlabTriangleCount({ cellSizeM: 0.05, textureSize: 0 }));
  expect(await page.locator('img[src="x"]').count()).toBe(0);
  await openDrawingMenu(page);
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('save-drawing').click()]);
  expect(download.suggestedFilename()).not.toMatch(/[<>/\\]/);
  expect(download.suggestedFilename()).toMatch(/evil\.glb\.d2v\.json$/);

  // No UVs: the surface worker runs xatlas (WebAssembly and its embind glue) to make them.
  await input.setInputFiles(sharedModelPath('demosthenes-photoscan/demosthenes-low-res.obj'));
  s = await waitForLoad(page, s.loadCount);
  expect(s.paint?.paintable, JSON.stringify(s.messages)).toBe(true);

  expect(await csp.violations()).toEqual([]);
});
