/**
 * The autosave's whole write in several transactions (staged under a new generation, switched in the last one)
 * and its sliced restore: atomic for a reader at every point, changes made meanwhile kept, format 1 autosaves
 * (base64 records under the drawing key) still restored and moved to format 2.
 */
import 'fake-indexeddb/auto';
import { afterEach, describe, expect, it, vi } from 'vitest';
import type { DrawingDocument } from '../../src/core/document/DrawingDocument';
import type { DocumentDiff } from '../../src/core/document/diff';
import type { LayerId } from '../../src/core/document/ids';
import { encodeRecord, SCHEMA_VERSION, serializeDocument } from '../../src/core/document/serialize';
import { createRandom } from '../../src/core/math/random';
import { Autosave, type AutosaveTarget } from '../../src/storage/Autosave';
import {
  AutosaveStore,
  DB_NAME,
  STAGE_MAX_RECORDS,
  STORAGE_FORMAT,
  type StoredDrawing,
} from '../../src/storage/AutosaveStore';
import { decodeStoredDrawing } from '../../src/storage/decodeStoredDrawing';
import { curveInput, makeSamples, strokeInput, testDocument } from '../core/document/fixtures';

const L1 = 'layer:t00000001' as LayerId;
const KEY = 'library:rock-slab';
const quiet = { onFailure: () => {}, onRecovered: () => {}, onState: () => {} };

function target(doc = testDocument(), key = KEY): AutosaveTarget {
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

/** A document of `strokes` strokes (more than one staging transaction holds when above STAGE_MAX_RECORDS) and a curve. */
function drawingOf(strokes: number, seed: number): DrawingDocument {
  const doc = testDocument();
  const random = createRandom(seed);
  doc.apply(
    Array.from({ length: strokes }, () => ({
      type: 'addStroke' as const,
      stroke: strokeInput(L1, { samples: makeSamples(5, random, true) }),
    })),
  );
  doc.apply({ type: 'addCurve', curve: curveInput(L1, {}, random) });
  return doc;
}

function rowOf(doc: DrawingDocument, updatedAt: number): StoredDrawing {
  const t = target(doc);
  return {
    key: KEY,
    model: t.model,
    bvh: t.bvh,
    settings: t.settings(),
    activeLayerId: doc.activeLayerId,
    schemaVersion: SCHEMA_VERSION,
    revision: 1,
    updatedAt,
    strokeCount: doc.getStrokes().length,
    curveCount: doc.getCurves().length,
  };
}

/** What a fresh page would restore: the stored drawing decoded, as JSON text (null: nothing stored). */
async function storedText(store: AutosaveStore): Promise<string | null> {
  const saved = await store.loadDrawing(KEY);
  if (!saved) return null;
  const snapshot = await decodeStoredDrawing(saved.drawing, saved.records, 'test');
  // In document order (stored rows come in id order).
  const doc = testDocument();
  doc.load(snapshot as NonNullable<typeof snapshot>);
  return serializeDocument(doc);
}

/** Every row of the `records` store, through a plain IndexedDB connection. */
function allRecordRows(): Promise<{ drawing: string; id: string; json: Record<string, unknown> }[]> {
  return new Promise((resolve, reject) => {
    const open = indexedDB.open(DB_NAME);
    open.onerror = () => reject(open.error);
    open.onsuccess = () => {
      const db = open.result;
      const get = db.transaction('records').objectStore('records').getAll();
      get.onsuccess = () => {
        db.close();
        resolve(get.result);
      };
      get.onerror = () => reject(get.error);
    };
  });
}

afterEach(async () => {
  await new Promise<void>((resolve) => {
    const r = indexedDB.deleteDatabase(DB_NAME);
    r.onsuccess = r.onerror = r.onblocked = () => resolve();
  });
});

describe('autosave whole writes in generations', () => {
  it('an interrupted whole write leaves the previous complete drawing, and the next whole write clears its staging', async () => {
    const store = await AutosaveStore.open();
    const before = drawingOf(3, 1);
    await store.writeSnapshot(rowOf(before, 1), before.getSnapshot());
    const big = drawingOf(STAGE_MAX_RECORDS * 2 + 10, 2);
    let staged = 0;
    // The tab goes away after the first staging transaction: no later transaction can start.
    const interrupted = store.writeSnapshot(rowOf(big, 2), big.getSnapshot(), (progress) => {
      staged = progress.written;
      store.close();
    });
    await expect(interrupted).rejects.toThrow();
    expect(staged).toBeGreaterThan(0);
    expect(staged).toBeLessThan(big.getSnapshot().records.length);
    expect((await allRecordRows()).length).toBeGreaterThan(before.getSnapshot().records.length);

    const reopened = await AutosaveStore.open();
    expect(await storedText(reopened)).toBe(serializeDocument(before));
    // Through the Autosave, as after a reload: the previous drawing comes back whole.
    const autosave = new Autosave(reopened, quiet);
    const page = target(testDocument());
    const { restored } = await autosave.attach(page);
    expect(restored).not.toBeNull();
    expect(serializeDocument(page.doc)).toBe(serializeDocument(before));
    // The next whole write (here Start over's load of a smaller drawing) deletes the abandoned staging rows.
    const after = drawingOf(2, 3);
    page.doc.load(after.getSnapshot());
    await autosave.flush();
    expect(await storedText(reopened)).toBe(serializeDocument(after));
    expect((await allRecordRows()).length).toBe(after.getSnapshot().records.length);
    reopened.close();
  });

  it('a reader during a sliced whole write finds the old or the new drawing, never a mix; savedRevision waits for the switch', async () => {
    const store = await AutosaveStore.open();
    const reader = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    const oldText = serializeDocument(t.doc);
    const big = drawingOf(STAGE_MAX_RECORDS * 3, 4);
    t.doc.load(big.getSnapshot());
    const newText = serializeDocument(t.doc);
    const seen = new Set<string>();
    while (autosave.state.savedRevision < autosave.state.revision) {
      const text = await storedText(reader);
      expect([oldText, newText]).toContain(text);
      seen.add(text === oldText ? 'old' : 'new');
      await new Promise((resolve) => setTimeout(resolve, 0));
    }
    // Reported saved: a reader finds the new drawing.
    expect(await storedText(reader)).toBe(newText);
    expect(seen.has('old')).toBe(true);
    await autosave.flush();
    expect((await reader.getDrawing(KEY))?.storageFormat).toBe(STORAGE_FORMAT);
    store.close();
    reader.close();
  });

  it('changes committed during a whole write are written after it, none lost', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    t.doc.load(drawingOf(STAGE_MAX_RECORDS * 2, 5).getSnapshot());
    // While it is staged: add a stroke, remove a loaded one, hide another.
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1, { samples: makeSamples(7) }) });
    const [first, second] = t.doc.getStrokes();
    t.doc.apply({ type: 'removeStrokes', ids: [first.id] });
    t.doc.apply({ type: 'setStrokesVisible', ids: [second.id], visible: false });
    expect(autosave.state.pending).toBeGreaterThan(1);
    await autosave.flush();
    expect(autosave.state).toMatchObject({ savedRevision: autosave.state.revision, lastError: null });
    const page = target(testDocument());
    await new Autosave(await AutosaveStore.open(), quiet).attach(page);
    expect(serializeDocument(page.doc)).toBe(serializeDocument(t.doc));
    store.close();
  });

  it('a tab that leaves a drawing keeps its lock until its whole write has landed: no other tab takes it meanwhile', async () => {
    // Web Locks as the browser grants them with ifAvailable (Node has none): a name is held until the callback's
    // promise settles.
    const held = new Set<string>();
    const locks = {
      request(name: string, _options: unknown, callback: (lock: unknown) => unknown) {
        // The callback runs on a later task, as in the browser.
        if (held.has(name)) return Promise.resolve().then(() => callback(null));
        held.add(name);
        return Promise.resolve()
          .then(() => callback({ name }))
          .finally(() => held.delete(name));
      },
    };
    vi.stubGlobal('navigator', { locks });
    try {
      const store = await AutosaveStore.open();
      const leaving = new Autosave(store, quiet);
      const t = target();
      await leaving.attach(t);
      expect(leaving.state.writable).toBe(true);
      t.doc.load(drawingOf(STAGE_MAX_RECORDS * 2, 8).getSnapshot());
      leaving.detach(); // the whole write is still being staged
      const other = new Autosave(await AutosaveStore.open(), quiet);
      await other.attach(target(testDocument()));
      expect(other.state.writable).toBe(false);
      await leaving.flush();
      await new Promise((resolve) => setTimeout(resolve, 0));
      const page = target(testDocument());
      const next = new Autosave(await AutosaveStore.open(), quiet);
      await next.attach(page);
      expect(next.state.writable).toBe(true);
      expect(serializeDocument(page.doc)).toBe(serializeDocument(t.doc));
      store.close();
    } finally {
      vi.unstubAllGlobals();
    }
  });

  it('with no room for a staged copy (QuotaExceededError) the whole write replaces the old copy in one transaction', async () => {
    const store = await AutosaveStore.open();
    const before = drawingOf(3, 11);
    await store.writeSnapshot(rowOf(before, 1), before.getSnapshot());
    const big = drawingOf(STAGE_MAX_RECORDS * 2 + 5, 12);
    const put = IDBObjectStore.prototype.put;
    let puts = 0;
    let refused = 0;
    // Storage fills up during the second staging transaction (once): the old copy still takes the space.
    IDBObjectStore.prototype.put = function (this: IDBObjectStore, ...args: Parameters<IDBObjectStore['put']>) {
      if (this.name === 'records' && ++puts === STAGE_MAX_RECORDS + 10 && refused === 0) {
        refused++;
        throw new DOMException('the quota is full', 'QuotaExceededError');
      }
      return put.apply(this, args);
    };
    try {
      await store.writeSnapshot(rowOf(big, 2), big.getSnapshot());
    } finally {
      IDBObjectStore.prototype.put = put;
    }
    expect(refused).toBe(1);
    expect(await storedText(store)).toBe(serializeDocument(big));
    // Only the new copy is left: no staged rows of the refused attempt, no old generation.
    expect((await allRecordRows()).length).toBe(big.getSnapshot().records.length);
    store.close();
  });

  it('a change whose record put throws (DataCloneError) is not reported saved', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    await autosave.flush();
    const put = IDBObjectStore.prototype.put;
    let thrown = 0;
    IDBObjectStore.prototype.put = function (this: IDBObjectStore, ...args: Parameters<IDBObjectStore['put']>) {
      if (this.name === 'records' && thrown === 0) {
        thrown++;
        throw new DOMException('could not be cloned', 'DataCloneError');
      }
      return put.apply(this, args);
    };
    try {
      t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
      await autosave.flush();
    } finally {
      IDBObjectStore.prototype.put = put;
    }
    expect(thrown).toBe(1);
    expect(autosave.state.savedRevision).toBeLessThan(autosave.state.revision);
    expect(autosave.state.lastError).not.toBeNull();
    store.close();
  });

  it('a change queued behind a failed whole write is not reported saved; the next write saves everything', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    await autosave.flush();
    const realWrite = store.writeSnapshot.bind(store);
    store.writeSnapshot = () => Promise.reject(new DOMException('the quota is full', 'QuotaExceededError'));
    t.doc.load(drawingOf(4, 6).getSnapshot());
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    expect(autosave.state.savedRevision).toBe(0);
    expect(autosave.state.lastError).toMatch(/QuotaExceededError/);
    store.writeSnapshot = realWrite;
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    expect(autosave.state).toMatchObject({ savedRevision: autosave.state.revision, lastError: null });
    expect(await storedText(store)).toBe(serializeDocument(t.doc));
    store.close();
  });

  it('restores a format 1 autosave (base64 records under the drawing key) and moves it to format 2', async () => {
    const old = drawingOf(STAGE_MAX_RECORDS + 5, 7);
    const { storageFormat: _none, generation: _gone, ...row } = rowOf(old, 1);
    // As the previous version wrote it, through a plain connection.
    const store0 = await AutosaveStore.open();
    store0.close();
    await new Promise<void>((resolve, reject) => {
      const open = indexedDB.open(DB_NAME);
      open.onsuccess = () => {
        const db = open.result;
        const tx = db.transaction(['drawings', 'records'], 'readwrite');
        tx.objectStore('drawings').put(row);
        for (const record of old.getSnapshot().records)
          tx.objectStore('records').put({ drawing: KEY, id: record.id, json: encodeRecord(record) });
        tx.oncomplete = () => {
          db.close();
          resolve();
        };
        tx.onerror = () => reject(tx.error);
      };
    });
    expect(typeof (await allRecordRows()).find((r) => r.json.typeName === 'stroke')?.json.samples).toBe('string');
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const page = target(testDocument());
    const { restored } = await autosave.attach(page);
    expect(restored).not.toBeNull();
    expect(serializeDocument(page.doc)).toBe(serializeDocument(old));
    await autosave.flush();
    expect((await store.getDrawing(KEY))?.storageFormat).toBe(STORAGE_FORMAT);
    const rows = await allRecordRows();
    expect(rows).toHaveLength(old.getSnapshot().records.length);
    expect(rows.every((r) => r.drawing !== KEY && r.drawing.startsWith(`${KEY}\u0000`))).toBe(true);
    expect(rows.find((r) => r.json.typeName === 'stroke')?.json.samples).toBeInstanceOf(Float64Array);
    // And the moved copy restores the same drawing.
    const again = target(testDocument());
    await new Autosave(await AutosaveStore.open(), quiet).attach(again);
    expect(serializeDocument(again.doc)).toBe(serializeDocument(old));
    store.close();
  });

  it('a stored stroke whose samples hold an infinite value is refused by name (checked slice by slice)', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    t.doc.load(drawingOf(3, 8).getSnapshot());
    await autosave.flush();
    autosave.detach();
    const rows = await allRecordRows();
    const index = rows.findIndex((r) => r.json.typeName === 'stroke');
    const samples = Float64Array.from(rows[index].json.samples as Float64Array);
    samples[0] = Infinity;
    await new Promise<void>((resolve) => {
      const open = indexedDB.open(DB_NAME);
      open.onsuccess = () => {
        const db = open.result;
        const tx = db.transaction('records', 'readwrite');
        tx.objectStore('records').put({ ...rows[index], json: { ...rows[index].json, samples } });
        tx.oncomplete = () => {
          db.close();
          resolve();
        };
      };
    });
    const failures: string[] = [];
    const next = new Autosave(store, { ...quiet, onFailure: (m) => failures.push(m) });
    const page = target(testDocument());
    const { restored } = await next.attach(page);
    await next.flush();
    expect(restored).toBeNull();
    expect(failures[0]).toMatch(new RegExp(`records\\[${index}\\]: samples\\[0\\]\\.\\w+ must be finite`));
    store.close();
  });

  it('Start over forgets every generation; an unreadable drawing is kept aside with its records', async () => {
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const t = target();
    await autosave.attach(t);
    t.doc.apply({ type: 'addStroke', stroke: strokeInput(L1) });
    await autosave.flush();
    // Break a stored stroke: the next page cannot read it, and keeps it as a backup.
    const rows = await allRecordRows();
    const stroke = rows.find((r) => r.json.typeName === 'stroke');
    await new Promise<void>((resolve) => {
      const open = indexedDB.open(DB_NAME);
      open.onsuccess = () => {
        const db = open.result;
        const tx = db.transaction('records', 'readwrite');
        tx.objectStore('records').put({ ...stroke, json: { ...stroke?.json, samples: 'not base64!' } });
        tx.oncomplete = () => {
          db.close();
          resolve();
        };
      };
    });
    const failures: string[] = [];
    const next = new Autosave(await AutosaveStore.open(), { ...quiet, onFailure: (m) => failures.push(m) });
    const page = target(testDocument());
    await next.attach(page);
    await next.flush();
    const backup = /kept as "([^"]+)"/.exec(failures[0] ?? '')?.[1];
    expect(backup).toMatch(/:broken:/);
    expect((await store.loadDrawing(backup as string))?.records).toHaveLength(rows.length);
    await next.forget(KEY);
    expect(await store.loadDrawing(KEY)).toBeNull();
    expect((await allRecordRows()).filter((r) => r.drawing.startsWith(KEY) && !r.drawing.includes(':broken:'))).toEqual(
      [],
    );
    store.close();
  });
});

describe('a big change written as one diff', () => {
  /** `doc` after `count` more curves, and the diff that added them (Vectorize all's commit, in small). */
  function bigChange(doc: DrawingDocument, count: number, seed: number): DocumentDiff {
    const random = createRandom(seed);
    let diff: DocumentDiff | null = null;
    const unsubscribe = doc.subscribe((d) => {
      diff = d;
    });
    doc.apply(Array.from({ length: count }, () => ({ type: 'addCurve' as const, curve: curveInput(L1, {}, random) })));
    unsubscribe();
    return diff!;
  }

  it('puts its records in batches, each in a task of its own, and lands whole', async () => {
    const store = await AutosaveStore.open();
    const doc = drawingOf(3, 7);
    await store.writeSnapshot(rowOf(doc, 1), doc.getSnapshot());
    const diff = bigChange(doc, STAGE_MAX_RECORDS * 2 + 5, 8);
    // A task counter: the tick each put is placed in.
    let tick = 0;
    let ticking = true;
    const loop = () => {
      tick++;
      if (ticking) setImmediate(loop);
    };
    setImmediate(loop);
    const putTicks: number[] = [];
    const put = IDBObjectStore.prototype.put;
    const spy = vi.spyOn(IDBObjectStore.prototype, 'put').mockImplementation(function (this: IDBObjectStore, ...args) {
      if (this.name === 'records') putTicks.push(tick);
      return put.apply(this, args as Parameters<typeof put>);
    });
    try {
      await store.writeDiff(rowOf(doc, 2), diff);
    } finally {
      spy.mockRestore();
      ticking = false;
    }
    expect(putTicks).toHaveLength(STAGE_MAX_RECORDS * 2 + 5);
    const perTick = new Map<number, number>();
    for (const t of putTicks) perTick.set(t, (perTick.get(t) ?? 0) + 1);
    expect(perTick.size).toBe(3);
    expect(Math.max(...perTick.values())).toBeLessThanOrEqual(STAGE_MAX_RECORDS);
    expect(await storedText(store)).toBe(serializeDocument(doc));
    store.close();
  });

  it('stays one transaction: a put that fails in a later batch leaves the drawing as it was', async () => {
    const store = await AutosaveStore.open();
    const doc = drawingOf(3, 9);
    await store.writeSnapshot(rowOf(doc, 1), doc.getSnapshot());
    const before = serializeDocument(doc);
    const diff = bigChange(doc, STAGE_MAX_RECORDS + 20, 10);
    let puts = 0;
    const put = IDBObjectStore.prototype.put;
    const spy = vi.spyOn(IDBObjectStore.prototype, 'put').mockImplementation(function (this: IDBObjectStore, ...args) {
      if (this.name === 'records' && ++puts === STAGE_MAX_RECORDS + 10)
        throw new DOMException('could not be cloned', 'DataCloneError');
      return put.apply(this, args as Parameters<typeof put>);
    });
    try {
      await expect(store.writeDiff(rowOf(doc, 2), diff)).rejects.toThrow();
    } finally {
      spy.mockRestore();
    }
    expect(puts).toBe(STAGE_MAX_RECORDS + 10);
    expect(await storedText(store)).toBe(before);
    store.close();
  });
});
