import { expect, test } from '@playwright/test';
import { collectErrors, qaState, waitForLoad, waitForVectorizer } from './helpers';
import { requireSharedModels, sharedModelPath } from './sharedModels';
import {
  aim,
  distance,
  drawStroke,
  enterXr,
  frames,
  handBeforeModel,
  openXrApp,
  parseBrushLabel,
  press,
  pressPanelItem,
  type Vec3,
  xrState,
} from './xrHelpers';

/**
 * Scale-correct drawing (Mars at 1 : 215) and leaving XR with everything kept. Inside an emulated immersive
 * session, on the production build (`?xr=emulate`). Every test first checks that the profile is what it claims,
 * then drives the emulated hands and controllers. (The XR specs are split into files so that CI's workers share
 * them; each file runs its tests one after another.)
 */

test.describe('XR: scale-correct drawing and leaving', () => {
  test('draws on the Mars terrain at its 1 : 215 placement with the brush size the panel shows', async ({ page }) => {
    requireSharedModels();
    const errors = collectErrors(page);
    const state = await openXrApp(page, 'hololens2');
    await page
      .getByTestId('file-input')
      .setInputFiles(sharedModelPath('mars-landform-terrain/mars_terrain_lod3_merged.glb'));
    await waitForLoad(page, state.loadCount);
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    const xr = await enterXr(page, 'ar');
    expect(xr.placement!.ratio).toBe('1 : 215');
    expect(xr.placement!.scale).toBeCloseTo(1.5 / 323.1499, 5);
    // Aim from above and in front down at the terrain's centre.
    const centre = xr.placement!.position as Vec3;
    const origin: Vec3 = [centre[0] + 0.05, centre[1] + 0.4, centre[2] + 0.35];
    await drawStroke(page, 'right', origin, centre, [0.1, 0, 0], 12);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const after = await qaState(page);
    const stroke = after.strokes[0];
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;
    expect(samples.length).toBeGreaterThan(5);
    // On the surface: within a millionth of the terrain's size.
    // One evaluate for all samples: in XR every round trip waits for a frame of the terrain.
    const distances = await page.evaluate(
      (points) => points.map((p) => window.draw2vector!.surfaceDistance(p[0], p[1], p[2])),
      samples.map((s) => s.p),
    );
    for (const d of distances) expect(d!).toBeLessThan(323 * 1e-6);
    // The brush the panel shows (world diameter) is the stroke's model radius at the placement's scale.
    const label = (await xrState(page)).panel.items.find((i) => i.id === 'brush-size')!.label;
    const shownMm = parseBrushLabel(label);
    const worldMm = 2 * stroke.radius * xr.placement!.scale * 1000;
    expect(Math.abs(worldMm - shownMm) / shownMm).toBeLessThan(0.06);
    // Gap filling at this scale: consecutive samples at most one brush radius apart (model units).
    for (let i = 1; i < samples.length; i++)
      expect(distance(samples[i].p, samples[i - 1].p)).toBeLessThan(stroke.radius * 1.01);
    expect(errors).toEqual([]);
  });

  test('exit keeps every stroke, curve and setting, and the desktop view', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'hololens2');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    await waitForVectorizer(page);
    const desktop = await qaState(page);
    await enterXr(page, 'vr');
    const { origin, target } = await handBeforeModel(page, -0.1);
    await drawStroke(page, 'left', origin, target, [0.1, -0.03, 0], 10);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    await pressPanelItem(page, 'right', 'vectorize');
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 60_000 });
    await pressPanelItem(page, 'right', 'color-5');
    await pressPanelItem(page, 'right', 'tool-vector');
    const inXr = await qaState(page);
    await pressPanelItem(page, 'right', 'exit-xr');
    await page.waitForFunction(() => !window.draw2vector!.state().xr.presenting);
    const after = await qaState(page);
    expect(after.strokes).toEqual(inXr.strokes);
    expect(after.curves.map((c) => c.keys)).toEqual(inXr.curves.map((c) => c.keys));
    expect(after.mode).toBe('vector');
    expect(after.brush!.color).toEqual(inXr.brush!.color);
    expect(after.modelScale).toBe(desktop.modelScale);
    // The desktop view renders the model again.
    expect(await page.evaluate(() => window.draw2vector!.coverage())).toBeGreaterThan(0.05);
    expect(errors).toEqual([]);
  });

  test('a session ended by the system mid-stroke commits the stroke so far', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'hololens2');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    await enterXr(page, 'ar');
    const { origin, target } = await handBeforeModel(page, 0.1);
    await aim(page, 'right', origin, target);
    await frames(page, 20);
    await press(page, 'right', 1, 2);
    for (let i = 1; i <= 6; i++) {
      await aim(
        page,
        'right',
        [origin[0] + 0.01 * i, origin[1], origin[2]],
        [target[0] + 0.01 * i, target[1], target[2]],
      );
      await frames(page, 1);
    }
    expect((await xrState(page)).sources.find((s) => s.handedness === 'right')!.gesture).toBe('draw');
    await page.evaluate(() => window.__xrDevice!.remote.dispatch('end_session', {}));
    await page.waitForFunction(() => !window.draw2vector!.state().xr.presenting);
    const after = await qaState(page);
    expect(after.strokes).toHaveLength(1);
    expect(after.strokes[0].sampleCount).toBeGreaterThan(3);
    expect(after.history.undo).toBe(1);
    expect(errors).toEqual([]);
  });
});
