import { HocuspocusProvider, HocuspocusProviderWebsocket } from '@hocuspocus/provider';
import { type Browser, type BrowserContext, expect, type Page, test } from '@playwright/test';
import WebSocket from 'ws';
import * as Y from 'yjs';
import { COLLAB_BASE_URL } from './collabPages';
import { CollabServerProcess } from './collabServer';
import { collectErrors, dragThrough, qaState } from './helpers';
import { drawAcross, openDrawingMenu, storedSessions } from './persistence';

/**
 * Live collaboration with the real server (dist-server/collab.mjs, as `npm run collab` runs it) and several browser
 * contexts on the default rock. One room for the whole file, in order: A shares, B joins by the edit link; then
 * strokes, concurrent and offline edits, a view-only link, a wrong token, and the server killed and restarted.
 */
test.use({ baseURL: COLLAB_BASE_URL });
test.describe.configure({ mode: 'serial' });

const server = new CollabServerProcess();
let contexts: BrowserContext[] = [];
let a: Page;
let b: Page;
let editLink = '';
let viewLink = '';
let roomCode = '';
/** Strokes in the room after the offline merge. */
let total = 0;
const errors: string[][] = [];

async function openPage(browser: Browser, url: string): Promise<Page> {
  const context = await browser.newContext();
  contexts.push(context);
  const page = await context.newPage();
  errors.push(collectErrors(page));
  await page.goto(url);
  await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 120_000 });
  return page;
}

/** Waits until the page is in the room with its document mirrored, and its paint shows the document. */
async function waitJoined(page: Page): Promise<void> {
  await page.waitForFunction(() => {
    const c = window.draw2vector!.state().collab;
    return c.joined && c.synced;
  });
  await page.evaluate(() => window.draw2vector!.whenPainted());
}

/** A stroke across the model at `row` of the view, without waiting for it (drawAcross waits for a count). */
async function drag(page: Page, row: number): Promise<void> {
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const y = box.y + box.height * row;
  for (const f of [0.3, 0.7]) {
    const hit = await page.evaluate(
      ([x, yy]) => window.draw2vector!.screenToSurface(x, yy),
      [box.x + box.width * f, y],
    );
    expect(hit, `the stroke at row ${row} must start and end on the model`).not.toBeNull();
  }
  await dragThrough(
    page,
    [0.3, 0.5, 0.7].map((f) => ({ x: box.x + box.width * f, y })),
    6,
  );
}

/** Dismisses the page's messages: stacked up, they cover the lower part of the view, where strokes are drawn. */
async function dismissMessages(page: Page): Promise<void> {
  // Through the DOM, all at once: information messages also fade by themselves meanwhile.
  await page.evaluate(() => {
    for (const close of document.querySelectorAll<HTMLButtonElement>(
      '[data-testid="messages"] .message > button:last-child',
    ))
      close.click();
  });
  await expect(page.getByTestId('messages').locator('.message')).toHaveCount(0);
}

const hashOf = (page: Page) => page.evaluate(() => window.draw2vector!.documentHash());
const strokeCount = async (page: Page) => (await qaState(page)).strokes.length;

/** Waits until every page holds the same document (the same hash), with `strokes` strokes, and returns the hash. */
async function converged(pages: Page[], strokes: number): Promise<string> {
  for (const page of pages)
    await page.waitForFunction((n) => window.draw2vector!.state().strokes.length === n, strokes);
  let hashes: (string | null)[] = [];
  await expect
    .poll(async () => {
      hashes = await Promise.all(pages.map(hashOf));
      return new Set(hashes).size;
    })
    .toBe(1);
  return hashes[0]!;
}

/** A client of the room outside the app (Hocuspocus provider in Node): a fresh participant, or a forger. */
async function nodeClient(
  link: string,
): Promise<{ provider: HocuspocusProvider; records: Y.Map<unknown>; close(): void }> {
  const params = new URL(link).searchParams;
  const doc = new Y.Doc();
  const socket = new HocuspocusProviderWebsocket({ url: server.url, WebSocketPolyfill: WebSocket });
  let refused = '';
  const provider = new HocuspocusProvider({
    websocketProvider: socket,
    name: params.get('room')!,
    token: params.get('token')!,
    document: doc,
    onAuthenticationFailed: ({ reason }) => {
      refused = reason;
    },
  });
  provider.attach();
  await expect.poll(() => provider.isSynced || refused !== '').toBe(true);
  expect(refused).toBe('');
  return {
    provider,
    records: doc.getMap('records'),
    close: () => {
      provider.destroy();
      socket.destroy();
    },
  };
}

test.beforeAll(async () => {
  await server.start();
});

test.afterAll(async () => {
  for (const context of contexts) await context.close();
  contexts = [];
  await server.dispose();
});

test('Share creates a room; B joins by its edit link; a stroke drawn in A appears in B, recorded and painted', async ({
  browser,
}) => {
  a = await openPage(browser, `/?model=rock-slab&collab=${encodeURIComponent(server.url)}`);
  await openDrawingMenu(a);
  await a.getByTestId('share-open').click();
  await expect(a.getByTestId('share-server')).toHaveValue(server.url);
  await a.getByTestId('share-create').click();
  await expect(a.getByTestId('share-result')).toBeVisible();
  editLink = await a.getByTestId('share-edit-link').inputValue();
  viewLink = await a.getByTestId('share-view-link').inputValue();
  roomCode = (await a.getByTestId('share-code').textContent()) ?? '';
  expect(roomCode).toMatch(/^[2-9A-Z]{3}-[2-9A-Z]{3}$/);
  // The QR code is drawn (dark modules on white).
  expect(await a.getByTestId('share-qr').evaluate((c) => (c as HTMLCanvasElement).width)).toBeGreaterThan(100);
  await a.getByTestId('share-close').click();
  await waitJoined(a);
  await expect(a.getByTestId('collab-status')).toContainText('live');
  await expect(a.getByTestId('collab-status')).toContainText('editing');

  // B drew on the rock before: joining keeps that drawing (saved in the browser, offered as a file).
  b = await openPage(browser, '/?model=rock-slab');
  await drawAcross(b, 0.5, 1);
  await b.goto(editLink);
  await waitJoined(b);
  const joined = await qaState(b);
  expect(joined.collab).toMatchObject({ role: 'edit', status: 'synced', lastError: null });
  expect(joined.strokes).toEqual([]);
  expect(joined.messages.some((m) => /Your own drawing on .* is kept/.test(m.text))).toBe(true);
  await expect(b.getByTestId('collab-download-mine')).toBeVisible();
  const kept = await storedSessions(b);
  expect(kept).toHaveLength(1);
  expect(
    JSON.parse(kept[0].text).document.records.filter((r: { typeName: string }) => r.typeName === 'stroke'),
  ).toHaveLength(1);
  await expect.poll(() => b.evaluate(() => window.draw2vector!.paintedTexels(0)!.count)).toBe(0);
  await dismissMessages(b);

  await drawAcross(a, 0.45, 1);
  await converged([a, b], 1);
  const [strokeA, strokeB] = [(await qaState(a)).strokes[0], (await qaState(b)).strokes[0]];
  expect(strokeB).toEqual(strokeA);
  // Painted in B: its paint follows the remote stroke as it follows local ones.
  await b.evaluate(() => window.draw2vector!.whenPainted());
  await expect.poll(() => b.evaluate(() => window.draw2vector!.paintedTexels(0)!.count)).toBeGreaterThan(0);
});

test('concurrent strokes, and edits made offline (a stroke each, the same curve changed in both), converge', async () => {
  // Both draw at once.
  await Promise.all([dismissMessages(a), dismissMessages(b)]);
  await Promise.all([drag(a, 0.35), drag(b, 0.55)]);
  await converged([a, b], 3);

  // A curve both will edit.
  const [curveId] = await a.evaluate(() =>
    window.draw2vector!.vectorizeStrokes([window.draw2vector!.state().strokes[0].id]),
  );
  await b.waitForFunction((id) => window.draw2vector!.state().curves.some((c) => c.id === id), curveId);
  const base = await strokeCount(a);
  await converged([a, b], base);

  // A goes offline: its edits and B's are concurrent, whatever the timing.
  await a.context().setOffline(true);
  await a.waitForFunction(() => window.draw2vector!.state().collab.status === 'offline');
  await expect(a.getByTestId('collab-status')).toContainText('offline');
  const setWidth = async (page: Page, width: number) => {
    await page.getByTestId('tool-vector').click();
    await page.evaluate((id) => window.draw2vector!.selectCurve(id), curveId);
    await page.getByTestId('curve-width').evaluate((input, w) => {
      (input as HTMLInputElement).value = String(w);
      input.dispatchEvent(new Event('change'));
    }, width);
    await page.waitForFunction(([id, w]) => window.draw2vector!.state().curves.find((c) => c.id === id)?.width === w, [
      curveId,
      width,
    ] as const);
    await page.getByTestId('tool-freehand').click();
  };
  await setWidth(a, 4);
  await drawAcross(a, 0.62, base + 1);
  await setWidth(b, 9);
  await drawAcross(b, 0.3, base + 1);
  expect(await hashOf(a)).not.toBe(await hashOf(b));

  await a.context().setOffline(false);
  await a.waitForFunction(() => window.draw2vector!.state().collab.status === 'synced', null, { timeout: 60_000 });
  total = await converged([a, b], base + 2).then(() => base + 2);
  const widths = await Promise.all(
    [a, b].map(async (p) => (await qaState(p)).curves.find((c) => c.id === curveId)!.width),
  );
  expect(widths[0]).toBe(widths[1]);
  expect([4, 9]).toContain(widths[0]);
});

test('a view-only link cannot change the document (read-only here, refused by the server); a room code joins; a wrong token or password is refused, clearly', async ({
  browser,
}) => {
  const viewer = await openPage(browser, viewLink);
  await waitJoined(viewer);
  const before = await hashOf(a);
  expect(await hashOf(viewer)).toBe(before);
  const state = await qaState(viewer);
  expect(state.collab.role).toBe('view');
  expect(state.autosave.readOnly).toBe(true);
  await expect(viewer.getByTestId('collab-status')).toContainText('view only');
  // Drawing does nothing in the UI (a press on the model, nothing over it).
  await dismissMessages(viewer);
  const box = (await viewer.getByTestId('viewport').boundingBox())!;
  const start = await viewer.evaluate(
    ([x, y]) => window.draw2vector!.screenToSurface(x, y),
    [box.x + box.width * 0.35, box.y + box.height * 0.5],
  );
  expect(start).not.toBeNull();
  await viewer.mouse.move(box.x + box.width * 0.35, box.y + box.height * 0.5);
  await viewer.mouse.down();
  await viewer.mouse.move(box.x + box.width * 0.6, box.y + box.height * 0.5, { steps: 8 });
  await viewer.mouse.up();
  expect((await qaState(viewer)).strokes.length).toBe(total);

  // An update forced through with the view link's token, below any UI: the server never applies nor relays it.
  const forger = await nodeClient(viewLink);
  forger.records.set('layer:forged', {
    typeName: 'layer',
    id: 'layer:forged',
    name: 'forged',
    visible: true,
    order: 9,
  });
  // A barrier: the server handles a connection's messages in order; once the forger's next message (its presence)
  // reaches another participant, the update before it was dealt with.
  const probe = await nodeClient(editLink);
  forger.provider.awareness!.setLocalStateField('probe', 1);
  const forgerId = forger.provider.document.clientID;
  await expect.poll(() => probe.provider.awareness!.getStates().get(forgerId)?.probe).toBe(1);
  expect(probe.records.has('layer:forged')).toBe(false);
  probe.close();
  forger.close();
  const fresh = await nodeClient(editLink);
  expect(fresh.records.has('layer:forged')).toBe(false);
  expect(fresh.records.size).toBeGreaterThan(0);
  fresh.close();
  expect(await hashOf(a)).toBe(before);
  expect((await qaState(a)).layers.some((l) => l.name === 'forged')).toBe(false);

  // The same page with the token altered: refused, with a clear message.
  const params = new URL(editLink).searchParams;
  const token = params.get('token')!;
  // The first character after the role (the last one holds padding bits, which decoding ignores).
  const at = token.indexOf('.') + 1;
  params.set('token', `${token.slice(0, at)}${token[at] === 'A' ? 'B' : 'A'}${token.slice(at + 1)}`);
  await viewer.goto(`/?${params}`);
  await viewer.waitForFunction(() => window.draw2vector?.state().collab.status === 'refused', null, {
    timeout: 120_000,
  });
  const refused = await qaState(viewer);
  expect(refused.collab.lastError).toMatch(/token is not valid/);
  expect(refused.messages.some((m) => m.level === 'error' && /token is not valid/.test(m.text))).toBe(true);
  await expect(viewer.getByTestId('collab-status')).toContainText('refused');

  // Join by code (a headset's keyboard): the code A's room was created with grants viewing.
  await openDrawingMenu(viewer);
  await viewer.getByTestId('share-open').click();
  await viewer.getByTestId('share-server').fill(server.url);
  await viewer.getByTestId('join-code').fill(roomCode.toLowerCase());
  await viewer.getByTestId('join-code-submit').click();
  await waitJoined(viewer);
  expect((await qaState(viewer)).collab).toMatchObject({ role: 'view', status: 'synced' });
  expect(await hashOf(viewer)).toBe(before);

  // A room with a password: its link alone is refused, the dialog asks; a wrong one is refused too.
  const locked = (await (
    await fetch(`${server.url.replace('ws:', 'http:')}/rooms`, { method: 'POST', body: '{"password":"outcrop 7"}' })
  ).json()) as { roomId: string; editToken: string };
  const lockedLink = new URLSearchParams({
    model: 'rock-slab',
    room: locked.roomId,
    role: 'edit',
    token: locked.editToken,
    collab: server.url,
  });
  await viewer.goto(`/?${lockedLink}`);
  await expect(viewer.getByTestId('join-password')).toBeVisible({ timeout: 120_000 });
  expect((await qaState(viewer)).collab.lastError).toMatch(/has a password/);
  await viewer.getByTestId('join-password').fill('outcrop 8');
  await viewer.getByTestId('join-password-submit').click();
  await viewer.waitForFunction(() => /Wrong password/.test(window.draw2vector!.state().collab.lastError ?? ''));
  await viewer.getByTestId('join-password').fill('outcrop 7');
  await viewer.getByTestId('join-password-submit').click();
  await waitJoined(viewer);
  expect((await qaState(viewer)).collab).toMatchObject({ roomId: locked.roomId, role: 'edit', lastError: null });
  await viewer.context().close();
  contexts = contexts.filter((c) => c !== viewer.context());
});

test('the server killed and restarted on its data: the room persists, the clients reconnect, nothing is lost', async () => {
  const before = await converged([a, b], total);
  await server.kill();
  await a.waitForFunction(() => window.draw2vector!.state().collab.status === 'offline');
  await b.waitForFunction(() => window.draw2vector!.state().collab.status === 'offline');
  // Drawing goes on while the server is down.
  await dismissMessages(a);
  await drawAcross(a, 0.4, total + 1);
  await server.start();
  for (const page of [a, b])
    await page.waitForFunction(() => window.draw2vector!.state().collab.status === 'synced', null, { timeout: 60_000 });
  const after = await converged([a, b], total + 1);
  expect(after).not.toBe(before);
  // The room on disk: a fresh participant gets everything (the server kept the room; A sent what it lacked).
  const fresh = await nodeClient(editLink);
  const strokes = [...fresh.records.keys()].filter((id) => id.startsWith('stroke:'));
  expect(strokes.sort()).toEqual((await qaState(a)).strokes.map((s) => s.id).sort());
  fresh.close();

  // Opening another model ends B's session; A's room goes on.
  const loads = (await qaState(b)).loadCount;
  await b.getByTestId('library-select').selectOption('rock-slab-lite');
  await b.waitForFunction((n) => window.draw2vector!.state().loadCount > n, loads);
  expect((await qaState(b)).collab.status).toBe('none');
  await expect(b.getByTestId('collab-status')).toBeHidden();
  // A reload does not join again: the room's part of the address is gone.
  expect(new URL(b.url()).searchParams.has('room')).toBe(false);
  expect((await qaState(a)).collab.status).toBe('synced');
  for (const list of errors)
    expect(list.filter((e) => !/WebSocket|ERR_INTERNET_DISCONNECTED|net::/.test(e))).toEqual([]);
});
