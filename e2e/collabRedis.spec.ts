import { existsSync } from 'node:fs';
import { expect, test } from '@playwright/test';
import { COLLAB_BASE_URL, CollabPages, onServer, shareRoom, waitJoined } from './collabPages';
import { CollabServerProcess, REDIS_SERVER, RedisProcess } from './collabServer';
import { qaState } from './helpers';
import { drawAcross } from './persistence';

/**
 * Scale-out: two instances of the real server (`--redis <url> --instance a|b`, one data directory) on a real
 * redis-server started here; A's page on instance a, B's on instance b, in one room. Skipped, with the reason in its
 * title, where redis-server is not installed, unless D2V_REQUIRE_REDIS=1 (CI), which fails instead.
 */
test.use({ baseURL: COLLAB_BASE_URL });
const installed = existsSync(REDIS_SERVER);
const required = process.env.D2V_REQUIRE_REDIS === '1';
const title = installed
  ? 'two server instances sharing a room through Redis: a stroke by A appears in B, and B sees A’s cursor'
  : required
    ? `two server instances sharing a room through Redis (${REDIS_SERVER} is missing, and D2V_REQUIRE_REDIS=1 requires it)`
    : `two server instances sharing a room through Redis (skipped: ${REDIS_SERVER} is missing; D2V_REQUIRE_REDIS=1 fails instead)`;

const redis = new RedisProcess();
let one: CollabServerProcess | undefined;
let two: CollabServerProcess | undefined;
let pages: CollabPages | undefined;

test.afterAll(async () => {
  await pages?.close();
  await two?.kill();
  await one?.dispose();
  await redis.dispose();
});

test(title, async ({ browser }) => {
  test.skip(!installed && !required, `${REDIS_SERVER} is not installed`);
  expect(installed, `${REDIS_SERVER} is required (D2V_REQUIRE_REDIS=1)`).toBe(true);
  const url = await redis.start();
  one = new CollabServerProcess({ args: ['--redis', url, '--instance', 'a'] });
  two = new CollabServerProcess({ dataDir: one.dataDir, args: ['--redis', url, '--instance', 'b'] });
  await Promise.all([one.start(), two.start()]);
  expect(two.url).not.toBe(one.url);

  pages = new CollabPages(browser);
  const a = await pages.open(`/?model=rock-slab&collab=${encodeURIComponent(one.url)}`);
  const editLink = await shareRoom(a, one.url);
  const b = await pages.open(onServer(editLink, two.url));
  await waitJoined(b);
  expect((await qaState(b)).collab).toMatchObject({ roomId: (await qaState(a)).collab.roomId, status: 'synced' });
  // Each on its own instance (the status chip's tooltip names the server).
  await expect(a.getByTestId('collab-status')).toHaveAttribute('title', new RegExp(` on ${one.url}:`));
  await expect(b.getByTestId('collab-status')).toHaveAttribute('title', new RegExp(` on ${two.url}:`));

  await drawAcross(a, 0.45, 1);
  await b.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  expect((await qaState(b)).strokes[0]).toEqual((await qaState(a)).strokes[0]);
  const hashes = () => Promise.all([a, b].map((page) => page.evaluate(() => window.draw2vector!.documentHash())));
  await expect.poll(async () => new Set(await hashes()).size).toBe(1);

  // A's cursor, relayed from instance a to instance b.
  const box = (await a.getByTestId('viewport').boundingBox())!;
  await a.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
  await a.mouse.move(box.x + box.width * 0.52, box.y + box.height * 0.5);
  await expect.poll(async () => (await qaState(b)).presence.participants[0]?.cursor ?? null).not.toBeNull();
  await expect(b.getByTestId('participant')).toHaveCount(2);

  expect(pages.unexpectedErrors()).toEqual([]);
});
