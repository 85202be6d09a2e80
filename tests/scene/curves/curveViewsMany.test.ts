import { Color, type Material } from 'three';
import { describe, expect, it } from 'vitest';
import type { CurveId, LayerId } from '../../../src/core/document/ids';
import { CURVES_PER_BATCH, SEGMENTS_PER_SLICE } from '../../../src/scene/curves/CurveBatches';
import { CurveViews } from '../../../src/scene/curves/CurveViews';
import { curveInput, makeCurveGeometry, testDocument } from '../../core/document/fixtures';
import { batchLines, drawnCurves, geometriesOf, visibleIds } from './curveViewsTestKit';

const N = 2000;

/** A drawing of `n` curves on two layers, two widths, each curve its own colour (vectorize all, in one apply). */
function manyCurves(n: number, keyCount = 4) {
  const doc = testDocument();
  const first = doc.activeLayerId;
  doc.apply({ type: 'addLayer', name: 'Second' });
  const second = doc.getLayers().find((l) => l.id !== first)?.id as LayerId;
  let renders = 0;
  const views = new CurveViews(doc, [1, 2, 3], () => renders++);
  views.setViewport(800, 600, 1);
  const colorOf = (i: number): [number, number, number] => [(i % 97) / 96, ((i * 7) % 89) / 88, ((i * 13) % 83) / 82];
  doc.apply(
    Array.from({ length: n }, (_, i) => ({
      type: 'addCurve' as const,
      curve: curveInput(i % 2 ? second : first, {
        ...makeCurveGeometry(keyCount),
        color: colorOf(i),
        width: i % 4 < 2 ? 3 : 5,
      }),
    })),
  );
  const ids = doc.getCurves().map((c) => c.id);
  return { doc, views, ids, first, second, colorOf, renders: () => renders };
}

function linear([r, g, b]: readonly number[]): number[] {
  const c = new Color().setRGB(r, g, b, 'srgb');
  return [c.r, c.g, c.b];
}

describe('CurveViews with thousands of curves', () => {
  it('draws 2,000 curves in a few merged lines (one per layer and width and 256 curves), not 2,000', () => {
    const { views, doc } = manyCurves(N);
    views.flush();
    // 2 layers × 2 widths, 500 curves each: 2 batches each.
    const perGroup = Math.ceil(N / 4 / CURVES_PER_BATCH);
    expect(batchLines(views)).toHaveLength(4 * perGroup);
    expect(views.drawObjects()).toEqual({ batches: 4 * perGroup, ownLines: 0, overlays: 0, pending: false });
    // Only the batches and the two handle sets are in the group.
    expect(views.group.children).toHaveLength(4 * perGroup + 2);
    // Every curve is drawn exactly once, in its own colour and width, with all its segments.
    const drawn = drawnCurves(views);
    expect(drawn.size).toBe(N);
    const wrong = doc.getCurves().filter((c) => {
      const d = drawn.get(c.id);
      const want = linear(c.color);
      return (
        d?.by !== 'batch' ||
        d.width !== c.width ||
        d.segments !== c.points.length / 3 - 1 ||
        want.some((w, k) => Math.abs(d.color[k] - w) > 1e-6) ||
        Math.abs(d.firstX - (c.points[0] - 1)) > 1e-6
      );
    });
    expect(wrong.map((c) => c.id)).toEqual([]);
  });

  it('builds a big arrival over several tasks, a render requested after each, and shows every curve at the end', async () => {
    // 2,000 curves of 39 segments: more than one slice's budget.
    const { views, renders } = manyCurves(N, 20);
    expect(N * 39).toBeGreaterThan(SEGMENTS_PER_SLICE);
    // Nothing is built inside the task that added the curves.
    expect(views.drawObjects()).toMatchObject({ batches: 0, pending: true });
    await Promise.resolve();
    const afterFirst = views.drawObjects();
    expect(afterFirst.batches).toBeGreaterThan(0);
    expect(afterFirst.pending).toBe(true);
    const rendersAfterFirst = renders();
    for (let i = 0; i < 20 && views.drawObjects().pending; i++) await new Promise((r) => setTimeout(r, 0));
    expect(views.drawObjects().pending).toBe(false);
    expect(renders()).toBeGreaterThan(rendersAfterFirst);
    expect(drawnCurves(views, false).size).toBe(N);
  });

  it('keeps colours, layers, hidden curves, selection, hover and groups mapped to the right curves', () => {
    const { views, doc, ids, first, second } = manyCurves(N);
    const onSecond = new Set(
      doc
        .getCurves()
        .filter((c) => c.layerId === second)
        .map((c) => c.id),
    );
    doc.apply({ type: 'setLayerVisible', id: second, visible: false });
    expect(visibleIds(views)).toEqual(ids.filter((id) => !onSecond.has(id)).sort());
    doc.apply({ type: 'setLayerVisible', id: second, visible: true });
    // Hidden by the view, invisible by the document, removed, recoloured.
    views.setHidden([ids[0], ids[1]]);
    doc.apply({ type: 'updateCurve', id: ids[2], changes: { visible: false } });
    doc.apply({ type: 'removeCurves', ids: [ids[3]] });
    doc.apply({ type: 'updateCurve', id: ids[4], changes: { color: [1, 0, 0] } });
    const shown = visibleIds(views);
    expect(shown).toHaveLength(N - 4);
    expect(shown).not.toContain(ids[0]);
    expect(shown).not.toContain(ids[3]);
    const drawn = drawnCurves(views);
    expect(drawn.get(ids[4])?.color).toEqual(linear([1, 0, 0]));
    expect(drawn.get(ids[5])?.color.map((c) => c.toFixed(4))).toEqual(
      linear(doc.getCurve(ids[5] as CurveId)?.color ?? []).map((c) => c.toFixed(4)),
    );
    // Selected and hovered curves have their own lines, grouped ones move to a wider batch; others stay put.
    views.setSelection(ids[6] as CurveId);
    views.setHover(ids[7] as CurveId);
    views.setGroup([ids[8], ids[9]] as CurveId[]);
    const highlighted = drawnCurves(views);
    // Widths: curves 0, 1, 4, 5, 8, 9 are 3 px, the others 5 px; highlighted ones are 2.5 px wider.
    expect(highlighted.get(ids[6])).toMatchObject({ by: 'own', width: 5 });
    expect(highlighted.get(ids[7])).toMatchObject({ by: 'own', width: 7.5 });
    expect(highlighted.get(ids[8])).toMatchObject({ by: 'batch', width: 5.5 });
    expect(highlighted.get(ids[9])).toMatchObject({ by: 'batch', width: 5.5 });
    expect(highlighted.get(ids[10])).toMatchObject({ by: 'batch', width: 5 });
    expect(views.drawObjects().ownLines).toBe(2);
    // An own line follows its layer.
    doc.apply({ type: 'setLayerVisible', id: first, visible: false });
    expect(drawnCurves(views).get(ids[6])?.visible).toBe(false);
    doc.apply({ type: 'setLayerVisible', id: first, visible: true });
    // An overlay stands in for its curve; clearing it brings the curve back to its batch.
    const points = doc.getCurve(ids[10] as CurveId)?.points as Float64Array;
    views.setOverlay(ids[10] as CurveId, null, new Float32Array(points.length).fill(0.5));
    expect(drawnCurves(views).has(ids[10])).toBe(false);
    expect(views.drawObjects().overlays).toBe(1);
    expect(views.sampledColors(ids[10] as CurveId, 2)).toEqual([
      [128, 128, 128],
      [128, 128, 128],
    ]);
    views.clearOverlays();
    views.setSelection(null);
    views.setHover(null);
    views.setGroup([]);
    expect(drawnCurves(views).get(ids[10])).toMatchObject({ by: 'batch', visible: true });
    expect(views.drawObjects()).toMatchObject({ ownLines: 0, overlays: 0 });
    expect(visibleIds(views)).toHaveLength(N - 4);
  });

  it('hovering a batched curve draws its wider line over the batch and rebuilds no batch', () => {
    const { views, ids } = manyCurves(600);
    views.flush();
    const before = batchLines(views).map((b) => b.geometry);
    views.setHover(ids[7] as CurveId);
    views.flush();
    const during = batchLines(views).map((b) => b.geometry);
    expect(during).toHaveLength(before.length);
    for (const [i, g] of during.entries()) expect(g).toBe(before[i]);
    expect(views.drawObjects().ownLines).toBe(1);
    views.setHover(null);
    views.flush();
    for (const [i, b] of batchLines(views).entries()) expect(b.geometry).toBe(before[i]);
    expect(views.drawObjects().ownLines).toBe(0);
  });

  it('disposes the old merged geometry on every rebuild, and everything on dispose', () => {
    const { views, doc, ids } = manyCurves(N);
    views.flush();
    const disposed = new Set<unknown>();
    const watch = (items: { addEventListener(t: 'dispose', f: () => void): void }[]) => {
      for (const item of items) item.addEventListener('dispose', () => disposed.add(item));
    };
    const before = geometriesOf(views);
    watch(before);
    doc.apply({ type: 'updateCurve', id: ids[0], changes: { width: 4 } });
    views.flush();
    // The batches it left and joined were rebuilt: their old geometries are freed, no other.
    expect(disposed.size).toBeGreaterThanOrEqual(1);
    for (const g of before) expect(disposed.has(g)).toBe(!geometriesOf(views).includes(g));
    const geometries = geometriesOf(views);
    const materials = batchLines(views).map((l) => l.material as Material);
    views.setSelection(ids[1] as CurveId);
    watch(geometriesOf(views));
    watch(materials);
    const own = views.group.children.find((o) => o.name === ids[1]) as unknown as { material: Material };
    watch([own.material]);
    views.dispose();
    for (const g of geometries) expect(disposed.has(g)).toBe(true);
    for (const m of materials) expect(disposed.has(m)).toBe(true);
    expect(disposed.has(own.material)).toBe(true);
    // Nothing is rebuilt after dispose, even for changes made meanwhile.
    doc.apply({ type: 'removeCurves', ids: [ids[2]] });
    views.flush();
    expect(views.drawObjects()).toEqual({ batches: 0, ownLines: 0, overlays: 0, pending: false });
  });
});
