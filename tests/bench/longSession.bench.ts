/**
 * Browser bench: a long session, 5,000 strokes and ~1,000,000 points drawn by the hand model on the 1M-triangle
 * rock (longSession.ts), in the real app (production build, a browser profile on disk, cross-origin isolated for a
 * 5 µs timer). `npm run bench -- --only=long`.
 *
 * One page on the rock, loaded by `?model=<its URL>` so that a reload reopens it with its drawing:
 * 1. empty drawing: one measured stroke (the app's own paint-submit timer, `state().paintFrames`, as
 *    paintFrame.bench.ts) and one CPU-profiled stroke (pointer path + submit + the rest of the frame's render);
 *    undone again, so the drawing is empty;
 * 2. Open drawing… with the session file: until "Opened …" shows and the paint is replayed (`whenPainted`), then
 *    until the autosave has it on disk;
 * 3. reload: until "Restored …" shows and the paint is replayed from the restored document;
 * 4. the same two strokes on the long drawing: the ratio to the empty drawing's is the figure (target ≤ 2×);
 * 5. undo and redo of that stroke, several times; Vectorize of every stroke; Remove of their paint (one undo step
 *    that leaves the history holding every sample); undo of that.
 * Every step records the longest main-thread task (PerformanceObserver `longtask`, from before the page's own
 * scripts), target ≤ 200 ms. Memory after each step: the JS heap after a forced GC (CDP
 * HeapProfiler.collectGarbage, then Runtime.getHeapUsage: V8 heap and ArrayBuffer backing stores), the paint's
 * GPU bytes (`state().paint.gpuBytes`), three's `renderer.info.memory`, and the whole page with its workers
 * (`performance.measureUserAgentSpecificMemory`), against a HoloLens 2 budget of 1 GiB for the tab.
 */
import { mkdir, writeFile } from 'node:fs/promises';
import { loadavg } from 'node:os';
import { join } from 'node:path';
import type { CDPSession, Page } from '@playwright/test';
import { phasesWithin } from '../../src/core/perf/phaseTimes';
import type { QAState } from '../../src/qa/qaHandle';
import { type BenchEntry, type BenchOptions, once } from './bench';
import {
  CROSS_ORIGIN_ISOLATION,
  lowerGpuProcessPriority,
  round1,
  startCpuProfile,
  withPersistentAppPage,
  withServedApp,
} from './browserHarness';
import {
  installSlowGlProbe,
  SLOW_GL_CALLS,
  slowGlCalls,
  slowGlCallsWithin,
  startTrace,
  summarizeTrace,
} from './chromeTrace';
import { summarizeProfile } from './cpuProfile';
import { type LongSessionInput, longSessionInput } from './longSession';
import { type Breakdown, breakDown } from './paintFrame.bench';

type Vec3 = [number, number, number];

const MODEL_PATH = 'bench/rock-1m.glb';
const SESSION_PATH = 'bench/rock-long-session.d2v.json';
/** `--trace`: Chrome traces of the open and the restore (load them in chrome://tracing or Perfetto). */
const OPEN_TRACE_FILE = 'bench-results/long-open.trace.json';
const RESTORE_TRACE_FILE = 'bench-results/long-restore.trace.json';
/** The HoloLens 2 budget this bench holds the tab to: 4 GB of RAM shared with the system and the shell. */
export const HOLOLENS2_TAB_BUDGET_BYTES = 1024 ** 3;
/** The drag (model space) across the rock's front face, as in paintFrame.bench.ts; the profiled one runs lower. */
const FROM: Vec3 = [-0.6, 0.7, 0.23];
const TO: Vec3 = [0.6, 0.45, 0.23];
const PROFILE_OFFSET_Y = -0.15;
const STEPS = 40;
const FRAME_TIMEOUT_MS = 120_000;
/** Opening, restoring and vectorizing a long drawing under software GL on 2 shared cores. */
const STEP_TIMEOUT_MS = 900_000;

/** A main-thread task longer than 50 ms, page clock. */
interface LongTask {
  start: number;
  duration: number;
}

/** One measured step: its wall time and its long tasks. */
interface Step {
  ms: number;
  longestTaskMs: number;
  longTaskMs: number;
  longTasks: number;
}

interface Memory {
  label: string;
  /** V8's heap in use after a forced GC, and ArrayBuffer backing stores (typed arrays live there). */
  heapUsedBytes: number;
  backingStoreBytes: number;
  /** The whole page with its workers (measureUserAgentSpecificMemory), or null where it did not answer. */
  pageBytes: number | null;
  gpuPaintBytes: number;
  renderer: { geometries: number; textures: number; programs: number } | null;
  historyHeldBytes: number;
  undoSteps: number;
}

interface StrokeFrames {
  paintFrames: QAState['paintFrames'];
  breakdown: Breakdown;
  samples: number;
}

interface Measured {
  input: Pick<LongSessionInput, 'strokes' | 'points' | 'triangles'> & { sessionMiB: number };
  empty: StrokeFrames;
  long: StrokeFrames;
  vectorized: StrokeFrames | null;
  open: Step & { rebuild: NonNullable<QAState['paint']>['lastRebuild']; longestTask: TaskPhases | null };
  autosave: Step & { writeMs: number };
  restore: Step & { sinceModelMs: number; rebuildMs: number | null; longestTask: TaskPhases | null };
  undo: Step[];
  redo: Step[];
  vectorize: Step & { curves: number };
  removePaint: Step;
  undoRemove: Step;
  memory: Memory[];
  loadAverage: number[];
  gpuThreadsNice19: number;
  profileLines: string[];
}

export function entries(options: BenchOptions): BenchEntry[] {
  const meta: Record<string, unknown> = {
    server: 'vite preview (production build), browser profile on disk',
    model: 'rock 1M (generated, untextured, UVs)',
    budgetGiB: HOLOLENS2_TAB_BUDGET_BYTES / 1024 ** 3,
  };
  const measured = once(() => measure(options, meta));
  const entry = (
    name: string,
    unit: string,
    pick: (m: Measured) => number[],
    details: (m: Measured) => Record<string, unknown> = () => ({}),
  ): BenchEntry => {
    const entryMeta: Record<string, unknown> = {};
    return {
      name: `browser: long session, ${name}`,
      group: 'long',
      unit,
      meta: entryMeta,
      async run() {
        const m = await measured();
        Object.assign(entryMeta, details(m));
        return pick(m);
      },
    };
  };
  const step = (s: Step) => ({
    longestTaskMs: round1(s.longestTaskMs),
    longTaskMs: round1(s.longTaskMs),
    longTasks: s.longTasks,
  });
  const mib = (bytes: number) => Math.round(bytes / 1024 ** 2);
  return [
    entry(
      'paint submit per frame, empty drawing (baseline)',
      'ms',
      (m) => [m.empty.paintFrames.medianMs],
      (m) => ({ ...meta, ...m.input, frames: m.empty.paintFrames.frames, loadAverage: m.loadAverage.join(' ') }),
    ),
    entry(
      'paint submit per frame, 5,000 strokes',
      'ms',
      (m) => [m.long.paintFrames.medianMs],
      (m) => ({
        frames: m.long.paintFrames.frames,
        ratioToEmpty: round2(m.long.paintFrames.medianMs / m.empty.paintFrames.medianMs),
        target: '≤ 2× the empty drawing',
      }),
    ),
    entry(
      'frame CPU (profiled: pointer + submit + render), 5,000 strokes ÷ empty',
      '×',
      (m) => [frameCpu(m.long.breakdown) / frameCpu(m.empty.breakdown)],
      (m) => ({
        emptyMsPerFrame: round2(frameCpu(m.empty.breakdown)),
        longMsPerFrame: round2(frameCpu(m.long.breakdown)),
        ...(m.vectorized
          ? {
              afterVectorizeMsPerFrame: round2(frameCpu(m.vectorized.breakdown)),
              afterVectorizeSubmitMs: m.vectorized.paintFrames.medianMs,
            }
          : {}),
      }),
    ),
    entry(
      'open the session file (Open drawing… → drawing shown)',
      'ms',
      (m) => [m.open.ms],
      (m) => ({ ...step(m.open), replay: m.open.rebuild }),
    ),
    entry(
      'open the session file, longest main-thread task',
      'ms',
      (m) => [m.open.longestTaskMs],
      (m) => ({ appPhasesInside: m.open.longestTask }),
    ),
    entry(
      'autosave of the opened drawing (whole, durable)',
      'ms',
      (m) => [m.autosave.ms],
      (m) => ({ ...step(m.autosave), writeMs: Math.round(m.autosave.writeMs) }),
    ),
    entry(
      'restore from IndexedDB after a reload (model shown → drawing back)',
      'ms',
      (m) => [m.restore.sinceModelMs],
      (m) => ({ ...step(m.restore), reloadToRestoredMs: Math.round(m.restore.ms), replayMs: m.restore.rebuildMs }),
    ),
    entry(
      'restore, longest main-thread task',
      'ms',
      (m) => [m.restore.longestTaskMs],
      (m) => ({ appPhasesInside: m.restore.longestTask }),
    ),
    entry(
      'undo one stroke',
      'ms',
      (m) => m.undo.map((s) => s.ms),
      (m) => ({ longestTaskMs: Math.max(...m.undo.map((s) => s.longestTaskMs)) }),
    ),
    entry(
      'redo one stroke',
      'ms',
      (m) => m.redo.map((s) => s.ms),
      (m) => ({ longestTaskMs: Math.max(...m.redo.map((s) => s.longestTaskMs)) }),
    ),
    entry(
      'vectorize all strokes',
      'ms',
      (m) => [m.vectorize.ms],
      (m) => ({ ...step(m.vectorize), curves: m.vectorize.curves }),
    ),
    entry('vectorize all, longest main-thread task', 'ms', (m) => [m.vectorize.longestTaskMs]),
    entry(
      'remove the vectorized strokes (one step), then undo it',
      'ms',
      (m) => [m.removePaint.ms, m.undoRemove.ms],
      (m) => ({ remove: step(m.removePaint), undo: step(m.undoRemove) }),
    ),
    entry(
      'JS heap after GC, undo history full (V8 heap + array buffers)',
      'MiB',
      (m) => [mib(heaviest(m.memory).heapUsedBytes + heaviest(m.memory).backingStoreBytes)],
      (m) => ({
        budgetMiB: mib(HOLOLENS2_TAB_BUDGET_BYTES),
        steps: m.memory.map((x) => ({
          label: x.label,
          heapMiB: mib(x.heapUsedBytes),
          arrayBuffersMiB: mib(x.backingStoreBytes),
          pageWithWorkersMiB: x.pageBytes === null ? null : mib(x.pageBytes),
          gpuPaintMiB: mib(x.gpuPaintBytes),
          renderer: x.renderer,
          historyHeldMiB: mib(x.historyHeldBytes),
          undoSteps: x.undoSteps,
        })),
      }),
    ),
    entry(
      'page with workers + paint GPU, undo history full',
      'MiB',
      (m) => {
        const h = heaviest(m.memory);
        return [mib((h.pageBytes ?? h.heapUsedBytes + h.backingStoreBytes) + h.gpuPaintBytes)];
      },
      (m) => ({ label: heaviest(m.memory).label, budgetMiB: mib(HOLOLENS2_TAB_BUDGET_BYTES) }),
    ),
  ];
}

async function measure(options: BenchOptions, meta: Record<string, unknown>): Promise<Measured> {
  let input: LongSessionInput | null = null;
  const sessionFile = { path: '' };
  return withServedApp(
    options,
    meta,
    async (app) => {
      input = await longSessionInput(1_000_000, MODEL_PATH, options.log);
      await mkdir(join(app.outDir, 'bench'), { recursive: true });
      await writeFile(join(app.outDir, MODEL_PATH), input.glb);
      sessionFile.path = join(app.outDir, SESSION_PATH);
      await writeFile(sessionFile.path, input.sessionText);
      return `GLB of ${input.triangles.toLocaleString('en-US')} triangles; session of ${input.strokes} strokes, ${input.points} points`;
    },
    async (app) => {
      const given = input!;
      const modelUrl = new URL(MODEL_PATH, app.base).href;
      const url = `${app.base}?model=${encodeURIComponent(modelUrl)}`;
      return withPersistentAppPage(url, async (page) => {
        const cdp = await page.context().newCDPSession(page);
        const result = await runSteps(page, cdp, app.outDir, sessionFile.path, options);
        return {
          ...result,
          input: {
            strokes: given.strokes,
            points: given.points,
            triangles: given.triangles,
            sessionMiB: Math.round(given.sessionText.length / 1024 ** 2),
          },
        };
      });
    },
    { headers: CROSS_ORIGIN_ISOLATION },
  );
}

async function runSteps(
  page: Page,
  cdp: CDPSession,
  buildDir: string,
  sessionPath: string,
  options: BenchOptions,
): Promise<Omit<Measured, 'input'>> {
  const log = options.log;
  const loadAverage: number[] = [];
  const sampleLoad = async () => {
    loadAverage.push(round2(loadavg()[0]));
  };
  await page.addInitScript(installLongTaskProbe);
  if (options.trace || options.glProbe) await page.addInitScript(installSlowGlProbe, SLOW_GL_CALLS);
  // The probe must see the page from its start: reload once under it (the drawing is still empty).
  await page.reload({ timeout: STEP_TIMEOUT_MS });
  await waitReady(page);
  const first = await state(page);
  if (!first.model || Math.abs(first.model.triangleCount - 1_000_000) > 50_000)
    throw new Error(`expected the 1M rock, got ${first.model?.triangleCount ?? 'no model'}`);
  if (!first.paint?.paintable) throw new Error('the rock is not paintable');
  const gpuThreads = lowerGpuProcessPriority() ?? 0;
  const memory: Memory[] = [];
  const profileLines: string[] = [];
  memory.push(await measureMemory(page, cdp, 'empty drawing on the 1M rock'));

  // 1. The empty drawing's strokes, then undone.
  await sampleLoad();
  const empty = await strokePair(page, buildDir);
  log(`empty drawing: paint submit ${empty.paintFrames.medianMs.toFixed(3)} ms/frame; ${empty.breakdown.lines[0]}`);
  while ((await state(page)).history.undo > 0) await page.evaluate(() => window.draw2vector!.undo());
  if ((await state(page)).strokes.length !== 0) throw new Error('the empty drawing kept strokes after undo');
  await waitSaved(page);

  // 2. Open the session file.
  await sampleLoad();
  const stopOpenProfile = options.profile ? await startCpuProfile(page) : null;
  const stopOpenTrace = options.trace ? await startTrace(cdp, OPEN_TRACE_FILE) : null;
  const openStart = await now(page);
  await page.setInputFiles('[data-testid=drawing-input]', sessionPath);
  await waitForMessage(page, /^Opened /, STEP_TIMEOUT_MS);
  // The paint replays in slices after the message: the open ends when the drawing is painted.
  await page.evaluate(() => window.draw2vector!.whenPainted());
  const openEnd = await now(page);
  if (stopOpenTrace) {
    await stopOpenTrace();
    for (const line of await summarizeTrace(OPEN_TRACE_FILE, 100)) log(`open trace: ${line}`);
    for (const line of await slowGlCalls(page, buildDir)) log(`open WebGL: ${line}`);
  }
  if (stopOpenProfile) {
    const lines = summarizeProfile(await stopOpenProfile(), buildDir).lines.map((l) => `open: ${l}`);
    for (const line of lines) log(line);
    profileLines.push(...lines);
  }
  const opened = await state(page);
  const sessionStrokes = opened.strokes.length;
  if (sessionStrokes < 4000) throw new Error(`the session opened with ${sessionStrokes} strokes`);
  const openPhases = await longTasksByPhase(page, openStart, openEnd);
  for (const line of openPhases.lines) log(`open: ${line}`);
  const open = {
    ...(await stepOf(page, openStart, openEnd)),
    rebuild: opened.paint?.lastRebuild ?? null,
    longestTask: openPhases.longest,
  };
  if (options.glProbe)
    for (const line of await longTasksNamed(page, buildDir, openStart, openEnd)) log(`open: ${line}`);
  log(
    `open: ${Math.round(open.ms)} ms, longest task ${Math.round(open.longestTaskMs)} ms, replay ${JSON.stringify(open.rebuild)}`,
  );
  await waitSaved(page);
  const savedEnd = await now(page);
  const afterSave = await state(page);
  const autosave = {
    ...(await stepOf(page, openEnd, savedEnd)),
    writeMs: afterSave.autosave.lastWrite?.ms ?? Number.NaN,
  };
  log(
    `autosave: ${Math.round(autosave.ms)} ms after open (write ${Math.round(autosave.writeMs)} ms), longest task ${Math.round(autosave.longestTaskMs)} ms`,
  );
  memory.push(await measureMemory(page, cdp, 'session opened (5,000 strokes)'));

  // 3. Reload: the drawing comes back from IndexedDB.
  await sampleLoad();
  // The page's CDP session (and its profile) outlives the reload: same renderer, same target.
  const stopRestoreProfile = options.profile ? await startCpuProfile(page) : null;
  const stopRestoreTrace = options.trace ? await startTrace(cdp, RESTORE_TRACE_FILE) : null;
  await page.reload({ timeout: STEP_TIMEOUT_MS });
  await waitReady(page);
  await waitForMessage(page, /^Restored /, STEP_TIMEOUT_MS);
  await page.evaluate(() => window.draw2vector!.whenPainted());
  const restoredAt = await now(page);
  if (stopRestoreTrace) {
    await stopRestoreTrace();
    for (const line of await summarizeTrace(RESTORE_TRACE_FILE, 100)) log(`restore trace: ${line}`);
    for (const line of await slowGlCalls(page, buildDir)) log(`restore WebGL: ${line}`);
  }
  if (stopRestoreProfile) {
    const lines = summarizeProfile(await stopRestoreProfile(), buildDir).lines.map((l) => `restore: ${l}`);
    for (const line of lines) log(line);
    profileLines.push(...lines);
  }
  const restoredState = await state(page);
  if (restoredState.strokes.length !== sessionStrokes)
    throw new Error(`restored ${restoredState.strokes.length} of ${sessionStrokes} strokes`);
  const modelShownAt = await page.evaluate(() => (window as unknown as ProbeWindow).__d2vProbe.modelShownAt);
  const restorePhases = await longTasksByPhase(page, modelShownAt, restoredAt);
  for (const line of restorePhases.lines) log(`restore: ${line}`);
  const restore = {
    ...(await stepOf(page, modelShownAt, restoredAt)),
    ms: restoredAt,
    sinceModelMs: restoredAt - modelShownAt,
    rebuildMs: restoredState.paint?.lastRebuild?.ms ?? null,
    longestTask: restorePhases.longest,
  };
  if (options.glProbe)
    for (const line of await longTasksNamed(page, buildDir, modelShownAt, restoredAt)) log(`restore: ${line}`);
  log(
    `restore: ${Math.round(restore.sinceModelMs)} ms after the model showed, longest task ${Math.round(restore.longestTaskMs)} ms`,
  );
  lowerGpuProcessPriority();
  memory.push(await measureMemory(page, cdp, 'restored after a reload'));

  // 4. The same strokes on the long drawing (the frame ring started with this page).
  await sampleLoad();
  const long = await strokePair(page, buildDir);
  log(`long drawing: paint submit ${long.paintFrames.medianMs.toFixed(3)} ms/frame; ${long.breakdown.lines[0]}`);

  // 5. Undo / redo of the last stroke, several times.
  const undo: Step[] = [];
  const redo: Step[] = [];
  for (let i = 0; i < 5; i++) {
    undo.push(await timedAction(page, 'undo'));
    redo.push(await timedAction(page, 'redo'));
  }
  log(
    `undo ${undo.map((s) => Math.round(s.ms)).join(', ')} ms; redo ${redo.map((s) => Math.round(s.ms)).join(', ')} ms`,
  );
  memory.push(await measureMemory(page, cdp, 'after drawing, undo and redo'));

  // Vectorize every stroke.
  await sampleLoad();
  await page.waitForFunction(() => window.draw2vector!.state().vectorizer.ready, null, { timeout: STEP_TIMEOUT_MS });
  const stopProfile = options.profile ? await startCpuProfile(page) : null;
  const vectorizeRun = await page.evaluate(async () => {
    const t0 = performance.now();
    const ids = await window.draw2vector!.vectorizeStrokes();
    return { t0, t1: performance.now(), curves: ids.length };
  });
  if (stopProfile) {
    const lines = summarizeProfile(await stopProfile(), buildDir).lines.map((l) => `vectorize: ${l}`);
    for (const line of lines) log(line);
    profileLines.push(...lines);
  }
  const vectorize = { ...(await stepOf(page, vectorizeRun.t0, vectorizeRun.t1)), curves: vectorizeRun.curves };
  log(
    `vectorize all: ${Math.round(vectorize.ms)} ms, ${vectorize.curves} curves, longest task ${Math.round(vectorize.longestTaskMs)} ms`,
  );
  // Frames of 5,000 Line2 curves take the software-GL GPU process minutes each here: not measured, rendering stops.
  await page.evaluate(() => window.draw2vector!.setRenderingPaused(true));
  await waitSaved(page);
  memory.push(await measureMemory(page, cdp, `vectorized (${vectorize.curves} curves)`));
  const vectorized: StrokeFrames | null = null;

  // Remove the vectorized strokes' paint (one step: the history alone keeps every sample), then undo it.
  // The button's handler removes them in one synchronous change: timed around the click in the page.
  const removeRun = await page.evaluate(() => {
    const t0 = performance.now();
    document.querySelector<HTMLButtonElement>('[data-testid=vectorized-remove]')!.click();
    return { t0, t1: performance.now() };
  });
  if ((await state(page)).strokes.length > 100) throw new Error('Remove left the vectorized strokes');
  const removePaint = await stepOf(page, removeRun.t0, removeRun.t1);
  await waitSaved(page);
  memory.push(await measureMemory(page, cdp, 'paint removed: the undo history holds every sample'));
  const undoRemove = await timedAction(page, 'undo', false);
  await waitSaved(page);
  memory.push(await measureMemory(page, cdp, 'removal undone'));
  await sampleLoad();
  return {
    empty,
    long,
    vectorized,
    open,
    autosave,
    restore,
    undo,
    redo,
    vectorize,
    removePaint,
    undoRemove,
    memory,
    loadAverage,
    gpuThreadsNice19: gpuThreads,
    profileLines,
  };
}

/** The page's probe: long tasks since the page's start, and when the model first showed in the status line. */
interface ProbeWindow {
  __d2vProbe: { tasks: LongTask[]; modelShownAt: number };
}

/** Runs before the page's scripts (an init script): self-contained, as Playwright sends its source text. */
function installLongTaskProbe(): void {
  const probe = { tasks: [] as { start: number; duration: number }[], modelShownAt: 0 };
  (window as unknown as { __d2vProbe: typeof probe }).__d2vProbe = probe;
  new PerformanceObserver((list) => {
    for (const e of list.getEntries()) probe.tasks.push({ start: e.startTime, duration: e.duration });
  }).observe({ type: 'longtask', buffered: true });
  const watch = () => {
    const status = document.querySelector('[data-testid=status-line]');
    if (!status) return void requestAnimationFrame(watch);
    new MutationObserver(() => {
      if (!probe.modelShownAt && (status.textContent ?? '').trim() !== '') probe.modelShownAt = performance.now();
    }).observe(status, { childList: true, characterData: true, subtree: true });
  };
  document.addEventListener('DOMContentLoaded', watch);
}

/** Wall time of [t0, t1] (page clock) and the long tasks that overlap it (delivered after their task ends). */
async function stepOf(page: Page, t0: number, t1: number): Promise<Step> {
  await page.waitForTimeout(300);
  const tasks = await page.evaluate(
    ([a, b]) =>
      (window as unknown as ProbeWindow).__d2vProbe.tasks.filter((t) => t.start + t.duration > a && t.start < b),
    [t0, t1],
  );
  return {
    ms: t1 - t0,
    longestTaskMs: Math.max(0, ...tasks.map((t) => t.duration)),
    longTaskMs: tasks.reduce((s, t) => s + t.duration, 0),
    longTasks: tasks.length,
  };
}

/** The long tasks (≥ 100 ms) of [t0, t1], each at its offset from t0 and with the probe's slow WebGL calls inside it. */
async function longTasksNamed(page: Page, buildDir: string, t0: number, t1: number): Promise<string[]> {
  const tasks = await page.evaluate(
    ([a, b]) =>
      (window as unknown as ProbeWindow).__d2vProbe.tasks.filter(
        (t) => t.duration >= 100 && t.start + t.duration > a && t.start < b,
      ),
    [t0, t1],
  );
  const lines = [`${tasks.length} long tasks ≥ 100 ms`];
  for (const task of tasks.sort((a, b) => b.duration - a.duration)) {
    const calls = await slowGlCallsWithin(page, buildDir, task.start, task.start + task.duration);
    lines.push(`task at +${Math.round(task.start - t0)} ms: ${Math.round(task.duration)} ms; WebGL over 30 ms in it:`);
    lines.push(...(calls.length > 0 ? calls.map((c) => `  ${c}`) : ['  none (JavaScript, GC or a commit)']));
  }
  return lines;
}

/** The longest task of a step, with the app's own phase timers that ran inside it (nothing external watches). */
interface TaskPhases {
  startMs: number;
  ms: number;
  /** Each timed phase inside, with the JS heap's change across it (negative: a collection ran inside it). */
  phases: { name: string; ms: number; heapDeltaMiB?: number }[];
  /** The task's time outside every timed phase of 16 ms or more (style, layout, IndexedDB, GC between phases…). */
  uncoveredMs: number;
}

/**
 * The long tasks (≥ 100 ms) of [t0, t1], each with the app's phase timers (`phaseTimes()`) that ran inside it: the
 * attribution of an unobserved run, where a trace or a profile would change the pacing that makes the task long.
 */
async function longTasksByPhase(
  page: Page,
  t0: number,
  t1: number,
): Promise<{ lines: string[]; longest: TaskPhases | null }> {
  const tasks = await page.evaluate(
    ([a, b]) =>
      (window as unknown as ProbeWindow).__d2vProbe.tasks.filter(
        (t) => t.duration >= 100 && t.start + t.duration > a && t.start < b,
      ),
    [t0, t1],
  );
  const { recent, phases } = await page.evaluate(() => window.draw2vector!.phaseTimes());
  const named = tasks
    .sort((a, b) => b.duration - a.duration)
    .map((task): TaskPhases => {
      const { inside, uncoveredMs } = phasesWithin(recent, task.start, task.duration);
      return {
        startMs: round1(task.start - t0),
        ms: round1(task.duration),
        phases: inside.map((e) => ({
          name: e.name,
          ms: round1(e.ms),
          ...(e.heapDelta !== undefined && { heapDeltaMiB: round1(e.heapDelta / 1024 ** 2) }),
        })),
        uncoveredMs: round1(uncoveredMs),
      };
    });
  // The ring keeps the latest 4,096 phases of 16 ms or more: a task older than its oldest entry cannot be named.
  const ringFrom = recent[0]?.start ?? Number.POSITIVE_INFINITY;
  const lines = [`${tasks.length} long tasks ≥ 100 ms; app phases inside each (ms):`];
  if (named.some((t) => t.startMs + t0 < ringFrom))
    lines.push('  (some tasks are older than the phase ring: their phases were dropped)');
  for (const t of named)
    lines.push(
      `  task at +${Math.round(t.startMs)} ms, ${Math.round(t.ms)} ms: ${t.phases.map(describePhase).join(', ') || 'no timed phase'}; outside the timed phases ${Math.round(t.uncoveredMs)}`,
    );
  const longestPhases = phases
    .filter((p) => p.count > 0)
    .sort((a, b) => b.longestMs - a.longestMs)
    .slice(0, 6)
    .map((p) => `${p.name} ${Math.round(p.longestMs)} (×${p.count})`);
  lines.push(`  longest of each phase since the page loaded: ${longestPhases.join(', ')}`);
  return { lines, longest: named[0] ?? null };
}

/** "replaySlice 540 (heap −310 MiB)": a phase's milliseconds, and its heap change where the page noted it. */
function describePhase(p: TaskPhases['phases'][number]): string {
  const heap =
    p.heapDeltaMiB === undefined ? '' : ` (heap ${p.heapDeltaMiB > 0 ? '+' : ''}${Math.round(p.heapDeltaMiB)} MiB)`;
  return `${p.name} ${Math.round(p.ms)}${heap}`;
}

/** Undo or redo through the app's own action; its time is the synchronous task (paint replay, views, autosave start). */
async function timedAction(page: Page, action: 'undo' | 'redo', waitForFrame = true): Promise<Step> {
  const run = await page.evaluate((which) => {
    const t0 = performance.now();
    const done = which === 'undo' ? window.draw2vector!.undo() : window.draw2vector!.redo();
    // Read in the same task: the frame it asked for may render before another evaluate could read the count.
    return { t0, t1: performance.now(), done, frames: window.draw2vector!.frameCount() };
  }, action);
  if (!run.done) throw new Error(`${action} was refused`);
  // The next rendered frame shows it (the GPU has replayed what the undo submitted).
  if (waitForFrame) await nextFrame(page, run.frames);
  await waitSaved(page);
  return stepOf(page, run.t0, run.t1);
}

/** A measured stroke (the app's submit timer over this page's frames) and a CPU-profiled one beside it. */
async function strokePair(page: Page, buildDir: string, dy = 0): Promise<StrokeFrames> {
  const shift = (p: Vec3, by: number): Vec3 => [p[0], p[1] + dy + by, p[2]];
  const before = await state(page);
  await drag(page, shift(FROM, 0), shift(TO, 0), before.frameCount);
  const after = await state(page);
  const stroke = after.strokes.at(-1)!;
  const stop = await startCpuProfile(page);
  const profiled = await drag(page, shift(FROM, PROFILE_OFFSET_Y), shift(TO, PROFILE_OFFSET_Y), after.frameCount);
  const profile = await stop();
  await waitSaved(page);
  return {
    paintFrames: after.paintFrames,
    breakdown: breakDown(profile, buildDir, profiled.frames),
    samples: stroke.sampleCount,
  };
}

/** As paintFrame.bench.ts: press, {@link STEPS} moves each after the previous move's frame, release. */
async function drag(page: Page, from: Vec3, to: Vec3, frame: number): Promise<{ frames: number }> {
  const [a, b] = await page.evaluate(
    ([p, q]) => [window.draw2vector!.modelToScreen(p), window.draw2vector!.modelToScreen(q)],
    [from, to],
  );
  if (!a?.inView || !b?.inView) throw new Error(`stroke ends off screen: ${JSON.stringify([a, b])}`);
  const onModel = await page.evaluate(([x, y]) => window.draw2vector!.screenToSurface(x, y) !== null, [a.x, a.y]);
  if (!onModel) throw new Error('the stroke would start off the model');
  const strokes = (await state(page)).strokes.length;
  await page.mouse.move(a.x, a.y);
  frame = await nextFrame(page, frame);
  const start = frame;
  await page.mouse.down();
  for (let i = 1; i <= STEPS; i++) {
    await page.mouse.move(a.x + ((b.x - a.x) * i) / STEPS, a.y + ((b.y - a.y) * i) / STEPS);
    frame = await nextFrame(page, frame);
  }
  await page.mouse.up();
  await page.waitForFunction((n) => window.draw2vector!.state().strokes.length > n, strokes, {
    timeout: FRAME_TIMEOUT_MS,
    polling: 100,
  });
  return { frames: frame - start };
}

async function nextFrame(page: Page, after: number): Promise<number> {
  const count = await page.evaluate(
    ([n, timeoutMs]) =>
      new Promise<number>((resolve) => {
        const deadline = performance.now() + timeoutMs;
        const check = () => {
          const c = window.draw2vector!.frameCount();
          if (c > n || performance.now() > deadline) resolve(c);
          else requestAnimationFrame(check);
        };
        check();
      }),
    [after, FRAME_TIMEOUT_MS],
  );
  if (count <= after) {
    // What the page was doing: whether the viewer ticked without rendering, a replay under way, the last messages.
    const why = await page.evaluate(() => {
      const qa = window.draw2vector!;
      const s = qa.state();
      const count = (name: string) => qa.phaseTimes().phases.find((p) => p.name === name)?.count;
      return {
        ticks: count('frame'),
        renders: count('render'),
        replaying: s.paint?.replaying,
        lastRebuild: s.paint?.lastRebuild,
        messages: s.messages.slice(-3).map((m) => `${m.level}: ${m.text}`),
      };
    });
    throw new Error(
      `no frame after frame ${after} rendered within ${FRAME_TIMEOUT_MS / 1000} s; the page: ${JSON.stringify(why)}`,
    );
  }
  return count;
}

async function measureMemory(page: Page, cdp: CDPSession, label: string): Promise<Memory> {
  await cdp.send('HeapProfiler.enable');
  await cdp.send('HeapProfiler.collectGarbage');
  const usage = (await cdp.send('Runtime.getHeapUsage')) as {
    usedSize: number;
    totalSize: number;
    backingStorageSize?: number;
  };
  const pageBytes = await page.evaluate(async () => {
    const measure = (performance as unknown as { measureUserAgentSpecificMemory?: () => Promise<{ bytes: number }> })
      .measureUserAgentSpecificMemory;
    if (!measure || !crossOriginIsolated) return null;
    const timeout = new Promise<null>((resolve) => setTimeout(() => resolve(null), 60_000));
    const result = await Promise.race([measure.call(performance), timeout]);
    return result ? result.bytes : null;
  });
  const s = await state(page);
  return {
    label,
    heapUsedBytes: usage.usedSize,
    backingStoreBytes: usage.backingStorageSize ?? 0,
    pageBytes,
    gpuPaintBytes: s.paint?.gpuBytes ?? 0,
    renderer: (s as { renderer?: Memory['renderer'] }).renderer ?? null,
    historyHeldBytes: s.history.heldBytes,
    undoSteps: s.history.undo,
  };
}

/** The memory step with the largest JS heap (the undo history at its fullest). */
function heaviest(memory: Memory[]): Memory {
  return memory.reduce((a, b) =>
    b.heapUsedBytes + b.backingStoreBytes > a.heapUsedBytes + a.backingStoreBytes ? b : a,
  );
}

function frameCpu(b: Breakdown): number {
  return b.submitMsPerFrame + b.pointerMsPerFrame + b.renderMsPerFrame;
}

async function waitReady(page: Page): Promise<void> {
  await page.waitForFunction(
    () => window.draw2vector?.state().ready === true && !window.draw2vector.state().loading,
    null,
    {
      timeout: STEP_TIMEOUT_MS,
      polling: 500,
    },
  );
}

/** Waits for a message whose text matches, reading the DOM only (no state() snapshot of a long drawing). */
async function waitForMessage(page: Page, pattern: RegExp, timeout: number): Promise<void> {
  await page.waitForFunction(
    ([source, flags]) => {
      const re = new RegExp(source, flags);
      return [...document.querySelectorAll('[data-testid=messages] li')].some((li) =>
        re.test((li.textContent ?? '').trim()),
      );
    },
    [pattern.source, pattern.flags],
    { timeout, polling: 250 },
  );
}

/** Until the autosave has every committed change on disk. */
async function waitSaved(page: Page): Promise<void> {
  await page.waitForFunction(
    () => {
      const a = window.draw2vector!.state().autosave;
      return a.pending === 0 && a.savedRevision === a.revision;
    },
    null,
    { timeout: STEP_TIMEOUT_MS, polling: 2000 },
  );
}

function now(page: Page): Promise<number> {
  return page.evaluate(() => performance.now());
}

function state(page: Page): Promise<QAState> {
  return page.evaluate(() => window.draw2vector!.state());
}

function round2(x: number): number {
  return Math.round(x * 100) / 100;
}
