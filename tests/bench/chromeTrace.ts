/**
 * Chrome's own tracing (the `--trace` run of the long-session bench): names what the renderer's main thread does
 * in its long tasks when the CPU profile cannot (a task whose time is not JavaScript: a wait on the GPU process,
 * a commit, a garbage collection). The trace streams to a file; `summarizeTrace` lists, for every long task, the
 * events inside it by self time, and what the GPU process's main thread did meanwhile.
 */
import { createReadStream, createWriteStream } from 'node:fs';
import { mkdir } from 'node:fs/promises';
import { dirname } from 'node:path';
import type { CDPSession, Page } from '@playwright/test';
import { frameResolver } from './cpuProfile';

/** Task-level, JavaScript-entry, GPU-client and GPU-service events: enough to name a wait, small enough to parse. */
const CATEGORIES = [
  'toplevel',
  'devtools.timeline',
  'gpu',
  'disabled-by-default-gpu.service',
  'cc',
  'v8.execute',
  'blink.user_timing',
];

/** Starts tracing the page's browser; the returned function stops it and writes the trace (JSON) to `path`. */
export async function startTrace(cdp: CDPSession, path: string): Promise<() => Promise<void>> {
  await cdp.send('Tracing.start', {
    transferMode: 'ReturnAsStream',
    traceConfig: { recordMode: 'recordUntilFull', includedCategories: CATEGORIES },
    bufferUsageReportingInterval: 10_000,
  });
  return async () => {
    const complete = new Promise<string>((resolve) =>
      cdp.once('Tracing.tracingComplete', (e) => resolve(e.stream as string)),
    );
    await cdp.send('Tracing.end');
    const handle = await complete;
    await mkdir(dirname(path), { recursive: true });
    const out = createWriteStream(path);
    for (;;) {
      const chunk = await cdp.send('IO.read', { handle, size: 4 << 20 });
      out.write(chunk.base64Encoded ? Buffer.from(chunk.data, 'base64') : chunk.data);
      if (chunk.eof) break;
    }
    await cdp.send('IO.close', { handle });
    await new Promise<void>((resolve, reject) =>
      out.end((error?: Error | null) => (error ? reject(error) : resolve())),
    );
  };
}

interface TraceEvent {
  name: string;
  ph: string;
  pid: number;
  tid: number;
  ts: number;
  dur?: number;
  args?: { name?: string };
}

/** Streams the trace's events without holding the whole text (a long trace outgrows a JS string). */
async function* traceEvents(path: string): AsyncGenerator<TraceEvent> {
  let buffer = '';
  let started = false;
  for await (const chunk of createReadStream(path, { encoding: 'utf8', highWaterMark: 1 << 20 })) {
    buffer += chunk;
    if (!started) {
      const at = buffer.indexOf('[');
      if (at < 0) continue;
      buffer = buffer.slice(at + 1);
      started = true;
    }
    // Events are flat objects except for `args`: split on top-level braces.
    let depth = 0;
    let begin = -1;
    let inString = false;
    let consumed = 0;
    for (let i = 0; i < buffer.length; i++) {
      const c = buffer[i];
      if (inString) {
        if (c === '\\') i++;
        else if (c === '"') inString = false;
        continue;
      }
      if (c === '"') inString = true;
      else if (c === '{') {
        if (depth === 0) begin = i;
        depth++;
      } else if (c === '}') {
        depth--;
        if (depth === 0 && begin >= 0) {
          yield JSON.parse(buffer.slice(begin, i + 1)) as TraceEvent;
          consumed = i + 1;
          begin = -1;
        }
      }
    }
    buffer = buffer.slice(begin >= 0 ? begin : consumed);
  }
}

/** The long tasks (≥ `minMs`) of the renderer's main thread, each with what filled it. */
export async function summarizeTrace(path: string, minMs: number): Promise<string[]> {
  const threadNames = new Map<string, string>();
  const complete: TraceEvent[] = [];
  for await (const e of traceEvents(path)) {
    if (e.ph === 'M' && e.name === 'thread_name') threadNames.set(`${e.pid}:${e.tid}`, e.args?.name ?? '');
    else if (e.ph === 'X' && e.dur !== undefined) complete.push(e);
  }
  const threadOf = (e: TraceEvent) => threadNames.get(`${e.pid}:${e.tid}`) ?? '';
  const onMain = complete.filter((e) => threadOf(e) === 'CrRendererMain');
  const onGpu = complete.filter((e) => threadOf(e) === 'CrGpuMain');
  const tasks = onMain.filter((e) => e.name.endsWith('RunTask') && e.dur! >= minMs * 1000);
  const lines = [`${tasks.length} main-thread tasks ≥ ${minMs} ms (${complete.length} complete events)`];
  const t0 = Math.min(...tasks.map((t) => t.ts));
  for (const task of tasks.sort((a, b) => b.dur! - a.dur!).slice(0, 12)) {
    const end = task.ts + task.dur!;
    const inside = onMain.filter((e) => e !== task && e.ts >= task.ts && e.ts + e.dur! <= end);
    lines.push(
      `task at +${((task.ts - t0) / 1000).toFixed(0)} ms: ${(task.dur! / 1000).toFixed(0)} ms; self: ${topBySelf(inside, task).join(', ')}`,
    );
    const gpu = onGpu.filter((e) => e.ts < end && e.ts + e.dur! > task.ts);
    lines.push(`  GPU main meanwhile: ${topBySelf(gpu, null).join(', ')}`);
  }
  return lines;
}

/** The heaviest event names by self time (their duration minus their children's), in ms. */
function topBySelf(events: TraceEvent[], root: TraceEvent | null): string[] {
  const sorted = [...events].sort((a, b) => a.ts - b.ts || b.dur! - a.dur!);
  const self = new Map<string, number>();
  const stack: { e: TraceEvent; children: number }[] = [];
  const close = (until: number) => {
    while (stack.length > 0 && stack[stack.length - 1].e.ts + stack[stack.length - 1].e.dur! <= until) {
      const { e, children } = stack.pop()!;
      self.set(e.name, (self.get(e.name) ?? 0) + e.dur! - children);
      if (stack.length > 0) stack[stack.length - 1].children += e.dur!;
    }
  };
  let covered = 0;
  for (const e of sorted) {
    close(e.ts);
    if (stack.length === 0) covered += e.dur!;
    stack.push({ e, children: 0 });
  }
  close(Number.POSITIVE_INFINITY);
  if (root) self.set('(task itself)', root.dur! - covered);
  return [...self.entries()]
    .sort((a, b) => b[1] - a[1])
    .slice(0, 8)
    .map(([name, us]) => `${name} ${(us / 1000).toFixed(0)}`);
}

/** WebGL calls that may wait for the GPU process (a round trip, a full command buffer), timed by the probe. */
export const SLOW_GL_CALLS = [
  'getProgramParameter',
  'getShaderParameter',
  'getUniformLocation',
  'getAttribLocation',
  'getActiveUniform',
  'getActiveAttrib',
  'getUniformBlockIndex',
  'getProgramInfoLog',
  'getShaderInfoLog',
  'getError',
  'checkFramebufferStatus',
  'readPixels',
  'getSyncParameter',
  'clientWaitSync',
  'fenceSync',
  'finish',
  'flush',
  'texImage2D',
  'texSubImage2D',
  'texStorage2D',
  'bufferData',
  'bufferSubData',
  'uniform4fv',
  'drawArrays',
  'drawElements',
  'linkProgram',
  'compileShader',
  'useProgram',
];

/**
 * An init script (self-contained: Playwright sends its source) that times the page's WebGL calls listed in
 * `calls` and keeps the stack of each one over 30 ms in `window.__d2vSlowGl`: which of our calls wait, and why.
 */
export function installSlowGlProbe(calls: string[]): void {
  const slow: { name: string; ms: number; at: number; stack: string }[] = [];
  (window as unknown as { __d2vSlowGl: typeof slow }).__d2vSlowGl = slow;
  const proto = WebGL2RenderingContext.prototype as unknown as Record<string, (...args: unknown[]) => unknown>;
  for (const name of calls) {
    const original = proto[name];
    if (typeof original !== 'function') continue;
    proto[name] = function (this: unknown, ...args: unknown[]) {
      const t0 = performance.now();
      const result = original.apply(this, args);
      const ms = performance.now() - t0;
      if (ms > 30) {
        // A ring of the latest calls: a long run's load must not crowd out its open and restore.
        if (slow.length >= 2000) slow.shift();
        slow.push({ name, ms, at: t0, stack: new Error().stack ?? '' });
      }
      return result;
    };
  }
}

interface SlowCall {
  name: string;
  ms: number;
  at: number;
  stack: string;
}

async function probedCalls(page: Page): Promise<SlowCall[] | undefined> {
  return page.evaluate(() => (window as unknown as { __d2vSlowGl?: SlowCall[] }).__d2vSlowGl);
}

/** The probe's slow calls since the page loaded, longest first, each with its app frames (source-mapped). */
export async function slowGlCalls(page: Page, buildDir: string): Promise<string[]> {
  const slow = await probedCalls(page);
  if (!slow) return ['no WebGL probe in this page'];
  const kept = slow.length < 2000 ? '' : ' (the latest 2,000 kept)';
  return [`${slow.length} WebGL calls over 30 ms${kept}`, ...describeCalls(slow, buildDir, 15)];
}

/** The probe's slow calls that started in [t0, t1] (page clock), longest first. */
export async function slowGlCallsWithin(page: Page, buildDir: string, t0: number, t1: number): Promise<string[]> {
  const slow = await probedCalls(page);
  if (!slow) return ['no WebGL probe in this page'];
  return describeCalls(
    slow.filter((c) => c.at >= t0 && c.at < t1),
    buildDir,
    8,
  );
}

function describeCalls(slow: SlowCall[], buildDir: string, max: number): string[] {
  const resolve = frameResolver(buildDir);
  const lines: string[] = [];
  for (const call of [...slow].sort((a, b) => b.ms - a.ms).slice(0, max)) {
    const frames: string[] = [];
    for (const m of call.stack.matchAll(/at (?:(\S+) )?\(?(https?:\/\/[^)\s]+):(\d+):(\d+)\)?/g)) {
      const named = resolve({ functionName: m[1] ?? '', url: m[2], lineNumber: +m[3] - 1, columnNumber: +m[4] - 1 });
      frames.push(named.fn);
      if (frames.length >= 6) break;
    }
    lines.push(`${call.name} ${call.ms.toFixed(0)} ms at ${(call.at / 1000).toFixed(1)} s: ${frames.join(' ← ')}`);
  }
  return lines;
}
