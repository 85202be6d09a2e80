import { expect, type Page, test } from '@playwright/test';
import { distancesToPolyline } from '../src/core/metrics/polylineDistance';
import { rockSlabTruthTraces } from '../src/core/model/rockSlabTruth';
import type { QAXrState } from '../src/qa/qaHandle';
import { collectErrors, qaState, waitForVectorizer } from './helpers';
import { enterXr, lookRotation, openXrApp, press, pressPanelItem, type Vec3, xrState } from './xrHelpers';

/**
 * Follow inside an emulated immersive session (HoloLens 2, select events alone), on the default rock: the panel
 * switches Follow on, a wobbly air-tap stroke along the fault is vectorized onto the true trace, and the panel
 * reads out the orientation of the curve tapped with "Select several".
 */

/** The rock's front face, model z (the generator's fault trace runs at z 0.219–0.226 there). */
const FACE_Z = 0.222;

/** The fault on the front face: the plane through (0.15, 0.58, 0.2) with normal (0.86, 0.5, 0.12), at z ≈ FACE_Z. */
const faultX = (y: number) => (0.416 - 0.5 * y) / 0.86;

/** The generator's true fault trace (a loop round the slab). */
function faultTrace(): Float64Array {
  const fault = rockSlabTruthTraces({}).find((t) => t.kind === 'fault')!;
  return fault.points;
}

const onFrontFace = (x: number, y: number, z: number) => z > 0.2 && y > 0.35 && y < 1.0 && Math.abs(x) < 0.5;

type Pose = { origin: Vec3; q: ReturnType<typeof lookRotation> };

/**
 * The right hand's poses (world) that aim at each model point from 15 cm in front of it: nearer the face than the
 * panel, which stands 0.7 m from the head, so no ray crosses it.
 */
async function posesAt(page: Page, modelPoints: Vec3[]): Promise<Pose[]> {
  const world = (await page.evaluate(
    (points) =>
      points.map((p) => [
        window.draw2vector!.modelToWorld(p),
        window.draw2vector!.modelToWorld([p[0], p[1], p[2] + 0.15]),
      ]),
    modelPoints,
  )) as [Vec3, Vec3][];
  return world.map(([target, origin]) => ({ origin, q: lookRotation(origin, target) }));
}

/** Puts the right hand at `pose` and runs `n` XR frames (one round trip). */
async function poseAndFrames(page: Page, pose: Pose, n: number): Promise<void> {
  await page.evaluate(
    ({ origin, q, n }) => {
      const emulator = window.__xrEmulator!;
      emulator.setPose('right', { x: origin[0], y: origin[1], z: origin[2] }, q);
      return emulator.nextFrame(n);
    },
    { ...pose, n },
  );
}

/**
 * Aims the right hand at `modelPoint` and runs frames until the (jitter-filtered) ray's cursor is on it: the
 * filter's lag depends on the frame times, which software rendering makes long and a GPU short.
 */
async function aimAndSettle(page: Page, modelPoint: Vec3): Promise<void> {
  const [pose] = await posesAt(page, [modelPoint]);
  for (let i = 0; i < 30; i++) {
    await poseAndFrames(page, pose, 2);
    const cursor = (await xrState(page)).sources.find((s) => s.handedness === 'right')?.cursor;
    // The ray runs along the model's −z: its hit has the aimed x and y.
    if (cursor && Math.hypot(cursor[0] - modelPoint[0], cursor[1] - modelPoint[1]) < 0.001) return;
  }
  throw new Error(`the right hand's cursor did not settle on ${modelPoint}`);
}

async function panelItem(page: Page, id: string): Promise<QAXrState['panel']['items'][number]> {
  const item = (await xrState(page)).panel.items.find((i) => i.id === id);
  expect(item, `panel item ${id}`).toBeTruthy();
  return item!;
}

/** An air tap (press and release) where the right hand aims at `modelPoint`. */
async function tapAt(page: Page, modelPoint: Vec3): Promise<void> {
  await aimAndSettle(page, modelPoint);
  await press(page, 'right', 1, 2);
  await press(page, 'right', 0, 2);
}

test('hololens2: Follow on the panel; a wobbly stroke along the fault vectorizes onto the trace; the read-out shows its orientation', async ({
  page,
}) => {
  // The default rock renders an XR frame in 0.2–0.7 s in software GL: this test runs ~100 XR frames.
  test.setTimeout(360_000);
  const errors = collectErrors(page);
  const opened = await openXrApp(page, 'hololens2', ''); // the default rock, whose texture shows the fault
  const D = Math.hypot(...opened.model!.bboxSize);
  await page.waitForFunction(() => window.draw2vector!.state().xr.supported.ar);
  await waitForVectorizer(page);
  await enterXr(page, 'ar');
  await page.waitForFunction(() => window.draw2vector!.state().xr.sources.length === 2);
  expect((await panelItem(page, 'follow-toggle')).active).toBe(false);
  expect((await panelItem(page, 'selection-orientation')).label).toBe('No curve selected (Vector tool: tap one)');

  // The stroke: up the front face along the fault, the hand drifting 1 cm either side of it (mimicry, the XR
  // default: the hand ray starts at the hand, which moves with the aimed point).
  const steps = 24;
  const path: Vec3[] = [];
  for (let k = 0; k <= steps; k++) {
    const y = 0.38 + (0.58 * k) / steps;
    path.push([faultX(y) + 0.01 * Math.sin(k * 1.3), y, FACE_Z]);
  }
  const poses = await posesAt(page, path);
  await aimAndSettle(page, path[0]);
  await press(page, 'right', 1, 2);
  expect((await xrState(page)).sources.find((s) => s.handedness === 'right')!.gesture).toBe('draw');
  for (let k = 1; k <= steps; k++) await poseAndFrames(page, poses[k], 1);
  await press(page, 'right', 0, 3);
  await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
  const stroke = (await qaState(page)).strokes[0];
  expect(stroke.device).toBe('xr-hand');
  expect(stroke.projection).toBe('mimicry');
  const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;

  // Follow on, then Vectorize, both from the panel.
  await pressPanelItem(page, 'right', 'follow-toggle');
  expect((await qaState(page)).follow.enabled).toBe(true);
  expect((await panelItem(page, 'follow-toggle')).active).toBe(true);
  expect((await panelItem(page, 'follow-cost')).label).toBe('Cost: darkness');
  expect((await panelItem(page, 'corridor-value')).label).toMatch(/^Corridor auto \d+\.\d % = [\d.]+ (mm|cm|m)$/);
  await pressPanelItem(page, 'right', 'vectorize');
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 60_000 });
  const state = await qaState(page);
  const curve = state.curves[0];
  expect(curve.smoothing).toBe('follow');
  // The default corridor (2 % of D here: more than 3 cm) is stored resolved, so the curve is re-followed alike
  // at any display scale.
  expect(curve.follow?.measures).toEqual({ darkness: 1 });
  expect(curve.follow?.corridor).toBeCloseTo(0.02, 9);
  expect(state.follow.last).toEqual({ followed: 1, total: 1, reasons: [] });

  // On the front face the curve lies on the true trace; the hand's stroke does not.
  const trace = faultTrace();
  const points = (await page.evaluate((id) => window.draw2vector!.curvePoints(id), curve.id))!;
  const front: number[] = [];
  for (let i = 0; i < points.length; i += 3)
    if (onFrontFace(points[i], points[i + 1], points[i + 2])) front.push(points[i], points[i + 1], points[i + 2]);
  expect(front.length / 3).toBeGreaterThan(20);
  const onTrace = distancesToPolyline(Float64Array.from(front), trace, true);
  const mean = onTrace.reduce((a, b) => a + b, 0) / onTrace.length;
  const hand = distancesToPolyline(Float64Array.from(samples.flatMap((s) => s.p)), trace, true);
  const handMean = hand.reduce((a, b) => a + b, 0) / hand.length;
  expect(mean, `mean ${(mean * 1000).toFixed(2)} mm vs hand ${(handMean * 1000).toFixed(2)} mm`).toBeLessThan(0.004);
  expect(Math.max(...onTrace)).toBeLessThan(0.005 * D);
  expect(handMean).toBeGreaterThan(2 * mean);

  // The cost and the corridor step on the panel.
  await pressPanelItem(page, 'right', 'follow-cost');
  expect((await qaState(page)).follow.measures).toEqual({ lightness: 1 });
  expect((await panelItem(page, 'follow-cost')).label).toBe('Cost: lightness');
  expect((await panelItem(page, 'corridor-narrower')).disabled).toBe(true);
  await pressPanelItem(page, 'right', 'corridor-wider');
  expect((await qaState(page)).follow.corridor).toBeCloseTo(0.01, 12);
  expect((await panelItem(page, 'corridor-value')).label).toBe('Corridor 1 % of D');
  expect((await panelItem(page, 'corridor-narrower')).disabled).toBe(false);

  // Select several, then an air tap on the curve selects it: the read-out shows its orientation, or why none.
  await pressPanelItem(page, 'right', 'tool-vector');
  await pressPanelItem(page, 'right', 'select-several');
  expect((await panelItem(page, 'select-several')).active).toBe(true);
  const middle = 3 * Math.floor(points.length / 6);
  const onCurve: Vec3 = [points[middle], points[middle + 1], points[middle + 2]];
  await tapAt(page, onCurve);
  expect((await qaState(page)).selectedCurveIds).toEqual([curve.id]);
  const o = curve.orientation;
  const readout = (await panelItem(page, 'selection-orientation')).label;
  if (o.undefinedReason === null) {
    const direction = String(Math.round(o.dipDirection!) % 360).padStart(3, '0');
    expect(readout).toBe(
      `Orientation dip ${Math.round(o.dip!)}° → ${direction}° · planarity ${o.planarity.toFixed(2)}`,
    );
  } else expect(readout).toBe(`No plane: ${o.undefinedReason}`);
  expect(readout).toMatch(/^(Orientation dip \d+° → \d{3}° · planarity \d\.\d\d|No plane: .+)$/);

  // In "Select several" a second tap on it takes it out again (without it, a tap on the selected curve adds a key).
  await tapAt(page, onCurve);
  const after = await qaState(page);
  expect(after.selectedCurveIds).toEqual([]);
  expect(after.curves[0].keyCount).toBe(curve.keyCount);
  expect((await panelItem(page, 'selection-orientation')).label).toBe('No curve selected (Vector tool: tap one)');
  expect(errors).toEqual([]);
});
