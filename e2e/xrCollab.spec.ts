import { expect, test } from '@playwright/test';
import { CollabPages, waitJoined } from './collabPages';
import { CollabServerProcess } from './collabServer';
import { qaState } from './helpers';
import { openDrawingMenu } from './persistence';
import { enterXr, expectProfile, frames, pressPanelItem, xrState } from './xrHelpers';

/**
 * The XR panel's Room row with the real server (dist-server/collab.mjs): an emulated HoloLens 2 shares from the
 * panel (its room code shows there, to be read aloud), a desktop participant joins by that code, the row then names
 * them, and Follow places the model as they see it. Join by code leaves XR for the page's code field.
 */
test.describe.configure({ mode: 'serial' });

// The XR specs run on the production build, whose CSP lets the page reach `npm run collab`'s room endpoints on
// loopback at its default port only.
const server = new CollabServerProcess({ port: 1234 });
let pages: CollabPages;

test.beforeAll(async () => {
  await server.start();
});

test.afterAll(async () => {
  await pages?.close();
  await server.dispose();
});

const itemLabel = async (page: Parameters<typeof xrState>[0], id: string) =>
  (await xrState(page)).panel.items.find((i) => i.id === id)?.label;

test('HoloLens 2: Share on the panel shows the room code; a desktop joins by it; the Room row follows them', async ({
  browser,
}) => {
  pages = new CollabPages(browser);
  const collab = `&collab=${encodeURIComponent(server.url)}`;
  const headset = await pages.open(`/?xr=emulate&device=hololens2&model=rock-slab-lite${collab}`);
  await headset.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
  await enterXr(headset, 'ar');
  await expectProfile(headset, 'hololens2');
  // Out of a room: Share and Join by code.
  const ids = (await xrState(headset)).panel.items.map((i) => i.id);
  expect(ids).toEqual(expect.arrayContaining(['room-share', 'room-join', 'room-note']));
  expect(ids.some((id) => id.startsWith('room-follow-'))).toBe(false);

  await pressPanelItem(headset, 'right', 'room-share');
  await headset.waitForFunction(() => window.draw2vector!.state().collab.joined, null, { timeout: 60_000 });
  await frames(headset, 2);
  const note = await itemLabel(headset, 'room-note');
  expect(note).toMatch(/^Code [2-9A-Z]{3}-[2-9A-Z]{3}$/);
  const code = note!.slice('Code '.length);

  // A desktop participant joins by the code the headset user reads aloud (the code grants viewing by default).
  const desk = await pages.open(`/?model=rock-slab-lite${collab}`);
  await openDrawingMenu(desk);
  await desk.getByTestId('share-open').click();
  await desk.getByTestId('join-code').fill(code);
  await desk.getByTestId('join-code-submit').click();
  await waitJoined(desk);
  const deskId = await desk.evaluate(() => {
    const rows = document.querySelectorAll<HTMLElement>('[data-testid="participant"][data-local]');
    return Number(rows[0]?.dataset.clientId);
  });
  expect(Number.isSafeInteger(deskId)).toBe(true);

  // The Room row names the desktop participant; in the page's list, the headset user is in XR.
  const deskName = await desk.getByTestId('participant-name-input').inputValue();
  expect(deskName).not.toBe('');
  await expect
    .poll(async () => {
      await frames(headset, 1);
      return itemLabel(headset, `room-follow-${deskId}`);
    })
    .toBe(deskName);
  await expect(desk.getByTestId('participant-xr')).toHaveCount(1);
  expect((await qaState(desk)).presence.participants[0]).toMatchObject({ inXr: true, hasRay: true });

  // Follow: the model is placed so that the headset sees it from where the desktop camera is.
  const before = (await xrState(headset)).placement!;
  await pressPanelItem(headset, 'right', `room-follow-${deskId}`);
  const after = (await xrState(headset)).placement!;
  const moved = Math.hypot(...after.position.map((c, i) => c - before.position[i]));
  expect(moved + Math.abs(after.yaw - before.yaw)).toBeGreaterThan(0.05);
  expect(after.scale).toBeCloseTo(before.scale, 9);

  expect(pages.unexpectedErrors()).toEqual([]);
});

test('Join by code on the panel leaves XR for the page, its code field focused', async () => {
  const headset = await pages.open(`/?xr=emulate&device=hololens2&model=rock-slab-lite`);
  await headset.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
  await enterXr(headset, 'ar');
  await expectProfile(headset, 'hololens2');
  await pressPanelItem(headset, 'right', 'room-join');
  await headset.waitForFunction(() => !window.draw2vector!.state().xr.presenting);
  await expect(headset.getByTestId('share-dialog')).toBeVisible();
  await expect(headset.getByTestId('join-code')).toBeFocused();
});
