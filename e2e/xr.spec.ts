import { expect, test } from '@playwright/test';
import { collectErrors, qaState } from './helpers';
import { enterXr, expectProfile, openXrApp, pressPanelItem, xrState } from './xrHelpers';

/**
 * Entering and leaving XR on every profile, and the README's example. Inside an emulated immersive session, on the
 * production build (`?xr=emulate`). Every test first checks that the profile is what it claims, then drives the
 * emulated hands and controllers. (The XR specs are split into files so that CI's workers share them; each file
 * runs its tests one after another.)
 */

test.describe('XR: enter and leave', () => {
  for (const [device, modes] of [
    ['hololens2', ['ar', 'vr']],
    ['quest3', ['ar', 'vr']],
    ['visionpro', ['vr']],
  ] as const) {
    test(`${device}: enters and exits in ${modes.join(' and ')}, restoring the placement`, async ({ page }) => {
      const errors = collectErrors(page);
      await openXrApp(page, device);
      await page.waitForFunction(() => {
        const s = window.draw2vector!.state().xr.supported;
        return s.ar || s.vr;
      });
      const supported = (await qaState(page)).xr.supported;
      expect(supported).toEqual({ ar: modes.includes('ar' as never), vr: true });
      await expect(page.getByTestId('xr-enter-ar')).toBeVisible({ visible: modes.includes('ar' as never) });
      const entries = [...modes, modes[0]]; // the last entry checks that re-entering restores the placement
      for (const [index, mode] of entries.entries()) {
        const xr = await enterXr(page, mode);
        await expectProfile(page, device);
        expect(xr.mode).toBe(`immersive-${mode}`);
        expect(xr.referenceSpace).toBe('local-floor');
        const head = await page.evaluate(() => window.__xrEmulator!.headPose().position);
        const p = xr.placement!.position;
        expect(Math.hypot(p[0] - head.x, p[2] - head.z), JSON.stringify({ p, head, mode })).toBeCloseTo(1.2, 2);
        expect(xr.panel.visible).toBe(true);
        if (index === 0) {
          // The rock (2 m) stands at 1:1, 1.2 m in front of the head; scale it up once before leaving.
          expect(xr.placement!.ratio).toBe('1 : 1');
          await pressPanelItem(page, 'right', 'scale-up');
          expect((await xrState(page)).placement!.scale).toBeCloseTo(1.25, 9);
        } else {
          expect(xr.placement!.scale, 'the last placement is restored').toBeCloseTo(1.25, 9);
        }
        await pressPanelItem(page, 'right', 'exit-xr');
        await page.waitForFunction(() => !window.draw2vector!.state().xr.presenting);
      }
      const after = await qaState(page);
      expect(after.modelScale).toBe(1);
      expect(errors).toEqual([]);
    });
  }

  test('hololens2 without local-floor falls back to local', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'hololens2-local');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    const xr = await enterXr(page, 'ar');
    expect(xr.referenceSpace).toBe('local');
    expect(xr.enabledFeatures).not.toContain('local-floor');
    expect(errors).toEqual([]);
  });
});

// Kept identical to the README's Playwright example (## In XR → Emulated XR for QA).
test("the README's example: hololens2, an air tap held draws one stroke on the model", async ({ page }) => {
  await page.goto('?xr=emulate&device=hololens2'); // relative: works under a deployed sub-path too
  await page.waitForFunction(() => window.draw2vector?.state().ready === true);

  await page.getByTestId('xr-enter-ar').click();
  await page.waitForFunction(() => window.draw2vector!.state().xr.placement !== null); // presenting, placed
  const xr = await page.evaluate(() => window.draw2vector!.state().xr);
  expect(xr.blendMode).toBe('additive');
  expect(xr.sources.every((s) => !s.hasJoints)).toBe(true); // HoloLens 2: hands without joints

  // Aim the right hand's ray at the middle of the model, from 40 cm in front of it.
  const target = await page.evaluate(() =>
    window.draw2vector!.modelToWorld(window.draw2vector!.state().xr.placement!.center),
  );
  await page.evaluate(async ([x, y, z]) => {
    const emu = window.__xrEmulator!;
    emu.setPose('right', { x, y, z: z + 0.4 }, { x: 0, y: 0, z: 0, w: 1 }); // ray down −Z, at the model
    await emu.nextFrame();
    emu.pinch('right', 1); // air tap: selectstart
    await emu.nextFrame(2);
    for (let i = 1; i <= 10; i++) {
      // drag 5 cm to the right
      emu.setPose('right', { x: x + i * 0.005, y, z: z + 0.4 });
      await emu.nextFrame();
    }
    emu.pinch('right', 0); // release: select + selectend
    await emu.nextFrame(2);
  }, target!);

  const strokes = await page.evaluate(() => window.draw2vector!.state().strokes);
  expect(strokes).toHaveLength(1);
  expect(strokes[0].device).toBe('xr-hand');
  expect(strokes[0].sampleCount).toBeGreaterThan(5);
});
