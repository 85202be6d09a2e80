import type { Points } from 'three';
import type { Line2 } from 'three/addons/lines/Line2.js';
import { describe, expect, it } from 'vitest';
import { CurveViews } from '../../../src/scene/curves/CurveViews';
import { curveInput, makeCurveGeometry, testDocument } from '../../core/document/fixtures';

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
    const { doc, lines } = setup();
    const geometry = makeCurveGeometry(3);
    geometry.points[0] = 1000.25; // a georeferenced-style coordinate: float32 keeps it relative to the origin
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, { ...geometry, color: [1, 0, 0], width: 5 }) });
    const [line] = lines();
    expect(line.material.linewidth).toBe(5);
    expect(line.material.color.r).toBeCloseTo(1, 6);
    expect(line.material.resolution.toArray()).toEqual([1600, 1200]);
    const start = line.geometry.getAttribute('instanceStart');
    expect(start.getX(0)).toBeCloseTo(1000.25 - ORIGIN[0], 6);
    expect(start.count).toBe(geometry.points.length / 3 - 1);
  });

  it('follows updates, removals, hidden curves and hidden layers; highlights the hovered curve', () => {
    const { doc, lines, views } = setup();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId) });
    const [curve] = doc.getCurves();
    doc.apply({ type: 'updateCurve', id: curve.id, changes: { width: 9 } });
    expect(lines()).toHaveLength(1);
    expect(lines()[0].material.linewidth).toBe(9);
    views.setHover(curve.id);
    expect(lines()[0].material.linewidth).toBe(11.5);
    views.setHover(null);
    expect(lines()[0].material.linewidth).toBe(9);
    doc.apply({ type: 'updateCurve', id: curve.id, changes: { visible: false } });
    expect(lines()[0].visible).toBe(false);
    doc.apply([
      { type: 'updateCurve', id: curve.id, changes: { visible: true } },
      { type: 'setLayerVisible', id: doc.activeLayerId, visible: false },
    ]);
    expect(lines()[0].visible).toBe(false);
    doc.apply({ type: 'setLayerVisible', id: doc.activeLayerId, visible: true });
    expect(lines()[0].visible).toBe(true);
    doc.apply({ type: 'removeCurves', ids: [curve.id] });
    expect(lines()).toHaveLength(0);
  });

  it('shows the selected curve’s keys as handles and the Tapline draft as its own line', () => {
    const { doc, views, lines, handles } = setup();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId) });
    const [curve] = doc.getCurves();
    const [keyHandles, draftHandles] = handles();
    expect(keyHandles.visible).toBe(false);
    views.setSelection(curve.id, 2);
    expect(keyHandles.visible).toBe(true);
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
    const shown = lines().filter((l) => l.visible);
    // b as it is, and a's two pieces in a's material (a's own line hidden).
    expect(shown).toHaveLength(3);
    expect(shown.filter((l) => l.name === b.id)).toHaveLength(1);
    const previewLines = shown.filter((l) => l.name !== b.id);
    expect(previewLines.map((l) => l.material.linewidth)).toEqual([4, 4]);
    expect(previewLines.map((l) => l.geometry.getAttribute('instanceStart').count)).toEqual([1, 2]);
    expect(previewLines[1].geometry.getAttribute('instanceStart').getX(1)).toBeCloseTo(3 - ORIGIN[0], 6);
    // A curve erased completely shows nothing; clearing brings every curve back as the document has it.
    views.setErasePreview(new Map([[a.id, []]]));
    expect(
      lines()
        .filter((l) => l.visible)
        .map((l) => l.name),
    ).toEqual([b.id]);
    views.setErasePreview(null);
    expect(
      lines()
        .filter((l) => l.visible)
        .map((l) => l.name)
        .sort(),
    ).toEqual([a.id, b.id].sort());
    expect(lines()).toHaveLength(2);
  });
});
