import { expect, type Page, test } from '@playwright/test';
import { crc32 } from '../src/core/bundle/zipBundle';
import { buildGlb, buildGltf } from '../tests/helpers/glb';
import { encodePng } from '../tests/helpers/png';
import { collectErrors, openApp, qaState, waitForLoad, waitForLoadError } from './helpers';
import { drawAcross, openDrawingMenu, waitForSaved } from './persistence';

/**
 * The browser half of the hostile-input corpus (the parse-level half runs in Node: tests/hostile/). Few tests,
 * several cases each in one page: markup in file names, layer names and model metadata renders as literal text
 * and never runs; textures that cannot be decoded or are absurdly large, blob: addresses and URLs answering
 * HTML or garbage give a message naming the file or URL, and the open model and drawing stay as they were.
 */
test.describe.configure({ mode: 'parallel' });

const PWN = {
  fileName: '<img src=x onerror=window.__pwned=1>.glb',
  script: '<script>window.__pwned=2</script>',
  img: '<img src=x onerror=window.__pwned=3>',
  svg: '<svg onload=window.__pwned=4>',
  column: '<img src=x onerror=window.__pwned=5>',
};

const file = (name: string, content: string | Uint8Array | ArrayBuffer, mimeType = 'application/octet-stream') => ({
  name,
  mimeType,
  buffer: typeof content === 'string' ? Buffer.from(content) : Buffer.from(content as ArrayBuffer),
});

/** How the loader says bytes are no glTF. */
const NOT_GLTF = /: (could not be read as glTF|is not a GLB file)/;

/** Bytes that are no model of any kind. */
const garbage = (n: number) => Uint8Array.from({ length: n }, (_, i) => (i * 131 + 7) & 255);

/** Packs glTF JSON (edited as a test likes) and its buffer into a GLB. */
function packGlb(json: unknown, bin: Uint8Array): Uint8Array {
  const text = new TextEncoder().encode(JSON.stringify(json));
  const jsonLength = text.length + ((4 - (text.length % 4)) % 4);
  const out = new Uint8Array(12 + 8 + jsonLength + 8 + bin.length);
  const view = new DataView(out.buffer);
  view.setUint32(0, 0x46546c67, true);
  view.setUint32(4, 2, true);
  view.setUint32(8, out.length, true);
  view.setUint32(12, jsonLength, true);
  view.setUint32(16, 0x4e4f534a, true);
  out.fill(0x20, 20, 20 + jsonLength);
  out.set(text, 20);
  view.setUint32(20 + jsonLength, bin.length, true);
  view.setUint32(24 + jsonLength, 0x004e4942, true);
  out.set(bin, 28 + jsonLength);
  return out;
}

/** A textured unit quad (two triangles with UVs) whose image is `image`, declared as PNG. */
function texturedQuad(image: Uint8Array): ArrayBuffer {
  return buildGlb([
    {
      positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]),
      uvs: new Float32Array([0, 0, 1, 0, 1, 1, 0, 1]),
      index: new Uint32Array([0, 1, 2, 0, 2, 3]),
      texture: { mimeType: 'image/png', bytes: image },
    },
  ]);
}

/** A PNG whose header declares `width` × `height` RGBA but whose data holds a few rows only (a "texture bomb"). */
function gigantic(width: number, height: number): Uint8Array {
  const chunk = (type: string, data: Uint8Array) => {
    const out = new Uint8Array(12 + data.length);
    const view = new DataView(out.buffer);
    view.setUint32(0, data.length);
    const typed = new Uint8Array(4 + data.length);
    typed.set(new TextEncoder().encode(type));
    typed.set(data, 4);
    out.set(typed, 4);
    view.setUint32(8 + data.length, crc32(typed));
    return out;
  };
  const ihdr = new Uint8Array(13);
  new DataView(ihdr.buffer).setUint32(0, width);
  new DataView(ihdr.buffer).setUint32(4, height);
  ihdr.set([8, 6, 0, 0, 0], 8);
  // The IDAT of a small real image: far too little for the declared size.
  const small = encodePng(4, 4, new Uint8Array(64).fill(200));
  const idat = small.subarray(33, small.length - 12);
  const parts = [small.subarray(0, 8), chunk('IHDR', ihdr), idat, chunk('IEND', new Uint8Array(0))];
  const out = new Uint8Array(parts.reduce((a, p) => a + p.length, 0));
  let at = 0;
  for (const p of parts) {
    out.set(p, at);
    at += p.length;
  }
  return out;
}

/** Watches the whole document for elements that markup in a name would create. */
async function watchForInjectedElements(page: Page): Promise<void> {
  await page.evaluate(() => {
    const w = window as unknown as { __injected: string[] };
    w.__injected = [];
    new MutationObserver((records) => {
      for (const r of records)
        for (const n of r.addedNodes) {
          if (!(n instanceof Element)) continue;
          for (const e of [n, ...n.querySelectorAll('*')])
            if (/^(img|script|svg|iframe|object|embed)$/i.test(e.tagName)) w.__injected.push(e.outerHTML);
        }
    }).observe(document, { childList: true, subtree: true });
  });
}

async function expectNothingRan(page: Page): Promise<void> {
  const { pwned, injected } = await page.evaluate(() => ({
    pwned: (window as unknown as { __pwned?: unknown }).__pwned,
    injected: (window as unknown as { __injected: string[] }).__injected,
  }));
  expect(pwned).toBeUndefined();
  expect(injected).toEqual([]);
}

/** The text of the message list as shown (textContent: markup would not be text there). */
async function shownMessages(page: Page): Promise<string> {
  return (await page.getByTestId('messages').textContent()) ?? '';
}

test('markup in file names, layer names and model metadata shows as literal text and never runs', async ({ page }) => {
  const errors = collectErrors(page);
  await openApp(page);
  await watchForInjectedElements(page);
  await drawAcross(page, 0.5, 1);

  // 1. A broken model whose file name is markup: the message quotes the name.
  let before = await qaState(page);
  await page.getByTestId('file-input').setInputFiles(file(PWN.fileName, garbage(2048)));
  const loadErrors = await waitForLoadError(page, before.messages.length);
  expect(loadErrors.join('\n').startsWith(`${PWN.fileName}: `)).toBe(true);
  expect(loadErrors.join('\n')).toMatch(NOT_GLTF);
  await expect(page.getByTestId('message-error').last()).toContainText(PWN.fileName);

  // 2. A session whose layer names and file name are markup (made from the app's own save).
  await openDrawingMenu(page);
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('save-drawing').click()]);
  const session = JSON.parse(
    await (await download.createReadStream()).toArray().then((b) => Buffer.concat(b).toString()),
  );
  const records = session.document.records as Record<string, unknown>[];
  const layer = records.find((r) => r.typeName === 'layer')!;
  layer.name = PWN.script;
  records.splice(1, 0, { typeName: 'layer', id: 'layer:hostile-2', name: PWN.img, visible: true, order: 1 });
  const sessionName = `${PWN.svg}.d2v.json`;
  before = await qaState(page);
  await page.getByTestId('drawing-input').setInputFiles(file(sessionName, JSON.stringify(session)));
  // The drawing has a stroke: replacing it asks first, naming the file.
  await expect(page.getByTestId('confirm-replace-drawing')).toContainText(sessionName);
  await page.getByTestId('confirm-replace-drawing').click();
  await page.waitForFunction(() => window.draw2vector!.state().layers.length === 2);
  const layerNames = await page.getByTestId('layer-name').allTextContents();
  expect(layerNames.sort()).toEqual([`${PWN.img} (0)`, `${PWN.script} (1)`].sort());
  expect(await shownMessages(page)).toContain(`Opened ${sessionName}: 1 stroke, 0 curves.`);

  // 3. A strokes CSV whose layer and an unknown column are markup: points from the drawn stroke, so they land.
  const strokeId = (await qaState(page)).strokes[0].id;
  const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), strokeId))!;
  const rows = samples.map((s, i) => `csv-1,freehand,,${i},${s.p.join(',')},"${PWN.svg}",x`);
  const csv = [`stroke_id,stage,kind,point_index,x,y,z,layer,${PWN.column}`, ...rows].join('\n');
  await page.getByTestId('drawing-input').setInputFiles(file(`${PWN.img}.csv`, csv, 'text/csv'));
  await page.waitForFunction(() => window.draw2vector!.state().layers.length === 3);
  expect(await page.getByTestId('layer-name').allTextContents()).toContain(`${PWN.svg} (1)`);
  const shown = await shownMessages(page);
  expect(shown).toContain(`${PWN.img}.csv: column "${PWN.column}" is not part of the strokes CSV format`);
  expect(shown).toContain(`Opened ${PWN.img}.csv: 1 strokes and 0 curves added`);

  // 4. Model metadata: mesh names in a message about the mesh, and a georeference warning quoting its value.
  const nan = buildGltf([
    { positions: new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), index: new Uint32Array([0, 1, 2]), name: PWN.script },
    {
      positions: new Float32Array([0, 0, 1, Number.NaN, 0, 1, 0, 1, 1]),
      index: new Uint32Array([0, 1, 2]),
      name: PWN.img,
    },
  ]);
  (nan.json as { accessors: { min?: number[]; max?: number[] }[] }).accessors.forEach((a) => {
    if (a.min) a.min = a.min.map((v) => (Number.isFinite(v) ? v : 0));
    if (a.max) a.max = a.max.map((v) => (Number.isFinite(v) ? v : 1));
  });
  before = await qaState(page);
  await page.getByTestId('file-input').setInputFiles(file('metadata-nan.glb', packGlb(nan.json, nan.bin)));
  const nanErrors = (await waitForLoadError(page, before.messages.length)).join('\n');
  expect(nanErrors).toMatch(/^metadata-nan\.glb: 1 vertices in mesh ".+" have non-finite/);
  expect(nanErrors).toContain('<img');

  const geo = buildGltf([
    { positions: new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), index: new Uint32Array([0, 1, 2]), name: PWN.script },
  ]);
  const asset = (geo.json as { asset: Record<string, unknown> }).asset;
  asset.generator = PWN.img;
  asset.copyright = PWN.script;
  asset.extras = { georeference: { origin: [1, 2, 3], epsg: PWN.script } };
  before = await qaState(page);
  await page.getByTestId('file-input').setInputFiles(file('metadata.glb', packGlb(geo.json, geo.bin)));
  await waitForLoad(page, before.loadCount);
  await expect(page.getByTestId('messages')).toContainText(
    `metadata.glb: asset.extras.georeference is ignored: "epsg" is "${PWN.script}", not a positive integer`,
  );

  await expectNothingRan(page);
  expect(errors).toEqual([]);
});

test('undecodable and gigantic textures, blob: and hostile URLs: a message names each, nothing is lost', async ({
  page,
}) => {
  const errors = collectErrors(page);
  // By path: a glob would also catch the page's own address, whose query names these URLs.
  await page.route(
    (url) => url.pathname.startsWith('/hostile/'),
    (route) => {
      const url = route.request().url();
      if (url.endsWith('missing.glb'))
        return route.fulfill({
          status: 404,
          contentType: 'text/html',
          body: '<html><body><h1>Not Found</h1></body></html>',
        });
      if (url.endsWith('garbage.glb'))
        return route.fulfill({ status: 200, contentType: 'model/gltf-binary', body: Buffer.from(garbage(4096)) });
      if (url.endsWith('page.obj'))
        return route.fulfill({
          status: 200,
          contentType: 'text/html',
          body: `<html><script>window.__pwned=7</script>${PWN.img}</html>`,
        });
      return route.fulfill({ status: 404 });
    },
  );
  await openApp(page);
  await watchForInjectedElements(page);
  await drawAcross(page, 0.5, 1);
  const start = await qaState(page);
  const modelName = start.model!.name;

  /** After a refused case: the handle answers, the model and the drawing are the ones from before. */
  const expectIntact = async () => {
    const s = await qaState(page);
    expect(s.model?.name).toBe(modelName);
    expect(s.loadCount).toBe(start.loadCount);
    expect(s.strokes.map((x) => [x.id, x.sampleCount])).toEqual(start.strokes.map((x) => [x.id, x.sampleCount]));
    expect(s.model?.bvhReady).toBe(true);
  };
  const loadUrl = async (url: string) => {
    const before = await qaState(page);
    await page.getByTestId('url-input').fill(url);
    await page.getByTestId('url-load').click();
    return (await waitForLoadError(page, before.messages.length)).join('\n');
  };

  // A blob: address (of something that is not a model, too): refused before anything is fetched.
  const blobUrl = await page.evaluate(() => URL.createObjectURL(new Blob(['not a model'], { type: 'text/plain' })));
  expect(await loadUrl(blobUrl)).toMatch(
    new RegExp(
      `^${blobUrl.replace(/[.*+?^${}()|[\]\\/]/g, '\\$&')}: the app only downloads models from http: and https:`,
    ),
  );
  await expectIntact();

  expect(await loadUrl('/hostile/missing.glb')).toMatch(/missing\.glb: the server answered HTTP 404/);
  await expectIntact();
  expect(await loadUrl('/hostile/garbage.glb')).toMatch(/garbage\.glb: (could not be read as glTF|is not a GLB file)/);
  await expectIntact();
  expect(await loadUrl('/hostile/page.obj')).toMatch(/page\.obj: /);
  await expectIntact();

  // ?model= with garbage: the app falls back to its default model and restores the drawing.
  await waitForSaved(page);
  const fallback = await openApp(page, '?model=/hostile/garbage.glb');
  expect(fallback.messages.map((m) => m.text).join('\n')).toMatch(
    /garbage\.glb: (could not be read as glTF|is not a GLB file)/,
  );
  expect(fallback.model?.name).toBe(modelName);
  await page.waitForFunction((n) => window.draw2vector!.state().strokes.length === n, start.strokes.length);
  await watchForInjectedElements(page);

  // Textures: the geometry loads, a warning names the file and says the texture is left out.
  const corruptPng = encodePng(8, 8, new Uint8Array(256).fill(90));
  corruptPng.fill(0x55, 41, corruptPng.length - 12); // the image data scrambled, the header intact
  for (const [name, image, problem] of [
    [
      'undecodable-texture.glb',
      corruptPng,
      /^undecodable-texture\.glb: the textures of 1 material\(s\) could not be decoded/m,
    ],
    [
      'gigantic-texture.glb',
      gigantic(60_000, 60_000),
      /^gigantic-texture\.glb: (the texture image 0 declares 60,000 × 60,000 pixels|the textures of 1 material\(s\) could not)/m,
    ],
  ] as const) {
    const before = await qaState(page);
    await page.getByTestId('file-input').setInputFiles(file(name, texturedQuad(image)));
    const s = await waitForLoad(page, before.loadCount);
    expect(s.model?.name).toBe(name);
    expect(s.model?.triangleCount).toBe(2);
    const warnings = s.messages.slice(before.messages.length).filter((m) => m.level === 'warning');
    expect(warnings.map((m) => m.text).join('\n')).toMatch(problem);
  }

  await expectNothingRan(page);
  expect(errors.filter((e) => !/Failed to load resource/.test(e))).toEqual([]);
});
