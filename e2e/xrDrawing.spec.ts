import { expect, test } from '@playwright/test';
import { collectErrors, qaState } from './helpers';
import {
  aim,
  distance,
  distanceToLine,
  drawStroke,
  enterXr,
  expectProfile,
  frames,
  handBeforeModel,
  openXrApp,
  pinch,
  type Vec3,
  xrState,
} from './xrHelpers';

/**
 * Drawing with hands and controllers: pinch thresholds, mimicry, triggers, gaze-and-pinch. Inside an emulated
 * immersive session, on the production build (`?xr=emulate`). Every test first checks that the profile is what it
 * claims, then drives the emulated hands and controllers. (The XR specs are split into files so that CI's workers
 * share them; each file runs its tests one after another.)
 */

test.describe('XR: drawing with hands and controllers', () => {
  for (const hand of ['right', 'left'] as const) {
    test(`quest3: a pinching ${hand} hand draws by mimicry from the ray's first hit`, async ({ page }) => {
      const errors = collectErrors(page);
      await openXrApp(page, 'quest3');
      await page.waitForFunction(() => window.draw2vector!.state().xr.supported.vr);
      await enterXr(page, 'vr');
      await page.evaluate(() => window.__xrEmulator!.setInputMode('hand'));
      await page.waitForFunction(() => {
        const xr = window.draw2vector!.state().xr;
        return xr.presenting && xr.sources.some((s) => s.kind === 'hand-joints');
      });
      const { origin, target } = await handBeforeModel(page, hand === 'right' ? 0.1 : -0.1);
      await aim(page, hand, origin, target);
      await frames(page, 30);
      const before = await xrState(page);
      const source = before.sources.find((s) => s.handedness === hand)!;
      expect(source.kind).toBe('hand-joints');
      expect(source.hasJoints).toBe(true);
      expect(source.cursor, 'the ray hits the model').not.toBeNull();
      const firstHit = source.cursor!;
      await pinch(page, hand, 1, 2);
      expect((await xrState(page)).sources.find((s) => s.handedness === hand)!.gesture).toBe('draw');
      // Translate the hand 12 cm sideways while aiming at the same surface point: the ray's hit stays, the pen
      // tip moves — a mimicry stroke follows the pen tip.
      const steps = 12;
      for (let i = 1; i <= steps; i++) {
        const o: Vec3 = [origin[0] + (0.12 * i) / steps, origin[1], origin[2]];
        await aim(page, hand, o, target);
        await frames(page, 1);
      }
      await pinch(page, hand, 0, 3);
      await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
      const state = await qaState(page);
      const stroke = state.strokes[0];
      expect(stroke.device).toBe('xr-hand');
      expect(stroke.projection).toBe('mimicry');
      const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;
      expect(distance(samples[0].p, firstHit)).toBeLessThan(0.003);
      const travelled = distance(samples[samples.length - 1].p, samples[0].p);
      expect(travelled).toBeGreaterThan(0.08);
      expect(travelled).toBeLessThan(0.16);
      // Paint at the samples' UVs.
      for (const s of [samples[0], samples[samples.length >> 1], samples[samples.length - 1]]) {
        const texel = await page.evaluate(({ mesh, uv }) => window.draw2vector!.readPaint(mesh, uv![0], uv![1]), {
          mesh: s.mesh,
          uv: s.uv,
        });
        expect(texel![3], `paint at ${s.uv}`).toBeGreaterThan(100);
      }
      expect(errors).toEqual([]);
    });
  }

  test('quest3: pinch 0.5 draws nothing, 0.95 starts, 0.78 keeps drawing, 0.6 ends', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'quest3');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.vr);
    await enterXr(page, 'vr');
    await page.evaluate(() => window.__xrEmulator!.setInputMode('hand'));
    await page.waitForFunction(() => window.draw2vector!.state().xr.sources.some((s) => s.kind === 'hand-joints'));
    const { origin, target } = await handBeforeModel(page, 0.1);
    await aim(page, 'right', origin, target);
    await frames(page, 20);
    const right = async () => (await xrState(page)).sources.find((s) => s.handedness === 'right')!;
    await pinch(page, 'right', 0.5, 3);
    expect((await right()).pressed).toBe(false);
    await pinch(page, 'right', 0.95, 3);
    expect((await right()).gesture).toBe('draw');
    await aim(page, 'right', [origin[0] + 0.03, origin[1], origin[2]], [target[0] + 0.03, target[1], target[2]]);
    await pinch(page, 'right', 0.78, 3);
    expect((await right()).pressed).toBe(true);
    expect((await qaState(page)).strokes).toHaveLength(0);
    await pinch(page, 'right', 0.6, 3);
    expect((await right()).pressed).toBe(false);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    expect(errors).toEqual([]);
  });

  test('quest3: a controller trigger draws a stroke', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'quest3');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    await enterXr(page, 'ar');
    const xr = await xrState(page);
    expect(xr.sources.every((s) => s.kind === 'controller')).toBe(true);
    const { origin, target } = await handBeforeModel(page, 0.1);
    await drawStroke(page, 'right', origin, target, [0.1, 0, 0], 10, 0.8);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const stroke = (await qaState(page)).strokes[0];
    expect(stroke.device).toBe('xr-controller');
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;
    expect(samples.length).toBeGreaterThan(5);
    expect(samples[1].pressure).toBeCloseTo(0.8, 2);
    expect(errors).toEqual([]);
  });

  test('visionpro: a gaze-and-pinch stroke starts at the gaze and follows the pinching hand', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'visionpro');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.vr);
    await enterXr(page, 'vr');
    await expectProfile(page, 'visionpro');
    const { centre } = await handBeforeModel(page, 0);
    const gaze: Vec3 = [centre[0] - 0.1, centre[1] + 0.1, centre[2]];
    await page.evaluate((g) => window.__xrEmulator!.gazeAt({ x: g[0], y: g[1], z: g[2] }), gaze);
    await page.evaluate(() => window.__xrEmulator!.setPose('right', { x: 0.15, y: 1.3, z: -0.35 }));
    await frames(page, 3);
    await pinch(page, 'right', 1, 3);
    const during = await xrState(page);
    expect(during.sources).toHaveLength(1);
    expect(during.sources[0].kind).toBe('transient');
    expect(during.sources[0].targetRayMode).toBe('transient-pointer');
    expect(during.sources[0].gesture).toBe('draw');
    for (let i = 1; i <= 10; i++) {
      await page.evaluate((x) => window.__xrEmulator!.setPose('right', { x, y: 1.3, z: -0.35 }), 0.15 + i * 0.01);
      await frames(page, 1);
    }
    await pinch(page, 'right', 0, 3);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    expect((await xrState(page)).sources).toHaveLength(0);
    const stroke = (await qaState(page)).strokes[0];
    expect(stroke.device).toBe('xr-hand');
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;
    // The first sample is where the gaze ray (head → gaze point) met the surface: on that line.
    const head = await page.evaluate(() => window.__xrEmulator!.headPose().position);
    const first = (await page.evaluate((p) => window.draw2vector!.modelToWorld(p), samples[0].p as Vec3))!;
    expect(distanceToLine(first, [head.x, head.y, head.z], gaze)).toBeLessThan(0.005);
    const travelled = distance(samples[samples.length - 1].p, samples[0].p);
    expect(travelled).toBeGreaterThan(0.07);
    expect(travelled).toBeLessThan(0.14);
    expect(errors).toEqual([]);
  });
});
