import { describe, expect, it } from 'vitest';
import { CurveViews } from '../../../src/scene/curves/CurveViews';
import { curveInput, testDocument } from '../../core/document/fixtures';
import { visibleIds } from './curveViewsTestKit';

describe('CurveViews.setHidden (study mode hides its reference curve)', () => {
  it('hides curves in the view alone, the document unchanged, and shows them again', () => {
    const doc = testDocument();
    const views = new CurveViews(doc, [0, 0, 0], () => {});
    doc.apply([
      { type: 'addCurve', curve: curveInput(doc.activeLayerId) },
      { type: 'addCurve', curve: curveInput(doc.activeLayerId) },
    ]);
    const [a, b] = doc.getCurves();
    const revision = doc.getCurves().map((c) => c.visible);
    views.setHidden([a.id]);
    expect(views.hides(a.id)).toBe(true);
    expect(visibleIds(views)).toEqual([b.id]);
    expect(doc.getCurves().map((c) => c.visible)).toEqual(revision);
    // An edit of the hidden curve keeps it hidden.
    doc.apply({ type: 'updateCurve', id: a.id, changes: { width: 7 } });
    expect(visibleIds(views)).toEqual([b.id]);
    // Selected or hovered (own line), it stays hidden as well.
    views.setSelection(a.id);
    views.setHover(a.id);
    expect(visibleIds(views)).toEqual([b.id]);
    views.setHidden([]);
    expect(visibleIds(views)).toEqual([a.id, b.id].sort());
  });
});
