import { describe, expect, it } from 'vitest';
import { type DocOp, DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { createIdFactory } from '../../../src/core/document/ids';
import { type DocRecord, recordsEqual } from '../../../src/core/document/records';
import { SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { diffBytes, History } from '../../../src/core/history/History';
import { createRandom, type Random } from '../../../src/core/math/random';
import { curveInput, makeCurveGeometry, makeSamples, strokeInput, testDocument } from '../document/fixtures';

function sameRecords(a: readonly DocRecord[], b: readonly DocRecord[]): boolean {
  return a.length === b.length && a.every((r, i) => recordsEqual(r, b[i]));
}

const records = (doc: DrawingDocument) => doc.getSnapshot().records;

/** One random valid op against the current document. */
function randomOp(doc: DrawingDocument, random: Random): DocOp {
  const layers = doc.getLayers();
  const strokes = doc.getStrokes();
  const layer = layers[Math.floor(random() * layers.length)];
  const r = random();
  if (r < 0.08) return { type: 'addLayer', name: `L${Math.floor(random() * 100)}` };
  if (r < 0.14) return { type: 'renameLayer', id: layer.id, name: random() < 0.5 ? 'Faults' : 'Notes' };
  if (r < 0.2) return { type: 'setLayerVisible', id: layer.id, visible: random() < 0.5 };
  if (r < 0.24 && layers.length > 1) return { type: 'removeLayer', id: layer.id };
  if (r < 0.28) return { type: 'clearLayer', layerId: layer.id };
  if (r < 0.4 && strokes.length > 0)
    return { type: 'removeStrokes', ids: [strokes[Math.floor(random() * strokes.length)].id] };
  const curves = doc.getCurves();
  const curve = curves[Math.floor(random() * curves.length)];
  if (r < 0.5)
    return {
      type: 'addCurve',
      curve: curveInput(layer.id, makeCurveGeometry(2 + Math.floor(random() * 5), random), random),
    };
  if (r < 0.56 && curve)
    return { type: 'updateCurve', id: curve.id, changes: makeCurveGeometry(2 + Math.floor(random() * 5), random) };
  if (r < 0.6 && curve) return { type: 'removeCurves', ids: [curve.id] };
  return {
    type: 'addStroke',
    stroke: strokeInput(layer.id, { samples: makeSamples(2 + Math.floor(random() * 5), random) }),
  };
}

describe('History', () => {
  for (const seed of [1, 2, 3, 4, 5, 6, 7, 8]) {
    it(`seed ${seed}: random changes and gestures, then undo all → the initial document, redo all → the final one`, () => {
      const random = createRandom(seed);
      const doc = new DrawingDocument({ ids: createIdFactory(`h${seed}-`), now: () => 0 });
      const history = new History(doc);
      const initial = records(doc);
      // States after each recorded step, to check every intermediate undo too.
      const states: (readonly DocRecord[])[] = [initial];
      for (let step = 0; step < 150; step++) {
        const kind = random();
        if (kind < 0.3) {
          // A gesture of several changes: one step.
          const gesture = history.beginGesture('drag');
          for (let i = 0, n = 1 + Math.floor(random() * 4); i < n; i++) doc.apply(randomOp(doc, random));
          if (random() < 0.2) {
            const before = states[states.length - 1];
            history.cancelGesture(gesture);
            expect(sameRecords(records(doc), before)).toBe(true);
            continue;
          }
          history.endGesture(gesture);
        } else doc.apply(randomOp(doc, random));
        if (random() < 0.1) doc.setActiveLayer(doc.getLayers()[0].id); // selection: never a step
        // A change that changes nothing (hiding a hidden layer) is no step.
        if (!sameRecords(records(doc), states[states.length - 1])) states.push(records(doc));
        expect(history.undoCount).toBe(states.length - 1);
      }
      const final = records(doc);
      for (let i = states.length - 2; i >= 0; i--) {
        expect(history.undo()).toBe(true);
        expect(sameRecords(records(doc), states[i])).toBe(true);
      }
      expect(history.undo()).toBe(false);
      expect(sameRecords(records(doc), initial)).toBe(true);
      while (history.redo());
      expect(sameRecords(records(doc), final)).toBe(true);
    });
  }

  it('a whole gesture is one step; a cancelled gesture leaves no undo or redo trace', () => {
    const doc = testDocument();
    const history = new History(doc);
    const layer = doc.getLayers()[0].id;
    doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    const afterFirst = records(doc);
    history.undo();
    expect(history.redoCount).toBe(1);
    const drag = history.beginGesture('drag');
    for (let i = 0; i < 5; i++) doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    history.cancelGesture(drag);
    expect(doc.strokeCount).toBe(0);
    expect(history.undoCount).toBe(0);
    // The cancelled gesture did not fork history: redo still brings back the first stroke.
    expect(history.redo()).toBe(true);
    expect(sameRecords(records(doc), afterFirst)).toBe(true);
    const draw = history.beginGesture('draw');
    for (let i = 0; i < 5; i++) doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    history.endGesture(draw);
    expect(history.undoCount).toBe(2);
    expect(history.undoLabels()).toEqual(['change', 'draw']);
    history.undo();
    expect(doc.strokeCount).toBe(1);
  });

  it('refuses undo and redo during a gesture, and a new change clears redo', () => {
    const doc = testDocument();
    const history = new History(doc);
    const layer = doc.getLayers()[0].id;
    doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    history.undo();
    const gesture = history.beginGesture('drag');
    expect(history.undo()).toBe(false);
    expect(history.redo()).toBe(false);
    history.endGesture(gesture); // empty: no step
    expect(history.undoCount).toBe(1);
    expect(history.redoCount).toBe(1);
    doc.apply({ type: 'renameLayer', id: layer, name: 'Faults' });
    expect(history.redoCount).toBe(0);
    expect(history.canRedo).toBe(false);
  });

  it('selection changes do not clear redo', () => {
    const doc = testDocument();
    const history = new History(doc);
    const first = doc.getLayers()[0].id;
    doc.apply({ type: 'addLayer', name: 'Second' });
    history.undo();
    doc.setActiveLayer(first);
    expect(history.canRedo).toBe(true);
  });

  it('keeps its memory bounded: the oldest steps go first, and the bound is on estimated bytes', () => {
    const doc = testDocument();
    const strokeBytes = 100 * SAMPLE_STRIDE * 8;
    const history = new History(doc, { maxBytes: 10 * (strokeBytes + 256) });
    const layer = doc.getLayers()[0].id;
    for (let i = 0; i < 25; i++)
      doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { samples: makeSamples(100) }) });
    expect(history.undoCount).toBe(10);
    expect(history.heldBytes).toBeLessThanOrEqual(10 * (strokeBytes + 256));
    while (history.undo());
    // The 15 oldest strokes are beyond undo; the document stays consistent.
    expect(doc.strokeCount).toBe(15);
    const small = testDocument();
    const steps = new History(small, { maxSteps: 3 });
    for (let i = 0; i < 5; i++) small.apply({ type: 'addLayer', name: `L${i}` });
    expect(steps.undoCount).toBe(3);
    while (steps.undo());
    expect(small.layerCount).toBe(3); // the first layer and the two additions beyond undo
  });

  it('estimates a diff by the sample arrays it keeps alive', () => {
    const doc = testDocument();
    const layer = doc.getLayers()[0].id;
    const diff = doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { samples: makeSamples(10) }) });
    expect(diffBytes(diff)).toBe(256 + 10 * SAMPLE_STRIDE * 8);
  });

  it('loading a document starts history afresh', () => {
    const doc = testDocument();
    const history = new History(doc);
    const snapshot = doc.getSnapshot();
    doc.apply({ type: 'addLayer', name: 'Second' });
    doc.load(snapshot);
    expect(history.undoCount).toBe(0);
    expect(history.canUndo).toBe(false);
  });
});
