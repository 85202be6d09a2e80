import { readFileSync } from 'node:fs';
import { createServer, type Server } from 'node:http';
import type { AddressInfo } from 'node:net';
import { expect, type Page, test } from '@playwright/test';
import { CUBE_CORNERS, cubeObj, cubePlyAscii } from '../tests/helpers/fixtures';
import { buildGlb } from '../tests/helpers/glb';
import { collectErrors, openApp, qaState, waitForLoadError } from './helpers';
import { requireSharedModels, sharedModelPath } from './sharedModels';

type FilePayload = { name: string; mimeType: string; buffer: Buffer };
const file = (name: string, content: string | Buffer | ArrayBuffer): FilePayload => ({
  name,
  mimeType: 'application/octet-stream',
  buffer: typeof content === 'string' ? Buffer.from(content) : Buffer.from(content as ArrayBuffer),
});

const nanCorners = CUBE_CORNERS.map((c) => [...c]) as (number | string)[][];
nanCorners[2] = [1, 'nan', 0];

const cube = buildGlb([
  { positions: new Float32Array(CUBE_CORNERS.flat()), index: new Uint32Array([0, 1, 2, 0, 2, 3]) },
]);

/** Each bad file, and what its message must say (file name and problem). */
const BAD_FILES: { what: string; payload: () => FilePayload; message: RegExp }[] = [
  {
    what: 'unknown format',
    payload: () => file('survey-notes.txt', 'not a model at all'),
    message: /^survey-notes\.txt: unknown format/,
  },
  {
    what: 'truncated file (a real scan cut in half)',
    payload: () => {
      requireSharedModels();
      const bytes = readFileSync(sharedModelPath('lee-perry-smith-head/LeePerrySmith.glb'));
      return file('LeePerrySmith-cut.glb', bytes.subarray(0, Math.floor(bytes.length / 2)));
    },
    message: /^LeePerrySmith-cut\.glb: could not be read as glTF: the file is truncated or corrupt/,
  },
  {
    what: 'corrupt file',
    payload: () => file('scrambled.glb', Buffer.from(Array.from({ length: 4096 }, (_, i) => (i * 131 + 7) & 255))),
    message: /^scrambled\.glb: could not be read as glTF/,
  },
  {
    what: 'no usable triangles',
    payload: () => file('points-only.ply', cubePlyAscii({ faces: [] })),
    message: /^points-only\.ply: the file holds no usable triangles/,
  },
  {
    what: 'NaN coordinates',
    payload: () => file('nan.ply', cubePlyAscii({ corners: nanCorners })),
    message: /^nan\.ply: 1 vertices have non-finite \(NaN or infinite\) coordinates/,
  },
  {
    what: 'infinite coordinates',
    payload: () => file('infinite.obj', cubeObj().replace('v 1 0 0', 'v 1e999 0 0')),
    message: /^infinite\.obj: line 3: vertex 2 has a non-finite coordinate/,
  },
  {
    what: 'indices out of range',
    payload: () =>
      file(
        'bad-index.ply',
        cubePlyAscii({
          faces: [
            [0, 1, 2],
            [0, 2, 77],
          ],
        }),
      ),
    message: /^bad-index\.ply: 1 triangle indices are out of range/,
  },
];

async function expectPreviousModelKept(page: Page, name: string, loadCount: number) {
  const s = await qaState(page);
  expect(s.model?.name).toBe(name);
  expect(s.loadCount).toBe(loadCount);
  expect(s.model?.bvhReady).toBe(true);
  // Still usable: the view renders it and the surface is pickable.
  expect(await page.evaluate(() => window.draw2vector!.coverage())).toBeGreaterThan(0.05);
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const hit = await page.evaluate(
    ([x, y]) => window.draw2vector!.screenToSurface(x, y),
    [box.x + box.width / 2, box.y + box.height / 2],
  );
  expect(hit).not.toBeNull();
}

test.describe('bad input keeps the previous model and says what is wrong', () => {
  test.describe.configure({ mode: 'serial' });
  let page: Page;
  let errors: string[];

  test.beforeAll(async ({ browser }) => {
    page = await browser.newPage();
    errors = collectErrors(page);
    await openApp(page);
  });
  test.afterAll(() => page.close());

  for (const bad of BAD_FILES) {
    test(`${bad.what}: a message names the file and the problem`, async () => {
      const before = await qaState(page);
      const payload = bad.payload();
      await page.getByTestId('file-input').setInputFiles(payload);
      const messages = await waitForLoadError(page, before.messages.length);
      expect(messages.join('\n')).toMatch(bad.message);
      await expect(page.getByTestId('message-error').last()).toContainText(payload.name);
      await expectPreviousModelKept(page, before.model!.name, before.loadCount);
    });
  }

  test('degenerate triangles load with a warning, not a refusal', async () => {
    const before = await qaState(page);
    await page.getByTestId('file-input').setInputFiles(
      file(
        'slivers.ply',
        cubePlyAscii({
          faces: [
            [0, 2, 1],
            [0, 0, 1],
            [4, 5, 6],
            [1, 1, 1],
          ],
        }),
      ),
    );
    await page.waitForFunction((n) => window.draw2vector!.state().loadCount > n, before.loadCount);
    const s = await qaState(page);
    expect(s.model?.name).toBe('slivers.ply');
    expect(s.model?.degenerateTriangleCount).toBe(2);
    await expect(page.getByTestId('message-warning').last()).toContainText(
      'slivers.ply: 2 degenerate (zero-area) triangles',
    );
  });

  test('a URL that answers 404 keeps the current model', async () => {
    const before = await qaState(page);
    await page.getByTestId('url-input').fill('/models/does-not-exist.glb');
    await page.getByTestId('url-load').click();
    const messages = await waitForLoadError(page, before.messages.length);
    expect(messages.join('\n')).toMatch(/does-not-exist\.glb: the server answered HTTP 404/);
    await expectPreviousModelKept(page, before.model!.name, before.loadCount);
  });

  test('no console errors were logged by the app', () => {
    expect(errors.filter((e) => !/Failed to load resource/.test(e))).toEqual([]);
  });
});

test.describe('?model= failures fall back to the default model', () => {
  let server: Server;
  let crossOrigin = '';

  test.beforeAll(async () => {
    // Another origin that serves a valid model without CORS headers: the browser must refuse it.
    server = createServer((_, res) => {
      res.writeHead(200, { 'content-type': 'model/gltf-binary' });
      res.end(Buffer.from(cube));
    });
    await new Promise<void>((r) => server.listen(0, '127.0.0.1', r));
    crossOrigin = `http://127.0.0.1:${(server.address() as AddressInfo).port}/outcrop.glb`;
  });
  test.afterAll(() => new Promise<void>((r) => server.close(() => r())));

  test('HTTP 404', async ({ page }) => {
    const s = await openApp(page, '?model=/nowhere/outcrop.glb');
    expect(s.messages.map((m) => m.text).join('\n')).toMatch(/\/nowhere\/outcrop\.glb: the server answered HTTP 404/);
    expect(s.model?.name).toMatch(/Rock slab/);
    await expect(page.getByTestId('message-error')).toContainText('outcrop.glb');
  });

  test('CORS failure', async ({ page }) => {
    const s = await openApp(page, `?model=${encodeURIComponent(crossOrigin)}`);
    expect(s.messages.map((m) => m.text).join('\n')).toMatch(/outcrop\.glb: could not be downloaded: .*\(CORS\)/);
    expect(s.model?.name).toMatch(/Rock slab/);
  });

  test('a library id loads that entry', async ({ page }) => {
    const s = await openApp(page, '?model=rock-slab');
    expect(s.model?.name).toMatch(/Rock slab/);
    expect(s.messages.filter((m) => m.level === 'error')).toEqual([]);
    await expect(page.getByTestId('library-select')).toHaveValue('rock-slab');
  });
});
