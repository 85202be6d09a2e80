import { describe, expect, it } from 'vitest';
import * as Y from 'yjs';
import { DocumentMirror, FALLBACK_LAYER } from '../../../src/core/collab/DocumentMirror';
import { encodeRecordValue, type RecordValue, recordsMap } from '../../../src/core/collab/yRecords';
import type { DocOp } from '../../../src/core/document/DrawingDocument';
import { parseDocument, serializeDocument } from '../../../src/core/document/serialize';
import { createRandom } from '../../../src/core/math/random';
import { curveInput, makeCurveGeometry, makeSamples, strokeInput, testDocument } from '../document/fixtures';
import { makePeer, type Peer, pull, room, sanitizedState, settle, shared, syncAll } from './peers';

/** Applies `op` in `peer`, delivers its updates one by one to the others, and checks they agree. */
function step(peer: Peer, others: readonly Peer[], op: DocOp | readonly DocOp[]): void {
  const before = peer.sent.length;
  peer.doc.apply(op);
  expect(peer.sent.length - before, 'one Yjs transaction per change').toBe(1);
  for (const other of others) for (const update of peer.sent.slice(before)) Y.applyUpdate(other.ydoc, update, 'net');
  for (const other of others) expect(shared(other)).toBe(shared(peer));
}

describe('DocumentMirror: local operations reach the other documents', () => {
  it('mirrors every kind of operation, one Yjs transaction and one remote diff each', () => {
    const [a, b] = room(['a', 'b']);
    expect(shared(b)).toBe(shared(a));
    const base = a.doc.getLayers()[0].id;
    step(a, [b], { type: 'addStroke', stroke: strokeInput(base, { samples: makeSamples(30, createRandom(2), true) }) });
    step(a, [b], { type: 'addStroke', stroke: strokeInput(base, { erase: true }) });
    const [s1, s2] = a.doc.getStrokes();
    step(a, [b], { type: 'setStrokesVisible', ids: [s1.id], visible: false });
    step(a, [b], { type: 'removeStrokes', ids: [s2.id] });
    step(a, [b], { type: 'addCurve', curve: curveInput(base, { sourceStrokeId: s1.id }) });
    const curve = a.doc.getCurves()[0];
    step(a, [b], { type: 'updateCurve', id: curve.id, changes: { width: 7, ...makeCurveGeometry(6) } });
    step(a, [b], { type: 'updateCurve', id: curve.id, changes: { smoothing: 'chaikin', color: [0.1, 0.2, 0.3] } });
    const faults = a.doc.createId('layer');
    step(
      a,
      [b],
      [
        { type: 'addLayer', name: 'Faults', id: faults },
        { type: 'addStroke', stroke: strokeInput(faults) },
      ],
    );
    step(a, [b], { type: 'addLayer', name: 'Notes' });
    step(a, [b], { type: 'renameLayer', id: faults, name: 'Fault traces' });
    step(a, [b], { type: 'setLayerVisible', id: faults, visible: false });
    step(a, [b], { type: 'moveLayer', id: faults, toIndex: 0 });
    // B changes things too: the mirror works both ways.
    step(b, [a], { type: 'addStroke', stroke: strokeInput(faults, { color: [0, 0, 1] }) });
    step(b, [a], { type: 'clearLayer', layerId: faults });
    step(b, [a], { type: 'removeCurves', ids: [curve.id] });
    step(a, [b], { type: 'removeLayer', id: base });
    expect(b.doc.layerCount).toBe(2);
    // Each change arrived as exactly one remote diff; the receivers recorded no undo step for them.
    expect(b.sources.filter((s) => s === 'remote').length).toBe(13 + 1); // 13 from A, plus B's join
    expect(a.sources.filter((s) => s === 'remote').length).toBe(3);
    expect(b.history.undoCount).toBe(3);
    expect(a.history.undoCount).toBe(13);
    expect(a.rejected).toEqual([]);
    expect(b.rejected).toEqual([]);
    expect(sanitizedState(a)).toBe(shared(a));
  });

  it('mirrors a load as one change, and its undo', () => {
    const [a, b] = room(['a', 'b']);
    const other = testDocument();
    other.apply({ type: 'addLayer', name: 'Imported' });
    other.apply({ type: 'addStroke', stroke: strokeInput(other.getLayers()[1].id) });
    other.apply({ type: 'addCurve', curve: curveInput(other.getLayers()[0].id) });
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(a.doc.getLayers()[0].id) });
    pull(b, a);
    const before = a.sent.length;
    a.doc.load(parseDocument(serializeDocument(other)));
    expect(a.sent.length - before).toBe(1);
    pull(b, a);
    expect(shared(b)).toBe(shared(a));
    expect(shared(b)).toBe(serializeDocument({ records: other.getSnapshot().records }));
  });

  it('join: an empty room gets the document; a joiner gets the room as one remote diff that is no undo step', () => {
    const a = makePeer('a', 1);
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(a.doc.getLayers()[0].id) });
    a.mirror.join();
    expect(recordsMap(a.ydoc).size).toBe(2);
    const b = makePeer('b', 2);
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(b.doc.getLayers()[0].id) });
    expect(b.history.undoCount).toBe(1);
    pull(b, a);
    expect(shared(b)).not.toBe(shared(a)); // nothing happens before join
    b.mirror.join();
    expect(shared(b)).toBe(shared(a));
    expect(b.sources.at(-1)).toBe('remote');
    // B's own earlier step no longer applies to the room's document: undo finds nothing of it and changes nothing.
    expect(b.history.undo()).toBe(false);
    expect(shared(b)).toBe(shared(a));
    expect(b.sent.length).toBe(1); // only the room's state it received
  });

  it('does not re-apply an update that only echoes a local change', () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(a.doc.getLayers()[0].id) });
    pull(b, a);
    const sources = a.sources.length;
    for (const update of b.sent) Y.applyUpdate(a.ydoc, update, 'net');
    pull(a, b);
    expect(a.sources.length).toBe(sources);
    expect(a.history.undoCount).toBe(1);
  });

  it('dispose stops both directions', () => {
    const [a, b] = room(['a', 'b']);
    b.mirror.dispose();
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(a.doc.getLayers()[0].id) });
    pull(b, a);
    expect(b.doc.strokeCount).toBe(0);
    const sent = b.sent.length;
    b.doc.apply({ type: 'addLayer', name: 'Mine' });
    expect(b.sent.length).toBe(sent);
  });

  it('leaves out malformed remote values, reports each once, and never throws', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0];
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer.id) });
    pull(b, a);
    const stroke = a.doc.getStrokes()[0];
    // A hostile client writes straight into the shared map.
    const evil = new Y.Doc();
    evil.clientID = 99;
    Y.applyUpdate(evil, Y.encodeStateAsUpdate(a.ydoc));
    const map = recordsMap(evil);
    evil.transact(() => {
      map.set('stroke:evil-1', { ...encodeRecordValue(stroke), id: 'stroke:evil-1', radius: Number.NaN });
      map.set('curve:evil-2', 'not a record' as unknown as RecordValue);
      map.set(stroke.id, { ...encodeRecordValue(stroke), samples: new Uint8Array(5) });
      map.set('layer:evil-3', { typeName: 'layer', id: 'layer:evil-3', name: 'x', visible: 'yes', order: 0 });
    });
    const update = Y.encodeStateAsUpdate(evil, Y.encodeStateVector(a.ydoc));
    expect(() => Y.applyUpdate(a.ydoc, update, 'net')).not.toThrow();
    Y.applyUpdate(b.ydoc, update, 'net');
    for (const peer of [a, b]) {
      expect(peer.rejected.map(([id]) => id).sort()).toEqual(
        ['curve:evil-2', 'layer:evil-3', stroke.id, 'stroke:evil-1'].sort(),
      );
      expect(peer.doc.strokeCount).toBe(0); // the overwritten stroke is refused everywhere alike
      expect(peer.doc.layerCount).toBe(1);
    }
    expect(shared(b)).toBe(shared(a));
    // A later unrelated update does not report them again.
    a.doc.apply({ type: 'addLayer', name: 'More' });
    pull(b, a);
    expect(b.rejected.length).toBe(4);
  });

  it('two people removing the last two layers at once: the same document on both', () => {
    const [a, b] = room(['a', 'b']);
    const first = a.doc.getLayers()[0].id;
    a.doc.apply({ type: 'addLayer', name: 'Second' });
    syncAll([a, b]);
    const second = a.doc.getLayers()[1].id;
    a.doc.apply({ type: 'removeLayer', id: first }); // also renumbers Second: an update, which wins over B's removal
    b.doc.apply({ type: 'removeLayer', id: second });
    syncAll([a, b]);
    expect(shared(b)).toBe(shared(a));
    expect(a.doc.getLayers().map((l) => [l.id, l.order])).toEqual([[second, 0]]);
  });

  it('keeps the fixed fallback layer when no valid layer is left, the same on every client', () => {
    const [a, b] = room(['a', 'b']);
    const layer = a.doc.getLayers()[0];
    a.doc.apply({ type: 'addStroke', stroke: strokeInput(layer.id) });
    syncAll([a, b]);
    // A hostile client spoils the only layer.
    const evil = new Y.Doc();
    evil.clientID = 99;
    Y.applyUpdate(evil, Y.encodeStateAsUpdate(a.ydoc));
    recordsMap(evil).set(layer.id, { ...encodeRecordValue(layer), order: 'first' });
    const update = Y.encodeStateAsUpdate(evil, Y.encodeStateVector(a.ydoc));
    Y.applyUpdate(a.ydoc, update, 'net');
    Y.applyUpdate(b.ydoc, update, 'net');
    for (const peer of [a, b]) {
      expect(peer.doc.getLayers()).toEqual([FALLBACK_LAYER]);
      expect(peer.doc.activeLayerId).toBe(FALLBACK_LAYER.id);
      expect(peer.doc.strokeCount).toBe(0); // its layer is refused
      expect(recordsMap(peer.ydoc).has(FALLBACK_LAYER.id)).toBe(true); // written, so that it stays
    }
    syncAll([a, b]);
    expect(shared(b)).toBe(shared(a));
    // Strokes drawn on it are kept for everyone, also after another layer is added.
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(FALLBACK_LAYER.id) });
    a.doc.apply({ type: 'addLayer', name: 'Later' });
    syncAll([a, b]);
    expect(shared(b)).toBe(shared(a));
    expect(a.doc.strokeCount).toBe(1);
    expect(a.doc.layerCount).toBe(2);
    expect(sanitizedState(a)).toBe(shared(a));
  });

  it('a mirror on a fresh Y.Doc of an existing document hosts it unchanged', () => {
    const doc = testDocument();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.getLayers()[0].id) });
    const text = serializeDocument(doc);
    const mirror = new DocumentMirror(doc, new Y.Doc());
    mirror.join();
    expect(serializeDocument(doc)).toBe(text);
    mirror.dispose();
  });

  it('orphan strokes come back when their layer does', async () => {
    const [a, b] = room(['a', 'b']);
    a.doc.apply({ type: 'addLayer', name: 'Shared' });
    syncAll([a, b]);
    const layer = a.doc.getLayers()[1].id;
    a.doc.apply({ type: 'removeLayer', id: layer });
    b.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    syncAll([a, b]);
    expect(shared(b)).toBe(shared(a));
    expect(a.doc.strokeCount).toBe(0); // on a removed layer: left out, still kept in the room
    a.history.undo(); // A brings the layer back
    await settle();
    syncAll([a, b]);
    expect(a.doc.strokeCount).toBe(1);
    expect(shared(b)).toBe(shared(a));
    expect(sanitizedState(a)).toBe(shared(a));
  });
});

describe('DocumentMirror: a view-only participant', () => {
  it('takes the room’s drawing, an empty room’s included, writes nothing, and undoes a local change', async () => {
    // An empty room: the viewer's own strokes do not go into it, and the viewer sees the room (nothing drawn).
    const [host] = room(['host']);
    const viewer = makePeer('viewer', 9);
    const rejected: unknown[] = [];
    viewer.mirror.dispose();
    const ownLayer = viewer.doc.getLayers()[0].id;
    viewer.doc.apply({ type: 'addStroke', stroke: strokeInput(ownLayer) });
    const written: Uint8Array[] = [];
    const ydoc = new Y.Doc();
    ydoc.on('update', (update: Uint8Array) => written.push(update));
    const mirror = new DocumentMirror(viewer.doc, ydoc, {
      readOnly: true,
      onRejected: (id) => rejected.push(id),
      onError: (error) => {
        throw error;
      },
    });
    mirror.join();
    expect(viewer.doc.getStrokes()).toEqual([]);
    expect(written).toEqual([]);

    // The host draws: the viewer follows.
    const base = host.doc.getLayers()[0].id;
    host.doc.apply({ type: 'addStroke', stroke: strokeInput(base) });
    Y.applyUpdate(ydoc, Y.encodeStateAsUpdate(host.ydoc), 'network');
    expect(serializeDocument({ records: viewer.doc.getSnapshot().records })).toBe(shared(host));
    const before = written.length;

    // A change made here anyway (past the UI) is not shared, and the room's drawing comes back.
    viewer.doc.apply({ type: 'removeStrokes', ids: viewer.doc.getStrokes().map((s) => s.id) });
    await Promise.resolve();
    expect(written.length).toBe(before);
    expect(serializeDocument({ records: viewer.doc.getSnapshot().records })).toBe(shared(host));
    expect(rejected).toEqual([]);
    mirror.dispose();
  });
});
