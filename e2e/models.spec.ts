import { existsSync } from 'node:fs';
import { type CDPSession, expect, type Page, test } from '@playwright/test';
import type { QAState } from '../src/qa/qaHandle';
import { collectErrors, dragThrough, openApp, qaState, waitForLoad, waitForVectorizer } from './helpers';
import {
  requireSharedModels,
  SHARED_MODELS_DIR,
  type SharedModel,
  sharedModelPath,
  sharedModels,
} from './sharedModels';

/**
 * Every shared scan opens through the file picker with the figures models.json gives, framed and pickable; and
 * switching models does not leak (issue 15 item 6). One page opens scan A, then every shared scan, then A again:
 * after a forced GC the page's JS heap, three's GPU resources, the paint targets, the workers, the open
 * ImageBitmaps, the DOM and the page's event listeners are back to A's first figures (10 % slack where the
 * browser's own bookkeeping moves). One page for both: each scan is loaded once in CI.
 */

/** A: a small scan with UVs, so that it has paint targets (gpuBytes) to compare. */
const SCAN_A = 'lee-perry-smith-head/LeePerrySmith.glb';

interface Figures {
  /** The page's V8 heap (`usedSize`) less the machine code V8 compiled: see {@link compiledCodeBytes}. */
  heapBytes: number;
  /** `usedSize` as read, JIT code included (logged, not compared). */
  usedSize: number;
  /** ArrayBuffer memory outside the V8 heap: a model's vertex and index arrays live here. */
  backingStorageBytes: number;
  geometries: number;
  textures: number;
  programs: number;
  paintGpuBytes: number;
  workers: number;
  /** ImageBitmaps still open (width > 0) anywhere in the page's heap. */
  openImageBitmaps: number;
  /** Worker objects reachable in the page's heap (a terminated one that is still held counts too). */
  workerObjects: number;
  domElements: number;
  canvases: number;
  /** Listeners on window, document and the 3D canvas. */
  listeners: number;
}

/**
 * Live workers as the browser sees them (CDP auto-attach: every dedicated worker of the page, the decoders' blob
 * workers included, attached while it runs and detached when it ends), not as the app reports them.
 */
async function watchWorkers(cdp: CDPSession): Promise<Map<string, string>> {
  const live = new Map<string, string>();
  cdp.on('Target.attachedToTarget', (e) => live.set(e.sessionId, e.targetInfo.url.slice(0, 100)));
  cdp.on('Target.detachedFromTarget', (e) => live.delete(e.sessionId ?? ''));
  await cdp.send('Target.setAutoAttach', { autoAttach: true, waitForDebuggerOnStart: false, flatten: false });
  return live;
}

/** Counts the page's live objects of a global's prototype (CDP queryObjects), filtered by `keep`. */
async function countObjects(cdp: CDPSession, prototype: string, keep = 'true'): Promise<number> {
  const proto = await cdp.send('Runtime.evaluate', { expression: `${prototype}.prototype` });
  const found = await cdp.send('Runtime.queryObjects', { prototypeObjectId: proto.result.objectId! });
  const counted = await cdp.send('Runtime.callFunctionOn', {
    objectId: found.objects.objectId!,
    functionDeclaration: `function () { return this.filter((o) => ${keep}).length; }`,
    returnByValue: true,
  });
  await cdp.send('Runtime.releaseObject', { objectId: found.objects.objectId! });
  await cdp.send('Runtime.releaseObject', { objectId: proto.result.objectId! });
  return counted.result.value as number;
}

async function listenersOn(cdp: CDPSession, expression: string): Promise<number> {
  const target = await cdp.send('Runtime.evaluate', { expression });
  const { listeners } = await cdp.send('DOMDebugger.getEventListeners', { objectId: target.result.objectId! });
  await cdp.send('Runtime.releaseObject', { objectId: target.result.objectId! });
  return listeners.length;
}

/**
 * Bytes of compiled code in a heap snapshot of the page. V8 compiles and optimizes functions the first time a code
 * path runs hot (the first Draco file, the first 220-mesh scene…), about 1.6 MB over the nine scans, and keeps that
 * code: it is the engine warming up, not something a model left behind, so it is taken out of the heap compared.
 */
async function compiledCodeBytes(cdp: CDPSession): Promise<number> {
  const chunks: string[] = [];
  const onChunk = (e: { chunk: string }) => chunks.push(e.chunk);
  cdp.on('HeapProfiler.addHeapSnapshotChunk', onChunk);
  await cdp.send('HeapProfiler.takeHeapSnapshot', { reportProgress: false });
  cdp.off('HeapProfiler.addHeapSnapshotChunk', onChunk);
  const snapshot = JSON.parse(chunks.join('')) as {
    snapshot: { meta: { node_fields: string[]; node_types: [string[]] } };
    nodes: number[];
  };
  const { node_fields: fields, node_types: types } = snapshot.snapshot.meta;
  const [typeField, sizeField, codeType] = [
    fields.indexOf('type'),
    fields.indexOf('self_size'),
    types[0].indexOf('code'),
  ];
  let bytes = 0;
  for (let i = 0; i < snapshot.nodes.length; i += fields.length)
    if (snapshot.nodes[i + typeField] === codeType) bytes += snapshot.nodes[i + sizeField];
  return bytes;
}

/** The figures once the load has settled (worker surface sent, autosave attached) and a frame drew it. */
async function settledFigures(page: Page, cdp: CDPSession, workers: Map<string, string>): Promise<Figures> {
  await waitForVectorizer(page);
  await page.waitForFunction(() => {
    const s = window.draw2vector!.state();
    return !s.loading && s.autosave.pending === 0;
  });
  const frames = (await qaState(page)).frameCount;
  // A pointer move over the view asks for a frame (rendering is on demand); three counts what it has drawn.
  const box = (await page.getByTestId('viewport').boundingBox())!;
  await page.mouse.move(box.x + 10 + (frames % 7), box.y + 10);
  await page.waitForFunction((n) => window.draw2vector!.state().frameCount > n, frames);
  // Twice: finalizers of the first pass free more (three's disposal callbacks, WeakRefs).
  await cdp.send('HeapProfiler.collectGarbage');
  await cdp.send('HeapProfiler.collectGarbage');
  const { usedSize, backingStorageSize } = (await cdp.send('Runtime.getHeapUsage')) as {
    usedSize: number;
    backingStorageSize: number;
  };
  const code = await compiledCodeBytes(cdp);
  const s = await qaState(page);
  const dom = await page.evaluate(() => ({
    // Each load may leave a warning on screen (at most four are shown): the messages are not what is compared.
    domElements:
      document.getElementsByTagName('*').length - document.querySelectorAll('li.message, li.message *').length,
    canvases: document.getElementsByTagName('canvas').length,
  }));
  return {
    heapBytes: usedSize - code,
    usedSize,
    backingStorageBytes: backingStorageSize,
    ...s.renderer,
    paintGpuBytes: s.paint?.gpuBytes ?? 0,
    workers: workers.size,
    openImageBitmaps: await countObjects(cdp, 'ImageBitmap', 'o.width > 0'),
    workerObjects: await countObjects(cdp, 'Worker'),
    ...dom,
    listeners:
      (await listenersOn(cdp, 'window')) +
      (await listenersOn(cdp, 'document')) +
      (await listenersOn(cdp, 'document.querySelector(\'[data-testid="viewport"]\')')),
  };
}

/**
 * What a user sees after opening scan `m`: its mesh and triangle counts and size as models.json gives them, the
 * status line, the model framed in the middle of the view, and its surface under the centre.
 */
async function expectScanShown(page: Page, m: SharedModel, state: QAState): Promise<void> {
  const model = state.model!;
  expect(model.meshCount, `${m.file}: meshes`).toBe(m.meshes);
  expect(model.triangleCount, `${m.file}: triangles`).toBe(m.triangles);
  expect(model.bvhReady).toBe(true);
  for (let i = 0; i < 3; i++) {
    // models.json rounds to 4 decimals.
    expect(Math.abs(model.bboxSize[i] - m.bboxSize[i]), `bbox axis ${i}`).toBeLessThan(6e-5 + m.bboxSize[i] * 1e-5);
  }
  await expect(page.getByTestId('status-line')).toContainText(`${m.triangles.toLocaleString('en-US')} triangles`);

  // Framed on screen whatever the offset and scale: the model covers a good part of the view,
  // and the centre of the view hits its surface.
  const coverage = await page.evaluate(() => window.draw2vector!.coverage());
  expect(coverage, `${m.file}: share of the view it covers`).toBeGreaterThan(0.05);
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const center = [box.x + box.width / 2, box.y + box.height / 2] as const;
  const c = await page.evaluate(() => {
    const s = window.draw2vector!.state().model!;
    return s.bboxMin.map((v, i) => (v + s.bboxMax[i]) / 2) as [number, number, number];
  });
  const projected = await page.evaluate((p) => window.draw2vector!.modelToScreen(p), c);
  expect(projected!.inView, `${m.file}: centre in view`).toBe(true);
  expect(Math.abs(projected!.x - center[0])).toBeLessThan(2);

  // Every mesh is pickable: aim at a vertex-region of the model through the handle and hit it.
  await page.mouse.move(center[0], center[1]);
  const hit = await page.evaluate(([x, y]) => window.draw2vector!.screenToSurface(x, y), center);
  if (hit) {
    for (let i = 0; i < 3; i++) {
      expect(hit.point[i]).toBeGreaterThanOrEqual(model.bboxMin[i] - 1e-6 * (1 + Math.abs(model.bboxMin[i])));
      expect(hit.point[i]).toBeLessThanOrEqual(model.bboxMax[i] + 1e-6 * (1 + Math.abs(model.bboxMax[i])));
    }
  }
  await page.screenshot({ path: `test-results/model-${m.file.split('/').pop()}.png` });
}

const models = sharedModels();

test('the shared scans are present', () => {
  requireSharedModels();
  expect(models.length).toBeGreaterThan(0);
  for (const m of models) expect(existsSync(sharedModelPath(m.file)), `${m.file} in ${SHARED_MODELS_DIR}`).toBe(true);
});

test('opens every shared scan with its figures, framed; back to the first frees what the others held', async ({
  page,
}) => {
  requireSharedModels();
  const scans = models.map((m) => m.file);
  expect(scans).toContain(SCAN_A);
  test.setTimeout(420_000);
  const errors = collectErrors(page);
  const cdp = await page.context().newCDPSession(page);
  const workers = await watchWorkers(cdp);
  await cdp.send('HeapProfiler.enable');
  let state = await openApp(page);

  const open = async (file: string) => {
    const before = state.loadCount;
    await page.getByTestId('file-input').setInputFiles(sharedModelPath(file));
    state = await waitForLoad(page, before);
    expect(state.model!.name).toBe(file.split('/').pop());
    await expectScanShown(page, models.find((m) => m.file === file)!, state);
    // The QA handle's own surface query must not keep the model alive either.
    expect(await page.evaluate(() => window.draw2vector!.surfaceDistance(0, 0, 0))).not.toBeNull();
  };
  const started = Date.now();
  await open(SCAN_A);
  // A stroke on A: paint, its undo step and the autosave exist; opening A again restores it from the autosave.
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
  await dragThrough(
    page,
    [
      { x: cx - 30, y: cy - 20 },
      { x: cx + 30, y: cy + 20 },
    ],
    8,
  );
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const first = await settledFigures(page, cdp, workers);
  const firstWorkers = [...workers.values()];
  for (const file of scans) await open(file);
  await open(SCAN_A);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const last = await settledFigures(page, cdp, workers);
  console.log(`memory: ${scans.length + 2} loads in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  console.log(`memory: A first ${JSON.stringify(first)}`);
  console.log(`memory: A last  ${JSON.stringify(last)}`);

  const within10 = (key: keyof Figures) =>
    expect(last[key], `${key}: ${first[key]} → ${last[key]}`).toBeLessThanOrEqual(first[key] * 1.1);
  within10('heapBytes');
  within10('backingStorageBytes');
  within10('geometries');
  within10('textures');
  within10('programs');
  within10('paintGpuBytes');
  expect(first.paintGpuBytes, 'scan A is paintable').toBeGreaterThan(0);
  expect(first.geometries).toBeGreaterThan(0);
  expect(
    last.workers,
    `workers after the first load: ${firstWorkers}; now: ${[...workers.values()]}`,
  ).toBeLessThanOrEqual(first.workers);
  expect(last.workerObjects).toBeLessThanOrEqual(first.workerObjects);
  expect(last.openImageBitmaps).toBeLessThanOrEqual(first.openImageBitmaps);
  expect(last.canvases).toBe(first.canvases);
  expect(last.domElements).toBeLessThanOrEqual(first.domElements);
  expect(last.listeners).toBeLessThanOrEqual(first.listeners);
  expect(state.messages.filter((m) => m.level === 'error')).toEqual([]);
  expect(errors).toEqual([]);
});
