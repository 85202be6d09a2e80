/**
 * CollabSession against a real collaboration server (in this process, on a free port) over real WebSockets: joining
 * (an empty room receives the document, a full one replaces it), live edits both ways, the room's model, refusals,
 * a view-only participant and leaving.
 */
import { mkdtemp, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import WebSocket, { WebSocketServer } from 'ws';
import { CollabSession } from '../../src/collab/CollabSession';
import { createRoom, resolveRoomCode } from '../../src/collab/roomApi';
import { recordsMap } from '../../src/core/collab/yRecords';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { serializeDocument } from '../../src/core/document/serialize';
import { type CollabServer, startCollabServer } from '../../src/server/collabServer';
import { strokeInput } from '../core/document/fixtures';

let server: CollabServer;
let dataDir: string;
const sessions: CollabSession[] = [];

beforeEach(async () => {
  dataDir = await mkdtemp(join(tmpdir(), 'd2v-session-'));
  server = await startCollabServer({ port: 0, dataDir, storeDebounceMs: 50 });
});
afterEach(async () => {
  for (const session of sessions.splice(0)) session.destroy();
  await server.stop();
  await rm(dataDir, { recursive: true, force: true });
});

function connect(roomId: string, token: string, role: 'edit' | 'view', password?: string): CollabSession {
  const session = new CollabSession({
    server: server.url,
    roomId,
    role,
    token,
    password,
    WebSocketPolyfill: WebSocket,
    reconnectDelayMs: 20,
    maxReconnectDelayMs: 100,
  });
  sessions.push(session);
  return session;
}

/** The records of a document as text (not its per-client active layer): what every participant must agree on. */
const shared = (doc: DrawingDocument) => serializeDocument({ records: doc.getSnapshot().records });

async function until(condition: () => boolean, what: string): Promise<void> {
  const start = Date.now();
  while (!condition()) {
    // A cap that only turns a hang into a clear failure.
    if (Date.now() - start > 15_000) throw new Error(`gave up waiting for ${what}`);
    await new Promise((resolve) => setTimeout(resolve, 5));
  }
}

function drawStroke(doc: DrawingDocument): void {
  doc.apply({ type: 'addStroke', stroke: strokeInput(doc.getLayers()[0].id) });
}

describe('CollabSession', () => {
  it('the host fills an empty room, a joiner receives it, then edits flow both ways', async () => {
    const room = await createRoom(server.url);
    const hostDoc = new DrawingDocument();
    drawStroke(hostDoc);
    const host = connect(room.roomId, room.editToken, 'edit');
    await host.whenSynced();
    expect(host.status).toBe('synced');
    expect(host.roomHasDrawing).toBe(false);
    host.setRoomModel({ kind: 'library', id: 'rock-slab' });
    host.join(hostDoc);

    const joinerDoc = new DrawingDocument();
    drawStroke(joinerDoc);
    drawStroke(joinerDoc);
    const joiner = connect(room.roomId, room.editToken, 'edit');
    await joiner.whenSynced();
    expect(joiner.roomHasDrawing).toBe(true);
    expect(joiner.roomModel).toEqual({ kind: 'library', id: 'rock-slab' });
    joiner.join(joinerDoc);
    // The joiner's document became the room's (its own two strokes are the controller's to keep elsewhere).
    expect(shared(joinerDoc)).toBe(shared(hostDoc));
    expect(joinerDoc.strokeCount).toBe(1);

    drawStroke(joinerDoc);
    await until(() => hostDoc.strokeCount === 2, 'the joiner’s stroke to reach the host');
    drawStroke(hostDoc);
    await until(() => joinerDoc.strokeCount === 3, 'the host’s stroke to reach the joiner');
    expect(shared(joinerDoc)).toBe(shared(hostDoc));
  });

  it('a wrong token is refused with a clear message, and the session stops retrying', async () => {
    const room = await createRoom(server.url);
    const other = await createRoom(server.url);
    const session = connect(room.roomId, other.editToken, 'edit');
    await expect(session.whenSynced()).rejects.toThrow(/token is not valid/);
    expect(session.status).toBe('refused');
    expect(session.lastError).toMatch(/token is not valid/);
  });

  it('a session left before its first sync ends the wait for it (a Share or a join is not left hanging)', async () => {
    // A server that accepts the connection and never answers: the session stays before its first sync.
    const silent = new WebSocketServer({ port: 0, host: '127.0.0.1' });
    try {
      await new Promise<void>((resolve) => silent.once('listening', () => resolve()));
      let connected = false;
      // Its first message says the client's socket is open (closing one still connecting throws in Node's ws).
      silent.on('connection', (socket) =>
        socket.once('message', () => {
          connected = true;
        }),
      );
      const session = new CollabSession({
        server: `ws://127.0.0.1:${(silent.address() as { port: number }).port}`,
        roomId: 'held',
        role: 'edit',
        token: 'any',
        WebSocketPolyfill: WebSocket,
      });
      const waiting = session.whenSynced();
      await until(() => connected, 'the connection');
      session.destroy();
      await expect(waiting).rejects.toThrow(/closed before the room synced/);
      expect(session.status).toBe('closed');
    } finally {
      await new Promise((resolve) => silent.close(resolve));
    }
  });

  it('a room with a password refuses a participant without it or with a wrong one', async () => {
    const room = await createRoom(server.url, { password: 'outcrop 7' });
    expect(room.hasPassword).toBe(true);
    await expect(connect(room.roomId, room.editToken, 'edit').whenSynced()).rejects.toThrow(/has a password/);
    await expect(connect(room.roomId, room.editToken, 'edit', 'nope').whenSynced()).rejects.toThrow(/Wrong password/);
    const admitted = connect(room.roomId, room.editToken, 'edit', 'outcrop 7');
    await admitted.whenSynced();
    expect(admitted.status).toBe('synced');
  });

  it('a view-only participant follows the room; what it writes is undone and never reaches the room', async () => {
    const room = await createRoom(server.url);
    const hostDoc = new DrawingDocument();
    const host = connect(room.roomId, room.editToken, 'edit');
    await host.whenSynced();
    host.join(hostDoc);
    drawStroke(hostDoc);

    const viewerDoc = new DrawingDocument();
    const viewer = connect(room.roomId, room.viewToken, 'view');
    await viewer.whenSynced();
    viewer.join(viewerDoc);
    expect(viewerDoc.strokeCount).toBe(1);
    // Forced through, below any UI: the mirror takes the room's drawing back and writes nothing (the server would
    // refuse it too: tests/server).
    const updates: Uint8Array[] = [];
    viewer.ydoc.on('update', (update: Uint8Array) => updates.push(update));
    drawStroke(viewerDoc);
    await until(() => viewerDoc.strokeCount === 1, 'the viewer’s own stroke to be undone');
    expect(updates).toEqual([]);
    drawStroke(hostDoc);
    await until(() => viewerDoc.strokeCount === 2, 'the host’s second stroke to reach the viewer');
    const fresh = connect(room.roomId, room.editToken, 'edit');
    await fresh.whenSynced();
    expect(recordsMap(fresh.ydoc).size).toBe(recordsMap(host.ydoc).size);
    expect(hostDoc.strokeCount).toBe(2);
  });

  it('a room code resolves to the room and the link of its role', async () => {
    const room = await createRoom(server.url, { codeRole: 'edit' });
    const resolved = await resolveRoomCode(server.url, room.code);
    expect(resolved).toMatchObject({ roomId: room.roomId, role: 'edit', token: room.editToken });
    await expect(resolveRoomCode(server.url, '222222')).rejects.toThrow(/unknown or expired/);
  });

  it('leaving stops the mirror: later edits stay local', async () => {
    const room = await createRoom(server.url);
    const a = new DrawingDocument();
    const b = new DrawingDocument();
    const sa = connect(room.roomId, room.editToken, 'edit');
    await sa.whenSynced();
    sa.join(a);
    const sb = connect(room.roomId, room.editToken, 'edit');
    await sb.whenSynced();
    sb.join(b);
    sb.destroy();
    expect(sb.status).toBe('closed');
    drawStroke(b);
    drawStroke(a);
    await until(() => sa.unsyncedChanges === 0, 'the server to confirm A’s stroke');
    expect(a.strokeCount).toBe(1);
    expect(b.strokeCount).toBe(1);
    expect(shared(a)).not.toBe(shared(b));
  });
});
