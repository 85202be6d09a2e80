import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { expect, test } from '@playwright/test';
import { zipSync } from 'fflate';
import { collectErrors, qaState, waitForLoad } from './helpers';
import {
  drawAcross,
  launchProfile,
  openAndWait,
  openDrawingMenu,
  storedSessions,
  strokeSummary,
  waitForSaved,
} from './persistence';
import { requireSharedModels, sharedModelPath } from './sharedModels';

// Its tests are independent (each opens its own page): let CI's workers share them instead of one worker running
// the whole file while the others wait.
test.describe.configure({ mode: 'parallel' });

/**
 * No work is ever lost: autosave to IndexedDB and restore after a reload, a crash and a relaunch; models opened
 * from disk; session files; another model's session; a full quota; a second tab. Every test runs on a browser
 * profile of its own on disk (launchPersistentContext), as a user's browser keeps IndexedDB.
 */

const LITE = '?model=rock-slab-lite';
let profileDir = '';

test.beforeEach(() => {
  profileDir = mkdtempSync(join(tmpdir(), 'd2v-profile-'));
});
test.afterEach(() => {
  rmSync(profileDir, { recursive: true, force: true });
});

test('a reload restores every stroke and curve, and says the undo history starts afresh', async () => {
  const context = await launchProfile(profileDir);
  const page = context.pages()[0] ?? (await context.newPage());
  const errors = collectErrors(page);
  await openAndWait(page, LITE);
  await drawAcross(page, 0.45, 1);
  await drawAcross(page, 0.55, 2);
  await waitForSaved(page);
  const before = await strokeSummary(page);
  const layersBefore = (await qaState(page)).layers;

  await page.reload();
  await page.waitForFunction(() => window.draw2vector?.state().ready === true);
  const after = await qaState(page);
  expect(after.strokes.map((s) => ({ id: s.id, sampleCount: s.sampleCount }))).toEqual(before);
  expect(after.layers).toEqual(layersBefore);
  expect(
    after.messages.some((m) => /Restored 2 strokes/.test(m.text) && /undo history is not restored/.test(m.text)),
  ).toBe(true);
  expect(after.history.undo).toBe(0);
  // The restored strokes are painted again (a large restore replays in slices: wait for them).
  await page.evaluate(() => window.draw2vector!.whenPainted());
  expect((await page.evaluate(() => window.draw2vector!.paintedTexels(0)))!.count).toBeGreaterThan(0);
  expect(errors).toEqual([]);
  await context.close();
});

test('a crash right after the save loses nothing: every completed stroke is back after a relaunch', async () => {
  let context = await launchProfile(profileDir);
  let page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  await drawAcross(page, 0.4, 1);
  await drawAcross(page, 0.5, 2);
  await drawAcross(page, 0.6, 3);
  await waitForSaved(page);
  const before = await strokeSummary(page);
  // Kill the renderer: no unload handlers, no chance to write anything more.
  const cdp = await context.newCDPSession(page);
  const crashed = page.waitForEvent('crash');
  void cdp.send('Page.crash').catch(() => {});
  await crashed;
  await context.close();

  context = await launchProfile(profileDir);
  page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  expect(await strokeSummary(page)).toEqual(before);
  await context.close();
});

test('a scan opened from disk is kept: after a reload the app offers to reopen it with its strokes', async () => {
  requireSharedModels();
  const context = await launchProfile(profileDir);
  const page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  const count = (await qaState(page)).loadCount;
  await page.getByTestId('file-input').setInputFiles(sharedModelPath('lee-perry-smith-head/LeePerrySmith.glb'));
  await waitForLoad(page, count);
  await page.waitForFunction(() => window.draw2vector!.state().autosave.key?.startsWith('file:'));
  // The head is narrow: a short stroke across its middle.
  await drawAcross(page, 0.45, 1, 0.45, 0.55);
  await waitForSaved(page);
  const before = await strokeSummary(page);

  // Without ?model= the app reopens what was open last: a file from disk is offered, not opened unasked.
  await openAndWait(page, '');
  await expect(page.getByTestId('reopen-last')).toHaveText(/Reopen LeePerrySmith\.glb \(1 stroke\)/);
  const loads = (await qaState(page)).loadCount;
  await page.getByTestId('reopen-last').click();
  const state = await waitForLoad(page, loads);
  expect(state.model!.name).toMatch(/LeePerrySmith/);
  await page.waitForFunction((n) => window.draw2vector!.state().strokes.length === n, before.length);
  expect(await strokeSummary(page)).toEqual(before);
  await context.close();
});

test('a saved session file opens in a fresh profile', async () => {
  const context = await launchProfile(profileDir);
  const page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  await drawAcross(page, 0.5, 1);
  await waitForSaved(page);
  const before = await strokeSummary(page);
  await openDrawingMenu(page);
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('save-drawing').click()]);
  expect(download.suggestedFilename()).toMatch(/\.d2v\.json$/);
  const sessionPath = join(profileDir, '..', `${Date.now()}-${download.suggestedFilename()}`);
  await download.saveAs(sessionPath);
  const session = JSON.parse(readFileSync(sessionPath, 'utf8'));
  expect(session.format).toBe('draw2vector-session');
  expect(session.model.libraryId).toBe('rock-slab-lite');
  expect(session.bvh.library).toMatch(/^three-mesh-bvh@/);
  await context.close();

  const freshDir = mkdtempSync(join(tmpdir(), 'd2v-fresh-'));
  try {
    const fresh = await launchProfile(freshDir);
    const p2 = fresh.pages()[0] ?? (await fresh.newPage());
    await openAndWait(p2, LITE);
    expect((await qaState(p2)).strokes).toHaveLength(0);
    // Through the model picker (as a drop would): files are routed by name and content, so it opens as a drawing.
    await p2.getByTestId('file-input').setInputFiles(sessionPath);
    await p2.waitForFunction((n) => window.draw2vector!.state().strokes.length === n, before.length);
    expect(await strokeSummary(p2)).toEqual(before);
    // It is autosaved in the new profile at once.
    await waitForSaved(p2);
    await fresh.close();
  } finally {
    rmSync(freshDir, { recursive: true, force: true });
    rmSync(sessionPath, { force: true });
  }
});

test('a session made on another model is applied only once confirmed, re-projected onto this one', async () => {
  const context = await launchProfile(profileDir);
  const page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  await drawAcross(page, 0.5, 1);
  await waitForSaved(page);
  await openDrawingMenu(page);
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('save-drawing').click()]);
  const original = JSON.parse(readFileSync(await download.path(), 'utf8'));
  // The same drawing, as if made on a file this browser has never seen (no library id, another hash).
  const foreign = {
    ...original,
    model: {
      kind: 'file',
      name: 'site-scan.glb',
      contentHash: 'f'.repeat(64),
      triangleCount: 1,
      diagonal: original.model.diagonal,
    },
  };
  const foreignPath = join(profileDir, 'foreign.d2v.json');
  writeFileSync(foreignPath, JSON.stringify(foreign));
  // Start over first, so the replacement needs no second confirmation.
  await page.getByTestId('start-over').click();
  await page.getByTestId('confirm-start-over').click();
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 0);

  await page.getByTestId('drawing-input').setInputFiles(foreignPath);
  await expect(page.getByTestId('confirm-reproject')).toBeVisible();
  expect((await qaState(page)).strokes).toHaveLength(0);
  await page.getByTestId('confirm-reproject').click();
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const messages = (await qaState(page)).messages.map((m) => m.text).join('\n');
  expect(messages).toMatch(/Re-projected \d+ points onto .*; dropped 0 points/);
  await context.close();
});

test('a full quota warns, and drawing goes on in memory', async () => {
  // A first visit creates the database; the quota is cut before the next visit touches storage (Chromium keeps
  // an origin's quota for the browser's lifetime once its storage is used).
  let context = await launchProfile(profileDir);
  let page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  const origin = new URL(page.url()).origin;
  await context.close();
  context = await launchProfile(profileDir);
  page = context.pages()[0] ?? (await context.newPage());
  const cdp = await context.newCDPSession(page);
  await cdp.send('Storage.overrideQuotaForOrigin', { origin, quotaSize: 1 });
  await openAndWait(page, LITE);
  await drawAcross(page, 0.5, 1);
  await page.waitForFunction(() => window.draw2vector!.state().autosave.lastError !== null);
  const state = await qaState(page);
  expect(state.autosave.lastError).toMatch(/Quota/i);
  expect(state.messages.some((m) => m.level === 'warning' && /Autosave failed.*kept in memory/.test(m.text))).toBe(
    true,
  );
  await expect(page.getByTestId('autosave-status')).toHaveText(/Not saved: storage full/);
  await drawAcross(page, 0.6, 2);
  expect((await qaState(page)).strokes).toHaveLength(2);
  await context.close();
});

test('a second tab on the same drawing is told the first holds it, and opens read-only', async () => {
  const context = await launchProfile(profileDir);
  const first = context.pages()[0] ?? (await context.newPage());
  await openAndWait(first, LITE);
  await drawAcross(first, 0.5, 1);
  await waitForSaved(first);
  const second = await context.newPage();
  await openAndWait(second, LITE);
  await second.waitForFunction(() => window.draw2vector!.state().autosave.writable === false);
  const state = await qaState(second);
  expect(state.autosave.readOnly).toBe(true);
  expect(state.strokes).toHaveLength(1);
  expect(state.messages.some((m) => /open in another tab.*read-only/.test(m.text))).toBe(true);
  await expect(second.getByTestId('autosave-status')).toHaveText(/Read-only/);
  // A drag in the read-only tab draws nothing.
  const box = (await second.getByTestId('viewport').boundingBox())!;
  await second.mouse.move(box.x + box.width * 0.35, box.y + box.height * 0.6);
  await second.mouse.down();
  await second.mouse.move(box.x + box.width * 0.6, box.y + box.height * 0.6, { steps: 5 });
  await second.mouse.up();
  expect((await qaState(second)).strokes).toHaveLength(1);
  await context.close();
});

test('Start over clears the drawing and its saved copy only after the confirmation', async () => {
  const context = await launchProfile(profileDir);
  const page = context.pages()[0] ?? (await context.newPage());
  await openAndWait(page, LITE);
  await drawAcross(page, 0.5, 1);
  await waitForSaved(page);
  await openDrawingMenu(page);
  await page.getByTestId('start-over').click();
  expect((await qaState(page)).strokes).toHaveLength(1);
  await page.getByTestId('confirm-start-over').click();
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 0);
  await waitForSaved(page);
  await page.reload();
  await page.waitForFunction(() => window.draw2vector?.state().ready === true);
  expect((await qaState(page)).strokes).toHaveLength(0);
  // Save drawing also keeps the session in the browser.
  await openDrawingMenu(page);
  await Promise.all([page.waitForEvent('download'), page.getByTestId('save-drawing').click()]);
  await expect.poll(async () => (await storedSessions(page)).length).toBe(1);
  await context.close();
});

test('malformed session, ZIP and CSV files are refused by name, and the drawing is untouched', async ({ page }) => {
  await openAndWait(page, LITE);
  await drawAcross(page, 0.5, 1);
  const before = await strokeSummary(page);
  const dir = mkdtempSync(join(tmpdir(), 'd2v-bad-'));
  try {
    const files: [string, Uint8Array | string, RegExp][] = [
      [
        'newer.d2v.json',
        JSON.stringify({ format: 'draw2vector-session', version: 99 }),
        /newer\.d2v\.json: version 99/,
      ],
      [
        'nan.d2v.json',
        '{"format":"draw2vector-session","version":1,"model":{"kind":"file","diagonal":NaN}}',
        /nan\.d2v\.json: not valid JSON/,
      ],
      [
        'fields.d2v.json',
        JSON.stringify({
          format: 'draw2vector-session',
          version: 1,
          savedAt: 'x',
          app: '1',
          model: { kind: 'file', name: 'a', contentHash: 'h', triangleCount: 1, diagonal: 1 },
          bvh: {},
          document: {},
        }),
        /fields\.d2v\.json: bvh\.library must be a string/,
      ],
      ['bomb.zip', zipSync({ 'a.d2v.json': new Uint8Array(64 * 1024 ** 2) }), /bomb\.zip: .*expands more than/],
      ['garbage.zip', new Uint8Array([0x50, 0x4b, 0x03, 0x04, 1, 2, 3]), /garbage\.zip:/],
      ['strokes.csv', 'stroke_id,stage,point_index,x,y,z\na,freehand,0,1,abc,3\n', /strokes\.csv: row 2, column "y"/],
    ];
    for (const [name, content, message] of files) {
      const path = join(dir, name);
      writeFileSync(path, content);
      const count = (await qaState(page)).messages.length;
      await page.getByTestId('drawing-input').setInputFiles(path);
      await page.waitForFunction((n) => window.draw2vector!.state().messages.length > n, count);
      const shown = (await qaState(page)).messages.slice(count).filter((m) => m.level === 'error');
      expect(shown.map((m) => m.text).join('\n')).toMatch(message);
      expect(shown[0].text).toMatch(/The current drawing is unchanged/);
      expect(await strokeSummary(page)).toEqual(before);
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
