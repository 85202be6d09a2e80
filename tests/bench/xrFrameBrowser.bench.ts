/**
 * Browser bench: the app's own time for its XR frame work under the emulator — `state().xrFrames`, measured by
 * XrSessionController.frame around input → routing → projection → stroke append → paint submit → panel, i.e.
 * without the emulator's own frame work and without three's render of the frame (software GL, seconds per frame
 * here). The production build is served cross-origin isolated (5 µs timer); `?xr=emulate&device=quest3` gives
 * jointed hands; the generated rock of 1M triangles is loaded through the URL field; the session enters VR, the
 * right hand pinches and sweeps the rock's front for 60 frames by mimicry (one pose change per XR frame).
 */
import type { Page } from '@playwright/test';
import type { QAState } from '../../src/qa/qaHandle';
import type { BenchEntry, BenchOptions } from './bench';
import {
  CROSS_ORIGIN_ISOLATION,
  round1,
  submitModelUrl,
  waitForLoadAfter,
  withAppPage,
  withServedApp,
  writeRockGlb,
} from './browserHarness';

const ROCK = { label: '1M', targetTriangles: 1_000_000, path: 'bench/rock-1m.glb' };
const DRAW_FRAMES = 60;

type Frames = QAState['xrFrames'];

export function entries(options: BenchOptions): BenchEntry[] {
  const meta: Record<string, unknown> = {
    model: `rock ${ROCK.label}`,
    device: 'quest3 (jointed hands)',
    frames: DRAW_FRAMES,
  };
  return [
    {
      name: `browser: xr frame work (state().xrFrames), drawing by pinch, rock ${ROCK.label}`,
      unit: 'ms/frame',
      meta,
      async run() {
        const frames = await withServedApp(
          options,
          meta,
          async (app) => {
            const { triangles, glbMiB } = await writeRockGlb(app, ROCK.path, ROCK.targetTriangles, options.log);
            meta.triangles = triangles;
            return `GLB of ${triangles.toLocaleString('en-US')} triangles, ${glbMiB} MiB at /${ROCK.path}`;
          },
          (app) =>
            withAppPage(app.browser, `${app.base}?xr=emulate&device=quest3`, (page) =>
              drawInXr(page, new URL(ROCK.path, app.base).href, options),
            ),
          { headers: CROSS_ORIGIN_ISOLATION },
        );
        Object.assign(meta, {
          xrFrames: frames.frames,
          p95Ms: round3(frames.p95Ms),
          maxMs: round3(frames.maxMs),
        });
        return [frames.medianMs];
      },
    },
  ];
}

async function drawInXr(page: Page, modelUrl: string, options: BenchOptions): Promise<Frames> {
  const before = await page.evaluate(() => window.draw2vector!.state().loadCount);
  const t0 = Date.now();
  await submitModelUrl(page, modelUrl);
  const loaded = await waitForLoadAfter(page, before, 300_000);
  if (loaded.loadCount <= before) throw new Error(`the rock did not load: ${JSON.stringify(loaded.messages)}`);
  options.log(`rock loaded in ${round1((Date.now() - t0) / 1000)} s; entering VR`);
  await page.waitForFunction(() => window.draw2vector!.state().xr.supported.vr, null, { timeout: 60_000 });
  await page.click('[data-testid=xr-enter-vr]');
  await page.waitForFunction(
    () => {
      const xr = window.draw2vector!.state().xr;
      return xr.presenting && xr.placement !== null;
    },
    null,
    { timeout: 300_000 },
  );
  await page.evaluate(() => window.__xrEmulator!.setInputMode('hand'));
  await page.waitForFunction(() => window.draw2vector!.state().xr.sources.some((s) => s.kind === 'hand-joints'), null, {
    timeout: 300_000,
  });
  const t1 = Date.now();
  const samples = await page.evaluate(async (n) => {
    const emulator = window.__xrEmulator!;
    const xr = window.draw2vector!.state().xr;
    const c = xr.placement!.position;
    // From 40 cm in front of the head, above the panel, at the rock's upper front; a still hand aiming, then a sweep.
    const aim = (x: number) => {
      const o = { x: 0.1 + x, y: 1.62, z: -0.4 };
      const t = { x: c[0] + 0.1 + x, y: c[1] + 0.15, z: c[2] };
      const d = { x: t.x - o.x, y: t.y - o.y, z: t.z - o.z };
      const l = Math.hypot(d.x, d.y, d.z);
      const yaw = Math.atan2(-d.x / l, -d.z / l);
      const pitch = Math.asin(d.y / l);
      const q = {
        x: Math.cos(yaw / 2) * Math.sin(pitch / 2),
        y: Math.sin(yaw / 2) * Math.cos(pitch / 2),
        z: -Math.sin(yaw / 2) * Math.sin(pitch / 2),
        w: Math.cos(yaw / 2) * Math.cos(pitch / 2),
      };
      emulator.setPose('right', o, q);
    };
    aim(0);
    await emulator.nextFrame(10);
    emulator.pinch('right', 1);
    await emulator.nextFrame(2);
    for (let i = 1; i <= n; i++) {
      aim((i / n) * 0.3);
      await emulator.nextFrame(1);
    }
    emulator.pinch('right', 0);
    await emulator.nextFrame(3);
    const stroke = window.draw2vector!.state().strokes.at(-1);
    return stroke?.sampleCount ?? 0;
  }, DRAW_FRAMES);
  const frames = await page.evaluate(() => window.draw2vector!.state().xrFrames);
  options.log(
    `${frames.frames} XR frames in ${round1((Date.now() - t1) / 1000)} s, stroke of ${samples} samples; ` +
      `xr frame work median ${frames.medianMs.toFixed(3)} ms, p95 ${frames.p95Ms.toFixed(3)} ms`,
  );
  if (samples === 0) throw new Error('no stroke was drawn in XR');
  return frames;
}

function round3(x: number): number {
  return Math.round(x * 1000) / 1000;
}
