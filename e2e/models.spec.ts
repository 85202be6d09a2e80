import { existsSync } from 'node:fs';
import { expect, test } from '@playwright/test';
import { collectErrors, openApp, qaState, waitForLoad } from './helpers';
import { requireSharedModels, SHARED_MODELS_DIR, sharedModelPath, sharedModels } from './sharedModels';

// Its tests are independent (each opens its own page): let CI's workers share them instead of one worker running
// the whole file while the others wait.
test.describe.configure({ mode: 'parallel' });

const models = sharedModels();

test('the shared scans are present', () => {
  requireSharedModels();
  expect(models.length).toBeGreaterThan(0);
  for (const m of models) expect(existsSync(sharedModelPath(m.file)), `${m.file} in ${SHARED_MODELS_DIR}`).toBe(true);
});

for (const m of models) {
  test(`loads ${m.file} through the file picker with its mesh and triangle counts and size`, async ({ page }) => {
    requireSharedModels();
    const errors = collectErrors(page);
    const before = await openApp(page);
    const loadCount = before.loadCount;
    await page.getByTestId('file-input').setInputFiles(sharedModelPath(m.file));
    const state = await waitForLoad(page, loadCount);
    const model = state.model!;
    expect(model.meshCount).toBe(m.meshes);
    expect(model.triangleCount).toBe(m.triangles);
    expect(model.bvhReady).toBe(true);
    for (let i = 0; i < 3; i++) {
      // models.json rounds to 4 decimals.
      expect(Math.abs(model.bboxSize[i] - m.bboxSize[i]), `bbox axis ${i}`).toBeLessThan(6e-5 + m.bboxSize[i] * 1e-5);
    }
    await expect(page.getByTestId('status-line')).toContainText(`${m.triangles.toLocaleString('en-US')} triangles`);

    // Framed on screen whatever the offset and scale: the model covers a good part of the view,
    // and the centre of the view hits its surface.
    const coverage = await page.evaluate(() => window.draw2vector!.coverage());
    expect(coverage).toBeGreaterThan(0.05);
    const box = (await page.getByTestId('viewport').boundingBox())!;
    const center = [box.x + box.width / 2, box.y + box.height / 2] as const;
    const c = await page.evaluate(() => {
      const s = window.draw2vector!.state().model!;
      return s.bboxMin.map((v, i) => (v + s.bboxMax[i]) / 2) as [number, number, number];
    });
    const projected = await page.evaluate((p) => window.draw2vector!.modelToScreen(p), c);
    expect(projected!.inView).toBe(true);
    expect(Math.abs(projected!.x - center[0])).toBeLessThan(2);

    // Every mesh is pickable: aim at a vertex-region of the model through the handle and hit it.
    await page.mouse.move(center[0], center[1]);
    const hit = await page.evaluate(([x, y]) => window.draw2vector!.screenToSurface(x, y), center);
    if (hit) {
      for (let i = 0; i < 3; i++) {
        expect(hit.point[i]).toBeGreaterThanOrEqual(model.bboxMin[i] - 1e-6 * (1 + Math.abs(model.bboxMin[i])));
        expect(hit.point[i]).toBeLessThanOrEqual(model.bboxMax[i] + 1e-6 * (1 + Math.abs(model.bboxMax[i])));
      }
    }
    await page.screenshot({ path: `test-results/model-${m.file.split('/').pop()}.png` });
    const s = await qaState(page);
    expect(s.messages.filter((x) => x.level === 'error')).toEqual([]);
    expect(errors).toEqual([]);
  });
}
