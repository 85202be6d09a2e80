import type { Line2 } from 'three/addons/lines/Line2.js';
import { describe, expect, it } from 'vitest';
import { CurveViews } from '../../../src/scene/curves/CurveViews';
import { curveInput, testDocument } from '../../core/document/fixtures';

describe('CurveViews.setHidden (study mode hides its reference curve)', () => {
  it('hides curves in the view alone, the document unchanged, and shows them again', () => {
    const doc = testDocument();
    const views = new CurveViews(doc, [0, 0, 0], () => {});
    doc.apply([
      { type: 'addCurve', curve: curveInput(doc.activeLayerId) },
      { type: 'addCurve', curve: curveInput(doc.activeLayerId) },
    ]);
    const [a, b] = doc.getCurves();
    const line = (id: string) => views.group.children.find((o) => o.name === id) as Line2;
    const revision = doc.getCurves().map((c) => c.visible);
    views.setHidden([a.id]);
    expect(line(a.id).visible).toBe(false);
    expect(line(b.id).visible).toBe(true);
    expect(doc.getCurves().map((c) => c.visible)).toEqual(revision);
    // An edit of the hidden curve keeps it hidden.
    doc.apply({ type: 'updateCurve', id: a.id, changes: { width: 7 } });
    expect(line(a.id).visible).toBe(false);
    views.setHidden([]);
    expect(line(a.id).visible).toBe(true);
  });
});
