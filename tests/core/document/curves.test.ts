import { describe, expect, it } from 'vitest';
import { DrawingDocument, type NewCurve } from '../../../src/core/document/DrawingDocument';
import type { CurveId, LayerId, StrokeId } from '../../../src/core/document/ids';
import { DocumentError } from '../../../src/core/document/records';
import { parseDocument, SCHEMA_VERSION, serializeDocument } from '../../../src/core/document/serialize';
import { curveInput, makeCurveGeometry, strokeInput, T0, testDocument } from './fixtures';

const L1 = 'layer:t00000001' as LayerId;

describe('curve records', () => {
  it('addCurve stores a frozen record owning copies of its arrays', () => {
    const doc = testDocument();
    const input = curveInput(L1);
    const diff = doc.apply({ type: 'addCurve', curve: input });
    const [id] = Object.keys(diff.added) as CurveId[];
    const curve = doc.getCurve(id)!;
    expect(curve).toMatchObject({
      typeName: 'curve',
      layerId: L1,
      width: 3,
      visible: true,
      closed: false,
      smoothing: 'catmull-rom',
      sourceStrokeId: null,
      createdAt: T0 + 1,
    });
    expect(curve.keys).toEqual(input.keys);
    expect(curve.keys).not.toBe(input.keys);
    input.points[0] = 99;
    expect(curve.points[0]).toBe(1);
    expect(Object.isFrozen(curve) && Object.isFrozen(curve.color)).toBe(true);
    expect(doc.getCurves()).toEqual([curve]);
    expect(doc.getCurves(L1)).toEqual([curve]);
    expect(doc.curveCount).toBe(1);
  });

  it.each([
    ['a closed curve of two keys', { closed: true, ...makeCurveGeometry(2) }, /closed needs at least three keys/],
    ['a width of 0 px', { width: 0 }, /width must be a number in 0.5..64/],
    ['a NaN point', { points: new Float64Array([1, 2, Number.NaN]) }, /points\[0\] must be finite/],
    [
      'a key index per key missing',
      { keyIndex: new Int32Array([0, 2]) },
      /keyIndex must be an Int32Array with one entry per key/,
    ],
    [
      'a key index past the points',
      { keyIndex: new Int32Array([0, 2, 4, 7]) },
      /keyIndex\[3\] must be non-decreasing and index a point/,
    ],
    [
      'a fractional face',
      { keys: new Float64Array([0, 0, 0, 0, 0, 1, 0, 1.5]) },
      /keys\[0\] mesh\/face must be integers/,
    ],
    [
      'an unknown smoothing',
      { smoothing: 'bezier' as never },
      /smoothing must be one of catmull-rom, chaikin, none, follow/,
    ],
    [
      'a follow curve without settings',
      { smoothing: 'follow' } as Partial<NewCurve>,
      /follow a follow curve needs its settings/,
    ],
    [
      'follow settings with an unknown measure',
      { smoothing: 'follow', follow: { measures: { blueness: 1 } as never, corridor: null } } as Partial<NewCurve>,
      /follow must be null or follow settings \(follow.measures: unknown measure "blueness"\)/,
    ],
    ['a missing layer', { layerId: 'layer:gone' as LayerId }, /layerId names no layer/],
  ])('refuses %s, changing nothing', (_, overrides, message) => {
    const doc = testDocument();
    expect(() => doc.apply({ type: 'addCurve', curve: curveInput(L1, overrides) })).toThrow(message);
    expect(() => doc.apply({ type: 'addCurve', curve: curveInput(L1, overrides) })).toThrow(DocumentError);
    expect(doc.curveCount).toBe(0);
  });

  it('updateCurve replaces fields, validates the result, and needs keys, points and keyIndex together', () => {
    const doc = testDocument();
    const id = doc.createId('curve');
    doc.apply({ type: 'addCurve', curve: curveInput(L1, { id }) });
    const before = doc.getCurve(id)!;
    const diff = doc.apply({ type: 'updateCurve', id, changes: { color: [1, 1, 0], width: 6 } });
    expect(diff.updated[id]).toEqual([before, doc.getCurve(id)]);
    expect(doc.getCurve(id)).toMatchObject({ color: [1, 1, 0], width: 6 });
    expect(() => doc.apply({ type: 'updateCurve', id, changes: { keys: new Float64Array(8) } })).toThrow(
      /keys, points and keyIndex change together/,
    );
    expect(() => doc.apply({ type: 'updateCurve', id, changes: { closed: true, ...makeCurveGeometry(2) } })).toThrow(
      /closed needs at least three keys/,
    );
    const closed = doc.apply({ type: 'updateCurve', id, changes: { closed: true } });
    expect(Object.keys(closed.updated)).toEqual([id]);
    // Unchanged values make no diff; a curve that is gone is refused quietly.
    expect(doc.apply({ type: 'updateCurve', id, changes: { closed: true } })).toEqual({
      added: {},
      updated: {},
      removed: {},
    });
    expect(doc.apply({ type: 'updateCurve', id: 'curve:gone' as CurveId, changes: { width: 2 } })).toEqual({
      added: {},
      updated: {},
      removed: {},
    });
  });

  it('removeCurves skips missing ids; removeLayer takes its curves; clearLayer keeps them', () => {
    const doc = testDocument();
    const ink = doc.createId('layer');
    doc.apply([
      { type: 'addLayer', name: 'Ink', id: ink },
      { type: 'addCurve', curve: curveInput(L1) },
      { type: 'addCurve', curve: curveInput(ink) },
      { type: 'addStroke', stroke: strokeInput(ink) },
    ]);
    const [onL1, onInk] = doc.getCurves();
    doc.apply({ type: 'clearLayer', layerId: ink });
    expect(doc.getCurves(ink)).toEqual([onInk]);
    const removed = doc.apply({ type: 'removeLayer', id: ink });
    expect(removed.removed[onInk.id]).toBe(onInk);
    expect(doc.apply({ type: 'removeCurves', ids: [onL1.id, 'curve:gone' as CurveId] }).removed).toEqual({
      [onL1.id]: onL1,
    });
    expect(doc.curveCount).toBe(0);
  });

  it('setStrokesVisible hides and shows strokes; eraser strokes are marked', () => {
    const doc = testDocument();
    doc.apply([
      { type: 'addStroke', stroke: strokeInput(L1) },
      { type: 'addStroke', stroke: strokeInput(L1, { erase: true }) },
    ]);
    const [paint, eraser] = doc.getStrokes();
    expect([paint.erase, paint.visible, eraser.erase]).toEqual([false, true, true]);
    const diff = doc.apply({ type: 'setStrokesVisible', ids: [paint.id, 'stroke:gone' as StrokeId], visible: false });
    expect(Object.keys(diff.updated)).toEqual([paint.id]);
    expect(doc.getStroke(paint.id)!.visible).toBe(false);
    expect(() => doc.apply({ type: 'setStrokesVisible', ids: [paint.id], visible: 'no' as never })).toThrow(
      /visible must be true or false/,
    );
  });

  it('saves and loads curves exactly, and names a broken curve field', () => {
    const doc = testDocument();
    doc.apply([
      { type: 'addCurve', curve: curveInput(L1, { closed: true, sourceStrokeId: 'stroke:x1' as StrokeId }) },
      { type: 'addCurve', curve: curveInput(L1, { smoothing: 'none', visible: false, ...makeCurveGeometry(1) }) },
    ]);
    const text = serializeDocument(doc);
    const copy = new DrawingDocument({ snapshot: parseDocument(text) });
    expect(copy.getCurves()).toEqual(doc.getCurves());
    expect(copy.getCurves()[0].keyIndex).toBeInstanceOf(Int32Array);
    const json = JSON.parse(text);
    json.records[1].keyIndex = [0, 1.5, 2, 3];
    expect(() => parseDocument(JSON.stringify(json))).toThrow(
      /records\[1\]: keyIndex must be an array of point indices/,
    );
    json.records[1].keyIndex = [0, 2, 4, 6];
    json.records[1].points = 'not base64!';
    expect(() => parseDocument(JSON.stringify(json))).toThrow(/records\[1\]: points is not base64/);
  });

  it('reads a version-1 file: its strokes paint and show', () => {
    const doc = testDocument();
    doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    const json = JSON.parse(serializeDocument(doc));
    expect(json.schemaVersion).toBe(SCHEMA_VERSION);
    json.schemaVersion = 1;
    delete json.records[1].erase;
    delete json.records[1].visible;
    const [stroke] = new DrawingDocument({ snapshot: parseDocument(JSON.stringify(json)) }).getStrokes();
    expect([stroke.erase, stroke.visible]).toEqual([false, true]);
  });

  it('reads a version-2 file (migration "curves gain follow = null"): its curves are not followed', () => {
    const doc = testDocument();
    doc.apply({ type: 'addCurve', curve: curveInput(L1) });
    const json = JSON.parse(serializeDocument(doc));
    expect(json.schemaVersion).toBe(4);
    json.schemaVersion = 2;
    delete json.records[1].follow;
    delete json.records[1].spline;
    const [curve] = new DrawingDocument({ snapshot: parseDocument(JSON.stringify(json)) }).getCurves();
    expect([curve.smoothing, curve.follow]).toEqual(['catmull-rom', null]);
  });

  it('reads a version-3 file (migration "curves gain spline = null"): its curves keep the default spline', () => {
    const doc = testDocument();
    doc.apply({ type: 'addCurve', curve: curveInput(L1) });
    const json = JSON.parse(serializeDocument(doc));
    json.schemaVersion = 3;
    delete json.records[1].spline;
    const [curve] = new DrawingDocument({ snapshot: parseDocument(JSON.stringify(json)) }).getCurves();
    expect(curve.spline).toBeNull();
  });

  it("keeps a curve's own Catmull-Rom settings through a save and a smoothing change, and refuses bad ones", () => {
    const doc = testDocument();
    const spline = { catmullRomKind: 'chordal' as const, samplesPerSpan: 4 };
    const diff = doc.apply({ type: 'addCurve', curve: curveInput(L1, { spline }) });
    const [id] = Object.keys(diff.added) as CurveId[];
    expect(doc.getCurve(id)?.spline).toEqual(spline);
    expect(Object.isFrozen(doc.getCurve(id)?.spline)).toBe(true);
    const reread = new DrawingDocument({ snapshot: parseDocument(serializeDocument(doc)) });
    expect(reread.getCurve(id)).toEqual(doc.getCurve(id));
    reread.apply({ type: 'updateCurve', id, changes: { smoothing: 'none' } });
    expect(reread.getCurve(id)?.spline).toEqual(spline);
    for (const bad of [
      { catmullRomKind: 'bezier', samplesPerSpan: 1 },
      { catmullRomKind: 'uniform', samplesPerSpan: 1.5 },
      { catmullRomKind: 'uniform', samplesPerSpan: 17 },
      'chordal',
    ])
      expect(() =>
        doc.apply({ type: 'addCurve', curve: curveInput(L1, { spline: bad as unknown as typeof spline }) }),
      ).toThrow(
        /spline must be null or \{catmullRomKind: centripetal \| uniform \| chordal, samplesPerSpan: 0\.\.16\}/,
      );
  });

  it("keeps a followed curve's cost settings through a save and an edit", () => {
    const doc = testDocument();
    const follow = { measures: { darkness: 0.7, gradient: 0.3 }, corridor: 0.01 };
    const diff = doc.apply({ type: 'addCurve', curve: curveInput(L1, { smoothing: 'follow', follow }) });
    const [id] = Object.keys(diff.added) as CurveId[];
    follow.measures.darkness = 5;
    expect(doc.getCurve(id)?.follow).toEqual({ measures: { darkness: 0.7, gradient: 0.3 }, corridor: 0.01 });
    expect(Object.isFrozen(doc.getCurve(id)?.follow?.measures)).toBe(true);
    const reread = new DrawingDocument({ snapshot: parseDocument(serializeDocument(doc)) });
    expect(reread.getCurve(id)).toEqual(doc.getCurve(id));
    reread.apply({ type: 'updateCurve', id, changes: { smoothing: 'none' } });
    expect(reread.getCurve(id)?.follow).toEqual({ measures: { darkness: 0.7, gradient: 0.3 }, corridor: 0.01 });
  });
});
