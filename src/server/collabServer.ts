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
 * 8 MiB: far above what one stroke or curve edit sends (a few kB to a few hundred kB), and enough for a host's
 * first upload of a large drawing into an empty room, which the document mirror writes as one update.
 */
export const DEFAULT_MAX_MESSAGE_BYTES = 8 * 1024 * 1024;
/** Updates, awareness (cursor, head, live stroke) and sync messages together, per connection. */
export const DEFAULT_MESSAGES_PER_SECOND = 100;
export const CLOSE_RATE_LIMITED = 4429;
export const CLOSE_MALFORMED = 4400;
/** The room endpoints' request bodies are tiny; anything bigger is refused. */
const MAX_REQUEST_BYTES = 16 * 1024;
const STOP_TIMEOUT_MS = 10_000;
const REDIS_CONNECT_TIMEOUT_MS = 10_000;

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
    async onAuthenticate({ documentName, token, connectionConfig }): Promise<ConnectionContext> {
      if (stopping) throw refusal('server stopping');
      const authorization = await store.authorize(documentName, decodeCredentials(token));
      if (!authorization.ok) {
        log(`refused a connection to room ${JSON.stringify(documentName.slice(0, 40))}: ${authorization.reason}`);
        throw refusal(authorization.reason);
      }
      connectionConfig.readOnly = authorization.role === 'view';
      return { role: authorization.role };
    },
    async onLoadDocument({ documentName, document }) {
      const state = await store.loadState(documentName);
      if (state) Y.applyUpdate(document, state);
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
      guardMessages(ws, messagesPerSecond, messageBurst, now, log);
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

/**
 * Hocuspocus's Redis extension without its storage lock, which skips a room's store while another instance holds the
 * lock: the skipped instance's last changes could then be missing on disk. Each instance writes only its own state
 * file (see RoomStore), so there is nothing to lock.
 */
class RedisRelay extends Redis {
  override async onStoreDocument(): Promise<void> {}
  override async afterStoreDocument(): Promise<void> {}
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

/**
 * Why `message` is not a Hocuspocus message (a document name and a type), or carries a Yjs update (sync step 2 or
 * update) that does not decode; undefined if it is fine (Hocuspocus checks the rest of other kinds itself).
 * Decoding reads every struct and the delete set: Yjs applies the structs before it reads the delete set, so an
 * update cut short there would be half applied.
 */
function malformedMessage(message: Uint8Array): string | undefined {
  try {
    const decoder = decoding.createDecoder(message);
    decoding.readVarString(decoder);
    const type = decoding.readVarUint(decoder);
    // MessageType.Sync and MessageType.SyncReply.
    if (type !== 0 && type !== 4) return undefined;
    const step = decoding.readVarUint(decoder);
    // y-protocols' messageYjsSyncStep2 and messageYjsUpdate.
    if (step !== 1 && step !== 2) return undefined;
    Y.decodeUpdate(decoding.readVarUint8Array(decoder));
    return undefined;
  } catch (error) {
    return error instanceof Error ? error.message : String(error);
  }
}

/**
 * Stands between `ws` and Hocuspocus, which has no hook before it decodes a message (or queues it while the
 * connection authenticates), and logs a stack trace for one that does not decode. Closes the socket with
 * {@link CLOSE_RATE_LIMITED} when it sends faster than `rate` messages per second beyond a burst of `burst`, or with
 * {@link CLOSE_MALFORMED} when a message is malformed, and drops everything it sends after that. Hocuspocus re-emits
 * the messages it queued: those were counted and checked already.
 */
function guardMessages(
  ws: WebSocket,
  rate: number,
  burst: number,
  now: () => number,
  log: (line: string) => void,
): void {
  let tokens = burst;
  let last = now();
  let refused = false;
  const passed = new WeakSet<object>();
  const emit = ws.emit;
  const refuse = (code: number, reason: string, line: string): false => {
    refused = true;
    log(line);
    ws.close(code, reason);
    return false;
  };
  ws.emit = function (this: WebSocket, event: string | symbol, ...args: unknown[]): boolean {
    if (event === 'message') {
      if (refused) return false;
      const data = args[0] as Buffer;
      if (!passed.has(data)) {
        const time = now();
        tokens = Math.min(burst, tokens + ((time - last) / 1000) * rate);
        last = time;
        if (tokens < 1)
          return refuse(
            CLOSE_RATE_LIMITED,
            `more than ${rate} messages per second`,
            `closed a connection that sent more than ${rate} messages per second`,
          );
        tokens -= 1;
        const problem = malformedMessage(data);
        if (problem !== undefined)
          return refuse(
            CLOSE_MALFORMED,
            'malformed message',
            `closed a connection that sent a malformed message: ${problem}`,
          );
        passed.add(data);
      }
    }
    return emit.call(this, event, ...args);
  } as WebSocket['emit'];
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
