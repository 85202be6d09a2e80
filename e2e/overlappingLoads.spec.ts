import { createServer, type Server } from 'node:http';
import type { AddressInfo } from 'node:net';
import { expect, type Page, test } from '@playwright/test';
import { cubeArrays } from '../tests/helpers/fixtures';
import { buildGlb, buildGltf } from '../tests/helpers/glb';
import { icosphere } from '../tests/helpers/meshes';
import { encodePng } from '../tests/helpers/png';
import { dragThrough, openApp, qaState, waitForLoad, waitForLoadError } from './helpers';

/** Console errors and warnings, and uncaught exceptions: none may come from anything but the app's own messages. */
function collectConsole(page: Page): string[] {
  const out: string[] = [];
  page.on('console', (m) => {
    if (m.type() === 'error' || m.type() === 'warning') out.push(`${m.type()}: ${m.text()}`);
  });
  page.on('pageerror', (e) => out.push(`pageerror: ${e}`));
  return out;
}

const glbFile = (name: string, bytes: ArrayBuffer) => ({
  name,
  mimeType: 'model/gltf-binary',
  buffer: Buffer.from(bytes),
});

test.describe('overlapping loads: the last request wins', () => {
  let server: Server;
  let heldUrl = '';
  let halfSent: Promise<void>;
  let closedEarly: Promise<void>;
  let release: () => void = () => {};

  test.beforeAll(async () => {
    const sphere = icosphere(4);
    const glb = Buffer.from(buildGlb([{ positions: sphere.positions, index: sphere.index, name: 'held' }]));
    let onHalf = () => {};
    let onClosed = () => {};
    halfSent = new Promise((r) => {
      onHalf = r;
    });
    closedEarly = new Promise((r) => {
      onClosed = r;
    });
    const released = new Promise<void>((r) => {
      release = r;
    });
    // route.fulfill cannot stream half a body: this server writes half, holds the rest until released.
    server = createServer((_, res) => {
      res.writeHead(200, {
        'content-type': 'model/gltf-binary',
        'content-length': String(glb.length),
        'access-control-allow-origin': '*',
      });
      res.write(glb.subarray(0, glb.length >> 1), () => onHalf());
      res.on('close', () => {
        if (!res.writableFinished) onClosed();
      });
      void released.then(() => {
        if (!res.destroyed) res.end(glb.subarray(glb.length >> 1));
      });
    });
    await new Promise<void>((r) => server.listen(0, '127.0.0.1', r));
    heldUrl = `http://127.0.0.1:${(server.address() as AddressInfo).port}/held.glb`;
  });
  test.afterAll(() => new Promise<void>((r) => server.close(() => r())));

  test('a model opened while another downloads supersedes it: the first download is aborted, never shown', async ({
    page,
  }) => {
    const messages = collectConsole(page);
    await openApp(page);
    // The page asks its own origin (its CSP and CORS rules stay as they are); the browser streams from the server.
    await page.route('**/held/held.glb', (route) => route.continue({ url: heldUrl }));
    const before = await qaState(page);
    // The download runs in a worker of its own (no chunk of it on the main thread), which the abort terminates.
    const downloads: { closed: boolean }[] = [];
    page.on('worker', (worker) => {
      if (!/download\.worker/.test(worker.url())) return;
      const entry = { closed: false };
      downloads.push(entry);
      worker.on('close', () => {
        entry.closed = true;
      });
    });
    await page.getByTestId('url-input').fill('/held/held.glb');
    await page.getByTestId('url-load').click();
    await halfSent;
    await expect(page.getByTestId('progress')).toBeVisible();
    expect(downloads).toEqual([{ closed: false }]);

    const { positions, index } = cubeArrays();
    await page.getByTestId('file-input').setInputFiles(glbFile('second.glb', buildGlb([{ positions, index }])));
    const second = await waitForLoad(page, before.loadCount);
    expect(second.model!.name).toBe('second.glb');
    await closedEarly; // the held download's connection was closed by the browser: aborted, not merely ignored
    await expect.poll(() => downloads).toEqual([{ closed: true }]);
    expect(second.loadsDropped).toBe(before.loadsDropped + 1);

    // Draw on the second model, then let the server try to deliver the rest of the first.
    const box = (await page.getByTestId('viewport').boundingBox())!;
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    await dragThrough(
      page,
      [
        { x: cx - 40, y: cy - 10 },
        { x: cx + 40, y: cy + 10 },
      ],
      10,
    );
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    release();
    const after = await qaState(page);
    expect(after.model!.name).toBe('second.glb');
    expect(after.loadCount).toBe(second.loadCount);
    expect(after.loadsDropped).toBe(second.loadsDropped);
    expect(after.loading).toBe(false);
    expect(after.strokes).toHaveLength(1);
    expect(after.messages.filter((m) => m.level === 'error')).toEqual([]);
    await expect(page.getByTestId('progress')).toBeHidden();
    expect(messages).toEqual([]);
  });

  test('a truncated textured GLB gives the app’s message only: no "Couldn\'t load texture" from three.js', async ({
    page,
  }) => {
    const messages = collectConsole(page);
    const before = await openApp(page);
    // Two textured meshes; the cut falls inside the first texture, so both images and the second mesh are lost.
    const grid = (x: number) => {
      const { positions, index } = cubeArrays();
      const uvs = new Float32Array((positions.length / 3) * 2).map((_, i) => (i * 0.37) % 1);
      const rgba = new Uint8Array(64 * 64 * 4).map((_, i) => (i * 97 + 13) & 255);
      return {
        positions,
        index,
        uvs,
        translation: [x, 0, 0] as [number, number, number],
        texture: { mimeType: 'image/png' as const, bytes: encodePng(64, 64, rgba) },
      };
    };
    const meshes = [grid(0), grid(2)];
    const glb = buildGlb(meshes);
    const { json } = buildGltf(meshes);
    const firstImageView = (json.images as { bufferView: number }[])[0].bufferView;
    const viewOffset = (json.bufferViews as { byteOffset: number }[])[firstImageView].byteOffset;
    const jsonChunk = new DataView(glb).getUint32(12, true);
    const cut = 12 + 8 + jsonChunk + 8 + viewOffset + 40;
    await page.getByTestId('file-input').setInputFiles(glbFile('cut-textures.glb', glb.slice(0, cut)));
    const errors = await waitForLoadError(page, before.messages.length);
    expect(errors.join('\n')).toMatch(/^cut-textures\.glb: could not be read as glTF/);
    const s = await qaState(page);
    expect(s.model!.name).toBe(before.model!.name);
    // The app logs its own message (console.warn of the text it shows); nothing else may appear.
    expect(messages.filter((m) => !m.startsWith('warning: cut-textures.glb: could not be read as glTF'))).toEqual([]);
  });
});
