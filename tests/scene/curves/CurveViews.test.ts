import type { Points } from 'three';
import type { Line2 } from 'three/addons/lines/Line2.js';
import { describe, expect, it } from 'vitest';
import { CurveViews } from '../../../src/scene/curves/CurveViews';
import { curveInput, makeCurveGeometry, testDocument } from '../../core/document/fixtures';
import { drawnCurves, visibleIds } from './curveViewsTestKit';

const ORIGIN = [1000, 2000, 3] as const;

function setup() {
  const doc = testDocument();
  let renders = 0;
  const views = new CurveViews(doc, ORIGIN, () => renders++);
  views.setViewport(800, 600, 2);
  const lines = () => views.group.children.filter((o) => (o as Line2).isLine2) as Line2[];
  const handles = () => views.group.children.filter((o) => (o as Points).isPoints) as Points[];
  return { doc, views, lines, handles, renders: () => renders };
}

describe('CurveViews', () => {
  it('draws each curve as a screen-space line in its colour and width, relative to the origin', () => {
    const { doc, views } = setup();
    const geometry = makeCurveGeometry(3);
    geometry.points[0] = 1000.25; // a georeferenced-style coordinate: float32 keeps it relative to the origin
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, { ...geometry, color: [1, 0, 0], width: 5 }) });
    const [curve] = doc.getCurves();
    const drawn = drawnCurves(views).get(curve.id);
    expect(drawn).toMatchObject({ by: 'batch', visible: true, width: 5, segments: geometry.points.length / 3 - 1 });
    expect(drawn?.color[0]).toBeCloseTo(1, 6);
    expect(drawn?.color[1]).toBeCloseTo(0, 6);
    expect(drawn?.firstX).toBeCloseTo(1000.25 - ORIGIN[0], 6);
    // Selected, it has its own line: same colour, width, points and resolution.
    views.setSelection(curve.id);
    const own = drawnCurves(views).get(curve.id);
    expect(own).toEqual({ ...drawn, by: 'own' });
    const line = views.group.children.find((o) => o.name === curve.id) as Line2;
    expect(line.material.resolution.toArray()).toEqual([1600, 1200]);
  });

  it('follows updates, removals, hidden curves and hidden layers; highlights the hovered curve', () => {
    const { doc, lines, views } = setup();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId) });
    const [curve] = doc.getCurves();
    doc.apply({ type: 'updateCurve', id: curve.id, changes: { width: 9 } });
    const drawn = () => drawnCurves(views).get(curve.id);
    expect(drawnCurves(views).size).toBe(1);
    expect(drawn()?.width).toBe(9);
    views.setHover(curve.id);
    // Its wider own line draws over its batch entry, which stays (hovering rebuilds no batch).
    expect(drawn()).toMatchObject({ by: 'own', width: 11.5, overBatch: true });
    views.setHover(null);
    expect(drawn()).toMatchObject({ by: 'batch', width: 9, overBatch: false });
    expect(lines()).toHaveLength(0);
    doc.apply({ type: 'updateCurve', id: curve.id, changes: { visible: false } });
    expect(visibleIds(views)).toEqual([]);
    doc.apply([
      { type: 'updateCurve', id: curve.id, changes: { visible: true } },
      { type: 'setLayerVisible', id: doc.activeLayerId, visible: false },
    ]);
    expect(visibleIds(views)).toEqual([]);
    // Hovered while its layer is hidden: its own line stays hidden too.
    views.setHover(curve.id);
    expect(drawn()).toMatchObject({ by: 'own', visible: false });
    views.setHover(null);
    doc.apply({ type: 'setLayerVisible', id: doc.activeLayerId, visible: true });
    expect(visibleIds(views)).toEqual([curve.id]);
    doc.apply({ type: 'removeCurves', ids: [curve.id] });
    expect(drawnCurves(views).size).toBe(0);
    expect(views.group.children.filter((o) => o.name.startsWith('curve'))).toHaveLength(0);
  });

  it('shows the selected curve’s keys as handles and the Tapline draft as its own line', () => {
    const { doc, views, lines, handles } = setup();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId) });
    const [curve] = doc.getCurves();
    const [keyHandles, draftHandles] = handles();
    expect(keyHandles.visible).toBe(false);
    views.setSelection(curve.id, 2);
    expect(keyHandles.visible).toBe(true);
    // The selected curve leaves its batch: dragging its keys rebuilds no batch, and it is not drawn twice.
    expect(drawnCurves(views).get(curve.id)).toMatchObject({ by: 'own', overBatch: false });
    expect(keyHandles.geometry.getAttribute('position').count).toBe(4);
    // The selected key is highlighted (yellow), the others white.
    const colors = keyHandles.geometry.getAttribute('color');
    expect([colors.getX(2), colors.getY(2), colors.getZ(2)]).not.toEqual([1, 1, 1]);
    expect([colors.getX(0), colors.getY(0), colors.getZ(0)]).toEqual([1, 1, 1]);
    doc.apply({ type: 'removeCurves', ids: [curve.id] });
    expect(keyHandles.visible).toBe(false);

    const { keys, points } = makeCurveGeometry(3);
    views.setDraft(points, keys);
    expect(lines()).toHaveLength(1);
    expect(draftHandles.geometry.getAttribute('position').count).toBe(3);
    views.setDraft(null, null);
    expect(lines()).toHaveLength(0);
    expect(draftHandles.visible).toBe(false);
  });

  it('the eraser preview shows a curve as its kept pieces, in its own material, until cleared', () => {
    const { doc, views, lines } = setup();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, { width: 4 }) });
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, { width: 6 }) });
    const [a, b] = doc.getCurves();
    const pieces = [new Float64Array([0, 0, 0, 1, 0, 0]), new Float64Array([2, 0, 0, 3, 0, 0, 4, 0, 0])];
    views.setErasePreview(new Map([[a.id, pieces]]));
    // b as it is, and a's two pieces in a's colour and width (a itself not drawn meanwhile).
    expect(visibleIds(views)).toEqual([b.id]);
    const previewLines = lines().filter((l) => l.visible);
    expect(previewLines).toHaveLength(2);
    expect(previewLines.map((l) => l.material.linewidth)).toEqual([4, 4]);
    expect(previewLines[0].material.color.g).toBeCloseTo(drawnCurves(views).get(b.id)?.color[1] ?? -1, 6);
    expect(previewLines[0].material.resolution.toArray()).toEqual([1600, 1200]);
    expect(previewLines.map((l) => l.geometry.getAttribute('instanceStart').count)).toEqual([1, 2]);
    expect(previewLines[1].geometry.getAttribute('instanceStart').getX(1)).toBeCloseTo(3 - ORIGIN[0], 6);
    // A curve erased completely shows nothing; clearing brings every curve back as the document has it.
    views.setErasePreview(new Map([[a.id, []]]));
    expect(lines()).toHaveLength(0);
    expect(visibleIds(views)).toEqual([b.id]);
    views.setErasePreview(null);
    expect(visibleIds(views)).toEqual([a.id, b.id].sort());
    expect(lines()).toHaveLength(0);
  });
});
