/**
 * Browser bench: how long the main thread blocks while the real app loads a 1M-triangle GLB
 * (download, glTF parse, checks and BVH build in the surface worker) with rendering paused, and
 * how long the first frame that shows it takes once rendering resumes.
 *
 * The app is a production build (`vite build` into a temp directory) served by `vite preview`;
 * the GLB is written next to the build, so the preview server streams it like any static asset
 * (same origin, real Content-Length). Each repetition opens a fresh page in a new context, waits
 * for the start-up load, pauses rendering, then types the model URL into the URL field and
 * records every `longtask` entry until the load has finished. Then it resumes rendering and times
 * the first rendered frame: from the resume to the end of the animation frame that rendered the
 * model (the render call, with whatever GPU uploads and shader compiles it still does), the long
 * task of that frame, and the next animation frame (the GPU process caught up with it).
 */
import { mkdir, writeFile } from 'node:fs/promises';
import type { Browser, Page } from '@playwright/test';
import { type BenchEntry, type BenchOptions, median, once } from './bench';
import {
  type BuiltApp,
  round1,
  startCpuProfile,
  submitModelUrl,
  waitForLoadAfter,
  withAppPage,
  withServedApp,
  writeRockGlb,
} from './browserHarness';
import { type CpuProfile, summarizeProfile } from './cpuProfile';

const MODEL_PATH = 'bench/rock-1m.glb';

/** What one load looked like from inside the page (times in ms, relative to the URL form's submit). */
interface LoadRun {
  wallMs: number;
  triangleCount: number;
  longTasks: { startMs: number; durationMs: number; stage: string }[];
  /** When each stage shown by the progress bar began, in order ('loaded' ends the list). */
  stages: { label: string; startMs: number }[];
  /** The first frame after rendering resumed (ms from the resume): rendered, its longest task, the next frame. */
  firstFrame: FirstFrame;
}

interface FirstFrame {
  /** Resume → end of the animation frame whose render showed the model. */
  renderedMs: number;
  /** Longest task between the resume and the next animation frame (0 when none reached 50 ms). */
  longestTaskMs: number;
  /** Resume → the animation frame after it (the frame went through the GPU process). */
  nextFrameMs: number;
}

/** The raw CPU profile of the `--profile` run, for Chrome DevTools' Performance panel. */
const PROFILE_FILE = 'bench-results/browser-load.cpuprofile';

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
    {
      name: 'browser: load 1M GLB, first frame rendered',
      unit: 'ms',
      meta: {},
      run: metric((r) => r.firstFrame.renderedMs),
    },
    {
      name: 'browser: load 1M GLB, first frame, longest task',
      unit: 'ms',
      meta: {},
      run: metric((r) => r.firstFrame.longestTaskMs),
    },
    {
      name: 'browser: load 1M GLB, first frame, next frame',
      unit: 'ms',
      meta: {},
      run: metric((r) => r.firstFrame.nextFrameMs),
    },
  ];
}

async function measureLoads(
  repetitions: number,
  meta: Record<string, unknown>,
  options: BenchOptions,
): Promise<LoadRun[]> {
  const beforeServe = async (app: BuiltApp) => {
    const { triangles, glbMiB } = await writeRockGlb(app, MODEL_PATH, 1_000_000, options.log);
    meta.triangles = triangles;
    meta.glbMiB = glbMiB;
    return `GLB ${glbMiB} MiB at /${MODEL_PATH}`;
  };
  return withServedApp(options, meta, beforeServe, async ({ browser, base, outDir }) => {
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
      await mkdir('bench-results', { recursive: true });
      await writeFile(PROFILE_FILE, JSON.stringify(profiled.profile));
      options.log(`raw profile (minified names) → ${PROFILE_FILE}`);
    }
    return runs;
  });
}

async function loadOnce(browser: Browser, base: string, profiled: { profile?: CpuProfile } | null): Promise<LoadRun> {
  return withAppPage(browser, base, async (page, errors) => {
    await page.evaluate(() => window.draw2vector!.setRenderingPaused(true));
    await page.waitForTimeout(1_000); // let the start-up frame and its stragglers finish

    const before = await page.evaluate(installProbe);
    const stopProfile = profiled ? await startCpuProfile(page) : null;
    await submitModelUrl(page, new URL(MODEL_PATH, base).href);
    await waitForLoadAfter(page, before, 300_000);
    await page.waitForTimeout(500); // long-task entries are delivered after their task
    const frame = await page.evaluate(timeFirstFrame);
    await page.waitForTimeout(300);
    if (stopProfile) profiled!.profile = await stopProfile();
    return await readProbe(page, before, errors, frame);
  });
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

/**
 * Runs in the page: resumes rendering and resolves with the resume time, the end of the animation
 * frame that rendered (the viewer's animation-loop callback was registered in an earlier frame, so
 * it runs before this probe's callback in the same frame) and the start of the frame after it.
 * frameCount is read in a task of its own, so the QA state's cost stays out of the frame.
 */
function timeFirstFrame(): Promise<{ resumed: number; rendered: number; next: number }> {
  const handle = window.draw2vector!;
  const before = handle.state().frameCount;
  const resumed = performance.now();
  handle.setRenderingPaused(false);
  return new Promise((resolve, reject) => {
    let frames = 0;
    const wait = () =>
      requestAnimationFrame(() => {
        const end = performance.now();
        setTimeout(() => {
          if (handle.state().frameCount > before) {
            requestAnimationFrame(() => resolve({ resumed, rendered: end, next: performance.now() }));
          } else if (++frames > 600) reject(new Error('no frame rendered within 600 animation frames'));
          else wait();
        });
      });
    wait();
  });
}

async function readProbe(
  page: Page,
  before: number,
  errors: string[],
  frame: { resumed: number; rendered: number; next: number },
): Promise<LoadRun> {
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
  const frameTasks = probe.tasks.filter((t) => t.start + t.duration > frame.resumed && t.start <= frame.next);
  const firstFrame: FirstFrame = {
    renderedMs: round1(frame.rendered - frame.resumed),
    longestTaskMs: round1(Math.max(0, ...frameTasks.map((t) => t.duration))),
    nextFrameMs: round1(frame.next - frame.resumed),
  };
  return { wallMs: round1(probe.loaded - probe.submit), triangleCount, longTasks, stages, firstFrame };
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
  const f = r.firstFrame;
  const frame = `first frame ${Math.round(f.renderedMs)} ms (task ${Math.round(f.longestTaskMs)} ms, next frame ${Math.round(f.nextFrameMs)} ms)`;
  return `wall ${Math.round(r.wallMs)} ms, ${r.longTasks.length} long tasks: ${tasks.join(', ') || 'none'}; ${frame}`;
}
