import { describe, expect, it } from 'vitest';
import { DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { reverseDiff } from '../../../src/core/document/diff';
import { createIdFactory, type LayerId, type StrokeId } from '../../../src/core/document/ids';
import { DocumentError, type LayerRecord, type StrokeRecord } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { makeSamples, strokeInput, T0, testDocument } from './fixtures';

const L1 = 'layer:t00000001' as LayerId;
const L2 = 'layer:t00000002' as LayerId;
const L3 = 'layer:t00000003' as LayerId;

function layer(id: LayerId, name: string, order: number, visible = true): LayerRecord {
  return { typeName: 'layer', id, name, visible, order };
}

/** A document with layers L1 "Layer 1", L2 "Ink", L3 "Notes" (bottom to top). */
function threeLayers(): DrawingDocument {
  const doc = testDocument();
  doc.apply([
    { type: 'addLayer', name: 'Ink' },
    { type: 'addLayer', name: 'Notes' },
  ]);
  return doc;
}

function expectNoChange(doc: DrawingDocument, change: () => unknown, message: RegExp): void {
  const before = doc.getSnapshot();
  const events: unknown[] = [];
  const off = doc.subscribe((d) => events.push(d));
  expect(change).toThrow(DocumentError);
  expect(change).toThrow(message);
  off();
  expect(doc.getSnapshot()).toEqual(before);
  expect(events).toEqual([]);
}

describe('DrawingDocument: the default document', () => {
  it('has one visible layer "Layer 1", active, and no strokes', () => {
    const doc = testDocument();
    expect(doc.getLayers()).toEqual([layer(L1, 'Layer 1', 0)]);
    expect(doc.activeLayerId).toBe(L1);
    expect(doc.getStrokes()).toEqual([]);
    expect(doc.recordCount).toBe(1);
    expect(doc.suggestLayerName()).toBe('Layer 2');
  });

  it('gives random-prefixed ids without a seeded factory, and never reuses a held id', () => {
    const a = new DrawingDocument();
    const b = new DrawingDocument();
    expect(a.activeLayerId).toMatch(/^layer:[0-9a-z]{8}-00000001$/);
    expect(a.activeLayerId).not.toBe(b.activeLayerId);
    // A second document loaded with the first one's records, using a factory with the same prefix.
    const c = new DrawingDocument({ ids: createIdFactory('t'), snapshot: testDocument().getSnapshot() });
    expect(c.createId('layer')).toBe('layer:t00000002');
  });
});

describe('DrawingDocument.apply: one fixture per op', () => {
  it('addLayer adds a visible layer on top', () => {
    const doc = testDocument();
    const diff = doc.apply({ type: 'addLayer', name: 'Ink' });
    expect(diff).toEqual({ added: { [L2]: layer(L2, 'Ink', 1) }, updated: {}, removed: {} });
    expect(doc.getLayers().map((l) => l.id)).toEqual([L1, L2]);
    expect(doc.activeLayerId).toBe(L1); // the editor decides whether a new layer becomes active
  });

  it('addLayer with a caller id lets the same call add strokes to it', () => {
    const doc = testDocument();
    const id = doc.createId('layer');
    const diff = doc.apply([
      { type: 'addLayer', name: 'Ink', id },
      { type: 'addStroke', stroke: strokeInput(id) },
    ]);
    expect(Object.keys(diff.added)).toEqual([id, 'stroke:t00000003']);
    expect(doc.getStrokes(id)).toHaveLength(1);
  });

  it('renameLayer replaces the record', () => {
    const doc = testDocument();
    const before = doc.getLayer(L1)!;
    const diff = doc.apply({ type: 'renameLayer', id: L1, name: 'Faults' });
    expect(diff).toEqual({
      added: {},
      updated: { [L1]: [layer(L1, 'Layer 1', 0), layer(L1, 'Faults', 0)] },
      removed: {},
    });
    expect(diff.updated[L1][0]).toBe(before);
    expect(before.name).toBe('Layer 1');
    expect(Object.isFrozen(doc.getLayer(L1))).toBe(true);
  });

  it('setLayerVisible hides and shows', () => {
    const doc = testDocument();
    expect(doc.apply({ type: 'setLayerVisible', id: L1, visible: false })).toEqual({
      added: {},
      updated: { [L1]: [layer(L1, 'Layer 1', 0), layer(L1, 'Layer 1', 0, false)] },
      removed: {},
    });
    expect(doc.getLayer(L1)!.visible).toBe(false);
  });

  it('a rename to the same name or an unchanged visibility is an empty diff with no event', () => {
    const doc = testDocument();
    let events = 0;
    doc.subscribe(() => events++);
    expect(doc.apply({ type: 'renameLayer', id: L1, name: 'Layer 1' })).toEqual({
      added: {},
      updated: {},
      removed: {},
    });
    expect(doc.apply({ type: 'setLayerVisible', id: L1, visible: true })).toEqual({
      added: {},
      updated: {},
      removed: {},
    });
    expect(events).toBe(0);
  });

  it('removeLayer removes its strokes and renumbers the layers above', () => {
    const doc = threeLayers();
    doc.apply({ type: 'addStroke', stroke: strokeInput(L2) });
    const onL1 = doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    const s = doc.getStrokes(L2)[0];
    const diff = doc.apply({ type: 'removeLayer', id: L2 });
    expect(diff).toEqual({
      added: {},
      updated: { [L3]: [layer(L3, 'Notes', 2), layer(L3, 'Notes', 1)] },
      removed: { [L2]: layer(L2, 'Ink', 1), [s.id]: s },
    });
    expect(doc.getLayers().map((l) => [l.id, l.order])).toEqual([
      [L1, 0],
      [L3, 1],
    ]);
    expect(doc.getStrokes()).toEqual(Object.values(onL1.added));
  });

  it('moveLayer moves to a display index, renumbers, and clamps', () => {
    const doc = threeLayers();
    expect(doc.apply({ type: 'moveLayer', id: L3, toIndex: 0 })).toEqual({
      added: {},
      updated: {
        [L3]: [layer(L3, 'Notes', 2), layer(L3, 'Notes', 0)],
        [L1]: [layer(L1, 'Layer 1', 0), layer(L1, 'Layer 1', 1)],
        [L2]: [layer(L2, 'Ink', 1), layer(L2, 'Ink', 2)],
      },
      removed: {},
    });
    expect(doc.getLayers().map((l) => l.id)).toEqual([L3, L1, L2]);
    doc.apply({ type: 'moveLayer', id: L3, toIndex: 99 });
    expect(doc.getLayers().map((l) => l.id)).toEqual([L1, L2, L3]);
    expect(doc.apply({ type: 'moveLayer', id: L3, toIndex: 2 })).toEqual({ added: {}, updated: {}, removed: {} });
  });

  it('addStroke stores a frozen record with a copy of the samples', () => {
    const doc = testDocument();
    const samples = makeSamples(2);
    const color: [number, number, number] = [0.2, 0.4, 0.6];
    const diff = doc.apply({
      type: 'addStroke',
      stroke: { layerId: L1, color, radius: 0.005, projection: 'mimicry', device: 'xr-hand', samples },
    });
    const expected: StrokeRecord = {
      typeName: 'stroke',
      id: 'stroke:t00000002' as StrokeId,
      layerId: L1,
      color: [0.2, 0.4, 0.6],
      radius: 0.005,
      projection: 'mimicry',
      device: 'xr-hand',
      samples: makeSamples(2),
      createdAt: T0 + 1,
      erase: false,
      visible: true,
    };
    expect(diff).toEqual({ added: { 'stroke:t00000002': expected }, updated: {}, removed: {} });
    const stored = doc.getStroke(expected.id)!;
    expect(stored.samples).not.toBe(samples);
    samples[S.px] = 99;
    color[0] = 1;
    expect(stored.samples[S.px]).toBe(expected.samples[S.px]);
    expect(stored.color[0]).toBe(0.2);
    expect(Object.isFrozen(stored) && Object.isFrozen(stored.color)).toBe(true);
  });

  it('addStroke keeps a given createdAt and NaN texture coordinates', () => {
    const doc = testDocument();
    const diff = doc.apply({
      type: 'addStroke',
      stroke: strokeInput(L1, { createdAt: 42, samples: makeSamples(1, undefined, true) }),
    });
    const s = Object.values(diff.added)[0] as StrokeRecord;
    expect(s.createdAt).toBe(42);
    expect(Number.isNaN(s.samples[S.u])).toBe(true);
  });

  it('removeStrokes removes the ids that exist and skips the others', () => {
    const doc = testDocument();
    const a = Object.values(doc.apply({ type: 'addStroke', stroke: strokeInput(L1) }).added)[0];
    const b = Object.values(doc.apply({ type: 'addStroke', stroke: strokeInput(L1) }).added)[0];
    const diff = doc.apply({
      type: 'removeStrokes',
      ids: [a.id as StrokeId, 'stroke:gone' as StrokeId, a.id as StrokeId],
    });
    expect(diff).toEqual({ added: {}, updated: {}, removed: { [a.id]: a } });
    expect(doc.getStrokes()).toEqual([b]);
  });

  it('clearLayer removes every stroke of one layer only', () => {
    const doc = threeLayers();
    const keep = Object.values(doc.apply({ type: 'addStroke', stroke: strokeInput(L1) }).added)[0];
    const s1 = Object.values(doc.apply({ type: 'addStroke', stroke: strokeInput(L2) }).added)[0];
    const s2 = Object.values(doc.apply({ type: 'addStroke', stroke: strokeInput(L2) }).added)[0];
    expect(doc.apply({ type: 'clearLayer', layerId: L2 })).toEqual({
      added: {},
      updated: {},
      removed: { [s1.id]: s1, [s2.id]: s2 },
    });
    expect(doc.getStrokes()).toEqual([keep]);
    expect(doc.getLayer(L2)).toBeDefined();
  });

  it('lists strokes in creation order (createdAt, then id), whatever the order they were added in', () => {
    const doc = testDocument();
    const ids = (['stroke:t9', 'stroke:t3', 'stroke:t5'] as StrokeId[]).map((id, i) => {
      doc.apply({ type: 'addStroke', stroke: strokeInput(L1, { id, createdAt: i === 0 ? 200 : 100 }) });
      return id;
    });
    expect(doc.getStrokes().map((s) => s.id)).toEqual([ids[1], ids[2], ids[0]]);
  });
});

describe('DrawingDocument.apply: invalid ops are refused with an error and no change', () => {
  const doc = threeLayers();
  doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });

  function nanAt(field: number, sample = 1): Float64Array {
    const samples = makeSamples(3);
    samples[sample * SAMPLE_STRIDE + field] = Number.NaN;
    return samples;
  }

  it.each([
    ['a NaN position', { samples: nanAt(S.py) }, /samples\[1\]\.py must be finite \(got NaN\)/],
    ['a NaN normal', { samples: nanAt(S.nz, 2) }, /samples\[2\]\.nz must be finite/],
    ['a NaN ray', { samples: nanAt(S.dx, 0) }, /samples\[0\]\.dx must be finite/],
    ['a NaN time', { samples: nanAt(S.t) }, /samples\[1\]\.t must be finite/],
    [
      'an infinite u',
      { samples: makeSamples(1).fill(Number.POSITIVE_INFINITY, S.u, S.u + 1) },
      /samples\[0\]\.u must be finite or NaN/,
    ],
    [
      'a ragged sample array',
      { samples: new Float64Array(SAMPLE_STRIDE + 1) },
      /samples length must be a multiple of SAMPLE_STRIDE \(19\) \(got 20\)/,
    ],
    ['no samples', { samples: new Float64Array(0) }, /samples must hold at least one sample/],
    [
      'a Float32Array',
      { samples: new Float32Array(SAMPLE_STRIDE) as unknown as Float64Array },
      /samples must be a Float64Array/,
    ],
    ['a zero radius', { radius: 0 }, /radius must be a finite number > 0 \(model units\) \(got 0\)/],
    ['a negative radius', { radius: -1 }, /radius must be/],
    ['a NaN radius', { radius: Number.NaN }, /radius must be .*\(got NaN\)/],
    ['an infinite radius', { radius: Number.POSITIVE_INFINITY }, /radius must be/],
    ['a colour above 1', { color: [1, 1.5, 0] as const }, /color\[1\] must be a number in 0..1 \(got 1.5\)/],
    ['a negative colour', { color: [0, 0, -0.1] as const }, /color\[2\] must be a number in 0..1/],
    ['a NaN colour', { color: [Number.NaN, 0, 0] as const }, /color\[0\] must be a number in 0..1 \(got NaN\)/],
    [
      'an unknown device',
      { device: 'joystick' as 'mouse' },
      /device must be one of mouse, pen, touch, xr-controller, xr-hand \(got "joystick"\)/,
    ],
    ['an unknown projection', { projection: 'decal' as 'mimicry' }, /projection must be one of spraycan, mimicry/],
    ['a NaN createdAt', { createdAt: Number.NaN }, /createdAt must be a finite number/],
    [
      'a missing layer',
      { layerId: 'layer:gone' as LayerId },
      /layerId names no layer of this document \(got "layer:gone"\)/,
    ],
    ['a stroke id in use', { id: doc.getStrokes()[0].id }, /id "stroke:t00000004" is already in use/],
    ['a layer id as stroke id', { id: L1 as unknown as StrokeId }, /id must be a stroke id/],
  ])('addStroke with %s', (_, overrides, message) => {
    expectNoChange(doc, () => doc.apply({ type: 'addStroke', stroke: strokeInput(L1, overrides) }), message);
  });

  it('removing the last layer', () => {
    const one = testDocument();
    expectNoChange(one, () => one.apply({ type: 'removeLayer', id: L1 }), /cannot remove the last layer/);
  });

  it.each([
    [
      'an empty layer name',
      { type: 'addLayer', name: '  ' },
      /apply\(addLayer\): name must be a non-empty string \(got " {2}"\)/,
    ],
    ['a used layer id', { type: 'addLayer', name: 'X', id: L2 }, /id "layer:t00000002" is already in use/],
    ['a rename to nothing', { type: 'renameLayer', id: L1, name: '' }, /name must be a non-empty string/],
    [
      'a non-boolean visibility',
      { type: 'setLayerVisible', id: L1, visible: 'no' },
      /visible must be true or false \(got "no"\)/,
    ],
    ['a fractional move', { type: 'moveLayer', id: L1, toIndex: 1.5 }, /toIndex must be an integer \(got 1.5\)/],
    ['ids that are not an array', { type: 'removeStrokes', ids: 'stroke:x' }, /ids must be an array/],
    ['an unknown op', { type: 'explode' }, /unknown op type "explode"/],
    ['null', null, /an op must be an object \(got null\)/],
  ])('%s', (_, op, message) => {
    expectNoChange(doc, () => doc.apply(op as never), message);
  });
});

describe('DrawingDocument.apply: ops on records that no longer exist do nothing, quietly', () => {
  it.each([
    { type: 'renameLayer', id: 'layer:gone', name: 'X' },
    { type: 'setLayerVisible', id: 'layer:gone', visible: false },
    { type: 'removeLayer', id: 'layer:gone' },
    { type: 'moveLayer', id: 'layer:gone', toIndex: 0 },
    { type: 'clearLayer', layerId: 'layer:gone' },
    { type: 'removeStrokes', ids: ['stroke:gone'] },
    { type: 'renameLayer', id: 'stroke:t00000002', name: 'X' }, // an id of the wrong kind
  ])('$type', (op) => {
    const doc = testDocument();
    doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    const before = doc.getSnapshot();
    let events = 0;
    doc.subscribe(() => events++);
    expect(doc.apply(op as never)).toEqual({ added: {}, updated: {}, removed: {} });
    expect(doc.getSnapshot()).toEqual(before);
    expect(events).toBe(0);
  });
});

describe('DrawingDocument.apply: atomicity', () => {
  it('a batch with one bad op changes nothing, even after earlier ops of it applied', () => {
    const doc = threeLayers();
    doc.apply({ type: 'addStroke', stroke: strokeInput(L2) });
    const before = doc.getSnapshot();
    const ops = [
      { type: 'renameLayer', id: L1, name: 'Renamed' },
      { type: 'removeLayer', id: L2 },
      { type: 'moveLayer', id: L3, toIndex: 0 },
      { type: 'addStroke', stroke: strokeInput(L1) },
      { type: 'addStroke', stroke: strokeInput(L1, { radius: -1 }) },
      { type: 'addLayer', name: 'Never' },
    ] as const;
    expectNoChange(doc, () => doc.apply(ops), /radius must be/);
    expect(doc.getSnapshot()).toEqual(before);
    expect(doc.getLayer(L1)!.name).toBe('Layer 1');
  });

  it('removing every layer in one batch is refused at the last one', () => {
    const doc = threeLayers();
    expectNoChange(
      doc,
      () =>
        doc.apply([
          { type: 'removeLayer', id: L1 },
          { type: 'removeLayer', id: L2 },
          { type: 'removeLayer', id: L3 },
        ]),
      /cannot remove the last layer/,
    );
  });

  it('a batch returns and publishes one combined diff (added then removed = nothing)', () => {
    const doc = testDocument();
    const seen: unknown[] = [];
    doc.subscribe((diff, source) => seen.push([diff, source]));
    const id = doc.createId('stroke');
    const diff = doc.apply([
      { type: 'addStroke', stroke: strokeInput(L1, { id }) },
      { type: 'renameLayer', id: L1, name: 'A' },
      { type: 'removeStrokes', ids: [id] },
      { type: 'renameLayer', id: L1, name: 'B' },
    ]);
    expect(diff).toEqual({ added: {}, updated: { [L1]: [layer(L1, 'Layer 1', 0), layer(L1, 'B', 0)] }, removed: {} });
    expect(seen).toEqual([[diff, 'user']]);
  });
});

describe('DrawingDocument: listeners', () => {
  it('get each non-empty change with its source, and stop after unsubscribing', () => {
    const doc = testDocument();
    const seen: string[] = [];
    const off = doc.subscribe((diff, source) => seen.push(`${source}:${Object.keys(diff.added).join()}`));
    const diff = doc.apply({ type: 'addLayer', name: 'Ink' });
    doc.applyDiff(reverseDiff(diff), 'undo');
    doc.applyDiff(diff, 'redo');
    off();
    doc.apply({ type: 'addLayer', name: 'Unseen' });
    expect(seen).toEqual([`user:${L2}`, 'undo:', `redo:${L2}`]);
  });

  it('all run even if one throws; the change stands and the first error is rethrown', () => {
    const doc = testDocument();
    const calls: string[] = [];
    doc.subscribe(() => {
      calls.push('a');
      throw new Error('listener a');
    });
    doc.subscribe(() => calls.push('b'));
    expect(() => doc.apply({ type: 'addLayer', name: 'Ink' })).toThrow('listener a');
    expect(calls).toEqual(['a', 'b']);
    expect(doc.layerCount).toBe(2);
  });
});

describe('DrawingDocument: the active layer', () => {
  it('is set explicitly, is not in diffs, and falls back to the layer below when removed', () => {
    const doc = threeLayers();
    doc.setActiveLayer(L2);
    expect(doc.activeLayerId).toBe(L2);
    expect(() => doc.setActiveLayer('layer:gone' as LayerId)).toThrow(/setActiveLayer: no layer "layer:gone"/);
    doc.apply({ type: 'removeLayer', id: L2 });
    expect(doc.activeLayerId).toBe(L1);
    doc.apply({ type: 'removeLayer', id: L1 }); // the bottom layer: the one above takes over
    expect(doc.activeLayerId).toBe(L3);
  });

  it('survives undoing the addition of the active layer', () => {
    const doc = testDocument();
    const diff = doc.apply({ type: 'addLayer', name: 'Ink' });
    doc.setActiveLayer(L2);
    doc.applyDiff(reverseDiff(diff), 'undo');
    expect(doc.activeLayerId).toBe(L1);
  });
});

describe('DrawingDocument.applyDiff', () => {
  it('refuses a diff whose starting state does not match, changing nothing', () => {
    const doc = testDocument();
    const rename = doc.apply({ type: 'renameLayer', id: L1, name: 'A' });
    const add = doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    expectNoChange(
      doc,
      () => doc.applyDiff(rename, 'redo'),
      /applyDiff\(redo\): "layer:t00000001" differs from the diff's starting state/,
    );
    expectNoChange(doc, () => doc.applyDiff(add, 'redo'), /cannot add "stroke:t00000002": it already exists/);
    const gone = reverseDiff(add);
    doc.applyDiff(gone, 'undo');
    expectNoChange(
      doc,
      () => doc.applyDiff(gone, 'undo'),
      /"stroke:t00000002" is removed by the diff but does not exist/,
    );
  });

  it('refuses a diff that would leave the document inconsistent, changing nothing', () => {
    const doc = threeLayers();
    const l2 = doc.getLayer(L2)!;
    const orphan = {
      added: {
        'stroke:x': {
          ...doc.getSnapshot().records[0],
          typeName: 'stroke',
          id: 'stroke:x',
          layerId: 'layer:gone',
        } as never,
      },
      updated: {},
      removed: {},
    };
    expectNoChange(doc, () => doc.applyDiff(orphan, 'redo'), /stroke "stroke:x" would be on a missing layer/);
    const gap = { added: {}, updated: {}, removed: { [L2]: l2 } };
    expectNoChange(doc, () => doc.applyDiff(gap, 'undo'), /layer orders would not be 0..n−1/);
  });
});

describe('DrawingDocument.load', () => {
  it('replaces the contents as one diff with source "load", which reverses', () => {
    const source = threeLayers();
    source.apply({ type: 'addStroke', stroke: strokeInput(L3) });
    source.setActiveLayer(L3);
    const doc = new DrawingDocument({ ids: createIdFactory('other') });
    const before = doc.getSnapshot();
    const seen: string[] = [];
    doc.subscribe((_, s) => seen.push(s));
    const diff = doc.load(source.getSnapshot());
    expect(doc.getSnapshot()).toEqual(source.getSnapshot());
    expect(seen).toEqual(['load']);
    expect(Object.keys(diff.removed)).toEqual([before.records[0].id]);
    doc.applyDiff(reverseDiff(diff), 'undo');
    expect(doc.getSnapshot().records).toEqual(before.records);
  });

  it('validates the snapshot and changes nothing on a bad one', () => {
    const doc = testDocument();
    expectNoChange(doc, () => doc.load({ records: [] }), /DrawingDocument\.load: a document needs at least one layer/);
  });
});
