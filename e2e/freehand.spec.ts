import { expect, type Page, test } from '@playwright/test';
import type { QASample } from '../src/qa/qaHandle';
import { collectErrors, openApp, qaState, waitForLoad } from './helpers';
import { requireSharedModels, sharedModelPath } from './sharedModels';

// Its tests are independent (each opens its own page): let CI's workers share them instead of one worker running
// the whole file while the others wait.
test.describe.configure({ mode: 'parallel' });

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;
const hitAt = (page: Page, x: number, y: number) =>
  page.evaluate(([a, b]) => window.draw2vector!.screenToSurface(a, b), [x, y]);

async function drag(page: Page, from: { x: number; y: number }, to: { x: number; y: number }, steps: number) {
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(to.x, to.y, { steps });
  await page.mouse.up();
}

/** Distance from a point to the polyline through a stroke's samples (model space). */
function distanceToStroke(p: Vec3, samples: QASample[]): number {
  let best = Infinity;
  for (let i = 0; i < samples.length; i++) {
    const a = samples[Math.max(0, i - 1)].p;
    const b = samples[i].p;
    const ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    const len2 = ab[0] ** 2 + ab[1] ** 2 + ab[2] ** 2;
    const t = len2 > 0 ? Math.min(1, Math.max(0, (ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / len2)) : 0;
    best = Math.min(best, Math.hypot(ap[0] - ab[0] * t, ap[1] - ab[1] * t, ap[2] - ab[2] * t));
  }
  return best;
}

/** Paint alpha of the active layer at the surface point under a screen position (null off the model). */
async function paintAlphaUnder(
  page: Page,
  x: number,
  y: number,
): Promise<{ alpha: number; rgb: Vec3; point: Vec3 } | null> {
  const hit = await hitAt(page, x, y);
  if (!hit?.uv) return null;
  const state = await qaState(page);
  const texel = await page.evaluate(
    ([mesh, u, v, layer]) => window.draw2vector!.readPaint(mesh as number, u as number, v as number, layer as string),
    [hit.meshIndex, hit.uv[0], hit.uv[1], state.activeLayerId!],
  );
  return { alpha: texel![3], rgb: [texel![0], texel![1], texel![2]], point: hit.point };
}

/**
 * Checks paint against the stroke geometry around screen points along it: texels within 0.7 r
 * of the stroke are painted, texels beyond 1.3 r are not (r = brush radius, model units).
 * Probes every pixel across the stroke, so the brush edge is sampled on both sides.
 */
async function expectPaintFollowsStroke(
  page: Page,
  strokeId: string,
  along: { x: number; y: number }[],
  radius: number,
) {
  const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), strokeId))!;
  const probes = await page.evaluate((points) => {
    const qa = window.draw2vector!;
    const out: { point: [number, number, number]; alpha: number }[] = [];
    for (const p of points) {
      for (let dy = -30; dy <= 30; dy++) {
        const hit = qa.screenToSurface(p.x, p.y + dy);
        if (!hit?.uv) continue;
        out.push({ point: hit.point, alpha: qa.readPaint(hit.meshIndex, hit.uv[0], hit.uv[1])![3] });
      }
    }
    return out;
  }, along);
  let inside = 0;
  let outside = 0;
  for (const probe of probes) {
    const d = distanceToStroke(probe.point, samples);
    if (d < 0.7 * radius) {
      expect(probe.alpha, `painted at ${d.toFixed(4)} from the stroke`).toBeGreaterThan(200);
      inside++;
    } else if (d > 1.3 * radius) {
      expect(probe.alpha, `unpainted at ${d.toFixed(4)} from the stroke`).toBe(0);
      outside++;
    }
  }
  expect(inside).toBeGreaterThan(along.length);
  expect(outside).toBeGreaterThan(along.length * 10);
}

test.describe('freehand drawing on the default rock', () => {
  test('paint lands under the cursor, within the brush radius, and the stroke is fully recorded', async ({ page }) => {
    const errors = collectErrors(page);
    await openApp(page);
    const a = await screenOf(page, [-0.6, 0.8, 0.24]);
    const b = await screenOf(page, [0.3, 0.5, 0.24]);
    await drag(page, a, b, 30);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const s = await qaState(page);
    const stroke = s.strokes[0];
    expect(stroke.device).toBe('mouse');
    expect(stroke.projection).toBe('spraycan');
    expect(stroke.layerId).toBe(s.activeLayerId);
    expect(stroke.radius).toBeCloseTo(s.brush!.radius, 9);

    // Every sample is complete and sane.
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;
    expect(samples.length).toBe(stroke.sampleCount);
    let lastT = -1;
    for (const x of samples) {
      for (const v of [...x.p, ...x.n, ...x.rayOrigin, ...x.rayDir, x.t, x.pressure])
        expect(Number.isFinite(v)).toBe(true);
      expect(Math.hypot(...x.n)).toBeCloseTo(1, 5);
      expect(Math.hypot(...x.rayDir)).toBeCloseTo(1, 5);
      expect(x.uv).not.toBeNull();
      expect(x.mesh).toBe(0);
      expect(x.face).toBeGreaterThanOrEqual(0);
      expect(x.t).toBeGreaterThanOrEqual(lastT);
      expect(x.pressure).toBe(0.5);
      lastT = x.t;
      // The point lies on the front face, where the drag went, in the file's coordinates.
      expect(x.p[2]).toBeGreaterThan(0.18);
    }

    const along = Array.from({ length: 6 }, (_, i) => ({
      x: a.x + ((b.x - a.x) * (i + 1)) / 7,
      y: a.y + ((b.y - a.y) * (i + 1)) / 7,
    }));
    await expectPaintFollowsStroke(page, stroke.id, along, stroke.radius);
    // The brush colour arrives as linear, premultiplied paint.
    const centre = await paintAlphaUnder(page, along[2].x, along[2].y);
    expect(centre!.rgb[0]).toBeGreaterThan(200);
    expect(centre!.rgb[1]).toBeLessThan(30);
    // And it shows on screen: the rendered pixel on the stroke is red.
    const [r, g] = await page.evaluate(([x, y]) => window.draw2vector!.readPixel(x, y), [along[2].x, along[2].y]);
    expect(r).toBeGreaterThan(g + 80);
    await page.screenshot({ path: 'test-results/freehand-rock.png' });
    expect(errors).toEqual([]);
  });

  test('a fast drag stays continuous: gap filling paints along the surface', async ({ page }) => {
    await openApp(page);
    const a = await screenOf(page, [-0.8, 0.3, 0.24]);
    const b = await screenOf(page, [0.8, 0.9, 0.24]);
    await drag(page, a, b, 3);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const s = await qaState(page);
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), s.strokes[0].id))!;
    expect(samples.some((x) => x.filled)).toBe(true);
    // Consecutive samples are at most half a brush radius apart (plus rounding).
    for (let i = 1; i < samples.length; i++) {
      const [p, q] = [samples[i - 1].p, samples[i].p];
      expect(Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2])).toBeLessThan(s.strokes[0].radius * 0.51);
    }
    for (let i = 1; i < 40; i++) {
      const paint = await paintAlphaUnder(page, a.x + ((b.x - a.x) * i) / 40, a.y + ((b.y - a.y) * i) / 40);
      expect(paint?.alpha, `paint at ${i}/40 along the fast drag`).toBeGreaterThan(200);
    }
  });

  test('colour and size changes apply; clear empties the layer; layers add, hide and delete', async ({ page }) => {
    await openApp(page);
    await page.getByTestId('brush-color').fill('#10e040');
    const before = (await qaState(page)).brush!.radius;
    await page.getByTestId('brush-size').fill('800');
    const s0 = await qaState(page);
    expect(s0.brush!.radius).toBeGreaterThan(before * 2);
    await expect(page.getByTestId('mode-banner')).toContainText(/Freehand · brush Ø \d+(\.\d)? (mm|cm)/);
    await expect(page.getByTestId('brush-size-label')).toHaveText(/Ø \d/);

    const a = await screenOf(page, [-0.5, 0.6, 0.24]);
    const b = await screenOf(page, [0.4, 0.6, 0.24]);
    await drag(page, a, b, 20);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const s1 = await qaState(page);
    expect(s1.strokes[0].color[1]).toBeCloseTo(0xe0 / 255, 3);
    expect(s1.strokes[0].radius).toBeCloseTo(s0.brush!.radius, 9);
    const mid = { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
    const paint = await paintAlphaUnder(page, mid.x, mid.y);
    expect(paint!.rgb[1]).toBeGreaterThan(paint!.rgb[0] + 100);
    await expectPaintFollowsStroke(page, s1.strokes[0].id, [mid], s1.strokes[0].radius);

    // Hide the layer: the screen shows the rock again; show it: the stroke is back.
    const greenness = async () => {
      const [r, g] = await page.evaluate(([x, y]) => window.draw2vector!.readPixel(x, y), [mid.x, mid.y]);
      return g - r;
    };
    const shown = await greenness();
    expect(shown).toBeGreaterThan(60);
    await page.getByTestId('layer-visible').first().uncheck();
    expect(await greenness()).toBeLessThan(shown - 60);
    await page.getByTestId('layer-visible').first().check();

    // A second layer takes the next stroke; deleting it removes that stroke only.
    await page.getByTestId('layer-add').click();
    const s2 = await qaState(page);
    expect(s2.layers).toHaveLength(2);
    expect(s2.activeLayerId).not.toBe(s1.activeLayerId);
    const c = await screenOf(page, [-0.5, 0.3, 0.24]);
    const d = await screenOf(page, [0.4, 0.3, 0.24]);
    await drag(page, c, d, 15);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 2);
    expect((await qaState(page)).strokes[1].layerId).toBe(s2.activeLayerId);
    await page.getByTestId('layer-item').first().getByTestId('layer-delete').click();
    const s3 = await qaState(page);
    expect(s3.layers).toHaveLength(1);
    expect(s3.strokes).toHaveLength(1);

    // Clear: the active layer empties, on the GPU too.
    await page.getByTestId('clear-layer').click();
    const s4 = await qaState(page);
    expect(s4.strokes).toEqual([]);
    const texels = await page.evaluate(() => window.draw2vector!.paintedTexels(0));
    expect(texels!.count).toBe(0);
  });
});

test('freehand drawing on a textured real scan (Smithsonian USNM 1145291, Draco)', async ({ page }) => {
  requireSharedModels();
  const errors = collectErrors(page);
  const before = await openApp(page);
  await page
    .getByTestId('file-input')
    .setInputFiles(sharedModelPath('smithsonian-usnm-1145291/USNM_1145291-150k-2048-medium-100k-2048_draco.glb'));
  const s = await waitForLoad(page, before.loadCount);
  expect(s.paint?.paintable).toBe(true);
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  // Find a stretch of surface through the centre of the view to draw along.
  const a = { x: cx - 40, y: cy };
  const b = { x: cx + 40, y: cy };
  expect(await hitAt(page, a.x, a.y)).not.toBeNull();
  expect(await hitAt(page, b.x, b.y)).not.toBeNull();
  await drag(page, a, b, 20);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const stroke = (await qaState(page)).strokes[0];
  // The scan is 0.38 m across: the default brush is a fraction of that, in its own units.
  expect(stroke.radius).toBeLessThan(0.01);
  const paint = await paintAlphaUnder(page, cx, cy);
  expect(paint?.alpha).toBeGreaterThan(200);
  await page.screenshot({ path: 'test-results/freehand-smithsonian.png' });
  expect(errors).toEqual([]);
});

test('strokes cross UV seams without gaps: over the rock edge from the front face to the top', async ({ page }) => {
  await openApp(page);
  const a = await screenOf(page, [-0.2, 0.95, 0.24]);
  const b = await screenOf(page, [0.1, 1.16, -0.05]);
  await drag(page, a, b, 25);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length >= 1);
  const s = await qaState(page);
  const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), s.strokes[0].id))!;
  // The stroke crossed from the front chart to the top chart: a jump in UV between neighbours.
  let seamJumps = 0;
  for (let i = 1; i < samples.length; i++) {
    const [u0, v0] = samples[i - 1].uv!;
    const [u1, v1] = samples[i].uv!;
    if (Math.hypot(u1 - u0, v1 - v0) > 0.05) seamJumps++;
  }
  expect(seamJumps).toBeGreaterThanOrEqual(1);
  // On screen the line is unbroken across the edge: every probe along it that is on the rock is red.
  for (let i = 1; i < 24; i++) {
    const x = a.x + ((b.x - a.x) * i) / 24;
    const y = a.y + ((b.y - a.y) * i) / 24;
    if (!(await hitAt(page, x, y))) continue;
    const [r, g, bl] = await page.evaluate(([px, py]) => window.draw2vector!.readPixel(px, py), [x, y]);
    expect(r, `red at ${i}/24 across the seam`).toBeGreaterThan(g + 60);
    expect(r).toBeGreaterThan(bl + 60);
  }
  await page.screenshot({ path: 'test-results/freehand-seam.png' });
});

test('a drag that leaves the model ends the stroke there and starts a new one when it returns', async ({ page }) => {
  await openApp(page);
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const a = await screenOf(page, [-0.5, 0.6, 0.24]);
  const off = { x: box.x + 15, y: a.y };
  const back = await screenOf(page, [-0.3, 0.5, 0.24]);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move(off.x, off.y, { steps: 10 });
  await page.mouse.move(back.x, back.y, { steps: 10 });
  await page.mouse.up();
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 2);
  const s = await qaState(page);
  for (const st of s.strokes) {
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), st.id))!;
    for (const x of samples) for (const v of [...x.p, ...x.n, ...x.rayDir, x.t]) expect(Number.isFinite(v)).toBe(true);
  }
});

test('multi-mesh scans paint continuously across tiles (Mars, 220 meshes)', async ({ page }) => {
  requireSharedModels();
  const before = await openApp(page);
  await page
    .getByTestId('file-input')
    .setInputFiles(sharedModelPath('mars-landform-terrain/mars_terrain_leaf_tiles_merged.glb'));
  const s = await waitForLoad(page, before.loadCount);
  expect(s.paint?.paintable).toBe(true);
  const box = (await page.getByTestId('viewport').boundingBox())!;
  // Draw along the widest stretch of terrain through the middle of the view.
  const y = box.y + box.height / 2;
  const xs: number[] = [];
  for (let x = box.x + box.width * 0.2; x < box.x + box.width * 0.8; x += 8) if (await hitAt(page, x, y)) xs.push(x);
  expect(xs.length).toBeGreaterThan(20);
  const a = { x: xs[0] + 4, y };
  const b = { x: xs[xs.length - 1] - 4, y };
  await drag(page, a, b, 30);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length >= 1);
  await page.screenshot({ path: 'test-results/freehand-mars.png' });
  const strokes = (await qaState(page)).strokes;
  const meshes = new Set<number>();
  let switches = 0;
  const all: QASample[] = [];
  for (const st of strokes) {
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), st.id))!;
    for (let i = 0; i < samples.length; i++) {
      meshes.add(samples[i].mesh);
      if (i > 0 && samples[i].mesh !== samples[i - 1].mesh) {
        switches++;
        // Continuous across the tile boundary: no gap between the last sample on one tile and the first on the next.
        const [p, q] = [samples[i - 1].p, samples[i].p];
        expect(Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2])).toBeLessThan(st.radius * 0.51);
      }
    }
    all.push(...samples);
  }
  expect(meshes.size).toBeGreaterThanOrEqual(3);
  expect(switches).toBeGreaterThanOrEqual(2);
  // Wherever the stroke passed, on whichever tile, the paint shows on screen.
  let checked = 0;
  for (let i = 1; i < 30; i++) {
    const x = a.x + ((b.x - a.x) * i) / 30;
    const hit = await hitAt(page, x, y);
    if (!hit || distanceToStroke(hit.point, all) > 0.5 * strokes[0].radius) continue;
    checked++;
    const [r, g, bl] = await page.evaluate(([px, py]) => window.draw2vector!.readPixel(px, py), [x, y]);
    expect(r - Math.max(g, bl), `red on screen at ${i}/30 (tile ${hit.meshIndex})`).toBeGreaterThan(60);
  }
  expect(checked).toBeGreaterThan(15);
  await page.screenshot({ path: 'test-results/freehand-mars.png' });
});
