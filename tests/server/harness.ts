/**
 * A real collaboration server on a free port with its own temporary data directory, and real clients: Hocuspocus
 * providers over the `ws` WebSocket (Node 20 has no global WebSocket), or raw sockets speaking the protocol by hand
 * for hostile input. Everything a test opens is closed by {@link Harness.close}.
 */
import { mkdtemp, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { HocuspocusProvider, HocuspocusProviderWebsocket } from '@hocuspocus/provider';
import * as decoding from 'lib0/decoding';
import * as encoding from 'lib0/encoding';
import WebSocket from 'ws';
import * as Y from 'yjs';
import { type CollabServer, type CollabServerOptions, startCollabServer } from '../../src/server/collabServer';

export interface CreatedRoomAnswer {
  roomId: string;
  editToken: string;
  viewToken: string;
  hasPassword: boolean;
  code: string;
  codeRole: 'edit' | 'view';
  codeExpiresAt: number;
}

export interface Client {
  readonly doc: Y.Doc;
  readonly provider: HocuspocusProvider;
  readonly socket: HocuspocusProviderWebsocket;
  /** Every `applied` flag the server sent back for this client's updates, in order. */
  readonly syncStatuses: boolean[];
  /** Reasons of refused authentications. */
  readonly refusals: string[];
  destroy(): void;
}

/** Hocuspocus message types (the server's and provider's `MessageType`). */
export const MESSAGE = { sync: 0, awareness: 1, auth: 2, syncStatus: 8 } as const;

export class Harness {
  readonly servers: CollabServer[] = [];
  private readonly clients: Client[] = [];
  private readonly rawSockets: WebSocket[] = [];
  private readonly dirs: string[] = [];

  async dataDir(): Promise<string> {
    const dir = await mkdtemp(join(tmpdir(), 'd2v-collab-'));
    this.dirs.push(dir);
    return dir;
  }

  async start(options: Partial<CollabServerOptions> & { dataDir: string }): Promise<CollabServer> {
    const server = await startCollabServer({ port: 0, storeDebounceMs: 50, ...options });
    this.servers.push(server);
    return server;
  }

  async createRoom(server: CollabServer, body: object = {}): Promise<CreatedRoomAnswer> {
    const response = await fetch(`${server.httpUrl}/rooms`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(body),
    });
    if (response.status !== 201) throw new Error(`POST /rooms answered ${response.status}: ${await response.text()}`);
    return (await response.json()) as CreatedRoomAnswer;
  }

  /** A provider joined to `roomId` with `token` (what the app passes), reconnecting quickly when cut off. */
  connect(server: Pick<CollabServer, 'url'>, roomId: string, token: string, doc = new Y.Doc()): Client {
    const socket = new HocuspocusProviderWebsocket({
      url: server.url,
      WebSocketPolyfill: WebSocket,
      delay: 20,
      minDelay: 10,
      maxDelay: 100,
      jitter: false,
    });
    const syncStatuses: boolean[] = [];
    const refusals: string[] = [];
    const provider = new HocuspocusProvider({
      websocketProvider: socket,
      name: roomId,
      token,
      document: doc,
      onAuthenticationFailed: ({ reason }) => refusals.push(reason),
      onMessage: ({ message }) => {
        // Peek at the server's "applied" answers, which the provider only counts.
        const decoder = decoding.createDecoder(new Uint8Array(message.data as ArrayBuffer));
        decoding.readVarString(decoder);
        if (decoding.readVarUint(decoder) === MESSAGE.syncStatus) syncStatuses.push(decoding.readVarInt(decoder) === 1);
      },
    });
    provider.attach();
    const client: Client = {
      doc,
      provider,
      socket,
      syncStatuses,
      refusals,
      destroy: () => {
        // Closing a socket still connecting (a client retrying a stopped server) makes ws report the abort as an
        // error event after the provider has removed its listeners: without one, it would be an uncaught error.
        socket.webSocket?.addEventListener('error', () => {});
        provider.destroy();
        socket.destroy();
      },
    };
    this.clients.push(client);
    return client;
  }

  /** A provider that has authenticated and received the room's state. */
  async join(server: Pick<CollabServer, 'url'>, roomId: string, token: string, doc?: Y.Doc): Promise<Client> {
    const client = this.connect(server, roomId, token, doc);
    await waitFor(() => client.provider.isSynced || client.refusals.length > 0, 'the client to sync');
    if (client.refusals.length > 0) throw new Error(`refused: ${client.refusals.join(', ')}`);
    return client;
  }

  /** A raw WebSocket to the server, open. */
  async raw(server: CollabServer): Promise<RawSocket> {
    const ws = new WebSocket(server.url);
    this.rawSockets.push(ws);
    const received: Uint8Array[] = [];
    const closed = new Promise<{ code: number; reason: string }>((resolve) =>
      ws.on('close', (code, reason) => resolve({ code, reason: reason.toString() })),
    );
    ws.on('message', (data: Buffer) => received.push(new Uint8Array(data)));
    // A socket the server cuts off may report an error on write: the close code is what tests check.
    ws.on('error', () => {});
    await new Promise<void>((resolve, reject) => {
      ws.once('open', () => resolve());
      ws.once('error', reject);
    });
    return { ws, received, closed };
  }

  /** Where the server keeps the Yjs state of `roomId`. */
  statePath(dataDir: string, roomId: string): string {
    return join(dataDir, 'rooms', `${roomId}.ydoc`);
  }

  async close(): Promise<void> {
    for (const client of this.clients) client.destroy();
    for (const ws of this.rawSockets) ws.terminate();
    await Promise.all(this.servers.map((server) => server.stop()));
    await Promise.all(this.dirs.map((dir) => rm(dir, { recursive: true, force: true })));
  }
}

export interface RawSocket {
  readonly ws: WebSocket;
  readonly received: Uint8Array[];
  readonly closed: Promise<{ code: number; reason: string }>;
}

/** The provider's authentication message: `token` for `roomId`. */
export function authMessage(roomId: string, token: string): Uint8Array {
  const encoder = encoding.createEncoder();
  encoding.writeVarString(encoder, roomId);
  encoding.writeVarUint(encoder, MESSAGE.auth);
  encoding.writeVarUint(encoder, 0); // AuthMessageType.Token
  encoding.writeVarString(encoder, token);
  return encoding.toUint8Array(encoder);
}

/** A Yjs update message (sync step "update") carrying `update`, whatever its bytes. */
export function updateMessage(roomId: string, update: Uint8Array): Uint8Array {
  const encoder = encoding.createEncoder();
  encoding.writeVarString(encoder, roomId);
  encoding.writeVarUint(encoder, MESSAGE.sync);
  encoding.writeVarUint(encoder, 2); // messageYjsUpdate
  encoding.writeVarUint8Array(encoder, update);
  return encoding.toUint8Array(encoder);
}

/** Whether `raw` received the server's "authenticated" answer (or a refusal) for `roomId`. */
export function authAnswer(raw: RawSocket): 'authenticated' | 'denied' | undefined {
  for (const message of raw.received) {
    const decoder = decoding.createDecoder(message);
    decoding.readVarString(decoder);
    if (decoding.readVarUint(decoder) !== MESSAGE.auth) continue;
    // AuthMessageType: 0 Token, 1 PermissionDenied, 2 Authenticated.
    const kind = decoding.readVarUint(decoder);
    if (kind === 2) return 'authenticated';
    if (kind === 1) return 'denied';
  }
  return undefined;
}

/**
 * Waits until `condition` holds, checking every few milliseconds. The cap only turns a hang into a clear failure;
 * no test depends on how fast anything happens.
 */
export async function waitFor(condition: () => boolean, what: string, capMs = 15_000): Promise<void> {
  const start = Date.now();
  while (!condition()) {
    if (Date.now() - start > capMs) throw new Error(`gave up waiting for ${what}`);
    await new Promise((resolve) => setTimeout(resolve, 5));
  }
}

/** The room's state as a Y.Doc: `Y.Map('records')` and friends, as the server keeps it. */
export function docOf(state: Uint8Array): Y.Doc {
  const doc = new Y.Doc();
  Y.applyUpdate(doc, state);
  return doc;
}
