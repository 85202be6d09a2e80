import 'fake-indexeddb/auto';
import { afterEach, describe, expect, it } from 'vitest';
import type { LayerId } from '../../src/core/document/ids';
import { serializeDocument } from '../../src/core/document/serialize';
import { Autosave, type AutosaveTarget } from '../../src/storage/Autosave';
import { AutosaveStore, DB_NAME } from '../../src/storage/AutosaveStore';
import { curveInput, makeSamples, strokeInput, testDocument } from '../core/document/fixtures';

const L1 = 'layer:t00000001' as LayerId;

function target(doc = testDocument(), key = 'library:rock-slab'): AutosaveTarget {
  return {
    key,
    doc,
    model: {
      kind: 'library',
      libraryId: 'rock-slab',
      name: 'Rock slab',
      contentHash: 'h',
      triangleCount: 10,
      diagonal: 2,
    },
    bvh: { library: 'three-mesh-bvh@0.9.18', options: 'default', triangleCount: 10 },
    settings: () => ({ brushRadius: 0.01 }),
  };
}

const quiet = { onFailure: () => {}, onRecovered: () => {}, onState: () => {} };

afterEach(async () => {
  await new Promise<void>((resolve) => {
    const r = indexedDB.deleteDatabase(DB_NAME);
    r.onsuccess = r.onerror = r.onblocked = () => resolve();
  });
});

describe('autosave', () => {
  it('writes each change as it is committed and restores the drawing into an empty document', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const first = target();
    await autosave.attach(first);
    first.doc.apply({ type: 'addStroke', stroke: strokeInput(L1, { samples: makeSamples(20, undefined, true) }) });
    first.doc.apply({ type: 'addCurve', curve: curveInput(L1) });
    expect(autosave.state.revision).toBe(2);
    expect(autosave.state.pending).toBeGreaterThan(0);
    await autosave.flush();
    expect(autosave.state).toMatchObject({ revision: 2, savedRevision: 2, pending: 0, lastError: null });
    autosave.detach();
    store.close();

    // A new page: a new store, an empty document.
    const store2 = await AutosaveStore.open();
    const again = new Autosave(store2, quiet);
    const second = target(testDocument());
    const { restored, stored } = await again.attach(second);
    expect(restored).not.toBeNull();
    expect(stored?.strokeCount).toBe(1);
    expect(serializeDocument(second.doc)).toBe(serializeDocument(first.doc));
    store2.close();
  });

  it('restores a drawing autosaved by the previous version (schema 2, curves without follow) and stores it migrated', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const first = target();
    await autosave.attach(first);
    first.doc.apply({ type: 'addCurve', curve: curveInput(L1) });
    await autosave.flush();
    autosave.detach();
    store.close();
    // Rewrite the stored copy as version 2 wrote it.
    await new Promise<void>((resolve, reject) => {
      const open = indexedDB.open(DB_NAME);
      open.onerror = () => reject(open.error);
      open.onsuccess = () => {
        const db = open.result;
        const tx = db.transaction(['drawings', 'records'], 'readwrite');
        const drawings = tx.objectStore('drawings');
        const get = drawings.get(first.key);
        get.onsuccess = () => drawings.put({ ...get.result, schemaVersion: 2 });
        const records = tx.objectStore('records');
        const cursor = records.openCursor();
        cursor.onsuccess = () => {
          const c = cursor.result;
          if (!c) return;
          const row = c.value as { json: Record<string, unknown> };
          if (row.json.typeName === 'curve') {
            const { follow: _gone, spline: _none, ...json } = row.json;
            c.update({ ...row, json });
          }
          c.continue();
        };
        tx.oncomplete = () => {
          db.close();
          resolve();
        };
        tx.onerror = () => reject(tx.error);
      };
    });
    const store2 = await AutosaveStore.open();
    const again = new Autosave(store2, quiet);
    const second = target(testDocument());
    const { restored } = await again.attach(second);
    expect(restored).not.toBeNull();
    const [curve] = second.doc.getCurves();
    expect([curve.smoothing, curve.follow]).toEqual(['catmull-rom', null]);
    await again.flush();
    expect((await store2.getDrawing(first.key))?.schemaVersion).toBe(4);
    store2.close();
  });

  it('writes only what changed: a removal deletes that record, others stay', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    const [a] = t.doc.getStrokes();
    t.doc.apply({ type: 'removeStrokes', ids: [a.id] });
    await autosave.flush();
    const loaded = await store.loadDrawing(t.key);
    expect(loaded?.records.filter((r) => r.typeName === 'stroke').map((r) => r.id)).toEqual([t.doc.getStrokes()[0].id]);
    store.close();
  });

  it('keeps drawing in memory when a write fails, reports it once, and writes everything when it works again', async () => {
    const store = await AutosaveStore.open();
    const failures: string[] = [];
    let recovered = 0;
    const autosave = new Autosave(store, {
      ...quiet,
      onFailure: (m) => failures.push(m),
      onRecovered: () => recovered++,
    });
    const t = target();
    await autosave.attach(t);
    const realWrite = store.writeDiff.bind(store);
    store.writeDiff = () => Promise.reject(new DOMException('the quota is full', 'QuotaExceededError'));
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    expect(failures).toHaveLength(1);
    expect(failures[0]).toMatch(/QuotaExceededError/);
    expect(autosave.state.savedRevision).toBe(0);
    expect(t.doc.getStrokes()).toHaveLength(2);
    store.writeDiff = realWrite;
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    expect(recovered).toBe(1);
    expect(autosave.state).toMatchObject({ savedRevision: 3, lastError: null });
    // The failed changes reached the disk too: the recovery wrote the whole document.
    const loaded = await store.loadDrawing(t.key);
    expect(loaded?.records.filter((r) => r.typeName === 'stroke')).toHaveLength(3);
    store.close();
  });

  it('forgets a drawing on start over', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.forget(t.key);
    expect(await store.loadDrawing(t.key)).toBeNull();
    store.close();
  });

  it('a drawing whose write failed is written whole when its model is opened again in the same page', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const doc = testDocument();
    const t = target(doc);
    await autosave.attach(t);
    const realWrite = store.writeDiff.bind(store);
    store.writeDiff = () => Promise.reject(new DOMException('the quota is full', 'QuotaExceededError'));
    doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    store.writeDiff = realWrite;
    // Another model, then back to this one (the page keeps its document in memory).
    await autosave.attach(target(testDocument(), 'library:other'));
    await autosave.attach(target(doc));
    await autosave.flush();
    const loaded = await store.loadDrawing(t.key);
    expect(loaded?.records.filter((r) => r.typeName === 'stroke')).toHaveLength(1);
    store.close();
  });

  it("a drawing another tab saved meanwhile replaces this tab's older copy when it is opened again", async () => {
    const store = await AutosaveStore.open();
    const mine = new Autosave(store, quiet);
    const doc = testDocument();
    await mine.attach(target(doc));
    doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await mine.flush();
    await mine.attach(target(testDocument(), 'library:other'));
    // The other tab opens the drawing, adds two strokes, and leaves.
    const other = new Autosave(store, quiet);
    const theirs = testDocument();
    await other.attach(target(theirs));
    expect(theirs.getStrokes()).toHaveLength(1);
    theirs.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    theirs.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await other.flush();
    other.detach();
    // Back in this tab: its in-memory copy (one stroke) gives way to the stored one (three).
    await mine.attach(target(doc));
    expect(doc.getStrokes()).toHaveLength(3);
    store.close();
  });

  it('never reports a change saved while an earlier write of it failed', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    const realWrite = store.writeDiff.bind(store);
    let calls = 0;
    // The first write fails, the second (started before the failure is known) succeeds.
    store.writeDiff = (drawing, diff) =>
      ++calls === 1 ? Promise.reject(new Error('disk error')) : realWrite(drawing, diff);
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    expect(autosave.state.revision).toBe(2);
    expect(autosave.state.savedRevision).toBe(0);
    expect(autosave.state.lastError).toMatch(/disk error/);
    store.close();
  });
});
