import { expect, type Page } from '@playwright/test';
import type { QAState, QAXrState } from '../src/qa/qaHandle';
import { aimQuaternion } from '../tests/helpers/aimQuaternion';
import { openApp } from './helpers';

export type Vec3 = [number, number, number];
export type Hand = 'left' | 'right';

/**
 * Opens the app with the emulated device on the light rock (24k triangles: software GL renders an XR frame of it
 * in ~0.1 s, of the default rock in ~0.2 s) and waits until the model has loaded.
 */
export async function openXrApp(page: Page, device: string, extraQuery = '&model=rock-slab-lite'): Promise<QAState> {
  return openApp(page, `?xr=emulate&device=${device}${extraQuery}`);
}

export async function xrState(page: Page): Promise<QAXrState> {
  const state = await page.evaluate(() => window.draw2vector!.state().xr);
  return state as QAXrState;
}

/** Lets the emulator run `n` XR frames (page callbacks included). */
export async function frames(page: Page, n = 1): Promise<void> {
  await page.evaluate((k) => window.__xrEmulator!.nextFrame(k), n);
}

/** Clicks Enter AR / Enter VR and waits until the session presents with the model placed. */
export async function enterXr(page: Page, mode: 'ar' | 'vr'): Promise<QAXrState> {
  await page.getByTestId(`xr-enter-${mode}`).click();
  await page.waitForFunction(
    () => {
      const xr = window.draw2vector!.state().xr;
      return xr.presenting && xr.placement !== null;
    },
    null,
    { timeout: 60_000 },
  );
  await frames(page, 2);
  return xrState(page);
}

/** The quaternion that turns −Z (a target ray at rest) towards `to` from `from`, keeping the ray's roll level. */
export function lookRotation(from: Vec3, to: Vec3): { x: number; y: number; z: number; w: number } {
  const d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
  const len = Math.hypot(d[0], d[1], d[2]);
  return aimQuaternion(d[0] / len, d[1] / len, d[2] / len, { x: 0, y: 0, z: 0, w: 1 });
}

/** Puts a hand's (or controller's) target ray at `origin`, pointing at `target` (world). */
export async function aim(page: Page, hand: Hand, origin: Vec3, target: Vec3): Promise<void> {
  const q = lookRotation(origin, target);
  await page.evaluate(
    ({ hand, origin, q }) => window.__xrEmulator!.setPose(hand, { x: origin[0], y: origin[1], z: origin[2] }, q),
    { hand, origin, q },
  );
}

/** The primary action (pinch for hands, trigger for controllers) at `value`, then `n` frames. */
export async function press(page: Page, hand: Hand, value: number, n = 2): Promise<void> {
  await page.evaluate(({ hand, value }) => window.__xrEmulator!.press(hand, value), { hand, value });
  await frames(page, n);
}

export async function pinch(page: Page, hand: Hand, value: number, n = 2): Promise<void> {
  await page.evaluate(({ hand, value }) => window.__xrEmulator!.pinch(hand, value), { hand, value });
  await frames(page, n);
}

export async function modelToWorld(page: Page, p: Vec3): Promise<Vec3> {
  return (await page.evaluate((q) => window.draw2vector!.modelToWorld(q), p)) as Vec3;
}

/** The world centre of a panel item (or the menu button with id 'xr-menu'). */
export async function panelItemPosition(page: Page, id: string): Promise<Vec3> {
  const xr = await xrState(page);
  if (id === 'xr-menu') return xr.panel.menuButton;
  const item = xr.panel.items.find((i) => i.id === id);
  expect(item, `panel item ${id}`).toBeTruthy();
  expect(item!.visible, `panel item ${id} visible`).toBe(true);
  return item!.position;
}

/**
 * Presses a panel item with a ray and an air tap / pinch / trigger, as a HoloLens 2 user does: the hand ray is
 * aimed at the item from a point between the head and the panel, the press held for two frames, released.
 */
export async function pressPanelItem(page: Page, hand: Hand, id: string): Promise<void> {
  const target = await panelItemPosition(page, id);
  const head = await page.evaluate(() => window.__xrEmulator!.headPose().position);
  const origin: Vec3 = [
    head.x + (target[0] - head.x) * 0.4 + (hand === 'right' ? 0.05 : -0.05),
    head.y + (target[1] - head.y) * 0.4 - 0.05,
    head.z + (target[2] - head.z) * 0.4,
  ];
  await aim(page, hand, origin, target);
  // visionOS: the transient pointer's ray starts along the gaze, so the user looks at the item and pinches.
  await page.evaluate((t) => {
    const emulator = window.__xrEmulator!;
    if (emulator.profile.startsWith('visionpro')) emulator.gazeAt({ x: t[0], y: t[1], z: t[2] });
  }, target);
  await frames(page, 2);
  await press(page, hand, 1, 2);
  await press(page, hand, 0, 2);
}

/**
 * A hand 40 cm in front of the head, at head height, offset sideways by `side` metres, and a target on the model's
 * front above its centre and offset the same way: rays from there pass above the panel (which stands low and to
 * the left, 0.7 m ahead) and meet the model first.
 */
export async function handBeforeModel(page: Page, side: number): Promise<{ origin: Vec3; target: Vec3; centre: Vec3 }> {
  const xr = await xrState(page);
  const centre = xr.placement!.position as Vec3;
  const head = await page.evaluate(() => window.__xrEmulator!.headPose().position);
  const toModel: Vec3 = [centre[0] - head.x, 0, centre[2] - head.z];
  const l = Math.hypot(toModel[0], toModel[2]);
  const dir: Vec3 = [toModel[0] / l, 0, toModel[2] / l];
  // Right of the view direction = dir × up.
  const right: Vec3 = [-dir[2], 0, dir[0]];
  const origin: Vec3 = [
    head.x + dir[0] * 0.4 + right[0] * side,
    head.y + 0.02,
    head.z + dir[2] * 0.4 + right[2] * side,
  ];
  const target: Vec3 = [centre[0] + right[0] * side, centre[1] + 0.15, centre[2] + right[2] * side];
  return { origin, target, centre };
}

/** Checks that the emulated profile is what it claims (blend mode, hands without joints, transient pointers). */
export async function expectProfile(page: Page, device: string): Promise<QAXrState> {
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
export async function drawStroke(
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
export function distanceToLine(p: number[], a: number[], b: number[]): number {
  const d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
  const v = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
  const t = (v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  return distance(p, [a[0] + d[0] * t, a[1] + d[1] * t, a[2] + d[2] * t]);
}

export function distance(a: number[], b: number[]): number {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

/** "Ø 19 mm" / "Ø 1.2 cm" / "Ø 0.5 m" → millimetres. */
export function parseBrushLabel(label: string): number {
  const m = /([\d.]+)\s*(mm|cm|m)\b/.exec(label);
  if (!m) throw new Error(`no size in "${label}"`);
  return Number(m[1]) * (m[2] === 'mm' ? 1 : m[2] === 'cm' ? 10 : 1000);
}
