import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { type Download, expect, type Page, test } from '@playwright/test';
import type { MetricsReport } from '../src/core/metrics/report';
import { collectErrors, openApp, qaState, waitForLoad, waitForVectorizer } from './helpers';
import { drawAcross, openDrawingMenu } from './persistence';

/**
 * The Analysis panel on the built-in rock: two mouse strokes vectorized; the figures it shows are the QA handle's
 * and those of `draw2vector metrics --model rock-slab` on the strokes CSV exported through the UI; a bar selects
 * its curve and outlines the stroke; selecting another curve moves the highlight; Export metrics writes
 * metrics.csv. It docks over the 3D view without moving the toolbar, the side panel or the canvas.
 */

const ROOT = fileURLToPath(new URL('..', import.meta.url));
const dir = mkdtempSync(join(tmpdir(), 'd2v-analysis-'));
test.afterAll(() => rmSync(dir, { recursive: true, force: true }));

/** The built CLI, run as a user runs it (built once when missing, as tests/cli does). */
function cli(...args: string[]): { status: number | null; stdout: string; stderr: string } {
  if (!existsSync(join(ROOT, 'dist-cli', 'draw2vector.mjs'))) {
    const vite = join(ROOT, 'node_modules', 'vite', 'bin', 'vite.js');
    const build = spawnSync(process.execPath, [vite, 'build', '--config', 'vite.cli.config.ts'], { cwd: ROOT });
    if (build.status !== 0) throw new Error(`building the CLI failed: ${build.stderr}`);
  }
  const r = spawnSync(process.execPath, ['bin/draw2vector.mjs', ...args], { cwd: ROOT, encoding: 'utf8' });
  return { status: r.status, stdout: r.stdout, stderr: r.stderr };
}

async function downloads(page: Page, click: () => Promise<void>, count: number) {
  const got: Download[] = [];
  const onDownload = (d: Download) => got.push(d);
  page.on('download', onDownload);
  await click();
  await expect.poll(() => got.length, { timeout: 120_000 }).toBe(count);
  page.off('download', onDownload);
  return Promise.all(
    got.map(async (d) => ({ name: d.suggestedFilename(), text: readFileSync((await d.path())!, 'utf8') })),
  );
}

/** The figures of one row of a panel table, by their report field (`data-field`), as shown. */
async function rowFigures(page: Page, table: string, strokeId: string): Promise<Record<string, string>> {
  return page
    .getByTestId(table)
    .locator(`tr[data-stroke-id="${strokeId}"]`)
    .evaluate((row) =>
      Object.fromEntries(
        [...row.querySelectorAll<HTMLElement>('[data-field]')].map((e) => [e.dataset.field!, e.textContent!]),
      ),
    );
}

const waitForFigures = (page: Page, strokes: number) =>
  page.waitForFunction(
    (n) => {
      const a = window.draw2vector!.state().analysis;
      return a.open && !a.computing && a.error === null && a.strokes.length === n;
    },
    strokes,
    { timeout: 120_000 },
  );

const number = (text: string) => Number(text.replace(/[,%°\s−]/g, ''));

test.use({ viewport: { width: 1280, height: 800 } });

test('the Analysis panel shows the CLI figures, and its bars select curves and outline strokes', async ({ page }) => {
  const errors = collectErrors(page);
  await openApp(page);
  await waitForVectorizer(page);
  const layout = async () => ({
    toolbar: await page.locator('header.toolbar').boundingBox(),
    canvas: await page.getByTestId('viewport').boundingBox(),
    side: await page.locator('.panel-host').boundingBox(),
  });
  const before = await layout();

  // Empty drawing: the panel says there is nothing to measure, and so does Export metrics.
  await page.getByTestId('analysis-toggle').click();
  await page.waitForFunction(() => {
    const a = window.draw2vector!.state().analysis;
    return a.open && !a.computing;
  });
  await expect(page.getByTestId('analysis-status')).toContainText('Nothing to measure');
  await page.getByTestId('analysis-export').click();
  await expect.poll(async () => (await qaState(page)).messages.at(-1)?.text ?? '').toMatch(/Export metrics: Nothing/);
  expect((await qaState(page)).analysis.bars).toEqual([]);
  // Docked over the view: the toolbar, the side panel and the canvas stay where they were.
  expect(await layout()).toEqual(before);
  await page.getByTestId('analysis-close').click();
  expect((await qaState(page)).analysis.open).toBe(false);

  await drawAcross(page, 0.42, 1, 0.25, 0.62);
  await drawAcross(page, 0.6, 2, 0.25, 0.62);
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 2, null, { timeout: 120_000 });

  // The A key opens it again; it measures both strokes in the worker.
  await page.getByTestId('viewport').focus();
  await page.keyboard.press('a');
  await waitForFigures(page, 2);
  const state = await qaState(page);
  const analysis = state.analysis;
  expect(analysis.strokes.map((s) => s.strokeId)).toEqual(state.strokes.map((s) => s.id));
  for (const s of analysis.strokes)
    expect(s.curveId).toBe(state.curves.find((c) => c.sourceStrokeId === s.strokeId)!.id);
  expect(await layout()).toEqual(before);
  await page.screenshot({ path: test.info().outputPath('analysis-1280.png') });

  // What the panel shows is what the handle reports.
  for (const s of analysis.strokes) {
    const size = await rowFigures(page, 'analysis-table-size', s.strokeId);
    expect(number(size.freehandPointCount)).toBe(s.freehandPointCount);
    expect(number(size.keyCount)).toBe(s.keyCount);
    expect(number(size.curvePointCount)).toBe(s.curvePointCount);
    expect(number(size['dataSize.freehandBytes'])).toBe(s.dataSize.freehandBytes);
    expect(number(size['dataSize.keyBytes'])).toBe(s.dataSize.keyBytes);
    expect(size['dataSize.reductionPct']).toBe(`${s.dataSize.reductionPct.toFixed(1)} %`);
    const deviation = await rowFigures(page, 'analysis-table-deviation', s.strokeId);
    expect(deviation['deviationOnSurface.maxPctD']).toBe(`${s.deviationOnSurface!.maxPctD.toFixed(3)} %`);
    expect(deviation['deviationOnSurface.meanPctD']).toBe(`${s.deviationOnSurface!.meanPctD.toFixed(3)} %`);
    expect(deviation['deviationOnSurface.stdPctD']).toBe(`${s.deviationOnSurface!.stdPctD.toFixed(3)} %`);
    expect(deviation['deviation.curveToFreehand.maxPctD']).toBe(`${s.deviation.curveToFreehand.maxPctD.toFixed(3)} %`);
    const smooth = await rowFigures(page, 'analysis-table-smoothness', s.strokeId);
    expect(smooth['smoothness.curve.resampled.meanDeg']).toBe(s.smoothness.curve.resampled.meanDeg.toFixed(2));
    expect(smooth['smoothness.freehand.perVertex.stdDeg']).toBe(s.smoothness.freehand.perVertex.stdDeg.toFixed(2));
  }
  const headline = await page
    .getByTestId('analysis-summary')
    .locator('[data-field="total.deviationOnSurface.maxOfMaxPctD"]')
    .textContent();
  expect(headline).toBe(`${analysis.total!.deviationOnSurface!.maxOfMaxPctD.toFixed(3)} %`);
  expect(analysis.total!.deviationOnSurface!.maxOfMax).toBe(
    Math.max(...analysis.strokes.map((s) => s.deviationOnSurface!.max)),
  );

  // …and what the CLI computes from the strokes CSV exported through the UI, with the same rock.
  const csv = await downloads(
    page,
    async () => {
      await openDrawingMenu(page);
      await page.getByTestId('export-csv').click();
    },
    2,
  );
  const strokesCsv = join(dir, 'strokes.csv');
  writeFileSync(strokesCsv, csv.find((f) => /_strokes\.csv$/.test(f.name))!.text);
  await page.keyboard.press('Escape');
  const run = cli('metrics', '--freehand', strokesCsv, '--vector', strokesCsv, '--model', 'rock-slab', '--json');
  expect(run.status, run.stderr).toBe(0);
  const fromCli = JSON.parse(run.stdout) as MetricsReport;
  expect(fromCli.strokes.map((s) => s.strokeId)).toEqual(analysis.strokes.map((s) => s.strokeId));
  const close = (a: number, b: number) => expect(Math.abs(a - b)).toBeLessThanOrEqual(1e-6 * Math.max(1, Math.abs(b)));
  fromCli.strokes.forEach((c, i) => {
    const s = analysis.strokes[i];
    expect([c.freehandPointCount, c.keyCount, c.curvePointCount]).toEqual([
      s.freehandPointCount,
      s.keyCount,
      s.curvePointCount,
    ]);
    expect(c.dataSize).toEqual(s.dataSize);
    close(c.deviation.curveToFreehand.maxPctD, s.deviation.curveToFreehand.maxPctD);
    close(c.deviation.curveToFreehand.meanPctD, s.deviation.curveToFreehand.meanPctD);
    close(c.deviationOnSurface!.maxPctD, s.deviationOnSurface!.maxPctD);
    close(c.deviationOnSurface!.meanPctD, s.deviationOnSurface!.meanPctD);
    close(c.smoothness.curve.resampled.meanDeg, s.smoothness.curve.resampled.meanDeg);
    close(c.smoothness.freehand.perVertex.stdDeg, s.smoothness.freehand.perVertex.stdDeg);
  });
  close(fromCli.total.dataSize.reductionPct, analysis.total!.dataSize.reductionPct);

  // A bar of the second stroke: its curve is selected and the stroke outlined in the 3D view.
  const [first, second] = analysis.strokes;
  await page.getByTestId('analysis-chart-deviation').scrollIntoViewIfNeeded();
  const bars = (await qaState(page)).analysis.bars;
  expect(bars.filter((b) => b.chart === 'dataSize')).toHaveLength(4);
  expect(new Set(bars.map((b) => b.chart))).toEqual(new Set(['dataSize', 'deviation', 'smoothness']));
  const bar = bars.find(
    (b) => b.chart === 'deviation' && b.series === 'deviationOnSurface.maxPctD' && b.strokeId === second.strokeId,
  )!;
  expect(bar.curveId).toBe(second.curveId);
  expect(bar.height).toBeGreaterThan(0);
  await page.mouse.click(bar.x + bar.width / 2, bar.y + bar.height / 2);
  await expect.poll(async () => (await qaState(page)).selection?.curveId).toBe(second.curveId);
  let now = await qaState(page);
  expect(now.selectedCurveIds).toEqual([second.curveId]);
  expect(now.analysis.outlinedStrokeId).toBe(second.strokeId);
  expect(now.analysis.highlightedStrokeId).toBe(second.strokeId);
  expect(now.analysis.bars.filter((b) => b.highlighted).map((b) => b.strokeId)).toEqual(Array(6).fill(second.strokeId));
  await expect(page.getByTestId('analysis-table-size').locator('tr.highlighted')).toHaveAttribute(
    'data-stroke-id',
    second.strokeId,
  );
  // The outline is drawn over everything at the stroke's first sample (left of the panel): bright cyan.
  const start = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), second.strokeId))![2].p;
  const at = (await page.evaluate((p) => window.draw2vector!.modelToScreen(p), start))!;
  const [r, g, b] = await page.evaluate(({ x, y }) => window.draw2vector!.readPixel(x, y), at);
  expect(g, `pixel ${r},${g},${b}`).toBeGreaterThan(180);
  expect(b).toBeGreaterThan(180);
  expect(r).toBeLessThan(g - 60);

  // Selecting the other curve anywhere (here as a tap does, through the handle) moves the highlight and outline.
  await page.evaluate((id) => window.draw2vector!.selectCurve(id), first.curveId);
  await expect.poll(async () => (await qaState(page)).analysis.highlightedStrokeId).toBe(first.strokeId);
  now = await qaState(page);
  expect(now.analysis.outlinedStrokeId).toBe(first.strokeId);
  expect(new Set(now.analysis.bars.filter((b) => b.highlighted).map((b) => b.strokeId))).toEqual(
    new Set([first.strokeId]),
  );
  await page.evaluate(() => window.draw2vector!.selectCurve(null));
  await expect.poll(async () => (await qaState(page)).analysis.outlinedStrokeId).toBeNull();

  // Export metrics: metrics.csv with the export ZIP's schema and the figures shown.
  const [metrics] = await downloads(page, () => page.getByTestId('analysis-export').click(), 1);
  expect(metrics.name).toBe('metrics.csv');
  const rows = metrics.text.trimEnd().split('\n');
  expect(rows).toHaveLength(4);
  const header = rows[0].split(',');
  expect(header.slice(0, 3)).toEqual(['row', 'strokeId', 'closed']);
  const keyColumn = header.indexOf('keyCount');
  const onSurfaceMax = header.indexOf('deviationOnSurface_maxPctD');
  rows.slice(1, 3).forEach((row, i) => {
    const cells = row.split(',');
    expect(cells[1]).toBe(analysis.strokes[i].strokeId);
    expect(Number(cells[keyColumn])).toBe(analysis.strokes[i].keyCount);
    expect(Number(cells[onSurfaceMax])).toBe(analysis.strokes[i].deviationOnSurface!.maxPctD);
  });
  expect(rows[3].startsWith('total,')).toBe(true);

  // The drawing changes: the figures follow (an undo of the Vectorize leaves nothing to measure).
  await page.keyboard.press('Control+z');
  await page.waitForFunction(() => {
    const a = window.draw2vector!.state().analysis;
    return !a.computing && a.strokes.length === 0;
  });
  await expect(page.getByTestId('analysis-status')).toContainText('Nothing to measure');
  expect((await qaState(page)).analysis.outlinedStrokeId).toBeNull();

  // Every control of the panel has a tooltip; nothing overflows its width.
  for (const id of ['analysis-toggle', 'analysis-export', 'analysis-close'])
    expect(await page.getByTestId(id).getAttribute('title')).toMatch(/./);
  const panel = page.getByTestId('analysis-panel');
  const fits = await panel.evaluate((p) => p.scrollWidth <= p.clientWidth);
  expect(fits).toBe(true);
  expect(errors).toEqual([]);
});

test('at 1400 px the panel docks over the view and its tables fit', async ({ page }) => {
  await page.setViewportSize({ width: 1400, height: 800 });
  await openApp(page);
  await waitForVectorizer(page);
  await drawAcross(page, 0.5, 1, 0.2, 0.55);
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 120_000 });
  const canvas = await page.getByTestId('viewport').boundingBox();
  const toolbar = await page.locator('header.toolbar').boundingBox();
  await page.getByTestId('analysis-toggle').click();
  await waitForFigures(page, 1);
  expect(await page.getByTestId('viewport').boundingBox()).toEqual(canvas);
  expect(await page.locator('header.toolbar').boundingBox()).toEqual(toolbar);
  const panel = (await page.getByTestId('analysis-panel').boundingBox())!;
  expect(panel.width).toBeLessThanOrEqual(421);
  expect(panel.x + panel.width).toBeLessThanOrEqual(canvas!.x + canvas!.width + 0.5);
  for (const table of ['analysis-table-size', 'analysis-table-deviation', 'analysis-table-smoothness']) {
    const box = (await page.getByTestId(table).boundingBox())!;
    expect(box.x + box.width, table).toBeLessThanOrEqual(panel.x + panel.width + 0.5);
  }
  await page.screenshot({ path: test.info().outputPath('analysis-1400.png') });
});

test('another model opened with the panel open, and the first one again: figures, never an error', async ({ page }) => {
  const errors = collectErrors(page);
  await openApp(page);
  await waitForVectorizer(page);
  await drawAcross(page, 0.5, 1, 0.2, 0.55);
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 120_000 });
  await page.getByTestId('analysis-toggle').click();
  await waitForFigures(page, 1);
  // Every error the status line ever shows, however briefly.
  await page.evaluate(() => {
    const status = document.querySelector<HTMLElement>('[data-testid="analysis-status"]')!;
    const seen: string[] = [];
    (window as unknown as { analysisErrors: string[] }).analysisErrors = seen;
    new MutationObserver(() => {
      if (status.dataset.state === 'error') seen.push(status.textContent ?? '');
    }).observe(status, { attributes: true, childList: true, characterData: true, subtree: true });
  });
  const shownErrors = () => page.evaluate(() => (window as unknown as { analysisErrors: string[] }).analysisErrors);

  // The light rock: an empty drawing, so nothing to measure (not "could not be computed").
  let loads = (await qaState(page)).loadCount;
  await page.getByTestId('library-select').selectOption('rock-slab-lite');
  await waitForLoad(page, loads);
  await page.waitForFunction(() => {
    const a = window.draw2vector!.state().analysis;
    return a.open && !a.computing && a.error === null && a.strokes.length === 0;
  });
  await expect(page.getByTestId('analysis-status')).toContainText('Nothing to measure');
  expect((await qaState(page)).analysis.outlinedStrokeId).toBeNull();

  // Back to the rock: its drawing comes back, and so do its figures.
  loads = (await qaState(page)).loadCount;
  await page.getByTestId('library-select').selectOption('rock-slab');
  await waitForLoad(page, loads);
  await waitForFigures(page, 1);
  const state = await qaState(page);
  expect(state.analysis.strokes.map((s) => [s.strokeId, s.curveId])).toEqual([
    [state.strokes[0].id, state.curves[0].id],
  ]);
  await expect(page.getByTestId('analysis-status')).toHaveText('1 stroke measured.');
  expect(await shownErrors()).toEqual([]);
  expect(errors).toEqual([]);
});

test('a stroke whose paint Vectorize hid is measured only with Include hidden, as the export does', async ({
  page,
}) => {
  const errors = collectErrors(page);
  await openApp(page);
  await waitForVectorizer(page);
  // The first stroke's paint is hidden by its Vectorize (Bitmap after: hide); the second one keeps its paint.
  await drawAcross(page, 0.42, 1, 0.25, 0.62);
  await page.getByTestId('bitmap-policy').selectOption('hide');
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 120_000 });
  await page.getByTestId('bitmap-policy').selectOption('keep');
  await drawAcross(page, 0.6, 2, 0.25, 0.62);
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 2, null, { timeout: 120_000 });
  let state = await qaState(page);
  const [hidden, kept] = state.strokes;
  expect([hidden.visible, kept.visible]).toEqual([false, true]);
  const curveOf = (strokeId: string) => state.curves.find((c) => c.sourceStrokeId === strokeId)!.id;

  // Without Include hidden: the kept stroke only, and the status says what was left out and how to measure it.
  await page.getByTestId('analysis-toggle').click();
  await waitForFigures(page, 1);
  state = await qaState(page);
  expect(state.analysis.strokes.map((s) => [s.strokeId, s.curveId])).toEqual([[kept.id, curveOf(kept.id)]]);
  await expect(page.getByTestId('analysis-status')).toHaveText(
    '1 stroke measured. 1 curve not measured: its stroke is hidden (tick Include hidden in the Drawing menu to measure them, as the export then does).',
  );
  // Its only bar selects the curve measured.
  const bar = state.analysis.bars.find((b) => b.chart === 'deviation' && b.series === 'deviationOnSurface.maxPctD')!;
  expect(bar.curveId).toBe(curveOf(kept.id));

  // …as the exported CSV, read back by the CLI, has it: the hidden stroke is not in it.
  const exported = async () => {
    const csv = await downloads(
      page,
      async () => {
        await openDrawingMenu(page);
        await page.getByTestId('export-csv').click();
      },
      2,
    );
    const path = join(dir, `strokes-${Date.now()}.csv`);
    writeFileSync(path, csv.find((f) => /_strokes\.csv$/.test(f.name))!.text);
    await page.keyboard.press('Escape');
    const run = cli('metrics', '--freehand', path, '--vector', path, '--model', 'rock-slab', '--json');
    expect(run.status, run.stderr).toBe(0);
    return (JSON.parse(run.stdout) as MetricsReport).strokes.map((s) => s.strokeId);
  };
  expect(await exported()).toEqual([kept.id]);

  // With Include hidden: both, in the document's order, and nothing left out.
  await openDrawingMenu(page);
  await page.getByTestId('include-hidden').check();
  await page.keyboard.press('Escape');
  await waitForFigures(page, 2);
  state = await qaState(page);
  expect(state.analysis.strokes.map((s) => [s.strokeId, s.curveId])).toEqual([
    [hidden.id, curveOf(hidden.id)],
    [kept.id, curveOf(kept.id)],
  ]);
  await expect(page.getByTestId('analysis-status')).toHaveText('2 strokes measured.');
  expect(await exported()).toEqual([hidden.id, kept.id]);
  expect(errors).toEqual([]);
});
