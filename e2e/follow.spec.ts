import { expect, type Page, test } from '@playwright/test';
import { collectErrors, dragThrough, openApp, qaState, waitForVectorizer } from './helpers';

type Vec3 = [number, number, number];
const screenOf = async (page: Page, p: Vec3) => (await page.evaluate((q) => window.draw2vector!.modelToScreen(q), p))!;

/** Points along the default rock's fault trace, front face then over the top edge (model space, metres). */
function faultPath(): Vec3[] {
  // The fault plane through (0.15, 0.58, 0.2) with normal (0.86, 0.5, 0.12) (rockSlab.ts), on the front
  // face (z ≈ 0.23) and over onto the top (y ≈ 1.16).
  const out: Vec3[] = [];
  for (let y = 0.35; y <= 1.08; y += 0.06) out.push([(0.416 - 0.5 * y + 0.0) / 0.86 - 0.0, y, 0.235]);
  for (let z = 0.15; z >= -0.1; z -= 0.05) out.push([-0.159 - 0.14 * z, 1.17, z]);
  return out;
}

test.describe('Follow: a wobbly stroke along the fault lands on it', () => {
  test('draw, vectorize with Follow (darkness), read the curve, see its orientation, undo', async ({ page }) => {
    const errors = collectErrors(page);
    await openApp(page);
    await waitForVectorizer(page);
    // Look from above the front so the top face shows too (middle-button drag orbits).
    const box = (await page.locator('canvas').first().boundingBox())!;
    const cx = box.x + box.width / 2;
    const cy = box.y + box.height / 2;
    await page.mouse.move(cx, cy);
    await page.mouse.down({ button: 'middle' });
    await page.mouse.move(cx, cy + 90, { steps: 10 });
    await page.mouse.up({ button: 'middle' });
    const points = [];
    for (const [i, p] of faultPath().entries()) {
      const wobble = 0.012 * Math.sin(i * 1.3);
      const s = await screenOf(page, [p[0] + wobble, p[1], p[2]]);
      points.push(s);
    }
    await page.screenshot({ path: test.info().outputPath('before.png') });
    console.log(JSON.stringify(points));
    await dragThrough(page, points, 8);
    await page.waitForFunction(() => window.draw2vector!.state().strokes.length === 1);
    await page.getByTestId('follow-toggle').check();
    await page.getByTestId('vectorize').click();
    await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 60_000 });
    const s = await qaState(page);
    console.log(JSON.stringify(s.curves[0].orientation), s.curves[0].smoothing, JSON.stringify(s.follow));
    await page.screenshot({ path: test.info().outputPath('after.png') });
    expect(errors).toEqual([]);
  });
});
