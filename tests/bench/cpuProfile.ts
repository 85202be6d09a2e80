/**
 * Reads a Chrome DevTools CPU profile of the main thread (the `--profile` run of the browser
 * bench): finds the long busy stretches and says which functions they spent their time in,
 * mapping the minified build back to source names through the build's source maps.
 */
import { existsSync, readFileSync } from 'node:fs';
import { SourceMap, type SourceMapPayload } from 'node:module';
import { join } from 'node:path';

/** The part of the DevTools protocol's Profiler.Profile used here. */
export interface CpuProfile {
  nodes: {
    id: number;
    callFrame: { functionName: string; url: string; lineNumber: number; columnNumber: number };
    children?: number[];
  }[];
  startTime: number;
  samples: number[];
  /** Microseconds between consecutive samples. */
  timeDeltas: number[];
}

export interface ProfileSummary {
  /**
   * Busy stretches of ≥ 50 ms (consecutive non-idle samples), each with its heaviest functions: by
   * nearest app frame (`top`) and by self time (`selfTop`: builtins and WebGL calls by name).
   */
  stretches: {
    startMs: number;
    durationMs: number;
    top: { fn: string; ms: number }[];
    selfTop: { fn: string; ms: number }[];
  }[];
  /** Over the whole load: self time per function (leaf frames, builtins and GC included). */
  selfTop: { fn: string; ms: number }[];
  /** Over the whole load: time per nearest app frame (src/…) on the stack. */
  appTop: { fn: string; ms: number }[];
  lines: string[];
}

const IDLE = '(idle)';

export function summarizeProfile(profile: CpuProfile, buildDir: string): ProfileSummary {
  const resolveFrame = frameResolver(buildDir);
  const byId = new Map(profile.nodes.map((n) => [n.id, n]));
  const parent = new Map<number, number>();
  for (const n of profile.nodes) for (const c of n.children ?? []) parent.set(c, n.id);
  const label = new Map<number, { fn: string; app: boolean }>();
  for (const n of profile.nodes) label.set(n.id, resolveFrame(n.callFrame));
  /** The nearest app frame (our src/) from the leaf up, else the leaf itself. */
  const appFrame = new Map<number, string>();
  const appOf = (id: number): string => {
    let found = appFrame.get(id);
    if (found === undefined) {
      for (let cur: number | undefined = id; cur !== undefined; cur = parent.get(cur)) {
        if (label.get(cur)!.app) {
          found = label.get(cur)!.fn;
          break;
        }
      }
      found ??= label.get(id)!.fn;
      appFrame.set(id, found);
    }
    return found;
  };

  const self = new Map<string, number>();
  const app = new Map<string, number>();
  const stretches: ProfileSummary['stretches'] = [];
  let t = 0;
  let stretch: { start: number; end: number; app: Map<string, number>; self: Map<string, number> } | null = null;
  const closeStretch = () => {
    if (stretch && stretch.end - stretch.start >= 50) {
      stretches.push({
        startMs: round1(stretch.start),
        durationMs: round1(stretch.end - stretch.start),
        top: top(stretch.app, 4),
        selfTop: top(stretch.self, 4),
      });
    }
    stretch = null;
  };
  for (let i = 0; i < profile.samples.length; i++) {
    const id = profile.samples[i];
    // Sample i covers the time until the next sample.
    const ms = (profile.timeDeltas[i + 1] ?? 0) / 1000;
    t += (profile.timeDeltas[i] ?? 0) / 1000;
    const fn = label.get(id)!.fn;
    if (byId.get(id)!.callFrame.functionName === IDLE) {
      closeStretch();
      continue;
    }
    add(self, fn, ms);
    const owner = appOf(id);
    add(app, owner, ms);
    stretch ??= { start: t, end: t, app: new Map(), self: new Map() };
    stretch.end = t + ms;
    add(stretch.app, owner, ms);
    add(stretch.self, fn, ms);
  }
  closeStretch();

  const selfTop = top(self, 10);
  const appTop = top(app, 10);
  const list = (items: { fn: string; ms: number }[]) => items.map((x) => `${x.fn} ${x.ms} ms`).join(', ');
  const lines = [
    `main thread, busy stretches ≥ 50 ms (profiler time, the profiler slows code down):`,
    ...stretches.map((s) => `  ${s.durationMs} ms at ${s.startMs} ms: ${list(s.top)}; self: ${list(s.selfTop)}`),
    `main thread, by nearest app function: ${list(appTop)}`,
    `main thread, self time: ${list(selfTop)}`,
  ];
  return { stretches, selfTop, appTop, lines };
}

/** Names a profile frame: minified build frames through the source map, `app` when it is our src/. */
export function frameResolver(buildDir: string) {
  const maps = new Map<string, SourceMap | null>();
  const mapFor = (url: string) => {
    if (!maps.has(url)) {
      const file = join(buildDir, new URL(url).pathname) + '.map';
      maps.set(
        url,
        existsSync(file) ? new SourceMap(JSON.parse(readFileSync(file, 'utf8')) as SourceMapPayload) : null,
      );
    }
    return maps.get(url)!;
  };
  return (frame: CpuProfile['nodes'][number]['callFrame']): { fn: string; app: boolean } => {
    const builtin = frame.functionName || '(anonymous)';
    if (!frame.url.startsWith('http')) return { fn: builtin, app: false };
    const map = mapFor(frame.url);
    const entry = map?.findEntry(frame.lineNumber, frame.columnNumber) as
      | { originalSource?: string; originalLine?: number; name?: string }
      | undefined;
    if (!map || !entry?.originalSource) return { fn: `${builtin} (${new URL(frame.url).pathname})`, app: false };
    const source = entry.originalSource.replace(/^.*?(?=src\/|node_modules\/)/, '').replace(/^node_modules\//, '');
    const sourceIndex = map.payload.sources.indexOf(entry.originalSource);
    const lineText = map.payload.sourcesContent?.[sourceIndex]?.split('\n')[entry.originalLine!] ?? '';
    const name = entry.name ?? nameOnLine(lineText) ?? builtin;
    return { fn: `${name} (${source}:${entry.originalLine! + 1})`, app: source.startsWith('src/') };
  };
}

/** The function or method declared on a source line, if the line declares one. */
function nameOnLine(line: string): string | undefined {
  const m =
    /function\s*\*?\s*([A-Za-z_$][\w$]*)/.exec(line) ??
    /^\s*(?:static\s+|async\s+|get\s+|set\s+|private\s+|public\s+)*([A-Za-z_$][\w$]*)\s*\(/.exec(line) ??
    /([A-Za-z_$][\w$]*)\s*[=:]\s*(?:async\s*)?(?:function|\([^)]*\)\s*=>|[A-Za-z_$][\w$]*\s*=>)/.exec(line);
  return m?.[1];
}

function add(map: Map<string, number>, key: string, ms: number): void {
  map.set(key, (map.get(key) ?? 0) + ms);
}

function top(map: Map<string, number>, n: number): { fn: string; ms: number }[] {
  return [...map]
    .sort((a, b) => b[1] - a[1])
    .slice(0, n)
    .map(([fn, ms]) => ({ fn, ms: round1(ms) }));
}

function round1(x: number): number {
  return Math.round(x * 10) / 10;
}
