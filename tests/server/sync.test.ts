import { readFile } from 'node:fs/promises';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import { encodeCredentials } from '../../src/server/credentials';
import { makePeer, shared } from '../core/collab/peers';
import { curveInput, strokeInput } from '../core/document/fixtures';
import { docOf, Harness, waitFor } from './harness';

let harness: Harness;
beforeEach(() => {
  harness = new Harness();
});
afterEach(() => harness.close());

describe('collab server: syncing a room', () => {
  it('relays a change of one edit client to another', async () => {
    const server = await harness.start({ dataDir: await harness.dataDir() });
    const room = await harness.createRoom(server);
    const a = await harness.join(server, room.roomId, room.editToken);
    const b = await harness.join(server, room.roomId, room.editToken);
    a.doc.getMap('notes').set('from-a', 'hello');
    await waitFor(() => b.doc.getMap('notes').get('from-a') === 'hello', 'B to receive A’s change');
    b.doc.getMap('notes').set('from-b', 42);
    await waitFor(() => a.doc.getMap('notes').get('from-b') === 42, 'A to receive B’s change');
  });

  it('joins two DrawingDocuments through DocumentMirror: concurrent edits end in the same document', async () => {
    const server = await harness.start({ dataDir: await harness.dataDir() });
    const room = await harness.createRoom(server);
    const host = makePeer('host', 1);
    const guest = makePeer('guest', 2);
    const layer = host.doc.getLayers()[0].id;
    host.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    await harness.join(server, room.roomId, room.editToken, host.ydoc);
    host.mirror.join(); // an empty room: the host's document becomes the room's
    await harness.join(server, room.roomId, room.editToken, guest.ydoc);
    // The guest joins once the room's state is in: its document becomes the room's.
    await waitFor(() => guest.ydoc.getMap('records').size === host.ydoc.getMap('records').size, 'the room’s state');
    guest.mirror.join();
    expect(shared(guest)).toBe(shared(host));
    // Both change the drawing at once; each keeps the other's change.
    host.doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { color: [0, 1, 0] }) });
    guest.doc.apply({ type: 'addCurve', curve: curveInput(layer) });
    await waitFor(
      () => host.doc.getCurves().length === 1 && guest.doc.getStrokes().length === 2,
      'both changes to reach both documents',
    );
    expect(shared(guest)).toBe(shared(host));
    expect(host.rejected).toEqual([]);
    expect(guest.rejected).toEqual([]);
  });
});

describe('collab server: who gets in', () => {
  it('lets a view link receive changes but refuses its own, on the server', async () => {
    const dataDir = await harness.dataDir();
    const server = await harness.start({ dataDir });
    const room = await harness.createRoom(server);
    const editor = await harness.join(server, room.roomId, room.editToken);
    const viewer = await harness.join(server, room.roomId, room.viewToken);
    const other = await harness.join(server, room.roomId, room.editToken);
    editor.doc.getMap('notes').set('before', 1);
    await waitFor(() => viewer.doc.getMap('notes').get('before') === 1, 'the viewer to receive the editor’s change');

    viewer.doc.getMap('notes').set('vandal', 'from the viewer');
    // The server answers the viewer's update with "not applied".
    await waitFor(() => viewer.syncStatuses.includes(false), 'the server to refuse the viewer’s update');
    // Anything the editor sends after that reaches the others; the viewer's change never does.
    editor.doc.getMap('notes').set('after', 2);
    await waitFor(() => other.doc.getMap('notes').get('after') === 2, 'the other editor to receive the later change');
    expect(other.doc.getMap('notes').has('vandal')).toBe(false);
    expect(editor.doc.getMap('notes').has('vandal')).toBe(false);
    const fresh = await harness.join(server, room.roomId, room.editToken);
    expect(fresh.doc.getMap('notes').toJSON()).toEqual({ before: 1, after: 2 });

    // Nor is it stored.
    await server.stop();
    const stored = docOf(new Uint8Array(await readFile(harness.statePath(dataDir, room.roomId))));
    expect(stored.getMap('notes').toJSON()).toEqual({ before: 1, after: 2 });
  });

  it('refuses a wrong token, a token of another room, a forged role and a missing or wrong password', async () => {
    const server = await harness.start({ dataDir: await harness.dataDir() });
    const room = await harness.createRoom(server);
    const otherRoom = await harness.createRoom(server);
    const owner = await harness.join(server, room.roomId, room.editToken);
    owner.doc.getMap('notes').set('secret', 'content');
    await waitFor(() => owner.syncStatuses.includes(true), 'the server to apply the owner’s change');

    const mac = room.viewToken.slice('view.'.length);
    const attempts: [token: string, reason: string][] = [
      [`edit.${'A'.repeat(43)}`, 'invalid token'],
      [otherRoom.editToken, 'invalid token'],
      // The view link's signature under the edit role: roles are signed, not only labelled.
      [`edit.${mac}`, 'invalid token'],
      ['', 'malformed credentials'],
      ['{"token": 5}', 'malformed credentials'],
    ];
    for (const [token, reason] of attempts) {
      const intruder = harness.connect(server, room.roomId, token);
      await waitFor(() => intruder.refusals.length > 0, `a refusal of ${JSON.stringify(token)}`);
      expect(intruder.refusals[0]).toBe(reason);
      expect(intruder.doc.getMap('notes').size).toBe(0);
      intruder.destroy();
    }

    const locked = await harness.createRoom(server, { password: 'granite' });
    expect(locked.hasPassword).toBe(true);
    const passwordAttempts: [token: string, reason: string][] = [
      [locked.editToken, 'password required'],
      [encodeCredentials({ token: locked.editToken, password: 'basalt' }), 'wrong password'],
      [encodeCredentials({ token: room.editToken, password: 'granite' }), 'invalid token'],
    ];
    for (const [token, reason] of passwordAttempts) {
      const intruder = harness.connect(server, locked.roomId, token);
      await waitFor(() => intruder.refusals.length > 0, `a refusal of ${token}`);
      expect(intruder.refusals[0]).toBe(reason);
      intruder.destroy();
    }
    const member = await harness.join(
      server,
      locked.roomId,
      encodeCredentials({ token: locked.editToken, password: 'granite' }),
    );
    member.doc.getMap('notes').set('ok', true);
    await waitFor(() => member.syncStatuses.includes(true), 'the server to apply the member’s change');
  });
});
