import { expect, test } from '@playwright/test';
import { collectErrors, qaState, waitForLoad, waitForVectorizer } from './helpers';
import {
  aim,
  distance,
  drawStroke,
  enterXr,
  expectProfile,
  frames,
  handBeforeModel,
  openXrApp,
  press,
  pressPanelItem,
  type Vec3,
  xrState,
} from './xrHelpers';

/**
 * HoloLens 2 with select events alone: the panel, the model handles, vector mode and the eraser. Inside an emulated
 * immersive session, on the production build (`?xr=emulate`). Every test first checks that the profile is what it
 * claims, then drives the emulated hands and controllers. (The XR specs are split into files so that CI's workers
 * share them; each file runs its tests one after another.)
 */

test.describe('XR: HoloLens 2 with select events alone', () => {
  test('draws, and uses the panel: tool, colour, brush size, vectorize, undo, menu button', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'hololens2');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    await waitForVectorizer(page);
    await enterXr(page, 'ar');
    await expectProfile(page, 'hololens2');

    // A stroke by air tap (hold to draw).
    const { origin, target } = await handBeforeModel(page, 0.1);
    await drawStroke(page, 'right', origin, target, [0.12, 0.02, 0], 12);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    expect((await qaState(page)).strokes[0].device).toBe('xr-hand');

    // Panel buttons: tool, colour, brush size, vectorize, undo.
    await pressPanelItem(page, 'right', 'tool-eraser');
    expect((await qaState(page)).mode).toBe('eraser');
    await pressPanelItem(page, 'right', 'tool-freehand');
    expect((await qaState(page)).mode).toBe('freehand');
    await pressPanelItem(page, 'left', 'color-3');
    expect((await xrState(page)).brushColorHex).toBe('#39e75f');
    const radius = (await qaState(page)).brush!.radius;
    await pressPanelItem(page, 'right', 'brush-larger');
    expect((await qaState(page)).brush!.radius).toBeCloseTo(radius * 1.25, 9);
    await pressPanelItem(page, 'right', 'vectorize');
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 60_000 });
    await pressPanelItem(page, 'right', 'undo');
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 0);
    expect((await qaState(page)).strokes).toHaveLength(1);

    // The menu button dismisses and summons the panel; dismissed, its items cannot be pressed.
    await pressPanelItem(page, 'right', 'xr-menu');
    expect((await xrState(page)).panel.open).toBe(false);
    expect((await xrState(page)).panel.items.every((i) => !i.visible)).toBe(true);
    await pressPanelItem(page, 'right', 'xr-menu');
    expect((await xrState(page)).panel.open).toBe(true);

    expect(errors).toEqual([]);
  });

  test('moves, scales and resets the model with the grab bar, a corner handle and the panel', async ({ page }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'hololens2');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    const entered = await enterXr(page, 'ar');
    await expectProfile(page, 'hololens2');
    const { origin, target } = await handBeforeModel(page, 0.1);
    await drawStroke(page, 'right', origin, target, [0.08, 0, 0], 6);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const samplesBefore = await page.evaluate(
      (id) => window.draw2vector!.strokeSamples(id),
      (await qaState(page)).strokes[0].id,
    );

    // Move: hold on the grab bar and move the hand 20 cm to the left.
    const bar = (await xrState(page)).handles.find((h) => h.kind === 'grab')!.position;
    const start = entered.placement!.position;
    const handAt: Vec3 = [bar[0] + 0.05, bar[1] + 0.25, bar[2] + 0.4];
    await aim(page, 'right', handAt, bar);
    await frames(page, 15);
    await press(page, 'right', 1, 2);
    expect((await xrState(page)).sources.find((s) => s.handedness === 'right')!.gesture).toBe('handle');
    for (let i = 1; i <= 10; i++) {
      await aim(page, 'right', [handAt[0] - 0.02 * i, handAt[1], handAt[2]], [bar[0] - 0.02 * i, bar[1], bar[2]]);
      await frames(page, 1);
    }
    await press(page, 'right', 0, 2);
    const moved = (await xrState(page)).placement!.position;
    expect(moved[0] - start[0]).toBeLessThan(-0.1);
    expect((await qaState(page)).strokes).toHaveLength(1);

    // Scale: hold on a corner handle and move the hand outwards.
    const corner = (await xrState(page)).handles.find((h) => h.kind === 'scale')!.position;
    const cornerHand: Vec3 = [corner[0], corner[1] + 0.1, corner[2] + 0.45];
    await aim(page, 'right', cornerHand, corner);
    await frames(page, 15);
    await press(page, 'right', 1, 2);
    const placed = (await xrState(page)).placement!;
    const outward: Vec3 = [corner[0] - placed.position[0], corner[1] - placed.position[1], 0];
    const ol = Math.hypot(outward[0], outward[1]);
    for (let i = 1; i <= 10; i++) {
      const d = (0.2 * i) / 10 / ol;
      const c: Vec3 = [corner[0] + outward[0] * d, corner[1] + outward[1] * d, corner[2]];
      await aim(page, 'right', [cornerHand[0] + outward[0] * d, cornerHand[1] + outward[1] * d, cornerHand[2]], c);
      await frames(page, 1);
    }
    await press(page, 'right', 0, 2);
    const scaled = (await xrState(page)).placement!;
    expect(scaled.scale).toBeGreaterThan(1.1);
    // Strokes live in model space: moving and scaling the model leaves them exactly as drawn.
    const samplesAfter = await page.evaluate(
      (id) => window.draw2vector!.strokeSamples(id),
      (await qaState(page)).strokes[0].id,
    );
    expect(samplesAfter).toEqual(samplesBefore);

    // Reset: back to the first placement.
    await pressPanelItem(page, 'right', 'scale-reset');
    const reset = (await xrState(page)).placement!;
    expect(reset.scale).toBe(1);
    expect(distance(reset.position, start)).toBeLessThan(1e-9);
    expect(errors).toEqual([]);
  });
});

test.describe('XR: vector mode, eraser and models', () => {
  test('hololens2: a Tapline by air taps, the eraser cutting it, and the next model of the library', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    await openXrApp(page, 'hololens2');
    await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
    await enterXr(page, 'ar');
    await pressPanelItem(page, 'right', 'tool-vector');
    expect((await qaState(page)).mode).toBe('vector');
    // Three taps along the rock's upper front, then Finish.
    const { origin, target } = await handBeforeModel(page, 0.1);
    for (const dx of [-0.15, 0, 0.15]) {
      await aim(page, 'right', origin, [target[0] + dx, target[1], target[2]]);
      await frames(page, 15);
      await press(page, 'right', 1, 2);
      await press(page, 'right', 0, 2);
    }
    expect((await qaState(page)).draftKeys).toBe(3);
    await pressPanelItem(page, 'right', 'finish-curve');
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1);
    const curve = (await qaState(page)).curves[0];
    expect(curve.keyCount).toBe(3);
    // The taps aim at the centre plane, 0.23 m behind the face: their hits lie ~0.21 m apart, not 0.3.
    expect(curve.length).toBeGreaterThan(0.18);

    // The eraser: a stroke across the curve's middle splits it in two.
    await pressPanelItem(page, 'right', 'tool-eraser');
    const cut: Vec3 = [target[0] + 0.07, target[1] + 0.06, target[2]];
    await drawStroke(page, 'right', origin, cut, [0, -0.12, 0], 10);
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 2);
    expect((await qaState(page)).history.undo).toBe(2);

    // Next model: the library's next entry, placed anew in front of the user.
    const before = await qaState(page);
    await pressPanelItem(page, 'right', 'model-next');
    await waitForLoad(page, before.loadCount);
    await page.waitForFunction(() => window.draw2vector!.state().xr.placement !== null);
    const next = await qaState(page);
    expect(next.model!.triangleCount).not.toBe(before.model!.triangleCount); // the 96k rock after the light one
    expect(next.xr.presenting).toBe(true);
    expect(next.xr.placement!.ratio).toBe('1 : 1');
    expect(errors).toEqual([]);
  });
});
