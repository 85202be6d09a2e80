/**
 * The collab bench's measurements (see collab.bench.ts), run by collabClientsChild.mjs in a process where
 * NODE_ENV=production; the server runs in another (collabServerChild.mjs).
 */
import { type ChildProcess, fork } from 'node:child_process';
import { mkdtemp, readdir, rm } from 'node:fs/promises';
import { connect, type createConnection, type NetConnectOpts, type Socket } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { HocuspocusProvider, HocuspocusProviderWebsocket } from '@hocuspocus/provider';
import * as decoding from 'lib0/decoding';
import WebSocket from 'ws';
import * as Y from 'yjs';
import { createRandom } from '../../src/core/math/random';
import { makePeer, type Peer } from '../core/collab/peers';
import { makeSamples, strokeInput } from '../core/document/fixtures';
import { authMessage, MESSAGE, updateMessage } from '../server/harness';

/** Samples per stroke: the long session's mean (src/core/corpus/longSession.ts). */
export const STROKE_SAMPLES = 200;
const STROKE_INTERVAL_MS = 2000;
/** Nothing here waits longer for an answer; a slower server fails the entry instead of hanging the bench. */
const CAP_MS = 60_000;

interface ServerChild {
  readonly url: string;
  readonly httpUrl: string;
  readonly dataDir: string;
  /** The server process's memory after two forced collections. */
  memory(): Promise<NodeJS.MemoryUsage>;
  /** The server process's CPU time so far (process.cpuUsage). */
  cpu(): Promise<NodeJS.CpuUsage>;
  stop(): Promise<void>;
}

interface Room {
  readonly roomId: string;
  readonly editToken: string;
}

/** A full participant: document, mirror, Y.Doc, provider, and the TCP sockets under its WebSocket. */
interface FullClient {
  readonly peer: Peer;
  readonly provider: HocuspocusProvider;
  readonly sockets: Socket[];
  destroy(): void;
}

/** `count` strokes from A to B, one at a time: each one's latency, and the bytes on the wire it took. */
export async function latencyAndWire(count: number): Promise<{
  latencies: number[];
  wire: { perStroke: number[]; updateBytes: number };
}> {
  const server = await startServer();
  const clients: FullClient[] = [];
  try {
    const room = await createRoom(server);
    const a = await joinFull(server, room, makePeer('a', 1), clients);
    const b = await joinFull(server, room, makePeer('b', 2), clients, a.peer);
    const layer = a.peer.doc.getLayers()[0].id;
    let arrived: ((time: number) => void) | undefined;
    b.peer.doc.subscribe((diff, source) => {
      if (source === 'remote' && Object.values(diff.added).some((r) => r.typeName === 'stroke'))
        arrived?.(performance.now());
    });
    let updateBytes = 0;
    a.peer.ydoc.on('update', (update: Uint8Array) => {
      updateBytes = update.length;
    });
    const wireBytes = () => [...a.sockets, ...b.sockets].reduce((sum, s) => sum + s.bytesRead + s.bytesWritten, 0);
    const latencies: number[] = [];
    const perStroke: number[] = [];
    const random = createRandom(16);
    for (let i = 0; i < count; i++) {
      const stroke = strokeInput(layer, { samples: makeSamples(STROKE_SAMPLES, random) });
      const before = wireBytes();
      const arrival = new Promise<number>((resolve) => {
        arrived = resolve;
      });
      const t0 = performance.now();
      a.peer.doc.apply({ type: 'addStroke', stroke });
      latencies.push((await withCap(arrival, 'B to receive a stroke')) - t0);
      // The server's "applied" answer to A closes the stroke's traffic.
      await until(() => !a.provider.hasUnsyncedChanges, 'the server to acknowledge the stroke');
      perStroke.push(wireBytes() - before);
    }
    return { latencies, wire: { perStroke, updateBytes } };
  } finally {
    for (const client of clients) client.destroy();
    await server.stop();
  }
}

/** The server's memory growth per room with `roomCount` rooms of `strokesPerRoom` strokes, one participant each. */
export async function memoryPerRoom(
  roomCount: number,
  strokesPerRoom: number,
): Promise<{ perRoomMB: number; meta: Record<string, number> }> {
  const server = await startServer();
  const sockets: WebSocket[] = [];
  try {
    // One drawing, sent to every room: each room decodes and keeps its own copy.
    const author = makePeer('author', 7);
    author.mirror.join();
    const layer = author.doc.getLayers()[0].id;
    const random = createRandom(100);
    for (let i = 0; i < strokesPerRoom; i++)
      author.doc.apply({
        type: 'addStroke',
        stroke: strokeInput(layer, { samples: makeSamples(STROKE_SAMPLES, random) }),
      });
    const state = Y.encodeStateAsUpdate(author.ydoc);
    const created: Room[] = [];
    for (let i = 0; i < roomCount; i++) created.push(await createRoom(server));
    const before = await server.memory();
    for (const room of created) {
      const socket = await rawParticipant(server, room);
      sockets.push(socket.ws);
      socket.ws.send(updateMessage(room.roomId, state));
      await withCap(socket.applied(), 'the server to apply a room’s drawing');
    }
    // Stored (Hocuspocus's debounce), so that no write's copy of a state is counted.
    const statesDir = join(server.dataDir, 'rooms');
    await until(
      async () => (await readdir(statesDir)).filter((name) => name.endsWith('.ydoc')).length === roomCount,
      'every room to be stored',
      200,
    );
    const after = await server.memory();
    const retained = after.heapUsed + after.external - (before.heapUsed + before.external);
    return {
      perRoomMB: retained / roomCount / 1e6,
      meta: {
        rooms: roomCount,
        strokesPerRoom,
        stateBytes: state.length,
        heapMBPerRoom: round((after.heapUsed - before.heapUsed) / roomCount / 1e6),
        arrayBufferMBPerRoom: round((after.arrayBuffers - before.arrayBuffers) / roomCount / 1e6),
        rssMBPerRoom: round((after.rss - before.rss) / roomCount / 1e6),
        serverRssMB: round(after.rss / 1e6),
      },
    };
  } finally {
    for (const ws of sockets) ws.terminate();
    await server.stop();
  }
}

/** `n` participants drawing at once for `drawMs`: every stroke's latency at the two observers, the server's memory. */
export async function loadRun(
  n: number,
  drawMs: number,
): Promise<{ latencies: number[]; meta: Record<string, number> }> {
  const server = await startServer();
  const clients: FullClient[] = [];
  const sockets: WebSocket[] = [];
  const timers: NodeJS.Timeout[] = [];
  try {
    const room = await createRoom(server);
    const before = await server.memory();
    const commits = new Map<string, number>();
    const latencies: number[] = [];
    const observe = (client: FullClient) =>
      client.peer.doc.subscribe((diff, source) => {
        if (source !== 'remote') return;
        const now = performance.now();
        for (const [id, record] of Object.entries(diff.added)) {
          const committed = commits.get(id);
          if (record.typeName === 'stroke' && committed !== undefined) latencies.push(now - committed);
        }
      });
    const host = await joinFull(server, room, makePeer('p0', 1), clients);
    const second = await joinFull(server, room, makePeer('p1', 2), clients, host.peer);
    observe(host);
    observe(second);
    const writers: Peer[] = [host.peer, second.peer];
    for (let i = 2; i < n; i++) {
      // The room's state (its layer) comes from the host; then only this participant's own strokes go in.
      const peer = makePeer(`p${i}`, i + 1);
      Y.applyUpdate(peer.ydoc, Y.encodeStateAsUpdate(host.peer.ydoc));
      peer.mirror.join();
      const socket = await rawParticipant(server, room);
      sockets.push(socket.ws);
      peer.ydoc.on('update', (update: Uint8Array) => socket.ws.send(updateMessage(room.roomId, update)));
      writers.push(peer);
    }
    const layer = host.peer.doc.getLayers()[0].id;
    const perWriter = Math.max(1, Math.floor(drawMs / STROKE_INTERVAL_MS));
    // Prepared before the clock starts: generating samples is the hand's work, not the system's.
    const random = createRandom(n);
    const prepared = writers.map(() =>
      Array.from({ length: perWriter }, () => strokeInput(layer, { samples: makeSamples(STROKE_SAMPLES, random) })),
    );
    // Where the time goes while they draw: the server's process and this one (every participant).
    const serverCpu = await server.cpu();
    const clientsCpu = process.cpuUsage();
    const start = performance.now();
    writers.forEach((peer, w) => {
      const offset = (w * STROKE_INTERVAL_MS) / writers.length;
      prepared[w].forEach((stroke, k) => {
        timers.push(
          setTimeout(
            () => {
              const t0 = performance.now();
              const id = Object.keys(peer.doc.apply({ type: 'addStroke', stroke }).added)[0];
              commits.set(id, t0);
            },
            offset + k * STROKE_INTERVAL_MS,
          ),
        );
      });
    });
    const total = writers.length * perWriter;
    // Each observer receives every stroke but its own.
    const expected = 2 * (total - perWriter);
    await until(() => latencies.length >= expected, `the observers to receive all ${total} strokes`, 50);
    const wallMs = performance.now() - start;
    const cpuPercent = (from: NodeJS.CpuUsage, to: NodeJS.CpuUsage) =>
      round((((to.user - from.user + to.system - from.system) / 1000) * 100) / wallMs);
    const serverCpuPercent = cpuPercent(serverCpu, await server.cpu());
    const clientsCpuPercent = cpuPercent(clientsCpu, process.cpuUsage());
    const after = await server.memory();
    return {
      latencies,
      meta: {
        participants: n,
        strokes: total,
        p95Ms: round(percentile(latencies, 0.95)),
        seconds: round(wallMs / 1000),
        serverCpuPercent,
        clientsCpuPercent,
        serverMemoryMB: round((after.heapUsed + after.external) / 1e6),
        serverMemoryGrowthMB: round((after.heapUsed + after.external - before.heapUsed - before.external) / 1e6),
        serverRssMB: round(after.rss / 1e6),
      },
    };
  } finally {
    for (const timer of timers) clearTimeout(timer);
    for (const client of clients) client.destroy();
    for (const ws of sockets) ws.terminate();
    await server.stop();
  }
}

async function startServer(): Promise<ServerChild> {
  const dataDir = await mkdtemp(join(tmpdir(), 'd2v-collab-bench-'));
  const child: ChildProcess = fork(fileURLToPath(new URL('collabServerChild.mjs', import.meta.url)), [dataDir], {
    execArgv: ['--expose-gc'],
    env: { ...process.env, NODE_ENV: 'production' },
    stdio: ['ignore', 'inherit', 'inherit', 'ipc'],
  });
  const next = <T>(type: string): Promise<T> =>
    withCap(
      new Promise<T>((resolve, reject) => {
        const onMessage = (message: { type: string }) => {
          if (message.type !== type) return;
          child.off('message', onMessage);
          child.off('exit', onExit);
          resolve(message as T);
        };
        const onExit = (code: number | null) => reject(new Error(`the server process exited (${code})`));
        child.on('message', onMessage);
        child.once('exit', onExit);
      }),
      `the server's ${type} message`,
    );
  const ready = await next<{ url: string; httpUrl: string }>('ready');
  return {
    url: ready.url,
    httpUrl: ready.httpUrl,
    dataDir,
    async memory() {
      const answer = next<{ usage: NodeJS.MemoryUsage }>('memory');
      child.send({ type: 'memory' });
      return (await answer).usage;
    },
    async cpu() {
      const answer = next<{ usage: NodeJS.CpuUsage }>('cpu');
      child.send({ type: 'cpu' });
      return (await answer).usage;
    },
    async stop() {
      const exited = new Promise((resolve) => child.once('exit', resolve));
      if (child.exitCode === null) child.send({ type: 'stop' });
      await withCap(exited, 'the server process to stop');
      await rm(dataDir, { recursive: true, force: true });
    },
  };
}

async function createRoom(server: ServerChild): Promise<Room> {
  const response = await fetch(`${server.httpUrl}/rooms`, { method: 'POST' });
  if (response.status !== 201) throw new Error(`POST /rooms answered ${response.status}`);
  return (await response.json()) as Room;
}

/**
 * `peer` joined to `room` as the app joins: the first one's document becomes the room's; the others wait for the
 * room's state (as long as `host`'s records) before their mirror joins.
 */
async function joinFull(
  server: ServerChild,
  room: Room,
  peer: Peer,
  clients: FullClient[],
  host?: Peer,
): Promise<FullClient> {
  const sockets: Socket[] = [];
  const websocket = new HocuspocusProviderWebsocket({ url: server.url, WebSocketPolyfill: countingWebSocket(sockets) });
  const provider = new HocuspocusProvider({
    websocketProvider: websocket,
    name: room.roomId,
    token: room.editToken,
    document: peer.ydoc,
  });
  provider.attach();
  const client: FullClient = {
    peer,
    provider,
    sockets,
    destroy: () => {
      provider.destroy();
      websocket.destroy();
      peer.mirror.dispose();
    },
  };
  clients.push(client);
  await until(() => provider.isSynced, 'a participant to sync');
  if (host) {
    const size = host.ydoc.getMap('records').size;
    await until(() => peer.ydoc.getMap('records').size === size, 'the room’s state');
  }
  peer.mirror.join();
  return client;
}

/** The `ws` WebSocket, keeping the TCP sockets it opens in `sockets` (their byte counts are the wire's). */
function countingWebSocket(sockets: Socket[]): new (address: string, protocols?: string | string[]) => WebSocket {
  const open = ((options: NetConnectOpts) => {
    const socket = connect(options);
    sockets.push(socket);
    return socket;
  }) as typeof createConnection;
  return class extends WebSocket {
    constructor(address: string, protocols?: string | string[]) {
      super(address, protocols, { createConnection: open });
    }
  };
}

/** A bare socket authenticated to `room`: it sends what it is given and counts the server's "applied" answers. */
async function rawParticipant(server: ServerChild, room: Room): Promise<{ ws: WebSocket; applied(): Promise<void> }> {
  const ws = new WebSocket(server.url);
  let authenticated = false;
  let waiting: (() => void) | undefined;
  ws.on('message', (data: Buffer) => {
    const decoder = decoding.createDecoder(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    decoding.readVarString(decoder);
    const type = decoding.readVarUint(decoder);
    if (type === MESSAGE.auth) authenticated = true;
    else if (type === MESSAGE.syncStatus) waiting?.();
  });
  await withCap(
    new Promise<void>((resolve, reject) => {
      ws.once('open', () => resolve());
      ws.once('error', reject);
    }),
    'a socket to open',
  );
  ws.send(authMessage(room.roomId, room.editToken));
  await until(() => authenticated, 'a participant to authenticate');
  return {
    ws,
    applied: () =>
      new Promise<void>((resolve) => {
        waiting = resolve;
      }),
  };
}

/** Polls `condition` every `everyMs` (never in a timed path: latencies come from events). */
async function until(condition: () => boolean | Promise<boolean>, what: string, everyMs = 1): Promise<void> {
  const start = performance.now();
  while (!(await condition())) {
    if (performance.now() - start > CAP_MS) throw new Error(`collab bench: gave up waiting for ${what}`);
    await new Promise((resolve) => setTimeout(resolve, everyMs));
  }
}

function withCap<T>(promise: Promise<T>, what: string): Promise<T> {
  let timer: NodeJS.Timeout | undefined;
  const cap = new Promise<never>((_, reject) => {
    timer = setTimeout(() => reject(new Error(`collab bench: gave up waiting for ${what}`)), CAP_MS);
  });
  return Promise.race([promise, cap]).finally(() => clearTimeout(timer));
}

export function percentile(samples: readonly number[], q: number): number {
  const sorted = [...samples].sort((a, b) => a - b);
  return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
}

export function round(x: number): number {
  return Math.round(x * 100) / 100;
}
