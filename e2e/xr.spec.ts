import { expect, type Page, test } from '@playwright/test';
import type { QAXrState } from '../src/qa/qaHandle';
import { collectErrors, qaState, waitForLoad, waitForVectorizer } from './helpers';
import { requireSharedModels, sharedModelPath } from './sharedModels';
import {
  aim,
  enterXr,
  frames,
  type Hand,
  handBeforeModel,
  openXrApp,
  pinch,
  press,
  pressPanelItem,
  type Vec3,
  xrState,
} from './xrHelpers';

/**
 * The whole workflow inside an emulated immersive session, on the production build (`?xr=emulate`). Every test
 * first checks that the profile is what it claims, then drives the emulated hands and controllers.
 */

async function expectProfile(page: Page, device: string): Promise<QAXrState> {
  let xr = await xrState(page);
  if (device.startsWith('hololens2')) {
    expect(xr.blendMode).toBe('additive');
    // Hands are listed from the session's first frames on.
    await page.waitForFunction(
      () => window.draw2vector!.state().xr.presenting && window.draw2vector!.state().xr.sources.length === 2,
    );
    xr = await xrState(page);
    for (const s of xr.sources) {
      expect(s.hasJoints).toBe(false);
      expect(s.kind).toBe('hand-select');
    }
  } else if (device === 'visionpro') {
    expect(xr.mode).toBe('immersive-vr');
    expect(xr.sources).toHaveLength(0); // transient pointers exist only while pinched
  }
  return xr;
}

/** Draws one stroke with `hand`: aims from `origin` at `target`, presses, moves the hand by `move` in `steps`. */
async function drawStroke(
  page: Page,
  hand: Hand,
  origin: Vec3,
  target: Vec3,
  move: Vec3,
  steps: number,
  pressValue = 1,
): Promise<void> {
  await aim(page, hand, origin, target);
  await frames(page, 30); // the jitter filter settles on the still hand
  await press(page, hand, pressValue, 2);
  for (let i = 1; i <= steps; i++) {
    const f = i / steps;
    const o: Vec3 = [origin[0] + move[0] * f, origin[1] + move[1] * f, origin[2] + move[2] * f];
    const t: Vec3 = [target[0] + move[0] * f, target[1] + move[1] * f, target[2] + move[2] * f];
    await aim(page, hand, o, t);
    await frames(page, 1);
  }
  await press(page, hand, 0, 3);
}

/** Distance from `p` to the line through `a` and `b`. */
function distanceToLine(p: number[], a: number[], b: number[]): number {
  const d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
  const v = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
  const t = (v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  return distance(p, [a[0] + d[0] * t, a[1] + d[1] * t, a[2] + d[2] * t]);
}

function distance(a: number[], b: number[]): number {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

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

/** "Ø 19 mm" / "Ø 1.2 cm" / "Ø 0.5 m" → millimetres. */
function parseBrushLabel(label: string): number {
  const m = /([\d.]+)\s*(mm|cm|m)\b/.exec(label);
  if (!m) throw new Error(`no size in "${label}"`);
  return Number(m[1]) * (m[2] === 'mm' ? 1 : m[2] === 'cm' ? 10 : 1000);
}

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
