import { describe, expect, it } from 'vitest';
import * as Y from 'yjs';
import type { DocOp, DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { createRandom, type Random } from '../../../src/core/math/random';
import { curveInput, makeCurveGeometry, makeSamples, strokeInput } from '../document/fixtures';
import { type Peer, pull, room, sanitizedState, settle, shared, syncAll } from './peers';

/** Each stroke's id and layer, sorted: what "both keep all strokes" compares. */
const strokeIds = (peer: Peer) => peer.doc.getStrokes().map((s) => s.id);

describe('DocumentMirror: concurrent edits converge', () => {
  it('strokes drawn by A and B while disconnected are all kept, in the same document', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0].id;
    for (let i = 0; i < 5; i++) {
      a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { samples: makeSamples(4 + i, createRandom(i)) }) });
      b.doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { color: [0, 0, 1] }) });
    }
    // B's updates reach A one by one, in reverse order (a slow, reordering network); A's reach B as one state.
    for (const update of [...b.sent].reverse()) Y.applyUpdate(a.ydoc, update, 'net');
    pull(b, a);
    expect(a.doc.strokeCount).toBe(10);
    expect(strokeIds(b)).toEqual(strokeIds(a));
    expect(shared(b)).toBe(shared(a));
  });

  it('A and B editing one curve at once end with the same curve, one of the two', () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addCurve', curve: curveInput(a.doc.getLayers()[0].id) });
    syncAll([a, b]);
    const id = a.doc.getCurves()[0].id;
    a.doc.apply({ type: 'updateCurve', id, changes: { ...makeCurveGeometry(5, createRandom(11)), width: 5 } });
    b.doc.apply({ type: 'updateCurve', id, changes: { ...makeCurveGeometry(7, createRandom(12)), closed: true } });
    const versions = [a.doc.getCurve(id), b.doc.getCurve(id)].map((c) => c && JSON.stringify([c.width, c.closed]));
    syncAll([a, b]);
    expect(shared(b)).toBe(shared(a));
    const merged = a.doc.getCurve(id);
    expect(versions).toContain(merged && JSON.stringify([merged.width, merged.closed]));
  });

  it('concurrent layer adds both get a place; a layer removed while the other draws on it', () => {
    const [a, b, c] = room(['a', 'b', 'c']);
    a.doc.apply({ type: 'addLayer', name: 'From A' });
    b.doc.apply({ type: 'addLayer', name: 'From B' });
    c.doc.apply({ type: 'addLayer', name: 'From C' });
    pull(c, b);
    pull(a, c);
    pull(b, a);
    syncAll([a, b, c]);
    for (const peer of [a, b, c]) {
      expect(peer.doc.getLayers().map((l) => l.order)).toEqual([0, 1, 2, 3]);
      expect(shared(peer)).toBe(shared(a));
    }
    // A removes B's layer while B draws on it.
    const fromB = a.doc.getLayers().find((l) => l.name === 'From B')!.id;
    a.doc.apply({ type: 'removeLayer', id: fromB });
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(fromB) });
    b.doc.apply({ type: 'moveLayer', id: fromB, toIndex: 0 });
    syncAll([a, b, c]);
    for (const peer of [a, b, c]) {
      expect(shared(peer)).toBe(shared(a));
      expect(sanitizedState(peer)).toBe(shared(peer));
      expect(peer.doc.getLayers().map((l) => l.order)).toEqual([...peer.doc.getLayers().keys()]);
    }
  });

  it('a move after concurrent adds rewrites stale stored orders, so that every client ranks the stack alike', () => {
    // Host m's first layer ties with nothing; a's and b's layers are both stored at order 1, ranked by id (a < b).
    const [m, a, b] = room(['m', 'a', 'b']);
    const base = m.doc.getLayers()[0].id;
    a.doc.apply({ type: 'addLayer', name: 'A' });
    b.doc.apply({ type: 'addLayer', name: 'B' });
    syncAll([m, a, b]);
    const fromA = a.doc.getLayers()[1].id;
    const fromB = a.doc.getLayers()[2].id;
    expect(a.doc.getLayers().map((l) => l.id)).toEqual([base, fromA, fromB]);
    // Moving A's layer down rewrites it and the base layer only; B's layer is still stored at 1, below base's new 1
    // by id ("layer:b…" < "layer:m…") unless the mirror rewrites it with its order in the document, 2.
    a.doc.apply({ type: 'moveLayer', id: fromA, toIndex: 0 });
    syncAll([m, a, b]);
    for (const peer of [m, a, b]) expect(peer.doc.getLayers().map((l) => l.id)).toEqual([fromA, base, fromB]);
  });

  it('moving layers after concurrent adds keeps every client on the same stack', () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addLayer', name: 'A1' });
    b.doc.apply({ type: 'addLayer', name: 'B1' });
    syncAll([a, b]);
    // The stored orders of A1 and B1 tie (both 1); the documents rank them by id. Moves must keep that ranking.
    for (const [peer, index] of [
      [a, 0],
      [b, 2],
      [a, 1],
    ] as const) {
      const layers = peer.doc.getLayers();
      peer.doc.apply({ type: 'moveLayer', id: layers[layers.length - 1].id, toIndex: index });
      syncAll([a, b]);
      expect(shared(b)).toBe(shared(a));
    }
  });

  for (const seed of [1, 2, 3, 4, 5, 6, 7, 8]) {
    it(`seed ${seed}: three people, random edits and undos, random partial syncs → one document`, async () => {
      const random = createRandom(seed);
      const peers = room(['a', 'b', 'c']);
      for (let round = 0; round < 60; round++) {
        const peer = peers[Math.floor(random() * peers.length)];
        const r = random();
        if (r < 0.15) peer.history.undo();
        else if (r < 0.2) peer.history.redo();
        else peer.doc.apply(randomOp(peer.doc, random));
        if (random() < 0.4) {
          const to = peers[Math.floor(random() * peers.length)];
          const from = peers[Math.floor(random() * peers.length)];
          if (to !== from) pull(to, from);
        }
        for (const p of peers) expect(p.doc.getLayers().map((l) => l.order)).toEqual([...p.doc.getLayers().keys()]);
        // Mostly let revivals settle, then every document is exactly what its Y state stands for.
        if (random() < 0.8) {
          await settle();
          for (const p of peers) expect(sanitizedState(p), `round ${round}, ${p.name}`).toBe(shared(p));
        }
      }
      await settle();
      syncAll(peers);
      for (const peer of peers) {
        expect(shared(peer)).toBe(shared(peers[0]));
        expect(sanitizedState(peer)).toBe(shared(peer));
        expect(peer.rejected).toEqual([]);
      }
    });
  }
});

/** One random valid op against the current document (as in History's tests). */
function randomOp(doc: DrawingDocument, random: Random): DocOp {
  const layers = doc.getLayers();
  const layer = layers[Math.floor(random() * layers.length)];
  const strokes = doc.getStrokes();
  const curves = doc.getCurves();
  const curve = curves[Math.floor(random() * curves.length)];
  const r = random();
  if (r < 0.1) return { type: 'addLayer', name: `L${Math.floor(random() * 100)}` };
  if (r < 0.15) return { type: 'renameLayer', id: layer.id, name: random() < 0.5 ? 'Faults' : 'Notes' };
  if (r < 0.2) return { type: 'setLayerVisible', id: layer.id, visible: random() < 0.5 };
  if (r < 0.25 && layers.length > 1) return { type: 'removeLayer', id: layer.id };
  if (r < 0.3) return { type: 'moveLayer', id: layer.id, toIndex: Math.floor(random() * layers.length) };
  if (r < 0.33) return { type: 'clearLayer', layerId: layer.id };
  if (r < 0.4 && strokes.length > 0)
    return { type: 'removeStrokes', ids: [strokes[Math.floor(random() * strokes.length)].id] };
  if (r < 0.5) return { type: 'addCurve', curve: curveInput(layer.id, {}, random) };
  if (r < 0.6 && curve)
    return { type: 'updateCurve', id: curve.id, changes: makeCurveGeometry(2 + Math.floor(random() * 5), random) };
  if (r < 0.65 && curve) return { type: 'removeCurves', ids: [curve.id] };
  return {
    type: 'addStroke',
    stroke: strokeInput(layer.id, { samples: makeSamples(2 + Math.floor(random() * 5), random) }),
  };
}
