/**
 * Browser bench: how long the main thread blocks while the real app loads a 1M-triangle GLB
 * (download, glTF parse, checks and BVH build in the surface worker) with rendering paused.
 *
 * The app is a production build (`vite build` into a temp directory) served by `vite preview`;
 * the GLB is written next to the build, so the preview server streams it like any static asset
 * (same origin, real Content-Length). Each repetition opens a fresh page in a new context, waits
 * for the start-up load, pauses rendering, then types the model URL into the URL field and
 * records every `longtask` entry until the load has finished.
 */
import { existsSync } from 'node:fs';
import { mkdir, mkdtemp, rm, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { type Browser, chromium, type Page } from '@playwright/test';
import { build, preview } from 'vite';
import { buildGlb } from '../helpers/glb';
import { type BenchEntry, type BenchOptions, BenchSkip, median, once } from './bench';
import { type CpuProfile, summarizeProfile } from './cpuProfile';
import { rockFixture } from './fixtures';

const MODEL_PATH = 'bench/rock-1m.glb';
const LAUNCH_ARGS = [
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-background-networking',
  '--no-first-run',
];

/** What one load looked like from inside the page (times in ms, relative to the URL form's submit). */
interface LoadRun {
  wallMs: number;
  triangleCount: number;
  longTasks: { startMs: number; durationMs: number; stage: string }[];
  /** When each stage shown by the progress bar began, in order ('loaded' ends the list). */
  stages: { label: string; startMs: number }[];
}

export function entries(options: BenchOptions): BenchEntry[] {
  const repetitions = options.quick ? 1 : 3;
  const meta: Record<string, unknown> = { server: 'vite preview (production build)', repetitions };
  const wallMeta: Record<string, unknown> = {};
  const runs = once(async () => {
    const measured = await measureLoads(repetitions, meta, options);
    // Median ms per progress stage; 'Checking and building BVH' is mostly the surface worker.
    wallMeta.stages = Object.entries(stageMedians(measured))
      .map(([label, ms]) => `${label} ${Math.round(ms)}`)
      .join(' · ');
    return measured;
  });
  const metric = (pick: (r: LoadRun) => number) => async () => (await runs()).map(pick);
  const longest = (r: LoadRun) => Math.max(0, ...r.longTasks.map((t) => t.durationMs));
  return [
    { name: 'browser: load 1M GLB, longest main-thread task', unit: 'ms', meta, run: metric(longest) },
    {
      name: 'browser: load 1M GLB, total long-task time',
      unit: 'ms',
      meta: {},
      run: metric((r) => r.longTasks.reduce((sum, t) => sum + t.durationMs, 0)),
    },
    {
      name: 'browser: load 1M GLB, long tasks (≥50 ms)',
      unit: 'count',
      meta: {},
      run: metric((r) => r.longTasks.length),
    },
    { name: 'browser: load 1M GLB, wall time', unit: 'ms', meta: wallMeta, run: metric((r) => r.wallMs) },
  ];
}

async function measureLoads(
  repetitions: number,
  meta: Record<string, unknown>,
  options: BenchOptions,
): Promise<LoadRun[]> {
  const executablePath =
    process.env.CHROMIUM_PATH ?? (existsSync('/usr/bin/chromium') ? '/usr/bin/chromium' : undefined);
  if (!executablePath && !existsSync(chromium.executablePath())) {
    throw new BenchSkip(
      'no Chromium (set CHROMIUM_PATH, install /usr/bin/chromium or run `npx playwright install chromium`)',
    );
  }
  const root = process.cwd();
  const outDir = await mkdtemp(join(tmpdir(), 'draw2vector-bench-'));
  let browser: Browser | null = null;
  let server: Awaited<ReturnType<typeof preview>> | null = null;
  try {
    try {
      browser = await chromium.launch({ executablePath, args: LAUNCH_ARGS });
    } catch (error) {
      throw new BenchSkip(`Chromium did not start: ${(error as Error).message.split('\n')[0]}`);
    }
    meta.chromium = browser.version();

    options.log(`vite build → ${outDir}`);
    try {
      await build({ root, logLevel: 'error', build: { outDir, emptyOutDir: true } });
    } catch (error) {
      throw new BenchSkip(`vite build failed: ${(error as Error).message.split('\n')[0]}`);
    }

    const fixture = rockFixture(1_000_000, options.log);
    const rock = await fixture.mesh();
    const glb = buildGlb([{ positions: rock.positions, index: rock.index, normals: rock.normals, uvs: rock.uvs }]);
    await mkdir(resolve(outDir, 'bench'), { recursive: true });
    await writeFile(resolve(outDir, MODEL_PATH), new Uint8Array(glb));
    meta.triangles = fixture.triangles;
    meta.glbMiB = Math.round((glb.byteLength / 1024 ** 2) * 10) / 10;

    // The config's preview port (4173) unless it is taken, e.g. by a preview someone else runs.
    server = await preview({ root, logLevel: 'error', build: { outDir }, preview: { strictPort: false } });
    const base = server.resolvedUrls?.local[0];
    if (!base) throw new Error('vite preview did not report its URL');
    options.log(`serving ${base} (GLB ${meta.glbMiB} MiB at /${MODEL_PATH})`);

    const runs: LoadRun[] = [];
    for (let i = 0; i < repetitions; i++) {
      const run = await loadOnce(browser, base, null);
      options.log(`run ${i + 1}/${repetitions}: ${describeRun(run)}`);
      runs.push(run);
    }
    meta.runs = runs;

    if (options.profile) {
      const profiled: { profile?: CpuProfile } = {};
      const run = await loadOnce(browser, base, profiled);
      options.log(`profiled run (not counted): ${describeRun(run)}`);
      const summary = summarizeProfile(profiled.profile!, outDir);
      const { lines, ...details } = summary;
      meta.profile = details;
      for (const line of lines) options.log(line);
    }
    return runs;
  } finally {
    await browser?.close();
    await server?.close();
    await rm(outDir, { recursive: true, force: true });
  }
}

async function loadOnce(browser: Browser, base: string, profiled: { profile?: CpuProfile } | null): Promise<LoadRun> {
  const context = await browser.newContext({ viewport: { width: 900, height: 640 } });
  try {
    const page = await context.newPage();
    const errors: string[] = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(base);
    await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 180_000 });
    await page.evaluate(() => window.draw2vector!.setRenderingPaused(true));
    await page.waitForTimeout(1_000); // let the start-up frame and its stragglers finish

    const before = await page.evaluate(installProbe);
    const cdp = profiled ? await page.context().newCDPSession(page) : null;
    if (cdp) {
      await cdp.send('Profiler.enable');
      await cdp.send('Profiler.setSamplingInterval', { interval: 250 });
      await cdp.send('Profiler.start');
    }
    await page.fill('[data-testid=url-input]', new URL(MODEL_PATH, base).href);
    await page.click('[data-testid=url-load]');
    await page.waitForFunction(
      (n) => {
        const s = window.draw2vector!.state();
        return !s.loading && (s.loadCount > n || s.messages.some((m) => m.level === 'error'));
      },
      before,
      { timeout: 300_000, polling: 250 },
    );
    await page.waitForTimeout(500); // long-task entries are delivered after their task
    if (cdp) profiled!.profile = (await cdp.send('Profiler.stop')).profile as CpuProfile;
    return await readProbe(page, before, errors);
  } finally {
    await context.close();
  }
}

/**
 * Runs in the page: records long tasks, the submit of the URL form, every change of the progress
 * label and the moment loadCount grows. Returns loadCount before the load. Self-contained, as
 * Playwright sends its source text.
 */
function installProbe(): number {
  const handle = window.draw2vector!;
  const before = handle.state().loadCount;
  const probe = {
    submit: 0,
    loaded: 0,
    tasks: [] as { start: number; duration: number }[],
    labels: [] as { t: number; label: string }[],
  };
  (window as unknown as { __benchProbe: typeof probe }).__benchProbe = probe;
  new PerformanceObserver((list) => {
    for (const e of list.getEntries()) probe.tasks.push({ start: e.startTime, duration: e.duration });
  }).observe({ type: 'longtask', buffered: false });
  const form = document.querySelector('[data-testid=url-form]')!;
  form.addEventListener('submit', () => (probe.submit = performance.now()), { capture: true });
  const label = document.querySelector('[data-testid=progress] .progress-label');
  let last = '';
  new MutationObserver(() => {
    const now = performance.now();
    const text = (label?.textContent ?? '').replace(/\s*\d+%$/, '');
    if (probe.submit && text && text !== last) {
      last = text;
      probe.labels.push({ t: now, label: text });
    }
    if (!probe.loaded && handle.state().loadCount > before) probe.loaded = now;
  }).observe(document.body, { subtree: true, childList: true, characterData: true, attributes: true });
  return before;
}

async function readProbe(page: Page, before: number, errors: string[]): Promise<LoadRun> {
  const { probe, state } = await page.evaluate(() => ({
    probe: (
      window as unknown as {
        __benchProbe: {
          submit: number;
          loaded: number;
          tasks: { start: number; duration: number }[];
          labels: { t: number; label: string }[];
        };
      }
    ).__benchProbe,
    state: window.draw2vector!.state(),
  }));
  if (state.loadCount <= before || !probe.loaded) {
    const shown = state.messages.filter((m) => m.level === 'error').map((m) => m.text);
    throw new Error(`the 1M model did not load: ${[...shown, ...errors].join(' | ') || 'no message'}`);
  }
  const triangleCount = state.model?.triangleCount ?? 0;
  if (Math.abs(triangleCount - 1_000_000) > 50_000)
    throw new Error(`loaded ${triangleCount} triangles, expected about 1M`);
  const stages = [
    ...probe.labels.map((l) => ({ label: l.label, startMs: round1(l.t - probe.submit) })),
    { label: 'loaded', startMs: round1(probe.loaded - probe.submit) },
  ];
  /** The stage a task began in, and those it ran into: 'Reading → Parsing'. */
  const stagesDuring = (start: number, end: number) => {
    const first = stages.filter((s) => s.startMs <= start).at(-1)?.label ?? 'before submit';
    const entered = stages.filter((s) => s.startMs > start && s.startMs <= end).map((s) => s.label);
    return [first, ...entered].join(' → ');
  };
  const longTasks = probe.tasks
    .filter((t) => t.start + t.duration > probe.submit && t.start <= probe.loaded)
    .map((t) => ({
      startMs: round1(t.start - probe.submit),
      durationMs: round1(t.duration),
      stage: stagesDuring(t.start - probe.submit, t.start + t.duration - probe.submit),
    }));
  return { wallMs: round1(probe.loaded - probe.submit), triangleCount, longTasks, stages };
}

/** Median time spent in each progress stage over the runs. */
function stageMedians(runs: LoadRun[]): Record<string, number> {
  const perStage = new Map<string, number[]>();
  for (const run of runs) {
    run.stages.slice(0, -1).forEach((s, i) => {
      const list = perStage.get(s.label) ?? [];
      list.push(run.stages[i + 1].startMs - s.startMs);
      perStage.set(s.label, list);
    });
  }
  return Object.fromEntries([...perStage].map(([label, ms]) => [label, round1(median(ms))]));
}

function describeRun(r: LoadRun): string {
  const tasks = r.longTasks.map((t) => `${Math.round(t.durationMs)} ms @${Math.round(t.startMs)} (${t.stage})`);
  return `wall ${Math.round(r.wallMs)} ms, ${r.longTasks.length} long tasks: ${tasks.join(', ') || 'none'}`;
}

function round1(x: number): number {
  return Math.round(x * 10) / 10;
}
