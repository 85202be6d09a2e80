/**
 * The browser's durable copy of every drawing, in IndexedDB (through idb, a small maintained wrapper that
 * turns requests into promises).
 *
 * Stores:
 * - `drawings`: one row per drawing (key: `library:<id>`, `url:<url>`, `file:<sha-256>`): the model reference,
 *   the BVH signature, settings, the active layer, the schema version and the revision.
 * - `records`: one row per document record ([records key, record id] → the record), so that a new stroke
 *   writes that stroke, not the whole document. Since storage format 2 ({@link STORAGE_FORMAT}) a drawing's
 *   records live under its current generation's key (`<drawing key>\0<generation>`, named by the drawing's row)
 *   and keep their typed arrays; format 1 rows (no `storageFormat` in the row) live under the drawing key and
 *   hold samples as base64 text, as session files do. Both are read; the next whole write moves a format 1
 *   drawing to format 2.
 * - `files`: the bytes of models opened from disk (a file cannot reopen itself after a reload), up to
 *   {@link MAX_STORED_FILE_BYTES}.
 * - `app`: what was open last (`last`) and the last model opened from disk (`lastFile`), for the next start.
 * - `sessions`: session files saved explicitly (Save drawing, also from the XR panel).
 *
 * A whole write (an opened session, Start over, recovery) is staged in several bounded transactions under a new
 * generation, and a last transaction switches the drawing's row to it and deletes the other generations: a
 * crash in between leaves the previous complete drawing (its row still names the old generation), never a mix,
 * and no single task clones the whole drawing.
 *
 * Writes use `durability: 'strict'`: `complete` fires only once the data is on disk, so that a revision
 * reported saved survives a crash of the browser, not only of the tab.
 */
import { type DBSchema, type IDBPDatabase, openDB } from 'idb';
import type { DocumentDiff } from '../core/document/diff';
import type { DocRecord, DocumentSnapshot } from '../core/document/records';
import { encodeStoredRecord } from '../core/document/serialize';
import { phaseTimes } from '../core/perf/phaseTimes';
import type { BvhSignature, SessionModelRef, SessionSettings } from '../core/session/sessionFile';

export const DB_NAME = 'draw2vector';
const DB_VERSION = 1;

/** Models opened from disk are kept in IndexedDB up to this size (all their files together). */
export const MAX_STORED_FILE_BYTES = 256 * 1024 ** 2;

/** The layout of a drawing's records (see the module comment); rows without `storageFormat` are format 1. */
export const STORAGE_FORMAT = 2;

/** A whole write's staging transactions hold at most this many records, or this many bytes of arrays. */
export const STAGE_MAX_RECORDS = 256;
export const STAGE_MAX_BYTES = 2 * 1024 ** 2;

/** Records read per request while loading (each request's rows are cloned in one task). */
const LOAD_BATCH = 256;

/** Saved session files kept per drawing (Save drawing, XR panel, end of an XR session). */
export const KEPT_SESSIONS = 10;

/** One drawing's row. */
export interface StoredDrawing {
  key: string;
  model: SessionModelRef;
  bvh: BvhSignature;
  settings: SessionSettings;
  activeLayerId?: string;
  /** The document schema version its records were written in. */
  schemaVersion: number;
  revision: number;
  updatedAt: number;
  strokeCount: number;
  curveCount: number;
  /** {@link STORAGE_FORMAT} of the records; absent: format 1. */
  storageFormat?: number;
  /** Format 2: the generation holding the records (set by the store). */
  generation?: string;
}

export interface StoredRecord {
  /** The records key: the drawing key (format 1) or its generation's key (format 2). */
  drawing: string;
  id: string;
  /** The record as `encodeStoredRecord` writes it (format 1: `encodeRecord`, base64 arrays). */
  json: Record<string, unknown>;
}

/** Progress of a whole write, for callers that show it (and tests that interrupt it). */
export interface StageProgress {
  written: number;
  total: number;
}

export interface StoredFiles {
  hash: string;
  /** The main file's name (the model), then its companions. */
  name: string;
  files: { name: string; blob: Blob }[];
  size: number;
  savedAt: number;
}

/** What the app had open last: enough to reopen it at the next start. */
export interface LastOpened {
  drawingKey: string;
  model: SessionModelRef;
  strokeCount: number;
  /** For files opened from disk: whether their bytes are in the `files` store. */
  bytesStored: boolean;
}

export interface StoredSession {
  drawing: string;
  savedAt: number;
  name: string;
  text: string;
}

interface Schema extends DBSchema {
  drawings: { key: string; value: StoredDrawing };
  records: { key: [string, string]; value: StoredRecord; indexes: { byDrawing: string } };
  files: { key: string; value: StoredFiles };
  app: { key: string; value: LastOpened };
  sessions: { key: number; value: StoredSession; indexes: { byDrawing: string } };
}

export class AutosaveStore {
  private constructor(private readonly db: IDBPDatabase<Schema>) {}

  /** Opens (or creates) the database; rejects when IndexedDB is unavailable (private modes, old browsers). */
  static async open(): Promise<AutosaveStore> {
    if (typeof indexedDB === 'undefined') throw new Error('this browser offers no IndexedDB');
    const db = await openDB<Schema>(DB_NAME, DB_VERSION, {
      upgrade(database) {
        database.createObjectStore('drawings', { keyPath: 'key' });
        database.createObjectStore('records', { keyPath: ['drawing', 'id'] }).createIndex('byDrawing', 'drawing');
        database.createObjectStore('files', { keyPath: 'hash' });
        database.createObjectStore('app');
        database.createObjectStore('sessions', { autoIncrement: true }).createIndex('byDrawing', 'drawing');
      },
      // Another tab upgrading the schema: let it, this one reloads its handle on next open.
      blocking() {
        db.close();
      },
    });
    return new AutosaveStore(db);
  }

  /**
   * The drawing's row and its current generation's records (as stored: decode them with `decodeStoredRecords`),
   * or null when nothing is stored under `key`. One transaction (a consistent copy), read in batches so that no
   * task clones every row.
   */
  async loadDrawing(key: string): Promise<{ drawing: StoredDrawing; records: Record<string, unknown>[] } | null> {
    const tx = this.db.transaction(['drawings', 'records'], 'readonly');
    const drawing = await tx.objectStore('drawings').get(key);
    if (!drawing) return null;
    const recordsKey = recordsKeyOf(drawing);
    const store = tx.objectStore('records');
    const records: Record<string, unknown>[] = [];
    let range = IDBKeyRange.bound([recordsKey, ''], [recordsKey, '\uffff']);
    for (;;) {
      const rows = await store.getAll(range, LOAD_BATCH);
      for (const r of rows) records.push(r.json);
      if (rows.length < LOAD_BATCH) break;
      range = IDBKeyRange.bound([recordsKey, rows[rows.length - 1].id], [recordsKey, '\uffff'], true);
    }
    await tx.done;
    return { drawing, records };
  }

  /** The row only (for "Reopen outcrop.glb (37 strokes)" offers). */
  getDrawing(key: string): Promise<StoredDrawing | undefined> {
    return this.db.get('drawings', key);
  }

  /**
   * Writes one change: the records the diff added or updated, deletes the removed ones, and the drawing's
   * row — one transaction, started synchronously (so that writes land in the order of the changes). A big change
   * (Vectorize all: 5,000 curves) is put in batches of at most {@link STAGE_MAX_RECORDS} records or
   * {@link STAGE_MAX_BYTES}, each placed when the previous batch's last put succeeds: each batch's cloning is a task
   * of its own (all of them in one task took ~0.4 s), and the change stays one atomic transaction.
   */
  writeDiff(drawing: StoredDrawing, diff: DocumentDiff): Promise<void> {
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    const drawings = tx.objectStore('drawings');
    const records = tx.objectStore('records');
    // Encoded before the transaction's first request returns: an encoding error throws here, not in a callback.
    const encodeStarted = phaseTimes.start('autosaveEncode');
    const puts = [...Object.values(diff.added), ...Object.values(diff.updated).map(([, to]) => to)].map((record) => ({
      id: record.id,
      json: encodeStoredRecord(record),
      bytes: arrayBytes(record),
    }));
    phaseTimes.end('autosaveEncode', encodeStarted);
    const abort = () => {
      try {
        tx.abort();
      } catch {
        // Already finished or aborted: tx.done reports it.
      }
    };
    // Into the generation the stored row names (read in this transaction: no whole write can switch it meanwhile).
    // A put that throws here (a DataCloneError) must fail the write: caught, the transaction aborts and tx.done
    // rejects; uncaught, the transaction would commit without the records and report them saved.
    void drawings
      .get(drawing.key)
      .then((current) => {
        const layout = current ? { storageFormat: current.storageFormat, generation: current.generation } : {};
        const key = recordsKeyOf({ key: drawing.key, ...layout });
        const putFrom = (from: number): void => {
          let next = from;
          let bytes = 0;
          let last: Promise<unknown> | null = null;
          while (
            next < puts.length &&
            next - from < STAGE_MAX_RECORDS &&
            (bytes === 0 || bytes + puts[next].bytes <= STAGE_MAX_BYTES)
          ) {
            const { id, json, bytes: size } = puts[next++];
            bytes += size;
            last = records.put({ drawing: key, id, json });
            // A failed request aborts the transaction: tx.done reports it, not each request.
            last.catch(ignore);
          }
          // The transaction stays active in its requests' callbacks: the next batch goes in from there.
          if (next < puts.length && last) {
            last.then(() => putFrom(next)).catch(abort);
            return;
          }
          for (const id of Object.keys(diff.removed)) records.delete([key, id]).catch(ignore);
          drawings.put({ ...drawing, ...layout }).catch(ignore);
        };
        putFrom(0);
      })
      .catch(abort);
    return tx.done;
  }

  /**
   * Replaces the whole drawing (first save, an opened session, a re-projection, recovery after a failed write):
   * stages the records under a new generation in transactions of at most {@link STAGE_MAX_RECORDS} records or
   * {@link STAGE_MAX_BYTES}, then switches the row to it and deletes every other generation in one last
   * transaction. Resolves once that one is on disk. With no room for the staged copy (QuotaExceededError) it
   * replaces the old copy in one transaction instead. The caller must not write this drawing meanwhile (the
   * Autosave queues its changes behind it).
   */
  async writeSnapshot(
    drawing: StoredDrawing,
    snapshot: DocumentSnapshot,
    onProgress?: (progress: StageProgress) => void,
  ): Promise<void> {
    const generation = `${drawing.updatedAt.toString(36)}.${Math.random().toString(36).slice(2, 10)}`;
    const stored: StoredDrawing = { ...drawing, storageFormat: STORAGE_FORMAT, generation };
    const recordsKey = recordsKeyOf(stored);
    const all = snapshot.records;
    let next = 0;
    try {
      while (next < all.length) {
        const tx = this.db.transaction('records', 'readwrite', { durability: 'strict' });
        const records = tx.objectStore('records');
        let bytes = 0;
        const end = Math.min(all.length, next + STAGE_MAX_RECORDS);
        const batchStarted = phaseTimes.start('autosaveEncode');
        while (next < end && (bytes === 0 || bytes + arrayBytes(all[next]) <= STAGE_MAX_BYTES)) {
          bytes += arrayBytes(all[next]);
          void records.put(row(recordsKey, all[next++]));
        }
        phaseTimes.end('autosaveEncode', batchStarted);
        await tx.done;
        onProgress?.({ written: next, total: all.length });
      }
    } catch (error) {
      if ((error as DOMException | null)?.name !== 'QuotaExceededError') throw error;
      // No room for a second copy beside the old one (storage nearly full): replace the old copy in one
      // transaction, atomic too, at the cost of one long clone, so that saving can recover.
      const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
      const records = tx.objectStore('records');
      for (const range of otherGenerations(drawing.key, null)) void records.delete(range);
      for (const record of all) void records.put(row(recordsKey, record));
      void tx.objectStore('drawings').put(stored);
      await tx.done;
      return;
    }
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    const records = tx.objectStore('records');
    for (const range of otherGenerations(drawing.key, recordsKey)) void records.delete(range);
    void tx.objectStore('drawings').put(stored);
    await tx.done;
  }

  /**
   * Copies a drawing's row and records to `<key>:broken:<time>` (an unreadable drawing is kept, not overwritten)
   * and returns that key, or null when nothing is stored under `key`.
   */
  async backupDrawing(key: string): Promise<string | null> {
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    const drawing = await tx.objectStore('drawings').get(key);
    if (!drawing) {
      await tx.done;
      return null;
    }
    const backup = `${key}:broken:${Date.now()}`;
    const rows = await tx.objectStore('records').index('byDrawing').getAll(recordsKeyOf(drawing));
    // Kept under the backup key itself (the format 1 place); each row keeps its own encoding.
    for (const r of rows) void tx.objectStore('records').put({ ...r, drawing: backup });
    const { generation: _moved, ...row } = drawing;
    void tx.objectStore('drawings').put({ ...row, key: backup, storageFormat: undefined });
    await tx.done;
    return backup;
  }

  /** Forgets a drawing (Start over). */
  async deleteDrawing(key: string): Promise<void> {
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    for (const range of otherGenerations(key, null)) void tx.objectStore('records').delete(range);
    void tx.objectStore('drawings').delete(key);
    await tx.done;
  }

  async putFiles(entry: StoredFiles): Promise<void> {
    await this.db.put('files', entry);
  }

  getFiles(hash: string): Promise<StoredFiles | undefined> {
    return this.db.get('files', hash);
  }

  async hasFiles(hash: string): Promise<boolean> {
    return (await this.db.getKey('files', hash)) !== undefined;
  }

  async setLast(last: LastOpened): Promise<void> {
    await this.db.put('app', last, 'last');
  }

  getLast(): Promise<LastOpened | undefined> {
    return this.db.get('app', 'last');
  }

  /** The last model opened from disk (offered again even after another model was opened). */
  async setLastFile(last: LastOpened): Promise<void> {
    await this.db.put('app', last, 'lastFile');
  }

  getLastFile(): Promise<LastOpened | undefined> {
    return this.db.get('app', 'lastFile');
  }

  /** Keeps a saved session file; only the newest {@link KEPT_SESSIONS} of each drawing stay (they are whole drawings). */
  async addSession(session: StoredSession): Promise<void> {
    const tx = this.db.transaction('sessions', 'readwrite', { durability: 'strict' });
    const store = tx.objectStore('sessions');
    void store.add(session);
    const keys = await store.index('byDrawing').getAllKeys(session.drawing);
    for (const old of keys.slice(0, Math.max(0, keys.length - KEPT_SESSIONS))) void store.delete(old);
    await tx.done;
  }

  /** Saved sessions of a drawing, oldest first. */
  sessionsOf(key: string): Promise<StoredSession[]> {
    return this.db.getAllFromIndex('sessions', 'byDrawing', key);
  }

  close(): void {
    this.db.close();
  }
}

function row(recordsKey: string, record: DocRecord): StoredRecord {
  return { drawing: recordsKey, id: record.id, json: encodeStoredRecord(record) };
}

/** Where a drawing's records live: its generation's key (format 2), else the drawing key (format 1). */
function recordsKeyOf(drawing: Pick<StoredDrawing, 'key' | 'storageFormat' | 'generation'>): string {
  return drawing.storageFormat && drawing.generation ? `${drawing.key}\u0000${drawing.generation}` : drawing.key;
}

/**
 * Key ranges of every records key of drawing `key` but `keep`: its format 1 rows and all its generations (an
 * interrupted whole write's staging too). Drawing keys hold no NUL, so `<key>\0…` belongs to this drawing only.
 */
function otherGenerations(key: string, keep: string | null): IDBKeyRange[] {
  const legacy = IDBKeyRange.bound([key, ''], [key, '\uffff']);
  const first = [`${key}\u0000`];
  const last = [`${key}\u0001`];
  if (keep === null) return [legacy, IDBKeyRange.bound(first, last)];
  return [legacy, IDBKeyRange.bound(first, [keep], false, true), IDBKeyRange.bound([keep, '\uffff'], last)];
}

/** The bytes of a record's typed arrays (what its clone copies). */
function ignore(): void {}

function arrayBytes(record: DocRecord): number {
  if (record.typeName === 'stroke') return record.samples.byteLength;
  if (record.typeName === 'curve')
    return record.keys.byteLength + record.points.byteLength + record.keyIndex.byteLength;
  return 0;
}
