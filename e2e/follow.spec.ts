import { expect, type Page, test } from '@playwright/test';
import { distancesToPolyline } from '../src/core/metrics/polylineDistance';
import { rockSlabTruthTraces } from '../src/core/model/rockSlabTruth';
import { collectErrors, dragThrough, openApp, qaState, waitForVectorizer } from './helpers';

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;

/** The default rock's true fault trace (the generator's), and the part of it on the front face and the top. */
function faultTrace(): { trace: Float64Array; path: Vec3[] } {
  const fault = rockSlabTruthTraces({}).find((t) => t.kind === 'fault')!;
  const path: Vec3[] = [];
  const p = fault.points;
  for (let i = 0; i < p.length; i += 3) {
    const [x, y, z] = [p[i], p[i + 1], p[i + 2]];
    // Front face (z ≈ +0.23) from 0.35 m up, then over the rounded edge onto the top, a third of the way back.
    const front = z > 0.2 && y > 0.35;
    const top = y > 1.1 && z > 0.05;
    if (front || top) path.push([x, y, z]);
  }
  // Front to top, in order of height then depth.
  path.sort((a, b) => a[1] - b[1] || b[2] - a[2]);
  return { trace: p, path };
}

test.describe('Follow: a wobbly stroke along the fault lands on it', () => {
  test('draw, vectorize with Follow (darkness), find the curve on the trace, see its orientation, undo', async ({
    page,
  }) => {
    const errors = collectErrors(page);
    const opened = await openApp(page);
    const D = Math.hypot(...opened.model!.bboxSize);
    await waitForVectorizer(page);
    // Look a little from above, so the top face shows beside the front (middle-button drag orbits).
    const box = (await page.locator('canvas').first().boundingBox())!;
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    await page.mouse.move(cx, cy);
    await page.mouse.down({ button: 'middle' });
    await page.mouse.move(cx, cy + 45, { steps: 8 });
    await page.mouse.up({ button: 'middle' });

    const { trace, path } = faultTrace();
    // A hand that drifts 1 cm either side of the trace, every ~3 cm along it.
    const points = [];
    const stride = Math.max(1, Math.floor(path.length / 30));
    for (let i = 0, k = 0; i < path.length; i += stride, k++) {
      const p = path[i];
      const s = await screenOf(page, [p[0] + 0.01 * Math.sin(k * 0.9), p[1], p[2]]);
      expect(s.inView).toBe(true);
      points.push(s);
    }
    await dragThrough(page, points, 6);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    const strokeId = (await qaState(page)).strokes[0].id;
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), strokeId))!;

    await page.getByTestId('follow-toggle').check();
    await expect(page.getByTestId('follow-mix')).toHaveValue('darkness');
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 60_000 });
    const state = await qaState(page);
    const curve = state.curves[0];
    expect(curve.smoothing).toBe('follow');
    // The default corridor (2 % of D here: more than 3 cm) is stored resolved, so the curve is re-followed alike
    // at any display scale.
    expect(curve.follow?.measures).toEqual({ darkness: 1 });
    expect(curve.follow?.corridor).toBeCloseTo(0.02, 9);
    expect(state.follow.last).toEqual({ followed: 1, total: 1, reasons: [] });

    // The curve lies on the true trace; the hand's stroke does not.
    const points3 = Float64Array.from((await page.evaluate((id) => window.draw2vector!.curvePoints(id), curve.id))!);
    const onTrace = distancesToPolyline(points3, trace, true);
    const mean = onTrace.reduce((a, b) => a + b, 0) / onTrace.length;
    const max = Math.max(...onTrace);
    const hand = distancesToPolyline(Float64Array.from(samples.flatMap((s) => s.p)), trace, true);
    const handMean = hand.reduce((a, b) => a + b, 0) / hand.length;
    expect(mean, `mean ${(mean * 1000).toFixed(2)} mm vs hand ${(handMean * 1000).toFixed(2)} mm`).toBeLessThan(
      0.001 * D,
    );
    expect(max).toBeLessThan(0.005 * D);
    expect(handMean).toBeGreaterThan(2 * mean);

    // Its orientation: the fault plane (dip 60°, dip direction 098°), in the panel once selected.
    expect(curve.orientation.undefinedReason).toBeNull();
    expect(Math.abs(curve.orientation.dip! - 60)).toBeLessThan(4);
    expect(Math.abs(curve.orientation.dipDirection! - 98)).toBeLessThan(5);
    await page.evaluate((id) => window.draw2vector!.selectCurve(id), curve.id);
    await expect(page.getByTestId('curve-orientation')).toHaveText(
      /^Orientation dip \d\d° → 0\d\d° · planarity 0\.\d\d$/,
    );

    // On request, its plane as a disc on the model.
    await page.getByTestId('orientation-discs').check();
    await page.waitForFunction(() => window.draw2vector!.state().orientationDiscs.count === 1);
    // One undo step takes it away.
    await page.getByRole('button', { name: 'Undo' }).click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 0);
    const undone = await qaState(page);
    expect(undone.strokes).toHaveLength(1);
    expect(undone.orientationDiscs).toEqual({ shown: true, count: 0 });
    expect(errors).toEqual([]);
  });
});
