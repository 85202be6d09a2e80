import { mkdtemp, readdir, rm, utimes } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterEach, describe, expect, it } from 'vitest';
import * as Y from 'yjs';
import { RoomStore, STALE_STATE_MS } from '../../src/server/roomStore';

const dirs: string[] = [];
afterEach(async () => {
  for (const dir of dirs.splice(0)) await rm(dir, { recursive: true, force: true });
});

async function store(now: () => number = Date.now): Promise<{ store: RoomStore; dir: string }> {
  const dir = await mkdtemp(join(tmpdir(), 'd2v-store-'));
  dirs.push(dir);
  // Every store looks for stale files (the server looks once an hour per room).
  const opened = await RoomStore.open({
    dataDir: dir,
    secret: 'a test secret of 16+ bytes',
    now,
    staleCheckIntervalMs: 0,
  });
  return { store: opened, dir };
}

/** The document's whole state, as one update (what Hocuspocus stores). */
function stateOf(doc: Y.Doc): Uint8Array {
  return Y.encodeStateAsUpdate(doc);
}

/** Ages a file's modification time by `ms`. */
async function age(path: string, ms: number): Promise<void> {
  const then = new Date(Date.now() - ms);
  await utimes(path, then, then);
}

describe('RoomStore: state files of several instances', () => {
  it('merges every instance’s file when a room loads', async () => {
    const { store: rooms } = await store();
    const { roomId } = await rooms.createRoom();
    const a = new Y.Doc();
    a.getMap('notes').set('a', 1);
    const b = new Y.Doc();
    b.getMap('notes').set('b', 2);
    await rooms.storeState(roomId, stateOf(a), 'one');
    await rooms.storeState(roomId, stateOf(b), 'two');
    const merged = new Y.Doc();
    Y.applyUpdate(merged, (await rooms.loadState(roomId))!);
    expect(merged.getMap('notes').toJSON()).toEqual({ a: 1, b: 2 });
  });

  it('removes a stale file of a gone instance once a store holds all of it, and keeps one that holds more', async () => {
    const { store: rooms, dir } = await store();
    const { roomId } = await rooms.createRoom();
    const files = async () => (await readdir(join(dir, 'rooms'))).filter((n) => n.endsWith('.ydoc')).sort();

    // "gone" stored the room, then stopped for good; "alive" loaded it (merged) and went on.
    const gone = new Y.Doc();
    gone.getMap('notes').set('from-gone', 1);
    gone.getMap('notes').set('deleted-by-gone', 1);
    gone.getMap('notes').delete('deleted-by-gone');
    await rooms.storeState(roomId, stateOf(gone), 'gone');
    // Another gone instance held a change nobody else has: its file must stay.
    const lone = new Y.Doc();
    lone.getMap('notes').set('only-in-lone', 1);
    await rooms.storeState(roomId, stateOf(lone), 'lone');
    await age(rooms.statePath(roomId, 'gone'), STALE_STATE_MS + 60_000);
    await age(rooms.statePath(roomId, 'lone'), STALE_STATE_MS + 60_000);

    const alive = new Y.Doc();
    Y.applyUpdate(alive, stateOf(gone));
    alive.getMap('notes').set('from-alive', 2);
    await rooms.storeState(roomId, stateOf(alive), 'alive');

    // The lone file stays, claimed under a name loading still merges.
    const left = await files();
    expect(left).toHaveLength(2);
    expect(left).toContain(`${roomId}.alive.ydoc`);
    expect(left.some((n) => n.includes('gone'))).toBe(false);
    const loaded = new Y.Doc();
    Y.applyUpdate(loaded, (await rooms.loadState(roomId))!);
    expect(loaded.getMap('notes').toJSON()).toEqual({ 'from-gone': 1, 'from-alive': 2, 'only-in-lone': 1 });
  });

  it('keeps a recent file of another instance even when it holds nothing new (that instance may be writing)', async () => {
    const { store: rooms, dir } = await store();
    const { roomId } = await rooms.createRoom();
    const doc = new Y.Doc();
    doc.getMap('notes').set('x', 1);
    await rooms.storeState(roomId, stateOf(doc), 'other');
    doc.getMap('notes').set('y', 2);
    await rooms.storeState(roomId, stateOf(doc), 'self');
    const names = (await readdir(join(dir, 'rooms'))).filter((n) => n.endsWith('.ydoc')).sort();
    expect(names).toEqual([`${roomId}.other.ydoc`, `${roomId}.self.ydoc`]);
  });

  it('keeps a stale file that holds a deletion the store lacks', async () => {
    const { store: rooms, dir } = await store();
    const { roomId } = await rooms.createRoom();
    const base = new Y.Doc();
    base.getMap('notes').set('doomed', 1);
    const alive = new Y.Doc();
    Y.applyUpdate(alive, stateOf(base));
    const gone = new Y.Doc();
    Y.applyUpdate(gone, stateOf(base));
    gone.getMap('notes').delete('doomed');
    await rooms.storeState(roomId, stateOf(gone), 'gone');
    await age(rooms.statePath(roomId, 'gone'), STALE_STATE_MS + 60_000);
    await rooms.storeState(roomId, stateOf(alive), 'alive');
    const names = (await readdir(join(dir, 'rooms'))).filter((n) => n.endsWith('.ydoc')).sort();
    expect(names).toHaveLength(2);
    const loaded = new Y.Doc();
    Y.applyUpdate(loaded, (await rooms.loadState(roomId))!);
    expect(loaded.getMap('notes').toJSON()).toEqual({});
  });

  it('keeps a stale file whose change waits on one the store lacks (pending in the merge, applied by a later load)', async () => {
    const { store: rooms, dir } = await store();
    const { roomId } = await rooms.createRoom();
    const writer = new Y.Doc();
    writer.getMap('notes').set('first', 1);
    const first = Y.encodeStateAsUpdate(writer);
    const afterFirst = Y.encodeStateVector(writer);
    writer.getMap('notes').set('second', 2);
    // Only the second change: it builds on the first, which neither the stale file nor the store holds.
    const second = Y.encodeStateAsUpdate(writer, afterFirst);
    await rooms.storeState(roomId, second, 'gone');
    await age(rooms.statePath(roomId, 'gone'), STALE_STATE_MS + 60_000);
    const alive = new Y.Doc();
    alive.getMap('other').set('x', 1);
    await rooms.storeState(roomId, Y.encodeStateAsUpdate(alive), 'alive');
    const names = (await readdir(join(dir, 'rooms'))).filter((n) => n.endsWith('.ydoc'));
    expect(names).toHaveLength(2);
    // The first change turns up (another instance stores it): the room loads with both.
    await rooms.storeState(roomId, first, 'late');
    const loaded = new Y.Doc();
    Y.applyUpdate(loaded, (await rooms.loadState(roomId))!);
    expect(loaded.getMap('notes').toJSON()).toEqual({ first: 1, second: 2 });
  });
});
