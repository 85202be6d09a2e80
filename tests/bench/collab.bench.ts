/**
 * Live collaboration on loopback (issue 16, "Measured"): the sync server (src/server) in a child process of its own
 * (collabServerChild.mjs, --expose-gc), the participants in another (see below). `npm run bench -- --only=collab`.
 *
 * A stroke is what the long session draws on average (1,000,000 points over 5,000 strokes): 200 samples of every
 * field, committed to a real DrawingDocument, mirrored into Yjs by DocumentMirror and sent by a HocuspocusProvider
 * over the `ws` WebSocket.
 * - Latency: ms from a stroke's commit in A's document to its arrival in B's (a remote diff), one stroke at a time.
 * - Wire: bytes per stroke over every client's TCP socket, both directions (frames, headers, the server's
 *   "applied" answer), against the Yjs update and the samples' own bytes. Hocuspocus 3.4 also sends every update
 *   back to its sender (Document.handleUpdate broadcasts to every connection of the room): with two participants a
 *   stroke crosses the wire three times.
 * - Memory: the server's heap and ArrayBuffers per room (after forced collections), over rooms each holding a
 *   100-stroke drawing with one participant connected.
 * - Load: N participants in one room, each committing a stroke every 2 s (staggered) for a bounded time. Two of
 *   them are full clients whose documents time every other participant's strokes; the others write through their
 *   own document and mirror, but receive on a bare socket that does not decode (N full Y.Docs in one process
 *   would measure this process, not the server). Latency against N, and the server's memory with the room loaded.
 * Every participant and the server share this machine's cores: under load the figures include the clients' work.
 *
 * The measurements (collabMeasure.ts) run in a process of their own (collabClientsChild.mjs) with
 * NODE_ENV=production, as the deployed server and the built app run: Vite's module runner, which loads the benches,
 * sets NODE_ENV=development, where Yjs deep-freezes every value it stores, and a typed array cannot be frozen
 * (DocumentMirror's sample arrays): every stroke would throw.
 */
import { fork } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { SAMPLE_STRIDE } from '../../src/core/document/samples';
import type { BenchEntry, BenchOptions } from './bench';
import { percentile, round, STROKE_SAMPLES } from './collabMeasure';

type Measures = typeof import('./collabMeasure');
type Measure = 'latencyAndWire' | 'memoryPerRoom' | 'loadRun';

export function entries(options: BenchOptions): BenchEntry[] {
  const strokes = options.quick ? 40 : 200;
  const rooms = options.quick ? 10 : 50;
  const drawMs = options.quick ? 4000 : 10_000;
  const loads = options.quick ? [10] : [10, 50, 100];
  const group = 'collab';
  return [
    {
      name: `collab: stroke latency A → B, ${STROKE_SAMPLES}-sample strokes`,
      group,
      unit: 'ms',
      meta: {},
      async run() {
        const { latencies, wire } = await measureInChild('latencyAndWire', strokes);
        Object.assign(this.meta, { strokes, p95Ms: round(percentile(latencies, 0.95)) });
        wireMeta = wire;
        return latencies;
      },
    },
    {
      name: 'collab: bytes on the wire per stroke (all clients, both directions)',
      group,
      unit: 'bytes/stroke',
      meta: {},
      async run() {
        // Counted during the latency entry's strokes (the same run), when that entry ran.
        wireMeta ??= (await measureInChild('latencyAndWire', strokes)).wire;
        Object.assign(this.meta, {
          yjsUpdateBytes: wireMeta.updateBytes,
          sampleBytes: STROKE_SAMPLES * SAMPLE_STRIDE * 8,
        });
        return wireMeta.perStroke;
      },
    },
    {
      name: `collab: server memory per room, ${rooms} rooms × 100 strokes, one participant each`,
      group,
      unit: 'MB/room',
      meta: {},
      async run() {
        const result = await measureInChild('memoryPerRoom', rooms, 100);
        Object.assign(this.meta, result.meta);
        return [result.perRoomMB];
      },
    },
    ...loads.map(
      (n): BenchEntry => ({
        name: `collab: load, ${n} participants drawing in one room (a stroke each per 2 s)`,
        group,
        unit: 'ms',
        meta: {},
        async run() {
          const result = await measureInChild('loadRun', n, drawMs);
          Object.assign(this.meta, result.meta);
          return result.latencies;
        },
      }),
    ),
  ];
}

let wireMeta: { perStroke: number[]; updateBytes: number } | undefined;

/** Runs `measure` of collabMeasure.ts with `args` in a child process with NODE_ENV=production (see above). */
function measureInChild<K extends Measure>(
  measure: K,
  ...args: Parameters<Measures[K]>
): Promise<Awaited<ReturnType<Measures[K]>>> {
  const child = fork(
    fileURLToPath(new URL('collabClientsChild.mjs', import.meta.url)),
    [measure, JSON.stringify(args)],
    {
      env: { ...process.env, NODE_ENV: 'production' },
      stdio: ['ignore', 'inherit', 'inherit', 'ipc'],
    },
  );
  return new Promise((resolve, reject) => {
    child.once('message', (message: { result?: Awaited<ReturnType<Measures[K]>>; error?: string }) => {
      if (message.error !== undefined) reject(new Error(message.error));
      else resolve(message.result as Awaited<ReturnType<Measures[K]>>);
    });
    child.once('exit', (code) => reject(new Error(`the collab bench's process exited (${code}) without a result`)));
  });
}
