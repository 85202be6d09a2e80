/**
 * Shared plumbing of the browser benches: Chromium with software WebGL, a production build of the
 * app (`vite build` into a temp directory) served by `vite preview`, generated GLBs written next
 * to the build (so the preview server streams them like any static asset: same origin, real
 * Content-Length), fresh pages on the app, loads through the URL field and CPU profiles.
 */
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { mkdir, mkdtemp, rm, writeFile } from 'node:fs/promises';
import { setPriority, tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { type Browser, chromium, type Page } from '@playwright/test';
import { build, preview } from 'vite';
import type { QAState } from '../../src/qa/qaHandle';
import { buildGlb } from '../helpers/glb';
import { type BenchOptions, BenchSkip } from './bench';
import type { CpuProfile } from './cpuProfile';
import { rockFixture } from './fixtures';

export const LAUNCH_ARGS = [
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-background-networking',
  '--no-first-run',
  // performance.memory exact and current (else bucketed and cached): the app's phase timers note heap changes with it.
  '--enable-precise-memory-info',
];

/** The built app, before it is served: files can still be added next to the build. */
export interface BuiltApp {
  browser: Browser;
  /** The build's directory (the served root; its source maps name profile frames). */
  outDir: string;
}

/**
 * Response headers that make the page cross-origin isolated: `performance.now()` then ticks in
 * 5 µs instead of 100 µs, fine enough for sub-millisecond per-frame costs.
 */
export const CROSS_ORIGIN_ISOLATION = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

/** The built app, served. */
export interface ServedApp extends BuiltApp {
  /** The preview server's URL, ending in '/'. */
  base: string;
}

/**
 * Launches Chromium, builds the app, lets `beforeServe` add files to the build (it may return a
 * note for the "serving" log line), serves it and runs `body`; everything is torn down after.
 * Throws {@link BenchSkip} when Chromium is missing or does not start, or the build fails.
 * Sets `meta.chromium`. `serve.headers` are sent with every response of the preview server.
 */
export async function withServedApp<T>(
  options: BenchOptions,
  meta: Record<string, unknown>,
  beforeServe: (app: BuiltApp) => Promise<string | undefined>,
  body: (app: ServedApp) => Promise<T>,
  serve: { headers?: Record<string, string> } = {},
): Promise<T> {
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

    const note = await beforeServe({ browser, outDir });

    // The config's preview port (4173) unless it is taken, e.g. by a preview someone else runs.
    server = await preview({
      root,
      logLevel: 'error',
      build: { outDir },
      preview: { strictPort: false, ...(serve.headers ? { headers: serve.headers } : {}) },
    });
    const base = server.resolvedUrls?.local[0];
    if (!base) throw new Error('vite preview did not report its URL');
    options.log(`serving ${base}${note ? ` (${note})` : ''}`);

    return await body({ browser, outDir, base });
  } finally {
    await browser?.close();
    await server?.close();
    await rm(outDir, { recursive: true, force: true });
  }
}

/**
 * Writes the generated rock (untextured, with normals and UVs) of about `targetTriangles`
 * triangles as a GLB at `path` inside the build. The preview server serves files added while it
 * runs too (sirv in dev mode), so this works before and after serving.
 */
export async function writeRockGlb(
  app: BuiltApp,
  path: string,
  targetTriangles: number,
  log: (message: string) => void,
): Promise<{ triangles: number; glbMiB: number }> {
  const fixture = rockFixture(targetTriangles, log);
  const rock = await fixture.mesh();
  const glb = buildGlb([{ positions: rock.positions, index: rock.index, normals: rock.normals, uvs: rock.uvs }]);
  const file = resolve(app.outDir, path);
  await mkdir(dirname(file), { recursive: true });
  await writeFile(file, new Uint8Array(glb));
  return { triangles: fixture.triangles, glbMiB: Math.round((glb.byteLength / 1024 ** 2) * 10) / 10 };
}

/**
 * Opens the app in a fresh context (900 × 640), waits for its start-up load and runs `body`;
 * the context is closed after. `errors` collects uncaught page exceptions.
 */
export async function withAppPage<T>(
  browser: Browser,
  base: string,
  body: (page: Page, errors: string[]) => Promise<T>,
): Promise<T> {
  const context = await browser.newContext({ viewport: { width: 900, height: 640 } });
  try {
    const page = await context.newPage();
    const errors: string[] = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(base);
    await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 180_000 });
    return await body(page, errors);
  } finally {
    await context.close();
  }
}

/**
 * As {@link withAppPage}, in a browser profile on disk (IndexedDB written to disk as for a user; the default
 * contexts keep it in memory). The profile is deleted after.
 */
export async function withPersistentAppPage<T>(url: string, body: (page: Page) => Promise<T>): Promise<T> {
  const executablePath =
    process.env.CHROMIUM_PATH ?? (existsSync('/usr/bin/chromium') ? '/usr/bin/chromium' : undefined);
  const profile = await mkdtemp(join(tmpdir(), 'draw2vector-profile-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath,
    args: LAUNCH_ARGS,
    viewport: { width: 900, height: 640 },
  });
  try {
    const page = context.pages()[0] ?? (await context.newPage());
    // A bench step that stalls says why: the page's uncaught errors go to the bench's output as they happen.
    page.on('pageerror', (error) => console.error(`  ! page error: ${error.message}`));
    await page.goto(url);
    await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 180_000 });
    return await body(page);
  } finally {
    await context.close();
    await rm(profile, { recursive: true, force: true });
  }
}

/** Types a model URL into the URL field and submits it. */
export async function submitModelUrl(page: Page, url: string): Promise<void> {
  await page.fill('[data-testid=url-input]', url);
  await page.click('[data-testid=url-load]');
}

/**
 * Waits until the app is no longer loading and either loadCount has grown past `before` or an
 * error message shows; returns the state then (check loadCount: this does not throw on errors).
 */
export async function waitForLoadAfter(page: Page, before: number, timeoutMs: number): Promise<QAState> {
  await page.waitForFunction(
    (n) => {
      const s = window.draw2vector!.state();
      return !s.loading && (s.loadCount > n || s.messages.some((m) => m.level === 'error'));
    },
    before,
    { timeout: timeoutMs, polling: 250 },
  );
  return page.evaluate(() => window.draw2vector!.state());
}

/** Starts the DevTools CPU profiler on a page (250 µs sampling); the returned function stops it. */
export async function startCpuProfile(page: Page): Promise<() => Promise<CpuProfile>> {
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Profiler.enable');
  await cdp.send('Profiler.setSamplingInterval', { interval: 250 });
  await cdp.send('Profiler.start');
  return async () => {
    const { profile } = await cdp.send('Profiler.stop');
    await cdp.detach();
    return profile as CpuProfile;
  };
}

/**
 * Linux only: drops every thread of the GPU processes of the Chromium this bench launched to the
 * lowest scheduling priority (nice 19). Under software GL the GPU process rasterizes on every
 * core at a raised priority, so a page's main thread waits for a core in the middle of short
 * sections it times; at nice 19 it still gets every idle cycle, so frames barely slow down.
 * Threads started later inherit the priority of the thread that starts them. Returns the number
 * of threads changed, or null where this cannot be done (not Linux, no GPU process found).
 */
export function lowerGpuProcessPriority(): number | null {
  if (process.platform !== 'linux') return null;
  const parents = new Map<number, number>();
  const pids: number[] = [];
  for (const name of readdirSync('/proc')) {
    if (!/^\d+$/.test(name)) continue;
    try {
      // /proc/<pid>/stat: "pid (comm) state ppid …"; comm may contain spaces and parentheses.
      const stat = readFileSync(`/proc/${name}/stat`, 'utf8');
      parents.set(Number(name), Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]));
      pids.push(Number(name));
    } catch {
      // The process ended meanwhile.
    }
  }
  const ours = (pid: number) => {
    for (let p = parents.get(pid); p !== undefined && p > 1; p = parents.get(p)) if (p === process.pid) return true;
    return false;
  };
  let changed = 0;
  for (const pid of pids) {
    if (!ours(pid)) continue;
    try {
      // Chromium rewrites its command line into one string, so look for the flag as text.
      if (!readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes('--type=gpu-process')) continue;
      for (const tid of readdirSync(`/proc/${pid}/task`)) {
        setPriority(Number(tid), 19);
        changed++;
      }
    } catch {
      // The process or thread ended meanwhile.
    }
  }
  return changed || null;
}

export function round1(x: number): number {
  return Math.round(x * 10) / 10;
}
