/**
 * The sync server of live collaboration (issue 16): Hocuspocus (a maintained Yjs server) behind one plain
 * node:http server, which also answers the room endpoints, on one port.
 *
 * HTTP (JSON, CORS for the app's origin, no credentials):
 *   POST /rooms              body {password?, codeRole?: 'edit'|'view'} → 201 {roomId, editToken, viewToken,
 *                            hasPassword, code, codeRole, codeExpiresAt}
 *   GET  /rooms/code/<code>  → 200 {roomId, role, token, hasPassword, expiresAt}, 404 once unknown or expired
 *   POST /rooms/<id>/codes   body {token: the edit token, password?, role?: 'edit'|'view'} → 201 {code, role,
 *                            expiresAt}: a new code (the first one expires), 403 unless the token is the edit link's
 *   GET  /health             → 200 {ok: true}
 * WebSocket (any path): the Hocuspocus protocol; the document name is the room id, the token is what
 * `encodeCredentials` makes of the link's token (and the room's password).
 *
 * What the server enforces, whatever the client:
 * - a token must be the room's HMAC for its role; a view token makes the connection read-only in Hocuspocus, which
 *   answers its document updates with "not applied" and never applies nor relays them;
 * - a message over `maxMessageBytes` closes its socket (1009, by ws); more than `messagesPerSecond` (beyond a burst
 *   of `messageBurst`) closes it with {@link CLOSE_RATE_LIMITED};
 * - a message that is not a Hocuspocus message (no document name and type), or whose Yjs update does not decode, is
 *   refused before Hocuspocus reads it (which would print its error and stack to stderr), and its socket closed with
 *   {@link CLOSE_MALFORMED}: the room keeps its state, other rooms and connections are untouched.
 *
 * Scale-out: instances given the same Redis (`redis`), data directory and secret share their rooms. Hocuspocus's
 * Redis extension relays every update and awareness change of a room to the other instances holding it, so
 * participants connected to different instances see each other live; each instance stores its own state file of a
 * room, and loading merges them (see RoomStore).
 */
import { createServer, type IncomingMessage, type ServerResponse } from 'node:http';
import type { AddressInfo } from 'node:net';
import { hostname } from 'node:os';
import type { Duplex } from 'node:stream';
import { Redis, type RedisInstance } from '@hocuspocus/extension-redis';
import { type Extension, Hocuspocus } from '@hocuspocus/server';
import * as decoding from 'lib0/decoding';
import { type WebSocket, WebSocketServer } from 'ws';
import * as Y from 'yjs';
import { decodeCredentials, type RoomRole } from './credentials';
import { DEFAULT_CODE_TTL_MS, MAX_PASSWORD_LENGTH, RoomStore } from './roomStore';

/**
 * 64 MiB. One stroke or curve edit sends a few kB to a few hundred kB (a 200-sample stroke: 30 kB), but some messages
 * carry a whole drawing: a host's first upload into an empty room (one update) and a client's sync answer after
 * it reconnects with offline work (all it has that the server lacks, in one message). 64 MiB holds about 2,000
 * strokes of 200 samples; larger rooms need `--max-message-mib`. The bound keeps one socket from making the server
 * buffer more than that.
 */
export const DEFAULT_MAX_MESSAGE_BYTES = 64 * 1024 * 1024;
/** Updates, awareness (cursor, head, live stroke) and sync messages together, per connection. */
export const DEFAULT_MESSAGES_PER_SECOND = 100;
export const CLOSE_RATE_LIMITED = 4429;
export const CLOSE_MALFORMED = 4400;
/** Not authenticated in time, or too much sent before authenticating. */
export const CLOSE_UNAUTHENTICATED = 4401;
/** Bytes per second a connection may send, sustained (a drawing's whole upload may come at once: the burst). */
const BYTES_PER_SECOND = 8 * 1024 * 1024;
/**
 * What a connection may send for a room before it is authenticated there (Hocuspocus queues it meanwhile, without a
 * bound): the provider's first sync step and presence, a few kB. Clients clear their offline queue on connecting.
 */
const PRE_AUTH_BYTES = 1024 * 1024;
/** Rooms one connection may use (a provider uses one; a few share a socket at most). */
const ROOMS_PER_CONNECTION = 4;
/** One participant's presence (cursor, head, ray, a live stroke of ≤ 256 points) is a few kB. */
const MAX_AWARENESS_BYTES = 64 * 1024;
/** A connection that has authenticated for no room by then is closed. @default */
export const DEFAULT_AUTH_TIMEOUT_MS = 10_000;
/**
 * Message kinds a client may send: sync (0), awareness (1), auth (2), query awareness (3), sync reply (4) and close
 * (7). Stateless messages (5, 6: broadcast to the whole room unchecked) and sync status (8, the server's) are refused.
 */
const CLIENT_MESSAGE_TYPES = new Set([0, 1, 2, 3, 4, 7]);
/** Room-code lookups, room creations and failed authentications per address: a burst, then this many per minute. */
const REQUESTS_PER_MINUTE = 30;
const REQUEST_BURST = 30;
/** The room endpoints' request bodies are tiny; anything bigger is refused. */
const MAX_REQUEST_BYTES = 16 * 1024;
const STOP_TIMEOUT_MS = 10_000;
const REDIS_CONNECT_TIMEOUT_MS = 10_000;
/** The transaction origin of changes the Redis extension applies (relayed from another instance). */
const REDIS_ORIGIN = '__hocuspocus__redis__origin__';

/** The server could not connect to the Redis of `redis` (refused, unknown host, wrong password, no answer). */
export class RedisConnectionError extends Error {}

export interface CollabServerOptions {
  /** 0: any free port (see `port` on the result). @default 1234 */
  readonly port?: number;
  /** @default '127.0.0.1' (this machine only; '0.0.0.0' to serve the LAN) */
  readonly host?: string;
  /** Where rooms, their states and the secret are kept (see RoomStore). */
  readonly dataDir: string;
  /** The HMAC key of room tokens (≥ 16 bytes); generated once and kept in `<dataDir>/secret` if not given. */
  readonly secret?: string | Uint8Array;
  /** The largest WebSocket message accepted from a client. @default {@link DEFAULT_MAX_MESSAGE_BYTES} */
  readonly maxMessageBytes?: number;
  /** The sustained message rate allowed per connection. @default {@link DEFAULT_MESSAGES_PER_SECOND} */
  readonly messagesPerSecond?: number;
  /** Messages a connection may send at once above the rate (a token bucket's size). @default 2 × messagesPerSecond */
  readonly messageBurst?: number;
  /** A connection authenticated for no room after this long is closed. @default {@link DEFAULT_AUTH_TIMEOUT_MS} */
  readonly authTimeoutMs?: number;
  /** Origins allowed to call the room endpoints from a browser. @default '*' (any origin; never with credentials) */
  readonly corsOrigins?: '*' | readonly string[];
  /** How long a room code stays valid. @default 1 hour */
  readonly codeTtlMs?: number;
  /** Quiet time before a changed room is written to disk (Hocuspocus's debounce); at most 5× this. @default 2000 */
  readonly storeDebounceMs?: number;
  /** The clock of code expiry and rate limits (milliseconds since the epoch). @default Date.now */
  readonly now?: () => number;
  /** Where the server reports refused connections and storage errors. @default nothing */
  readonly log?: (line: string) => void;
  /** Share rooms with the other instances on this Redis (which must also share `dataDir` and the secret). */
  readonly redis?: RedisOptions;
}

export interface RedisOptions {
  /** redis://[user:password@]host[:port][/db], or rediss:// for TLS. */
  readonly url: string;
  /**
   * This instance's name among those sharing the data directory, in its state files' names: stable across restarts,
   * different for every instance (letters, digits, _ and -). @default `<host name>-<port>`
   */
  readonly instance?: string;
}

export interface CollabServer {
  readonly port: number;
  /** The WebSocket URL for the provider, e.g. ws://127.0.0.1:1234 */
  readonly url: string;
  /** The base URL of the room endpoints, e.g. http://127.0.0.1:1234 */
  readonly httpUrl: string;
  /** Stores every open room, closes every connection and the port. */
  stop(): Promise<void>;
}

interface ConnectionContext {
  readonly role: RoomRole;
}

/** Starts the server; rejects (with Node's EADDRINUSE error, for instance) if it cannot listen. */
export async function startCollabServer(options: CollabServerOptions): Promise<CollabServer> {
  const now = options.now ?? Date.now;
  const log = options.log ?? (() => {});
  const host = options.host ?? '127.0.0.1';
  const messagesPerSecond = options.messagesPerSecond ?? DEFAULT_MESSAGES_PER_SECOND;
  const messageBurst = options.messageBurst ?? 2 * messagesPerSecond;
  const codeTtlMs = options.codeTtlMs ?? DEFAULT_CODE_TTL_MS;
  const debounce = options.storeDebounceMs ?? 2000;
  const named = options.redis?.instance;
  if (named !== undefined && !RoomStore.isInstanceName(named))
    throw new RangeError(`an instance name has 1 to 64 letters, digits, _ or - (got ${JSON.stringify(named)})`);
  const store = await RoomStore.open({ dataDir: options.dataDir, secret: options.secret, now });
  let stopping: Promise<void> | undefined;
  // Known once listening (the port may be 0 until then); no room is stored before.
  let instance: string | undefined;

  const rooms: Extension = {
    async onAuthenticate({ documentName, token, connectionConfig, request }): Promise<ConnectionContext> {
      if (stopping) throw refusal('server stopping');
      // Guessing tokens or passwords (each check of a password is an scrypt) is bounded per address.
      if (!perAddress.take(addressOf(request))) throw refusal('too many attempts: try again in a minute');
      const authorization = await store.authorize(documentName, decodeCredentials(token));
      if (!authorization.ok) {
        log(`refused a connection to room ${JSON.stringify(documentName.slice(0, 40))}: ${authorization.reason}`);
        throw refusal(authorization.reason);
      }
      perAddress.give(addressOf(request));
      authenticated.get(request)?.set(documentName, authorization.role);
      connectionConfig.readOnly = authorization.role === 'view';
      return { role: authorization.role };
    },
    async onLoadDocument({ documentName, document }) {
      const state = await store.loadState(documentName);
      if (state) Y.applyUpdate(document, state);
    },
    async onChange(payload) {
      // Hocuspocus stores only changes made through this instance's own connections. One relayed from another
      // instance is stored here too: if that instance stops before its debounced store, it is on disk all the same.
      if ((payload.transactionOrigin as unknown) === REDIS_ORIGIN)
        hocuspocus.storeDocumentHooks(payload.document, payload);
    },
    async onStoreDocument({ documentName, document }) {
      try {
        await store.storeState(documentName, Y.encodeStateAsUpdate(document), instance);
      } catch (error) {
        // Not rethrown: Hocuspocus runs this hook from a timer, where a rejection would stop the process. The
        // previous state stays on disk, and every client keeps the whole document, which it sends again on its next
        // sync: nothing is lost as long as one of them comes back.
        log(`could not store room ${documentName}: ${error instanceof Error ? error.message : String(error)}`);
      }
    },
  };
  /** Per upgrade request: the rooms its connection has authenticated for, and as what (read by its message guard). */
  const authenticated = new WeakMap<IncomingMessage, Map<string, RoomRole>>();
  const perAddress = new AddressLimiter(REQUESTS_PER_MINUTE, REQUEST_BURST, now);
  const relay = options.redis && (await connectRedis(options.redis.url, log));
  const hocuspocus = new Hocuspocus({
    quiet: true,
    debounce,
    maxDebounce: 5 * debounce,
    extensions: relay ? [relay, rooms] : [rooms],
  });

  const sockets = new WebSocketServer({
    noServer: true,
    maxPayload: options.maxMessageBytes ?? DEFAULT_MAX_MESSAGE_BYTES,
  });
  const cors = corsHeaders(options.corsOrigins ?? '*');
  const http = createServer((request, response) => {
    handleRequest(request, response).catch((error: unknown) => {
      log(`request ${request.method} ${request.url} failed: ${error instanceof Error ? error.message : String(error)}`);
      if (!response.headersSent) sendJson(response, 500, { error: 'internal error' }, cors(request));
      else response.destroy();
    });
  });

  async function handleRequest(request: IncomingMessage, response: ServerResponse): Promise<void> {
    const headers = cors(request);
    const path = new URL(request.url ?? '/', 'http://localhost').pathname;
    if (request.method === 'OPTIONS') {
      response.writeHead(204, headers).end();
      return;
    }
    if (path === '/health' && request.method === 'GET') return sendJson(response, 200, { ok: true }, headers);
    // Creating rooms and resolving codes (6 characters: guessable by brute force) are bounded per address.
    if (path.startsWith('/rooms') && request.method !== 'GET' && request.method !== 'POST')
      return sendJson(response, 405, { error: 'use GET or POST' }, headers);
    if (path.startsWith('/rooms') && !perAddress.take(addressOf(request)))
      return sendJson(
        response,
        429,
        { error: 'too many requests: try again in a minute' },
        {
          ...headers,
          'Retry-After': '60',
        },
      );
    if (path === '/rooms') {
      if (request.method !== 'POST') return sendJson(response, 405, { error: 'use POST' }, headers);
      const body = await readJsonBody(request);
      if (!body.ok) return sendJson(response, body.status, { error: body.error }, headers);
      const { password, codeRole } = body.value as { password?: unknown; codeRole?: unknown };
      if (
        password !== undefined &&
        (typeof password !== 'string' || password.length === 0 || password.length > MAX_PASSWORD_LENGTH)
      )
        return sendJson(
          response,
          400,
          { error: `password must be a string of 1 to ${MAX_PASSWORD_LENGTH} characters` },
          headers,
        );
      if (codeRole !== undefined && codeRole !== 'edit' && codeRole !== 'view')
        return sendJson(response, 400, { error: 'codeRole must be "edit" or "view"' }, headers);
      const room = await store.createRoom({ password, codeRole, codeTtlMs });
      return sendJson(
        response,
        201,
        {
          roomId: room.roomId,
          editToken: room.editToken,
          viewToken: room.viewToken,
          hasPassword: room.hasPassword,
          code: room.code.code,
          codeRole: room.code.role,
          codeExpiresAt: room.code.expiresAt,
        },
        headers,
      );
    }
    const codes = /^\/rooms\/([A-Za-z0-9_-]{22})\/codes$/.exec(path);
    if (codes) {
      if (request.method !== 'POST') return sendJson(response, 405, { error: 'use POST' }, headers);
      const body = await readJsonBody(request);
      if (!body.ok) return sendJson(response, body.status, { error: body.error }, headers);
      const { token, password, role = 'view' } = body.value as { token?: unknown; password?: unknown; role?: unknown };
      if (role !== 'edit' && role !== 'view')
        return sendJson(response, 400, { error: 'role must be "edit" or "view"' }, headers);
      const credentials =
        typeof token === 'string' && (password === undefined || typeof password === 'string')
          ? { token, ...(password === undefined ? {} : { password }) }
          : undefined;
      // Only an editor hands out codes: a viewer must not turn its link into an edit code, nor spread it further.
      const authorization = await store.authorize(codes[1], credentials);
      if (!authorization.ok) return sendJson(response, 403, { error: authorization.reason }, headers);
      if (authorization.role !== 'edit')
        return sendJson(response, 403, { error: 'only an edit link can issue room codes' }, headers);
      const issued = await store.issueCode(codes[1], role, codeTtlMs);
      return sendJson(response, 201, { code: issued.code, role: issued.role, expiresAt: issued.expiresAt }, headers);
    }
    const code = /^\/rooms\/code\/([^/]{1,32})$/.exec(path);
    if (code) {
      if (request.method !== 'GET') return sendJson(response, 405, { error: 'use GET' }, headers);
      const resolved = await store.resolveCode(decodeURIComponent(code[1]));
      if (!resolved) return sendJson(response, 404, { error: 'unknown or expired room code' }, headers);
      // Only failed lookups (guesses) count against the address.
      perAddress.give(addressOf(request));
      const { roomId, role, token, hasPassword, expiresAt } = resolved;
      return sendJson(response, 200, { roomId, role, token, hasPassword, expiresAt }, headers);
    }
    sendJson(response, 404, { error: 'not found' }, headers);
  }

  http.on('upgrade', (request: IncomingMessage, socket: Duplex, head: Buffer) => {
    // Errors on a socket being upgraded would otherwise be unhandled and stop the process.
    socket.on('error', () => socket.destroy());
    if (stopping) {
      socket.destroy();
      return;
    }
    sockets.handleUpgrade(request, socket, head, (ws) => {
      ws.on('error', (error) => log(`connection error: ${error.message}`));
      const rooms = new Map<string, RoomRole>();
      authenticated.set(request, rooms);
      guardMessages(ws, {
        rate: messagesPerSecond,
        burst: messageBurst,
        byteBurst: (options.maxMessageBytes ?? DEFAULT_MAX_MESSAGE_BYTES) + BYTES_PER_SECOND,
        authTimeoutMs: options.authTimeoutMs ?? DEFAULT_AUTH_TIMEOUT_MS,
        authenticated: rooms,
        now,
        log,
      });
      hocuspocus.handleConnection(ws, request);
    });
  });

  try {
    await new Promise<void>((resolve, reject) => {
      const failed = (error: Error) => reject(error);
      http.once('error', failed);
      http.listen(options.port ?? 1234, host, () => {
        http.off('error', failed);
        resolve();
      });
    });
  } catch (error) {
    await relay?.onDestroy();
    throw error;
  }
  http.on('error', (error) => log(`server error: ${error.message}`));
  const { port } = http.address() as AddressInfo;
  // The host name and port tell instances on different machines, or on one machine, apart, and stay across restarts.
  if (options.redis)
    instance = options.redis.instance ?? `${hostname()}-${port}`.replace(/[^A-Za-z0-9_-]/g, '-').slice(-64);
  const hostInUrl = host.includes(':') ? `[${host}]` : host;

  async function stop(): Promise<void> {
    const closed = new Promise<void>((resolve) => http.close(() => resolve()));
    // The sockets close first, and Hocuspocus's connections with them. An update a client sent before it saw the
    // closing handshake still arrives before the close and is applied, then stored. (Hocuspocus's closeConnections()
    // detached every connection at once: such an update was dropped, and the room stored without it.)
    await Promise.all([...sockets.clients].map(closeSocket));
    // A room's last connection closing runs its pending store at once, and the room unloads only once that store
    // has finished: no room left means every room is on disk.
    const deadline = Date.now() + STOP_TIMEOUT_MS;
    while ((hocuspocus.getDocumentsCount() > 0 || hocuspocus.loadingDocuments.size > 0) && Date.now() < deadline)
      await new Promise((resolve) => setTimeout(resolve, 10));
    if (hocuspocus.getDocumentsCount() > 0) log('stopped before every room was stored');
    await hocuspocus.hooks('onDestroy', { instance: hocuspocus });
    sockets.close();
    http.closeAllConnections();
    await closed;
  }

  return {
    port,
    url: `ws://${hostInUrl}:${port}`,
    httpUrl: `http://${hostInUrl}:${port}`,
    stop: () => {
      stopping ??= stop();
      return stopping;
    },
  };
}

/** How long stopping waits for Redis to answer QUIT before it drops the connections. */
const REDIS_QUIT_MS = 2000;

/**
 * Hocuspocus's Redis extension without its storage lock, which skips a room's store while another instance holds the
 * lock: the skipped instance's last changes could then be missing on disk. Each instance writes only its own state
 * file (see RoomStore), so there is nothing to lock.
 */

class RedisRelay extends Redis {
  /** Where a failed publish is reported (set by connectRedis). */
  log: (line: string) => void = () => {};

  override async onStoreDocument(): Promise<void> {}
  override async afterStoreDocument(): Promise<void> {}

  /**
   * The extension's own onDestroy sends QUIT through Redlock, which waits for a Redis that is down (~10 s of retries,
   * then a rejection that would make stop() fail): a relay not connected is dropped at once, and a QUIT that does not
   * answer within {@link REDIS_QUIT_MS} too.
   */
  override async onDestroy(): Promise<void> {
    if (this.pub.status === 'ready' && this.sub.status === 'ready') {
      let timer: NodeJS.Timeout | undefined;
      const quit = super.onDestroy().then(
        () => true,
        (error: unknown) => {
          this.log(`Redis: could not quit: ${messageOf(error)}`);
          return false;
        },
      );
      const late = new Promise<false>((resolve) => {
        timer = setTimeout(() => resolve(false), REDIS_QUIT_MS);
      });
      const quitted = await Promise.race([quit, late]);
      clearTimeout(timer);
      if (quitted) return;
    }
    this.pub.disconnect(false);
    this.sub.disconnect(false);
  }

  // Hocuspocus runs these hooks without catching, and ioredis rejects queued commands once Redis has been away for
  // ~10 s: uncaught, that rejection would stop the process and lose every room's unsaved changes. A missed publish
  // costs only liveness: the other instances' clients catch up at their next sync.
  override async onChange(data: Parameters<Redis['onChange']>[0]): Promise<void> {
    try {
      await super.onChange(data);
    } catch (error) {
      this.log(`Redis: could not relay a change of room ${data.documentName}: ${messageOf(error)}`);
    }
  }

  override async onAwarenessUpdate(data: Parameters<Redis['onAwarenessUpdate']>[0]): Promise<number | undefined> {
    try {
      return await super.onAwarenessUpdate(data);
    } catch (error) {
      this.log(`Redis: could not relay presence in room ${data.documentName}: ${messageOf(error)}`);
      return undefined;
    }
  }
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}

/** The relay on the Redis at `url`, once both its connections are ready; rejects with a one-line reason otherwise. */
async function connectRedis(url: string, log: (line: string) => void): Promise<RedisRelay> {
  let parsed: URL;
  try {
    parsed = new URL(url);
  } catch {
    throw new RangeError(`not a Redis URL: ${JSON.stringify(url)}`);
  }
  if (parsed.protocol !== 'redis:' && parsed.protocol !== 'rediss:')
    throw new RangeError(`a Redis URL starts with redis:// or rediss:// (got ${JSON.stringify(url)})`);
  const db = parsed.pathname.length > 1 ? Number(parsed.pathname.slice(1)) : 0;
  if (!Number.isInteger(db) || db < 0) throw new RangeError(`not a Redis database number: ${parsed.pathname}`);
  const relay = new RedisRelay({
    host: parsed.hostname.replace(/^\[(.*)\]$/, '$1'),
    port: parsed.port === '' ? 6379 : Number(parsed.port),
    // A room's own key space, should the Redis serve other applications too.
    prefix: 'draw2vector',
    options: {
      db,
      ...(parsed.username ? { username: decodeURIComponent(parsed.username) } : {}),
      ...(parsed.password ? { password: decodeURIComponent(parsed.password) } : {}),
      ...(parsed.protocol === 'rediss:' ? { tls: {} } : {}),
    },
  });
  const where = `${parsed.protocol}//${parsed.host}`;
  try {
    await Promise.all([ready(relay.pub, where), ready(relay.sub, where)]);
  } catch (error) {
    await relay.onDestroy();
    throw error;
  }
  // ioredis reconnects by itself; a relay lost meanwhile is repaired by the next change (a full sync step 1).
  for (const client of [relay.pub, relay.sub]) client.on('error', (error: Error) => log(`Redis: ${error.message}`));
  relay.log = log;
  return relay;
}

function ready(client: RedisInstance, where: string): Promise<void> {
  if (client.status === 'ready') return Promise.resolve();
  return new Promise<void>((resolve, reject) => {
    const timer = setTimeout(
      () => settle(new RedisConnectionError(`cannot reach Redis at ${where}: no answer`)),
      REDIS_CONNECT_TIMEOUT_MS,
    );
    const onReady = () => settle();
    const onError = (error: Error) =>
      settle(new RedisConnectionError(`cannot reach Redis at ${where}: ${error.message}`));
    function settle(error?: Error): void {
      clearTimeout(timer);
      client.off('ready', onReady);
      client.off('error', onError);
      if (error) reject(error);
      else resolve();
    }
    client.once('ready', onReady);
    client.once('error', onError);
  });
}

/** Closes `ws` with the closing handshake, which lets the client's messages already on their way arrive first. */
function closeSocket(ws: WebSocket): Promise<void> {
  return new Promise<void>((resolve) => {
    if (ws.readyState === ws.CLOSED) return resolve();
    ws.once('close', () => resolve());
    ws.close(1001, 'server stopping');
    // A client that does not answer the closing handshake is cut off.
    setTimeout(() => ws.terminate(), 1000).unref();
  });
}

/**
 * What Hocuspocus turns into a "permission denied" answer with `reason`, which the provider reports. Not an Error:
 * Hocuspocus would log the message of every refusal to stderr; the server's `log` reports them instead.
 */
function refusal(reason: string): { reason: string } {
  return { reason };
}

/** A client message's room and kind, or why it is refused. */
type Inspected =
  | { room: string; type: number; problem?: undefined; awareness: readonly AwarenessEntry[] }
  | { problem: string };

/**
 * Reads a client message's room and type, and refuses what a client may not send: a message that is not a
 * Hocuspocus message, a kind outside {@link CLIENT_MESSAGE_TYPES}, an awareness update over
 * {@link MAX_AWARENESS_BYTES}, or a Yjs update (sync step 2 or update) that does not decode. Decoding reads every
 * struct and the delete set: Yjs applies the structs before it reads the delete set, so an update cut short there
 * would be half applied.
 */
function inspectMessage(message: Uint8Array): Inspected {
  try {
    const decoder = decoding.createDecoder(message);
    const room = decoding.readVarString(decoder);
    const type = decoding.readVarUint(decoder);
    if (!CLIENT_MESSAGE_TYPES.has(type)) return { problem: `message type ${type} is not accepted from clients` };
    if (type === 1 && message.length > MAX_AWARENESS_BYTES)
      return { problem: `a presence update of ${message.length} bytes (at most ${MAX_AWARENESS_BYTES})` };
    if (type === 1) return { room, type, awareness: awarenessEntries(decoding.readVarUint8Array(decoder)) };
    // MessageType.Sync and MessageType.SyncReply.
    if (type !== 0 && type !== 4) return { room, type, awareness: [] };
    const step = decoding.readVarUint(decoder);
    // y-protocols' messageYjsSyncStep2 and messageYjsUpdate.
    if (step === 1 || step === 2) Y.decodeUpdate(decoding.readVarUint8Array(decoder));
    return { room, type, awareness: [] };
  } catch (error) {
    return { problem: error instanceof Error ? error.message : String(error) };
  }
}

/** One client's state in an awareness update: its Yjs client id and the state as JSON ("null" removes it). */
interface AwarenessEntry {
  client: number;
  json: string;
}

/** The states an awareness update (y-protocols) carries; throws when it does not decode. */
function awarenessEntries(update: Uint8Array): AwarenessEntry[] {
  const decoder = decoding.createDecoder(update);
  const count = decoding.readVarUint(decoder);
  const entries: AwarenessEntry[] = [];
  for (let i = 0; i < count; i++) {
    const client = decoding.readVarUint(decoder);
    decoding.readVarUint(decoder); // clock
    entries.push({ client, json: decoding.readVarString(decoder) });
  }
  return entries;
}

/**
 * Whether a presence state claims more than the connection was granted: a view-only participant shown as an editor
 * (`user.role: "edit"`). A state that is not JSON claims nothing the clients would show (they drop it).
 */
function claimsEdit(json: string): boolean {
  // Parsed every time, no text pre-check: JSON may spell "edit" with escapes (\u0065dit) that every client decodes.
  try {
    const state = JSON.parse(json) as { user?: { role?: unknown } } | null;
    return state?.user?.role === 'edit';
  } catch {
    return false;
  }
}

interface GuardOptions {
  /** Messages per second, sustained, and at once. */
  rate: number;
  burst: number;
  /** Bytes at once (one message of the largest size and more); {@link BYTES_PER_SECOND} sustained. */
  byteBurst: number;
  authTimeoutMs: number;
  /** The rooms this connection has authenticated for, and its role there (filled by onAuthenticate). */
  authenticated: ReadonlyMap<string, RoomRole>;
  now: () => number;
  log: (line: string) => void;
}

/**
 * Stands between `ws` and Hocuspocus, which has no hook before it decodes a message (or queues it, unbounded, while
 * the connection authenticates), and logs a stack trace for one that does not decode. Closes the socket, and drops
 * everything it sends after that:
 * - with {@link CLOSE_RATE_LIMITED} beyond `rate` messages or {@link BYTES_PER_SECOND} per second (token buckets);
 * - with {@link CLOSE_MALFORMED} for a message {@link inspectMessage} refuses, or a fifth room on one connection;
 * - with {@link CLOSE_UNAUTHENTICATED} after {@link PRE_AUTH_BYTES} sent for a room before authenticating there,
 *   or when no room is authenticated `authTimeoutMs` after connecting.
 * Hocuspocus re-emits the messages it queued: those were counted and checked already, except for the role a presence
 * state claims, which is checked once its room is authenticated (on re-emission for one sent before).
 */
function guardMessages(ws: WebSocket, options: GuardOptions): void {
  const { rate, burst, byteBurst, authenticated, now, log } = options;
  let tokens = burst;
  let bytes = byteBurst;
  let last = now();
  let refused = false;
  const rooms = new Set<string>();
  const preAuthBytes = new Map<string, number>();
  /** Per room: the Yjs client id of this connection's presence (the first it sent). */
  const ownClient = new Map<string, number>();
  let droppedForeign = false;
  let droppedClaim = false;
  const passed = new WeakSet<object>();
  /** Presence messages whose role claim is still to be checked (sent before their room was authenticated). */
  const presence = new WeakMap<object, { room: string; awareness: readonly AwarenessEntry[] }>();
  const emit = ws.emit;
  const refuse = (code: number, reason: string, line: string): false => {
    refused = true;
    clearTimeout(timer);
    log(line);
    ws.close(code, reason);
    return false;
  };
  const timer = setTimeout(() => {
    if (!refused && authenticated.size === 0)
      refuse(CLOSE_UNAUTHENTICATED, 'not authenticated', 'closed a connection that did not authenticate in time');
  }, options.authTimeoutMs);
  timer.unref?.();
  ws.once('close', () => clearTimeout(timer));
  ws.emit = function (this: WebSocket, event: string | symbol, ...args: unknown[]): boolean {
    if (event === 'message') {
      if (refused) return false;
      const data = args[0] as Buffer;
      if (!passed.has(data)) {
        const time = now();
        const seconds = Math.max(0, time - last) / 1000;
        tokens = Math.min(burst, tokens + seconds * rate);
        bytes = Math.min(byteBurst, bytes + seconds * BYTES_PER_SECOND);
        last = time;
        if (tokens < 1)
          return refuse(
            CLOSE_RATE_LIMITED,
            `more than ${rate} messages per second`,
            `closed a connection that sent more than ${rate} messages per second`,
          );
        if (bytes < data.length)
          return refuse(
            CLOSE_RATE_LIMITED,
            `more than ${BYTES_PER_SECOND / 1024 ** 2} MiB per second`,
            `closed a connection that sent more than ${BYTES_PER_SECOND / 1024 ** 2} MiB per second`,
          );
        tokens -= 1;
        bytes -= data.length;
        const inspected = inspectMessage(data);
        if (inspected.problem !== undefined)
          return refuse(
            CLOSE_MALFORMED,
            'malformed message',
            `closed a connection that sent a malformed message: ${inspected.problem}`,
          );
        rooms.add(inspected.room);
        if (rooms.size > ROOMS_PER_CONNECTION)
          return refuse(
            CLOSE_MALFORMED,
            'too many rooms on one connection',
            `closed a connection that used more than ${ROOMS_PER_CONNECTION} rooms`,
          );
        // Presence only for the connection's own client: a state under another id would overwrite, remove or
        // multiply other participants (y-protocols takes any id). Dropped, not closed: a client relays others'
        // timed-out removals, which are not its to send either.
        if (inspected.type === 1) {
          const own = ownClient.get(inspected.room) ?? inspected.awareness[0]?.client;
          if (own !== undefined) ownClient.set(inspected.room, own);
          if (inspected.awareness.some((entry) => entry.client !== own)) {
            if (!droppedForeign) log('dropped presence a connection sent for another client');
            droppedForeign = true;
            return false;
          }
          // Its role is known once the room is authenticated: checked below, now or when Hocuspocus re-emits it.
          presence.set(data, { room: inspected.room, awareness: inspected.awareness });
        }
        if (inspected.type !== 2 && !authenticated.has(inspected.room)) {
          const sent = (preAuthBytes.get(inspected.room) ?? 0) + data.length;
          preAuthBytes.set(inspected.room, sent);
          if (sent > PRE_AUTH_BYTES)
            return refuse(
              CLOSE_UNAUTHENTICATED,
              'too much before authenticating',
              `closed a connection that sent ${sent} bytes before authenticating`,
            );
        }
        passed.add(data);
      }
      const claimed = presence.get(data);
      const role = claimed && authenticated.get(claimed.room);
      if (claimed && role) {
        presence.delete(data);
        // A view-only connection's presence saying "edit" would show it as an editor to everyone: dropped.
        if (role === 'view' && claimed.awareness.some((entry) => claimsEdit(entry.json))) {
          if (!droppedClaim) log('dropped presence that claimed a role the connection was not granted');
          droppedClaim = true;
          return false;
        }
      }
    }
    return emit.call(this, event, ...args);
  } as WebSocket['emit'];
}

/** Token buckets per client address (the socket's peer: behind a proxy, the proxy; see the README). */
class AddressLimiter {
  private readonly buckets = new Map<string, { tokens: number; at: number }>();

  constructor(
    private readonly perMinute: number,
    private readonly burst: number,
    private readonly now: () => number,
  ) {}

  /** Takes one request's token; false when the address has none left. */
  take(address: string): boolean {
    const time = this.now();
    const bucket = this.buckets.get(address) ?? { tokens: this.burst, at: time };
    // A clock that steps back (NTP) gives nothing and takes nothing.
    bucket.tokens = Math.min(this.burst, bucket.tokens + (Math.max(0, time - bucket.at) / 60_000) * this.perMinute);
    bucket.at = time;
    this.buckets.set(address, bucket);
    // Full buckets carry no information: dropped, so the map stays as small as the addresses now active.
    if (this.buckets.size > 10_000)
      for (const [key, b] of this.buckets) if (b.tokens >= this.burst) this.buckets.delete(key);
    if (bucket.tokens < 1) return false;
    bucket.tokens -= 1;
    return true;
  }

  /** Gives a token back (a successful authentication does not count against the address). */
  give(address: string): void {
    const bucket = this.buckets.get(address);
    if (bucket) bucket.tokens = Math.min(this.burst, bucket.tokens + 1);
  }
}

function addressOf(request: IncomingMessage): string {
  return request.socket.remoteAddress ?? 'unknown';
}

function corsHeaders(origins: '*' | readonly string[]): (request: IncomingMessage) => Record<string, string> {
  const common = {
    'Access-Control-Allow-Methods': 'GET, POST, OPTIONS',
    'Access-Control-Allow-Headers': 'Content-Type',
    'Access-Control-Max-Age': '600',
  };
  if (origins === '*') return () => ({ ...common, 'Access-Control-Allow-Origin': '*' });
  return (request) => {
    const origin = request.headers.origin;
    const allowed = origin !== undefined && origins.includes(origin);
    return allowed ? { ...common, 'Access-Control-Allow-Origin': origin, Vary: 'Origin' } : { Vary: 'Origin' };
  };
}

function sendJson(response: ServerResponse, status: number, body: unknown, headers: Record<string, string>): void {
  const text = JSON.stringify(body);
  response.writeHead(status, {
    ...headers,
    'Content-Type': 'application/json; charset=utf-8',
    'Content-Length': String(Buffer.byteLength(text)),
    // Answers carry tokens: no cache may keep them.
    'Cache-Control': 'no-store',
    'X-Content-Type-Options': 'nosniff',
  });
  response.end(text);
}

type JsonBody = { ok: true; value: object } | { ok: false; status: number; error: string };

/** The request's JSON object body (an empty body is `{}`), at most {@link MAX_REQUEST_BYTES}. */
async function readJsonBody(request: IncomingMessage): Promise<JsonBody> {
  const chunks: Buffer[] = [];
  let size = 0;
  for await (const chunk of request as AsyncIterable<Buffer>) {
    size += chunk.length;
    if (size > MAX_REQUEST_BYTES)
      return { ok: false, status: 413, error: `the body exceeds ${MAX_REQUEST_BYTES} bytes` };
    chunks.push(chunk);
  }
  const text = Buffer.concat(chunks).toString('utf8').trim();
  if (text === '') return { ok: true, value: {} };
  try {
    const value: unknown = JSON.parse(text);
    if (typeof value !== 'object' || value === null || Array.isArray(value))
      return { ok: false, status: 400, error: 'the body must be a JSON object' };
    return { ok: true, value };
  } catch {
    return { ok: false, status: 400, error: 'the body is not JSON' };
  }
}
