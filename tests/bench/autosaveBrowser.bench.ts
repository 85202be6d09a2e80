/**
 * Browser bench: from a committed change to its durable save. Each stroke drawn with the mouse on the light rock
 * (24k triangles) is committed to the document, whose listener starts the IndexedDB write in the same task;
 * `state().autosave.lastWrite.ms` is the time from there to the transaction's `complete` with strict durability
 * (the data is on disk; a browser profile on disk, as a user's). Short strokes (one pass across 40 % of the view, ~240 samples) and long ones (ten passes, ~2,400 samples).
 */
import type { Page } from '@playwright/test';
import { type BenchEntry, type BenchOptions, median, once } from './bench';
import { withPersistentAppPage, withServedApp } from './browserHarness';

interface SaveRun {
  short: number[];
  long: number[];
  samples: { short: number; long: number };
}

export function entries(options: BenchOptions): BenchEntry[] {
  const strokes = options.quick ? 3 : 10;
  const meta: Record<string, unknown> = { model: 'rock-slab-lite (24k triangles)', strokes, durability: 'strict' };
  const runs = once(() =>
    withServedApp(
      options,
      meta,
      async () => undefined,
      (app) => withPersistentAppPage(`${app.base}?model=rock-slab-lite`, (page) => measure(page, strokes)),
    ),
  );
  return [
    {
      name: 'browser: change → durable autosave, one stroke (~240 samples)',
      unit: 'ms',
      meta,
      async run() {
        const r = await runs();
        meta.shortSamples = r.samples.short;
        return r.short;
      },
    },
    {
      name: 'browser: change → durable autosave, one long stroke (~2,400 samples)',
      unit: 'ms',
      meta,
      async run() {
        const r = await runs();
        meta.longSamples = r.samples.long;
        meta.longMedianMs = median(r.long);
        return r.long;
      },
    },
  ];
}

async function measure(page: Page, strokes: number): Promise<SaveRun> {
  const box = (await page.locator('[data-testid=viewport]').boundingBox())!;
  const out: SaveRun = { short: [], long: [], samples: { short: 0, long: 0 } };
  for (const kind of ['short', 'long'] as const) {
    for (let i = 0; i < strokes; i++) {
      const y = box.y + box.height * (0.4 + (0.2 * i) / strokes);
      const saved = await page.evaluate(() => window.draw2vector!.state().autosave.savedRevision);
      await page.mouse.move(box.x + box.width * 0.3, y);
      await page.mouse.down();
      const passes = kind === 'short' ? 1 : 10;
      for (let p = 0; p < passes; p++)
        await page.mouse.move(box.x + box.width * (p % 2 === 0 ? 0.7 : 0.3), y + p, { steps: 60 });
      await page.mouse.up();
      await page.waitForFunction((n) => window.draw2vector!.state().autosave.savedRevision > n, saved);
      const state = await page.evaluate(() => window.draw2vector!.state());
      out[kind].push(state.autosave.lastWrite!.ms);
      out.samples[kind] = state.strokes[state.strokes.length - 1].sampleCount;
    }
  }
  return out;
}
