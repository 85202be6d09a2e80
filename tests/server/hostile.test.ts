import { randomBytes } from 'node:crypto';
import { readFile } from 'node:fs/promises';
import * as encoding from 'lib0/encoding';
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import * as Y from 'yjs';
import {
  CLOSE_MALFORMED,
  CLOSE_RATE_LIMITED,
  CLOSE_UNAUTHENTICATED,
  type CollabServer,
} from '../../src/server/collabServer';
import {
  authAnswer,
  authMessage,
  type Client,
  type CreatedRoomAnswer,
  Harness,
  type RawSocket,
  updateMessage,
  waitFor,
} from './harness';

const T0 = 1_765_000_000_000;
const MAX_BYTES = 64 * 1024;
const BURST = 40;

let harness: Harness;
beforeEach(() => {
  harness = new Harness();
});
afterEach(() => harness.close());

interface Setup {
  server: CollabServer;
  dataDir: string;
  target: CreatedRoomAnswer;
  /** An editor of the target room, connected before the attack. */
  owner: Client;
  other: CreatedRoomAnswer;
  /** A participant of another room, connected before the attack. */
  bystander: Client;
}

/**
 * A server with a small message limit and a frozen clock (so the rate limit is a plain count: a burst of
 * {@link BURST} messages and nothing more), a target room with content and another room in use.
 */
async function setup(): Promise<Setup> {
  const dataDir = await harness.dataDir();
  const server = await harness.start({
    dataDir,
    maxMessageBytes: MAX_BYTES,
    messagesPerSecond: 10,
    messageBurst: BURST,
    now: () => T0,
  });
  const target = await harness.createRoom(server);
  const owner = await harness.join(server, target.roomId, target.editToken);
  owner.doc.getMap('notes').set('kept', 'safe');
  await waitFor(() => owner.syncStatuses.includes(true), 'the server to apply the owner’s change');
  const other = await harness.createRoom(server);
  const bystander = await harness.join(server, other.roomId, other.editToken);
  return { server, dataDir, target, owner, other, bystander };
}

/** A raw socket authenticated as an editor of `room`. */
async function intruder(server: CollabServer, room: CreatedRoomAnswer): Promise<RawSocket> {
  const raw = await harness.raw(server);
  raw.ws.send(authMessage(room.roomId, room.editToken));
  await waitFor(() => authAnswer(raw) !== undefined, 'the server’s answer to the authentication');
  expect(authAnswer(raw)).toBe('authenticated');
  return raw;
}

/** The server still serves: the bystander's room relays changes to a newcomer, and the target room kept its state. */
async function expectStillServing({ server, target, owner, other, bystander }: Setup): Promise<void> {
  const newcomer = await harness.join(server, other.roomId, other.editToken);
  bystander.doc.getMap('notes').set('still', 'serving');
  await waitFor(() => newcomer.doc.getMap('notes').get('still') === 'serving', 'the other room to relay a change');
  const fresh = await harness.join(server, target.roomId, target.editToken);
  expect(fresh.doc.getMap('notes').get('kept')).toBe('safe');
  owner.doc.getMap('notes').set('later', 'edit');
  await waitFor(() => fresh.doc.getMap('notes').get('later') === 'edit', 'the target room to relay a change');
  fresh.destroy();
  newcomer.destroy();
}

/** An encoder of one-state awareness messages for `room`, with a clock of its own. */
function presenceIn(room: string): (clientId: number, json: string) => Uint8Array {
  let clock = 0;
  return (clientId, json) => {
    const inner = encoding.createEncoder();
    encoding.writeVarUint(inner, 1);
    encoding.writeVarUint(inner, clientId);
    encoding.writeVarUint(inner, ++clock);
    encoding.writeVarString(inner, json);
    const message = encoding.createEncoder();
    encoding.writeVarString(message, room);
    encoding.writeVarUint(message, 1); // Awareness
    encoding.writeVarUint8Array(message, encoding.toUint8Array(inner));
    return encoding.toUint8Array(message);
  };
}

describe('collab server: hostile input', () => {
  it('closes a socket that sends a malformed update, without applying any of it', async () => {
    const state = await setup();
    // Refused before Hocuspocus reads them, which would print each one's error (and stack) to stderr.
    const printed = vi.spyOn(console, 'error');
    const garbage = await intruder(state.server, state.target);
    garbage.ws.send(updateMessage(state.target.roomId, randomBytes(64)));
    expect((await garbage.closed).code).toBe(CLOSE_MALFORMED);

    // A real update cut short in its delete set: Yjs would apply its structs before failing on the rest.
    const source = new Y.Doc();
    source.getMap('notes').set('injected', 'half an update');
    const update = Y.encodeStateAsUpdate(source);
    const truncated = await intruder(state.server, state.target);
    truncated.ws.send(updateMessage(state.target.roomId, update.subarray(0, update.length - 1)));
    expect((await truncated.closed).code).toBe(CLOSE_MALFORMED);

    // Bytes that are not a Hocuspocus message at all, before any authentication.
    const noise = await harness.raw(state.server);
    noise.ws.send(new Uint8Array(32).fill(0xff));
    expect((await noise.closed).code).toBe(CLOSE_MALFORMED);
    expect(printed).not.toHaveBeenCalled();
    printed.mockRestore();

    await expectStillServing(state);
    expect(state.owner.doc.getMap('notes').has('injected')).toBe(false);
    const stored = new Y.Doc();
    await state.server.stop();
    Y.applyUpdate(stored, await readFile(harness.statePath(state.dataDir, state.target.roomId)));
    expect(stored.getMap('notes').toJSON()).toEqual({ kept: 'safe', later: 'edit' });
  });

  it('closes a socket that sends a message over the size limit', async () => {
    const state = await setup();
    const raw = await intruder(state.server, state.target);
    const big = new Y.Doc();
    big.getMap('notes').set('huge', new Uint8Array(MAX_BYTES));
    raw.ws.send(updateMessage(state.target.roomId, Y.encodeStateAsUpdate(big)));
    expect((await raw.closed).code).toBe(1009);
    // Just under the limit is fine.
    const ok = await intruder(state.server, state.target);
    const fits = new Y.Doc();
    fits.getMap('notes').set('big', new Uint8Array(MAX_BYTES - 1024));
    ok.ws.send(updateMessage(state.target.roomId, Y.encodeStateAsUpdate(fits)));
    await waitFor(() => state.owner.doc.getMap('notes').has('big'), 'the large update to reach the owner');
    await expectStillServing(state);
  });

  it('closes a socket that floods, authenticated or not, and drops what it sent beyond the limit', async () => {
    const state = await setup();
    const flood = await intruder(state.server, state.target);
    for (let i = 0; i < 5 * BURST; i++) {
      const doc = new Y.Doc();
      doc.getMap('notes').set(`flood-${i}`, i);
      flood.ws.send(updateMessage(state.target.roomId, Y.encodeStateAsUpdate(doc)));
    }
    const closed = await flood.closed;
    expect(closed.code).toBe(CLOSE_RATE_LIMITED);
    expect(closed.reason).toBe('more than 10 messages per second');
    // The authentication used one message of the burst: at most BURST − 1 updates were applied, in order.
    const fresh = await harness.join(state.server, state.target.roomId, state.target.editToken);
    const flooded = Object.keys(fresh.doc.getMap('notes').toJSON()).filter((key) => key.startsWith('flood-'));
    expect(flooded.length).toBeLessThanOrEqual(BURST - 1);
    expect(flooded).not.toContain(`flood-${BURST - 1}`);
    fresh.destroy();

    // Before authenticating: Hocuspocus queues those messages, so the limit must hold there too.
    const unauthenticated = await harness.raw(state.server);
    for (let i = 0; i < 5 * BURST; i++) unauthenticated.ws.send(authMessage('room-x', 'edit.x'));
    expect((await unauthenticated.closed).code).toBe(CLOSE_RATE_LIMITED);

    await expectStillServing(state);
  });

  it('closes a socket that sends much before authenticating, never authenticates, or uses many rooms', async () => {
    const state = await setup();
    // Hocuspocus queues what comes before the authentication, without a bound: 1 MiB at most here.
    const early = await harness.raw(state.server);
    const filler = new Y.Doc();
    filler.getMap('notes').set('filler', new Uint8Array(MAX_BYTES / 2));
    const update = updateMessage(state.target.roomId, Y.encodeStateAsUpdate(filler));
    for (let i = 0; i < 40 && early.ws.readyState === early.ws.OPEN; i++) early.ws.send(update);
    expect((await early.closed).code).toBe(CLOSE_UNAUTHENTICATED);

    const rooms = await harness.raw(state.server);
    for (let i = 0; i < 6; i++) rooms.ws.send(authMessage(`room-${i}`, 'edit.x'));
    expect((await rooms.closed).code).toBe(CLOSE_MALFORMED);
    await expectStillServing(state);
    expect(state.owner.doc.getMap('notes').has('filler')).toBe(false);
  });

  it('refuses stateless broadcasts and oversized presence, and closes a socket that never authenticates', async () => {
    const dataDir = await harness.dataDir();
    const server = await harness.start({ dataDir, authTimeoutMs: 200 });
    const room = await harness.createRoom(server);
    const silent = await harness.raw(server);
    expect((await silent.closed).code).toBe(CLOSE_UNAUTHENTICATED);

    const broadcast = await intruder(server, room);
    const encoder = encoding.createEncoder();
    encoding.writeVarString(encoder, room.roomId);
    encoding.writeVarUint(encoder, 6); // BroadcastStateless: relayed to the whole room unchecked
    encoding.writeVarString(encoder, 'x'.repeat(1000));
    broadcast.ws.send(encoding.toUint8Array(encoder));
    expect((await broadcast.closed).code).toBe(CLOSE_MALFORMED);

    const presence = await intruder(server, room);
    const big = encoding.createEncoder();
    encoding.writeVarString(big, room.roomId);
    encoding.writeVarUint(big, 1); // Awareness
    encoding.writeVarUint8Array(big, new Uint8Array(100 * 1024));
    presence.ws.send(encoding.toUint8Array(big));
    expect((await presence.closed).code).toBe(CLOSE_MALFORMED);
  });

  it('answers 429 to an address that resolves room codes or creates rooms too fast', async () => {
    const dataDir = await harness.dataDir();
    const server = await harness.start({ dataDir, now: () => T0 });
    const statuses: number[] = [];
    for (let i = 0; i < 35; i++) statuses.push((await fetch(`${server.httpUrl}/rooms/code/ABCDEF`)).status);
    expect(statuses.slice(0, 30).every((status) => status === 404)).toBe(true);
    expect(statuses.slice(30)).toEqual([429, 429, 429, 429, 429]);
    const create = await fetch(`${server.httpUrl}/rooms`, { method: 'POST', body: '{}' });
    expect(create.status).toBe(429);
  });

  it('relays a connection’s presence for its own client only: states under other ids are dropped', async () => {
    const state = await setup();
    const raw = await intruder(state.server, state.target);
    const presence = presenceIn(state.target.roomId);
    const ownerId = state.owner.provider.awareness!.clientID;
    // Its own state first, then one forged for the owner and one for a made-up participant.
    raw.ws.send(presence(111, '{"user":{"name":"me"}}'));
    raw.ws.send(presence(ownerId, '{"user":{"name":"forged"}}'));
    raw.ws.send(presence(222, '{"user":{"name":"ghost"}}'));
    raw.ws.send(presence(111, '{"user":{"name":"me again"}}'));
    const states = () => state.owner.provider.awareness!.getStates();
    await waitFor(() => states().get(111)?.user?.name === 'me again', 'the connection’s own presence');
    expect(states().has(222)).toBe(false);
    expect(states().get(ownerId)?.user?.name).not.toBe('forged');
    expect(raw.ws.readyState).toBe(raw.ws.OPEN);
  });

  it('drops presence in which a view-only connection claims to edit, sent before or after it authenticates', async () => {
    const state = await setup();
    const raw = await harness.raw(state.server);
    const presence = presenceIn(state.target.roomId);
    const seen: string[] = [];
    state.owner.provider.awareness!.on('change', () => {
      const name = state.owner.provider.awareness!.getStates().get(333)?.user?.name;
      if (name && seen.at(-1) !== name) seen.push(name);
    });
    // Before the authentication (Hocuspocus queues it, then re-emits it), then after it.
    raw.ws.send(presence(333, '{"user":{"name":"early","role":"edit"}}'));
    raw.ws.send(authMessage(state.target.roomId, state.target.viewToken));
    await waitFor(() => authAnswer(raw) !== undefined, 'the server’s answer to the authentication');
    expect(authAnswer(raw)).toBe('authenticated');
    raw.ws.send(presence(333, '{"user":{"name":"late","role":"edit"}}'));
    const states = () => state.owner.provider.awareness!.getStates();
    // What it was granted is relayed: the owner sees the viewer, as a viewer, and never as an editor.
    raw.ws.send(presence(333, '{"user":{"name":"honest","role":"view"}}'));
    await waitFor(() => states().get(333)?.user?.name === 'honest', 'the viewer’s honest presence');
    raw.ws.send(presence(333, '{"user":{"name":"again","role":"edit"}}'));
    // The same claim spelt with a JSON escape, which every client decodes to "edit".
    raw.ws.send(presence(333, '{"user":{"name":"escaped","role":"\\u0065dit"}}'));
    raw.ws.send(presence(333, '{"user":{"name":"last","role":"view"}}'));
    await waitFor(() => states().get(333)?.user?.name === 'last', 'the viewer’s last presence');
    expect(seen).toEqual(['honest', 'last']);
    expect(raw.ws.readyState).toBe(raw.ws.OPEN);
  });
});
