import { describe, expect, it } from 'vitest';
import { type DocOp, DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { type DocumentDiff, reverseDiff } from '../../../src/core/document/diff';
import { createIdFactory } from '../../../src/core/document/ids';
import { History, rebaseDiff } from '../../../src/core/history/History';
import { createRandom, type Random } from '../../../src/core/math/random';
import { curveInput, makeCurveGeometry, makeSamples, strokeInput } from '../document/fixtures';
import { room, sanitizedState, settle, shared, syncAll } from './peers';

describe('per-person undo in a shared drawing', () => {
  it('A draws s1, B draws s2, A undoes: s1 goes, s2 stays, on both', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0].id;
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    syncAll([a, b]);
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { color: [0, 0, 1] }) });
    syncAll([a, b]);
    const [s1, s2] = [a.doc.getStrokes()[0].id, b.doc.getStrokes()[1].id];
    expect(a.history.undoCount).toBe(1); // B's stroke is no step of A's
    expect(a.history.undo()).toBe(true);
    syncAll([a, b]);
    for (const peer of [a, b]) expect(peer.doc.getStrokes().map((s) => s.id)).toEqual([s2]);
    expect(a.history.redo()).toBe(true);
    syncAll([a, b]);
    for (const peer of [a, b])
      expect(
        peer.doc
          .getStrokes()
          .map((s) => s.id)
          .sort(),
      ).toEqual([s1, s2].sort());
    // B's undo takes only B's stroke, although A's redo came later.
    expect(b.history.undo()).toBe(true);
    syncAll([a, b]);
    for (const peer of [a, b]) expect(peer.doc.getStrokes().map((s) => s.id)).toEqual([s1]);
  });

  it("A edits a curve, B edits it later, A undoes: B's version stays, and A's step is dropped", () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addCurve', curve: curveInput(a.doc.getLayers()[0].id) });
    syncAll([a, b]);
    const id = a.doc.getCurves()[0].id;
    a.doc.apply({ type: 'updateCurve', id, changes: { width: 6 } });
    syncAll([a, b]);
    b.doc.apply({ type: 'updateCurve', id, changes: { width: 9, ...makeCurveGeometry(5, createRandom(3)) } });
    syncAll([a, b]);
    const bVersion = shared(b);
    // A's last step (the width) no longer applies; undo goes on to A's step before it: adding the curve, which
    // B has changed since, so that is dropped too. B's curve stays on both.
    expect(a.history.undo()).toBe(false);
    expect(a.history.undoCount).toBe(0);
    syncAll([a, b]);
    expect(shared(a)).toBe(bVersion);
    expect(shared(b)).toBe(bVersion);
    expect(a.doc.getCurve(id)?.width).toBe(9);
  });

  it('undo of a stroke still applies when someone else changed other records meanwhile', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0].id;
    a.doc.apply({ type: 'addCurve', curve: curveInput(layer) });
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    syncAll([a, b]);
    b.doc.apply({ type: 'updateCurve', id: b.doc.getCurves()[0].id, changes: { width: 12 } });
    b.doc.apply({ type: 'renameLayer', id: layer, name: 'Renamed by B' });
    syncAll([a, b]);
    expect(a.history.undo()).toBe(true);
    syncAll([a, b]);
    expect(a.doc.strokeCount).toBe(0);
    expect(a.doc.getCurves()[0].width).toBe(12);
    expect(shared(b)).toBe(shared(a));
  });

  it('undoing a layer add keeps the layer while someone else drew on it', () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addLayer', name: 'Mine' });
    syncAll([a, b]);
    const mine = a.doc.getLayers()[1].id;
    a.doc.apply({ type: 'addLayer', name: 'Mine too' });
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(mine) });
    b.doc.apply({ type: 'addLayer', name: 'Theirs' });
    syncAll([a, b]);
    const mineToo = a.doc.getLayers().find((l) => l.name === 'Mine too')!.id;
    // The second layer goes (the stack is renumbered around B's), the first stays: B drew on it.
    expect(a.history.undo()).toBe(true);
    expect(a.history.undo()).toBe(false);
    syncAll([a, b]);
    for (const peer of [a, b]) {
      expect(peer.doc.getLayer(mineToo)).toBeUndefined();
      expect(peer.doc.getLayer(mine)).toBeDefined();
      expect(peer.doc.strokeCount).toBe(1);
      expect(peer.doc.getLayers().map((l) => l.order)).toEqual([0, 1, 2]);
    }
    expect(shared(b)).toBe(shared(a));
  });

  it('undoing a layer removal after someone moved the others renumbers the stack densely, the same for all', async () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addLayer', name: 'Two' });
    a.doc.apply({ type: 'addLayer', name: 'Three' });
    syncAll([a, b]);
    const [one, two, three] = a.doc.getLayers().map((l) => l.id);
    a.doc.apply({ type: 'removeLayer', id: two });
    syncAll([a, b]);
    b.doc.apply({ type: 'moveLayer', id: three, toIndex: 0 });
    b.doc.apply({ type: 'addLayer', name: 'Four' });
    syncAll([a, b]);
    expect(a.history.undo()).toBe(true);
    await settle();
    syncAll([a, b]);
    for (const peer of [a, b]) {
      expect(peer.doc.getLayers().map((l) => l.order)).toEqual([0, 1, 2, 3]);
      expect(peer.doc.getLayer(two)).toBeDefined();
      expect(peer.doc.getLayer(one)).toBeDefined();
      expect(sanitizedState(peer)).toBe(shared(peer));
    }
    expect(shared(b)).toBe(shared(a));
  });

  it('redo of a stroke on a layer someone removed meanwhile does nothing and is dropped', () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addLayer', name: 'Soon gone' });
    syncAll([a, b]);
    const gone = a.doc.getLayers()[1].id;
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(gone) });
    a.history.undo();
    syncAll([a, b]);
    b.doc.apply({ type: 'removeLayer', id: gone });
    syncAll([a, b]);
    expect(a.history.redo()).toBe(false);
    expect(a.doc.strokeCount).toBe(0);
    expect(a.history.redoCount).toBe(0);
  });

  it('a gesture cancelled after a remote change to its record rolls back only what is still its own', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0].id;
    a.doc.apply({ type: 'addCurve', curve: curveInput(layer) });
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    syncAll([a, b]);
    const curve = a.doc.getCurves()[0].id;
    const gesture = a.history.beginGesture('drag');
    a.doc.apply({ type: 'updateCurve', id: curve, changes: { width: 4 } });
    a.doc.apply({ type: 'removeStrokes', ids: [a.doc.getStrokes()[0].id] });
    syncAll([a, b]);
    b.doc.apply({ type: 'updateCurve', id: curve, changes: { width: 20 } });
    syncAll([a, b]);
    a.history.cancelGesture(gesture);
    syncAll([a, b]);
    expect(a.doc.strokeCount).toBe(1);
    expect(a.doc.getCurve(curve)?.width).toBe(20);
    expect(shared(b)).toBe(shared(a));
  });

  it('remote changes are not recorded and do not clear redo', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0].id;
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    a.history.undo();
    expect(a.history.redoCount).toBe(1);
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    b.doc.apply({ type: 'addLayer', name: 'B' });
    syncAll([a, b]);
    expect(a.sources).toContain('remote');
    expect(a.history.undoCount).toBe(0);
    expect(a.history.redoCount).toBe(1);
    expect(a.history.redo()).toBe(true);
  });
});

describe('rebaseDiff without remote changes', () => {
  for (const seed of [1, 2, 3]) {
    it(`seed ${seed}: returns every undo and redo step unchanged (History behaves as before)`, () => {
      const random = createRandom(seed);
      const doc = new DrawingDocument({ ids: createIdFactory(`r${seed}-`), now: () => 0 });
      const history = new History(doc);
      const steps: DocumentDiff[] = [];
      doc.subscribe((diff, source) => {
        if (source === 'user') steps.push(diff);
      });
      for (let i = 0; i < 80; i++) doc.apply(randomOp(doc, random));
      for (let i = steps.length - 1; i >= 0; i--) {
        const reverse = reverseDiff(steps[i]);
        expect(rebaseDiff(doc, reverse)).toBe(reverse);
        expect(history.undo()).toBe(true);
      }
      for (const step of steps) {
        expect(rebaseDiff(doc, step)).toBe(step);
        expect(history.redo()).toBe(true);
      }
    });
  }
});

function randomOp(doc: DrawingDocument, random: Random): DocOp {
  const layers = doc.getLayers();
  const layer = layers[Math.floor(random() * layers.length)];
  const r = random();
  if (r < 0.12) return { type: 'addLayer', name: `L${Math.floor(random() * 100)}` };
  if (r < 0.2 && layers.length > 1) return { type: 'removeLayer', id: layer.id };
  if (r < 0.28) return { type: 'moveLayer', id: layer.id, toIndex: Math.floor(random() * layers.length) };
  if (r < 0.32) return { type: 'clearLayer', layerId: layer.id };
  if (r < 0.4) return { type: 'renameLayer', id: layer.id, name: `N${Math.floor(random() * 9)}` };
  const curves = doc.getCurves();
  if (r < 0.55) return { type: 'addCurve', curve: curveInput(layer.id, {}, random) };
  if (r < 0.65 && curves.length > 0)
    return { type: 'updateCurve', id: curves[0].id, changes: makeCurveGeometry(3, random) };
  return { type: 'addStroke', stroke: strokeInput(layer.id, { samples: makeSamples(3, random) }) };
}
