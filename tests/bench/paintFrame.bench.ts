/**
 * Browser bench: the CPU cost of the per-frame paint submit while a freehand stroke is drawn on a
 * big mesh, in the real app (production build, like browserLoad.bench.ts).
 *
 * A generated rock of 4M triangles (1M with --quick), with normals and UVs so it is paintable, is
 * loaded through the URL field. Then, with rendering running (drawing needs frames), the real
 * mouse drags across the rock's front face, one move per rendered frame: the pace of a mouse
 * that reports about once a frame, so a frame stamps the previous frame's samples (a frame that
 * renders before the next move arrives submits nothing: the app counts it too, so frames ≥ moves).
 * The app measures the submit itself (DrawingController.frame → FreehandTool.frame: stamps to the
 * GPU, composite and dilation of the painted rectangle) and reports it as state().paintFrames;
 * the frames themselves are slow under software GL, which does not enter that number. The page is
 * served cross-origin isolated, so performance.now() resolves 5 µs (100 µs otherwise).
 *
 * The app's frame ring covers every frame drawn since the page opened, so each projection method
 * gets its own page (and its own load). With --profile, each page also draws one extra,
 * unmeasured stroke under the DevTools CPU profiler and logs where main-thread time went.
 */
import { existsSync, readFileSync } from 'node:fs';
import { writeFile } from 'node:fs/promises';
import { SourceMap, type SourceMapPayload } from 'node:module';
import { join } from 'node:path';
import type { Page } from '@playwright/test';
import type { QAState } from '../../src/qa/qaHandle';
import { type BenchEntry, type BenchOptions, once } from './bench';
import {
  type BuiltApp,
  CROSS_ORIGIN_ISOLATION,
  lowerGpuProcessPriority,
  round1,
  type ServedApp,
  startCpuProfile,
  submitModelUrl,
  waitForLoadAfter,
  withAppPage,
  withServedApp,
  writeRockGlb,
} from './browserHarness';
import { type CpuProfile, summarizeProfile } from './cpuProfile';
import { type GlFloor, glFloorPage, measureGlFloor } from './glFloor';

type Vec3 = [number, number, number];
type Method = 'spraycan' | 'mimicry';
const METHODS: Method[] = ['spraycan', 'mimicry'];

/** The drag, in model space: across the front face (z ≈ +0.225), left-high to right-low. */
const FROM: Vec3 = [-0.6, 0.7, 0.23];
const TO: Vec3 = [0.6, 0.45, 0.23];
/** The profiled stroke runs parallel, lower, so it paints fresh texels too. */
const PROFILE_OFFSET_Y = -0.15;
const STEPS = 40;
/** The machine-floor page (glFloor.ts), written into the served build. */
const FLOOR_PAGE = 'bench/gl-floor.html';
/** A 4M load slower than this falls back to the 1M rock (the brief: "a reasonable time"). */
const LOAD_BUDGET_MS = 180_000;
/** Any single frame slower than this means rendering stalled. */
const FRAME_TIMEOUT_MS = 120_000;

interface RockModel {
  label: string;
  targetTriangles: number;
  path: string;
}

const ROCK_4M: RockModel = { label: '4M', targetTriangles: 4_000_000, path: 'bench/rock-4m.glb' };
const ROCK_1M: RockModel = { label: '1M', targetTriangles: 1_000_000, path: 'bench/rock-1m.glb' };

type PaintFrames = QAState['paintFrames'];

/** The model did not load within its budget. */
class LoadTooSlow extends Error {
  override name = 'LoadTooSlow';
}

/** One method's page: the load, then one measured stroke. */
interface StrokeRun {
  method: Method;
  triangles: number;
  loadMs: number;
  paintFrames: PaintFrames;
  strokeSamples: number;
  /** Threads of the GPU process set to nice 19 before the stroke (0: not done). */
  gpuThreadsDeprioritized: number;
  /** Smallest step of performance.now() seen in the page (ms). */
  timerResolutionMs: number;
  /** Frames rendered during the drag, and the wall time per frame (software GL, for context). */
  renderedFrames: number;
  frameIntervalMs: number;
  profile?: { summary: ReturnType<typeof summarizeProfile>; breakdown: Breakdown };
}

interface Measured {
  runs: Map<Method, StrokeRun>;
  /** The machine floor (glFloor.ts): idle, and under software-GL frames about as slow as the app's. */
  floor: { idle: GlFloor; loaded: GlFloor };
}

/** Tiny triangles per frame of the loaded floor page: about a second of SwiftShader per frame here. */
const FLOOR_LOAD_TRIANGLES = 1_000_000;

export function entries(options: BenchOptions): BenchEntry[] {
  const wanted = options.quick ? ROCK_1M : ROCK_4M;
  const meta: Record<string, unknown> = {
    server: 'vite preview (production build)',
    steps: STEPS,
    pacing: 'one mouse move per rendered frame',
    loadBudgetS: LOAD_BUDGET_MS / 1000,
  };
  const measured = once(() => measure(wanted, meta, options));
  const runs = async () => (await measured()).runs;
  const floor = (which: 'idle' | 'loaded'): BenchEntry => {
    const floorMeta: Record<string, unknown> = {};
    return {
      name: `browser: paint floor, minimal stamp + composite submit as a frame's first GL work, ${which === 'idle' ? 'idle page' : '1M-triangle frames'}`,
      unit: 'ms',
      meta: floorMeta,
      async run() {
        const f = (await measured()).floor[which];
        Object.assign(floorMeta, {
          calls: f.twoPassCalls,
          frames: f.frames,
          repeatedInOneTaskUs: round1(f.twoPassRepeatedUs),
          stampOnly: { calls: f.calls, firstInFrameUs: round1(f.firstInFrameUs), repeatedUs: round1(f.repeatedUs) },
        });
        return [f.twoPassFirstInFrameUs / 1000];
      },
    };
  };
  const methods = METHODS.map((method, i) => {
    const entryMeta: Record<string, unknown> = i === 0 ? meta : {};
    return {
      name: `browser: paint submit per frame, ${method}, rock ${wanted.label}`,
      unit: 'ms',
      meta: entryMeta,
      async run() {
        const run = (await runs()).get(method)!;
        const f = run.paintFrames;
        Object.assign(entryMeta, {
          triangles: run.triangles,
          frames: f.frames,
          p95Ms: round3(f.p95Ms),
          maxMs: round3(f.maxMs),
          meanDrawCalls: round1(f.meanDrawCalls),
          strokeSamples: run.strokeSamples,
          timerResolutionUs: round1(run.timerResolutionMs * 1000),
          gpuThreadsNice19: run.gpuThreadsDeprioritized,
          samplesPerFrame: round1(run.strokeSamples / Math.max(1, f.frames)),
          renderedFrames: run.renderedFrames,
          frameIntervalMs: Math.round(run.frameIntervalMs),
          loadS: round1(run.loadMs / 1000),
          ...(run.profile ? { profile: { ...run.profile.breakdown, appTop: run.profile.summary.appTop } } : {}),
        });
        return [f.medianMs];
      },
    };
  });
  return [...methods, floor('idle'), floor('loaded')];
}

async function measure(wanted: RockModel, meta: Record<string, unknown>, options: BenchOptions): Promise<Measured> {
  const beforeServe = async (app: BuiltApp) => {
    const { triangles, glbMiB } = await writeRockGlb(app, wanted.path, wanted.targetTriangles, options.log);
    await writeFile(join(app.outDir, FLOOR_PAGE), glFloorPage());
    meta.glbMiB = glbMiB;
    return `GLB of ${triangles.toLocaleString('en-US')} triangles, ${glbMiB} MiB at /${wanted.path}`;
  };
  return withServedApp(
    options,
    meta,
    beforeServe,
    async (app) => {
      const results = new Map<Method, StrokeRun>();
      let model = wanted;
      let loadedOnce = false;
      for (const method of METHODS) {
        // The first load of a model must fit the budget; once it did, a later one may take longer.
        const budget = model === ROCK_4M && !loadedOnce ? LOAD_BUDGET_MS : 2 * LOAD_BUDGET_MS;
        let run: StrokeRun;
        try {
          run = await drawOnPage(app, model, method, budget, options);
        } catch (error) {
          if (model !== ROCK_4M || loadedOnce || !(error instanceof LoadTooSlow)) throw error;
          options.log(`the 4M rock did not load within ${LOAD_BUDGET_MS / 1000} s: falling back to the 1M rock`);
          meta.fallback = `4M load exceeded ${LOAD_BUDGET_MS / 1000} s; measured on the 1M rock`;
          model = ROCK_1M;
          const written = await writeRockGlb(app, model.path, model.targetTriangles, options.log);
          meta.glbMiB = written.glbMiB;
          run = await drawOnPage(app, model, method, 2 * LOAD_BUDGET_MS, options);
        }
        loadedOnce = true;
        results.set(method, run);
        const f = run.paintFrames;
        options.log(
          `${method}: ${f.frames} frames, paint submit median ${f.medianMs.toFixed(3)} ms, p95 ${f.p95Ms.toFixed(3)} ms, ` +
            `max ${f.maxMs.toFixed(3)} ms, ${f.meanDrawCalls.toFixed(1)} draw calls/frame, ${run.strokeSamples} samples; ` +
            `load ${round1(run.loadMs / 1000)} s, ${Math.round(run.frameIntervalMs)} ms per rendered frame`,
        );
        if (run.profile) {
          for (const line of run.profile.summary.lines) options.log(`${method} profile: ${line}`);
          for (const line of run.profile.breakdown.lines) options.log(`${method} profile: ${line}`);
        }
      }
      meta.model = `rock ${model.label}`;
      // The same browser, a page with nothing but the smallest stamp-like GL sequence per frame.
      const floorOf = async (loadTriangles: number) => {
        const context = await app.browser.newContext({ viewport: { width: 900, height: 640 } });
        const url = new URL(FLOOR_PAGE, app.base).href;
        const f = await measureGlFloor(await context.newPage(), url, loadTriangles).finally(() => context.close());
        options.log(
          `paint floor (${loadTriangles ? `${loadTriangles.toLocaleString('en-US')} triangles per frame` : 'idle'}), ` +
            `as a frame's first GL work / repeated in one task: stamps only (${f.calls} GL calls) ` +
            `${round1(f.firstInFrameUs)} / ${round1(f.repeatedUs)} µs, stamps + composite (${f.twoPassCalls} calls) ` +
            `${round1(f.twoPassFirstInFrameUs)} / ${round1(f.twoPassRepeatedUs)} µs`,
        );
        return f;
      };
      const floor = { idle: await floorOf(0), loaded: await floorOf(FLOOR_LOAD_TRIANGLES) };
      return { runs: results, floor };
    },
    { headers: CROSS_ORIGIN_ISOLATION },
  );
}

/** A fresh page: load the rock through the URL field, pick the method, draw one measured stroke. */
async function drawOnPage(
  app: ServedApp,
  model: RockModel,
  method: Method,
  loadBudgetMs: number,
  options: BenchOptions,
): Promise<StrokeRun> {
  return withAppPage(app.browser, app.base, (page, errors) =>
    // A stalled frame is often an exception in the page: name it.
    measureOnPage(page, errors, app, model, method, loadBudgetMs, options).catch((error: Error) => {
      if (errors.length && !error.message.includes('page errors'))
        error.message += ` (page errors: ${errors.join(' | ')})`;
      throw error;
    }),
  );
}

async function measureOnPage(
  page: Page,
  errors: string[],
  app: ServedApp,
  model: RockModel,
  method: Method,
  loadBudgetMs: number,
  options: BenchOptions,
): Promise<StrokeRun> {
  // Loading is not what is measured here: no software-GL frames competing with it.
  await page.evaluate(() => window.draw2vector!.setRenderingPaused(true));
  const before = (await state(page)).loadCount;
  const t0 = performance.now();
  await submitModelUrl(page, new URL(model.path, app.base).href);
  const loaded = await waitForLoadAfter(page, before, loadBudgetMs).catch((error: Error) => {
    throw error.name === 'TimeoutError' ? new LoadTooSlow(`the ${model.label} rock took > ${loadBudgetMs} ms`) : error;
  });
  const loadMs = performance.now() - t0;
  if (loaded.loadCount <= before) {
    const shown = loaded.messages.filter((m) => m.level === 'error').map((m) => m.text);
    throw new Error(`the ${model.label} rock did not load: ${[...shown, ...errors].join(' | ') || 'no message'}`);
  }
  const triangles = loaded.model?.triangleCount ?? 0;
  if (Math.abs(triangles - model.targetTriangles) > model.targetTriangles * 0.05)
    throw new Error(`loaded ${triangles} triangles, expected about ${model.label}`);
  if (!loaded.paint?.paintable) throw new Error('the loaded rock is not paintable (no UVs?)');
  options.log(`${method}: ${model.label} rock loaded in ${round1(loadMs / 1000)} s`);

  // Without isolation performance.now() ticks in 100 µs, too coarse for the 0.1 ms target.
  const clock = await page.evaluate(timerResolution);
  if (!clock.isolated) throw new Error('the page is not cross-origin isolated (COOP/COEP headers missing?)');

  if (method !== 'spraycan') await page.selectOption('[data-testid=projection]', method);
  const brush = (await state(page)).brush;
  if (brush?.projection !== method) throw new Error(`projection is ${brush?.projection}, expected ${method}`);

  // Resume rendering (on demand: this renders one frame); it uploads the mesh and compiles shaders.
  // The count is read in the same task as the resume: read in a later evaluate, the resumed frame
  // may already have rendered, and nothing would ask for the frame waited for.
  const resumedAt = await page.evaluate(() => {
    const count = window.draw2vector!.state().frameCount;
    window.draw2vector!.setRenderingPaused(false);
    return count;
  });
  const frame = await nextFrame(page, resumedAt);
  // SwiftShader would otherwise take both cores from the main thread mid-submit (see the harness).
  const gpuThreads = lowerGpuProcessPriority();

  const measured = await drag(page, FROM, TO, frame);
  const after = await state(page);
  const stroke = after.strokes.at(-1)!;
  if (stroke.projection !== method) throw new Error(`stroke was drawn with ${stroke.projection}`);
  const run: StrokeRun = {
    method,
    triangles,
    loadMs,
    paintFrames: after.paintFrames,
    strokeSamples: stroke.sampleCount,
    timerResolutionMs: clock.stepMs,
    gpuThreadsDeprioritized: gpuThreads ?? 0,
    renderedFrames: measured.frames,
    frameIntervalMs: measured.wallMs / Math.max(1, measured.frames),
  };

  if (options.profile) {
    const stop = await startCpuProfile(page);
    const offset = (p: Vec3): Vec3 => [p[0], p[1] + PROFILE_OFFSET_Y, p[2]];
    const profiled = await drag(page, offset(FROM), offset(TO), after.frameCount);
    const profile = await stop();
    run.profile = {
      summary: summarizeProfile(profile, app.outDir),
      breakdown: breakDown(profile, app.outDir, profiled.frames),
    };
  }
  if (errors.length) throw new Error(`page errors: ${errors.join(' | ')}`);
  return run;
}

/**
 * Presses at `from`, moves to `to` in {@link STEPS} moves, each after the previous move's frame
 * has rendered, and releases; waits for the stroke to be committed.
 */
async function drag(page: Page, from: Vec3, to: Vec3, frame: number): Promise<{ frames: number; wallMs: number }> {
  const [a, b] = await page.evaluate(
    ([p, q]) => [window.draw2vector!.modelToScreen(p), window.draw2vector!.modelToScreen(q)],
    [from, to],
  );
  if (!a?.inView || !b?.inView) throw new Error(`stroke ends off screen: ${JSON.stringify([a, b])}`);
  const onModel = await page.evaluate(([x, y]) => window.draw2vector!.screenToSurface(x, y) !== null, [a.x, a.y]);
  if (!onModel) throw new Error('the stroke would start off the model');
  const strokes = (await state(page)).strokes.length;

  // Hover first: its frame shows the cursor, so the press starts on a settled frame.
  await page.mouse.move(a.x, a.y);
  frame = await nextFrame(page, frame);
  const start = { frame, t: performance.now() };
  await page.mouse.down();
  for (let i = 1; i <= STEPS; i++) {
    await page.mouse.move(a.x + ((b.x - a.x) * i) / STEPS, a.y + ((b.y - a.y) * i) / STEPS);
    frame = await nextFrame(page, frame);
  }
  await page.mouse.up();
  await page.waitForFunction((n) => window.draw2vector!.state().strokes.length > n, strokes, {
    timeout: FRAME_TIMEOUT_MS,
  });
  return { frames: frame - start.frame, wallMs: performance.now() - start.t };
}

/** Waits until the app has rendered a frame after frame number `after`; returns the frame count. */
async function nextFrame(page: Page, after: number): Promise<number> {
  const count = await page.evaluate(
    ([n, timeoutMs]) =>
      new Promise<number>((resolve) => {
        const deadline = performance.now() + timeoutMs;
        const check = () => {
          const c = window.draw2vector!.state().frameCount;
          if (c > n || performance.now() > deadline) resolve(c);
          else requestAnimationFrame(check);
        };
        check();
      }),
    [after, FRAME_TIMEOUT_MS],
  );
  if (count <= after) throw new Error(`no frame after frame ${after} rendered within ${FRAME_TIMEOUT_MS / 1000} s`);
  return count;
}

function state(page: Page): Promise<QAState> {
  return page.evaluate(() => window.draw2vector!.state());
}

function round3(x: number): number {
  return Math.round(x * 1000) / 1000;
}

/** Runs in the page: whether it is cross-origin isolated, and the smallest step of its clock. */
function timerResolution(): { isolated: boolean; stepMs: number } {
  let step = Infinity;
  let last = performance.now();
  for (let i = 0; i < 200_000 && step > 0.001; i++) {
    const now = performance.now();
    if (now > last) {
      step = Math.min(step, now - last);
      last = now;
    }
  }
  return { isolated: globalThis.crossOriginIsolated === true, stepMs: step };
}

/** Where the profiled stroke's main-thread time went, per rendered frame (profiler time: inflated). */
export interface Breakdown {
  frames: number;
  /** Inclusive ms per frame: the paint submit, the pointer path, the rest of the frame's render. */
  submitMsPerFrame: number;
  pointerMsPerFrame: number;
  renderMsPerFrame: number;
  /** Within the submit: ms per frame by the deepest app function on the stack, and by leaf (self time). */
  submitByStep: { fn: string; ms: number }[];
  submitByLeaf: { fn: string; ms: number }[];
  /** Within the pointer path (mouseAdapter's frame callback → projection → gap fill → append), by app function. */
  pointerByStep: { fn: string; ms: number }[];
  lines: string[];
}

/**
 * Splits a CPU profile of a stroke into the paint submit (everything under FreehandTool.frame),
 * the pointer path (under mouseAdapter: projection, gap filling, stroke append) and the rest of
 * rendering (under Viewer.renderNow), naming the heaviest steps of each through the source maps.
 */
export function breakDown(profile: CpuProfile, buildDir: string, frames: number): Breakdown {
  const resolve = sourceResolver(buildDir);
  const parent = new Map<number, number>();
  for (const n of profile.nodes) for (const c of n.children ?? []) parent.set(c, n.id);
  const frameOf = new Map(profile.nodes.map((n) => [n.id, resolve(n.callFrame)]));
  const totals = { submit: 0, pointer: 0, render: 0 };
  const byStep = new Map<string, number>();
  const byLeaf = new Map<string, number>();
  const pointerByStep = new Map<string, number>();
  for (let i = 0; i < profile.samples.length; i++) {
    const ms = (profile.timeDeltas[i + 1] ?? 0) / 1000;
    // The stack from the leaf up, as resolved frames.
    const stack: ResolvedFrame[] = [];
    for (let id: number | undefined = profile.samples[i]; id !== undefined; id = parent.get(id))
      stack.push(frameOf.get(id)!);
    const leaf = stack[0];
    const at = (test: (f: ResolvedFrame) => boolean) => stack.findIndex(test);
    const submit = at((f) => f.source.endsWith('src/tools/FreehandTool.ts') && f.name === 'frame');
    const pointer = at((f) => f.source.endsWith('src/input/mouseAdapter.ts'));
    /** The deepest app frame at or below stack[top] (the app function doing the work), else the leaf. */
    const stepBelow = (top: number) => stack.slice(0, top + 1).find((f) => f.app)?.label ?? leaf.label;
    if (submit >= 0) {
      totals.submit += ms;
      add(byStep, stepBelow(submit), ms);
      add(byLeaf, leaf.label, ms);
    } else if (pointer >= 0) {
      totals.pointer += ms;
      add(pointerByStep, stepBelow(pointer), ms);
    } else if (at((f) => f.source.endsWith('src/scene/Viewer.ts') && f.name === 'renderNow') >= 0) {
      totals.render += ms;
    }
  }
  const perFrame = (ms: number) => Math.round((ms / Math.max(1, frames)) * 1000) / 1000;
  const top = (map: Map<string, number>, n: number) =>
    [...map]
      .sort((a, b) => b[1] - a[1])
      .slice(0, n)
      .map(([fn, ms]) => ({ fn, ms: perFrame(ms) }));
  const list = (items: { fn: string; ms: number }[]) => items.map((x) => `${x.fn} ${x.ms}`).join(', ');
  const result = {
    frames,
    submitMsPerFrame: perFrame(totals.submit),
    pointerMsPerFrame: perFrame(totals.pointer),
    renderMsPerFrame: perFrame(totals.render),
    submitByStep: top(byStep, 8),
    submitByLeaf: top(byLeaf, 8),
    pointerByStep: top(pointerByStep, 6),
  };
  return {
    ...result,
    lines: [
      `per rendered frame (${frames} frames, ms, profiler-inflated): paint submit ${result.submitMsPerFrame}, ` +
        `pointer → projection → append ${result.pointerMsPerFrame}, rest of renderNow ${result.renderMsPerFrame}`,
      `paint submit by step (ms/frame): ${list(result.submitByStep)}`,
      `paint submit by leaf (ms/frame): ${list(result.submitByLeaf)}`,
      `pointer path by step (ms/frame): ${list(result.pointerByStep)}`,
    ],
  };
}

interface ResolvedFrame {
  /** Original source path ('src/…', 'three/…'), or '' for builtins and unmapped code. */
  source: string;
  name: string;
  /** `name (source:line)`, or the builtin's name. */
  label: string;
  app: boolean;
}

/** Resolves profile call frames of the minified build to source names through its source maps. */
function sourceResolver(buildDir: string): (frame: CpuProfile['nodes'][number]['callFrame']) => ResolvedFrame {
  const maps = new Map<string, SourceMap | null>();
  const mapFor = (url: string) => {
    if (!maps.has(url)) {
      const file = `${join(buildDir, new URL(url).pathname)}.map`;
      const payload = existsSync(file) ? (JSON.parse(readFileSync(file, 'utf8')) as SourceMapPayload) : null;
      maps.set(url, payload ? new SourceMap(payload) : null);
    }
    return maps.get(url)!;
  };
  const cache = new Map<string, ResolvedFrame>();
  return (frame) => {
    const key = `${frame.url}:${frame.lineNumber}:${frame.columnNumber}:${frame.functionName}`;
    let resolved = cache.get(key);
    if (resolved) return resolved;
    const builtin = frame.functionName || '(anonymous)';
    const map = frame.url.startsWith('http') ? mapFor(frame.url) : null;
    const entry = map?.findEntry(frame.lineNumber, frame.columnNumber) as
      | { originalSource?: string; originalLine?: number; name?: string }
      | undefined;
    if (!map || !entry?.originalSource) {
      resolved = { source: '', name: builtin, label: builtin, app: false };
    } else {
      const source = entry.originalSource.replace(/^.*?(?=src\/|node_modules\/)/, '').replace(/^node_modules\//, '');
      const text = map.payload.sourcesContent?.[map.payload.sources.indexOf(entry.originalSource)] ?? '';
      const line = text.split('\n')[entry.originalLine!] ?? '';
      const declared =
        /function\s*\*?\s*([A-Za-z_$][\w$]*)/.exec(line)?.[1] ??
        /^\s*(?:(?:static|async|get|set|private|public|readonly)\s+)*([A-Za-z_$][\w$]*)\s*[(=]/.exec(line)?.[1];
      const name = entry.name ?? declared ?? builtin;
      resolved = {
        source,
        name,
        label: `${name} (${source}:${entry.originalLine! + 1})`,
        app: source.startsWith('src/'),
      };
    }
    cache.set(key, resolved);
    return resolved;
  };
}

function add(map: Map<string, number>, key: string, ms: number): void {
  map.set(key, (map.get(key) ?? 0) + ms);
}
