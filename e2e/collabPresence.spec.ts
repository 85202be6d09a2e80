import { expect, type Page, test } from '@playwright/test';
import { COLLAB_BASE_URL, CollabPages, shareRoom, waitJoined } from './collabPages';
import { CollabServerProcess } from './collabServer';
import { qaState } from './helpers';
import { openDrawingMenu } from './persistence';

/**
 * Presence with the real server (dist-server/collab.mjs) and two browser contexts on the default rock: A shares, B
 * joins by the edit link; B sees A's cursor, A's stroke while it is drawn (before it is committed), both names in
 * the participant list, and Follow puts B's view where A looks.
 */
test.use({ baseURL: COLLAB_BASE_URL });
test.describe.configure({ mode: 'serial' });

const server = new CollabServerProcess();
let pages: CollabPages;

test.beforeAll(async () => {
  await server.start();
});

test.afterAll(async () => {
  await pages?.close();
  await server.dispose();
});

/** The other participant as this page's presence reports it. */
async function remote(page: Page) {
  const { participants } = (await qaState(page)).presence;
  expect(participants).toHaveLength(1);
  return participants[0];
}

/** Where a corner of the model's box shows in the page: the same in two pages whose cameras see the model alike. */
async function cornerOnScreen(page: Page): Promise<{ x: number; y: number }> {
  const corner = (await qaState(page)).model!.bboxMax;
  return page.evaluate((p) => window.draw2vector!.modelToScreen(p)!, corner);
}

test('B sees A: the list, a rename, the cursor, the stroke in progress then committed, and Follow', async ({
  browser,
}) => {
  pages = new CollabPages(browser);
  const a = await pages.open(`/?model=rock-slab&collab=${encodeURIComponent(server.url)}`);
  // Outside a room there is no list.
  await expect(a.getByTestId('participants')).toBeHidden();
  expect((await qaState(a)).presence).toMatchObject({ inRoom: false, participants: [] });
  const editLink = await shareRoom(a, server.url);
  const b = await pages.open(editLink);
  await waitJoined(b);

  // The list in both: the local participant first (a name field), the other with Follow.
  for (const page of [a, b]) {
    await expect(page.getByTestId('participants')).toBeVisible();
    await expect(page.getByTestId('participant')).toHaveCount(2);
    await expect(page.getByTestId('participants-count')).toHaveText('(2)');
    // The other participant is drawn in the scene (head marker; cursor and ray when they have one).
    await expect.poll(async () => (await qaState(page)).presence.shown).toBe(1);
  }
  await a.getByTestId('participant-name-input').fill('Ana at the outcrop');
  await a.getByTestId('participant-name-input').press('Enter');
  await a.getByTestId('participant-name-input').blur();
  await expect(b.getByTestId('participant-name')).toHaveText('Ana at the outcrop');
  expect(await remote(b)).toMatchObject({ name: 'Ana at the outcrop', role: 'edit', inXr: false, hasHead: true });
  // Kept in A's browser: the next room starts with it.
  expect(await a.evaluate(() => Object.values(localStorage).includes('Ana at the outcrop'))).toBe(true);

  // A's cursor on the model, in B.
  const box = (await a.getByTestId('viewport').boundingBox())!;
  const y = box.y + box.height * 0.45;
  const start = { x: box.x + box.width * 0.35, y };
  const onA = await a.evaluate(([x, yy]) => window.draw2vector!.screenToSurface(x, yy), [start.x, start.y]);
  expect(onA, 'the stroke must start on the model').not.toBeNull();
  await a.mouse.move(start.x, start.y);
  await a.mouse.move(start.x + 2, start.y);
  await expect.poll(async () => (await remote(b)).cursor).not.toBeNull();
  const cursor = (await remote(b)).cursor!;
  const diagonal = Math.hypot(...(await qaState(b)).model!.bboxSize);
  expect(Math.hypot(...cursor.map((c, i) => c - onA!.point[i]))).toBeLessThan(diagonal * 0.02);

  // A presses and drags, and holds the button: B sees the stroke grow before it is committed anywhere.
  await a.mouse.down();
  await a.mouse.move(box.x + box.width * 0.5, y, { steps: 8 });
  await expect.poll(async () => (await remote(b)).liveStroke?.points ?? 0).toBeGreaterThan(2);
  expect((await qaState(a)).strokes).toHaveLength(0);
  expect((await qaState(b)).strokes).toHaveLength(0);
  await a.mouse.move(box.x + box.width * 0.6, y, { steps: 4 });
  await a.mouse.up();
  await b.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  await expect.poll(async () => (await remote(b)).liveStroke).toBeNull();
  expect((await qaState(b)).strokes[0]).toEqual((await qaState(a)).strokes[0]);

  // Follow: A turns the view (middle drag orbits) and leaves the view (no cursor: Follow looks along A's view).
  await a.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
  await a.mouse.down({ button: 'middle' });
  await a.mouse.move(box.x + box.width * 0.2, box.y + box.height * 0.35, { steps: 6 });
  await a.mouse.up({ button: 'middle' });
  await a.mouse.move(box.x - 20, box.y + box.height * 0.5);
  await expect.poll(async () => (await remote(b)).cursor).toBeNull();
  const seenByA = await cornerOnScreen(a);
  const distanceToA = async () => {
    const seen = await cornerOnScreen(b);
    return Math.hypot(seen.x - seenByA.x, seen.y - seenByA.y);
  };
  expect(await distanceToA()).toBeGreaterThan(30);
  const follow = b.locator('[data-testid="participant"]:not([data-local]) [data-testid="participant-follow"]');
  await follow.click();
  expect((await qaState(b)).presence.following).toBe((await remote(b)).clientId);
  await expect(follow).toHaveText('Stop following');
  await expect.poll(distanceToA).toBeLessThan(3);
  await follow.click();
  expect((await qaState(b)).presence.following).toBeNull();

  expect(pages.unexpectedErrors()).toEqual([]);
});

test('a model opened while the room is being created: nothing is shared, and the dialog says so', async ({
  browser,
}) => {
  const pages2 = new CollabPages(browser);
  try {
    const page = await pages2.open(`/?model=rock-slab-lite&collab=${encodeURIComponent(server.url)}`);
    // The room's creation is held at the server's answer while another model opens.
    let release: () => void = () => {};
    const held = new Promise<void>((resolve) => {
      release = resolve;
    });
    let asked = false;
    await page.route('**/rooms', async (route) => {
      asked = true;
      await held;
      await route.continue();
    });
    await openDrawingMenu(page);
    await page.getByTestId('share-open').click();
    await page.getByTestId('share-server').fill(server.url);
    await page.getByTestId('share-create').click();
    await expect.poll(() => asked).toBe(true);
    const loads = (await qaState(page)).loadCount;
    await page.getByTestId('library-select').selectOption('rock-slab');
    await page.waitForFunction((n) => window.draw2vector!.state().loadCount > n, loads);
    release();
    await expect(page.getByTestId('share-error')).toContainText('Another model was opened');
    await expect(page.getByTestId('share-result')).toBeHidden();
    const collab = (await qaState(page)).collab;
    expect(collab.status).toBe('none');
    expect(collab.joined).toBe(false);
    expect(pages2.unexpectedErrors()).toEqual([]);
  } finally {
    await pages2.close();
  }
});

test('a model opened while the new room syncs: the same message, nothing shared', async ({ browser }) => {
  const pages2 = new CollabPages(browser);
  try {
    const page = await pages2.open(`/?model=rock-slab-lite&collab=${encodeURIComponent(server.url)}`);
    // The room exists; its first sync is held: the server's messages wait while another model opens.
    let release: () => void = () => {};
    const held = new Promise<void>((resolve) => {
      release = resolve;
    });
    let connected = false;
    await page.routeWebSocket(
      (url) => url.protocol.startsWith('ws'),
      (ws) => {
        connected = true;
        const upstream = ws.connectToServer();
        upstream.onMessage((message) => void held.then(() => ws.send(message)));
      },
    );
    await openDrawingMenu(page);
    await page.getByTestId('share-open').click();
    await page.getByTestId('share-server').fill(server.url);
    await page.getByTestId('share-create').click();
    await expect.poll(() => connected).toBe(true);
    const loads = (await qaState(page)).loadCount;
    await page.getByTestId('library-select').selectOption('rock-slab');
    await page.waitForFunction((n) => window.draw2vector!.state().loadCount > n, loads);
    await expect(page.getByTestId('share-error')).toContainText('Another model was opened');
    // The dialog is not left "Creating the room…": the abandoned session's first sync ended with it.
    await expect(page.getByTestId('share-busy')).toBeHidden();
    release();
    await expect(page.getByTestId('share-result')).toBeHidden();
    const collab = (await qaState(page)).collab;
    expect(collab.status).toBe('none');
    expect(collab.joined).toBe(false);
    expect(pages2.unexpectedErrors()).toEqual([]);
  } finally {
    await pages2.close();
  }
});
