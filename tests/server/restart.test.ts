import { mkdir, readFile, stat, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { WebSocketStatus } from '@hocuspocus/provider';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import { docOf, Harness, waitFor } from './harness';

let harness: Harness;
beforeEach(() => {
  harness = new Harness();
});
afterEach(() => harness.close());

describe('collab server: restarts', () => {
  it('keeps a room across a restart on the same data directory; a client reconnects and its offline edits merge', async () => {
    const dataDir = await harness.dataDir();
    const first = await harness.start({ dataDir });
    const room = await harness.createRoom(first);
    const a = await harness.join(first, room.roomId, room.editToken);
    a.doc.getMap('notes').set('before', 'the restart');
    // Not `syncStatuses.includes(true)`: the server also answers the handshake's sync step 2 with "applied".
    await waitFor(() => !a.provider.hasUnsyncedChanges, 'the server to apply A’s change');

    await first.stop();
    await waitFor(() => a.socket.status === WebSocketStatus.Disconnected, 'A to see the server go');
    expect((await stat(harness.statePath(dataDir, room.roomId))).size).toBeGreaterThan(0);
    // A keeps drawing while the server is away.
    a.doc.getMap('notes').set('while', 'offline');

    // The same port: A's provider finds the server again by itself, with the same link (the secret was kept).
    const second = await harness.start({ dataDir, port: first.port });
    await waitFor(() => a.provider.isSynced && !a.provider.hasUnsyncedChanges, 'A to reconnect and send its edits');
    const b = await harness.join(second, room.roomId, room.editToken);
    expect(b.doc.getMap('notes').toJSON()).toEqual({ before: 'the restart', while: 'offline' });
    b.doc.getMap('notes').set('after', 'the restart');
    await waitFor(() => a.doc.getMap('notes').get('after') === 'the restart', 'A to receive B’s change');
  });

  it('stores an update that is still on its way to the server when stop() begins', async () => {
    const dataDir = await harness.dataDir();
    const server = await harness.start({ dataDir });
    const room = await harness.createRoom(server);
    const a = await harness.join(server, room.roomId, room.editToken);
    // The provider sends the update at once; the server has not read it yet when it starts stopping.
    a.doc.getMap('notes').set('last', 'word');
    expect(a.provider.hasUnsyncedChanges).toBe(true);
    await server.stop();
    const stored = docOf(new Uint8Array(await readFile(harness.statePath(dataDir, room.roomId))));
    expect(stored.getMap('notes').toJSON()).toEqual({ last: 'word' });
  });

  it('survives a failing disk: it reports the error and keeps serving the room from memory', async () => {
    const dataDir = await harness.dataDir();
    const lines: string[] = [];
    const server = await harness.start({ dataDir, log: (line) => lines.push(line) });
    const room = await harness.createRoom(server);
    const a = await harness.join(server, room.roomId, room.editToken);
    // A directory where the room's state file goes: every write of the room fails from now on.
    const statePath = harness.statePath(dataDir, room.roomId);
    await mkdir(statePath, { recursive: true });
    await writeFile(join(statePath, 'in-the-way'), '');
    a.doc.getMap('notes').set('unstored', 'change');
    await waitFor(() => lines.some((line) => line.startsWith(`could not store room ${room.roomId}`)), 'the error');
    const b = await harness.join(server, room.roomId, room.editToken);
    expect(b.doc.getMap('notes').get('unstored')).toBe('change');
  });
});
