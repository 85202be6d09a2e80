/**
 * The browser's durable copy of every drawing, in IndexedDB (through idb, a small maintained wrapper that
 * turns requests into promises).
 *
 * Stores:
 * - `drawings`: one row per drawing (key: `library:<id>`, `url:<url>`, `file:<sha-256>`): the model reference,
 *   the BVH signature, settings, the active layer, the schema version and the revision.
 * - `records`: one row per document record ([drawing key, record id] → the record's JSON as session files
 *   hold it), so that a new stroke writes that stroke, not the whole document.
 * - `files`: the bytes of models opened from disk (a file cannot reopen itself after a reload), up to
 *   {@link MAX_STORED_FILE_BYTES}.
 * - `app`: what was open last (`last`) and the last model opened from disk (`lastFile`), for the next start.
 * - `sessions`: session files saved explicitly (Save drawing, also from the XR panel).
 *
 * Writes use `durability: 'strict'`: `complete` fires only once the data is on disk, so that a revision
 * reported saved survives a crash of the browser, not only of the tab.
 */
import { type DBSchema, type IDBPDatabase, openDB } from 'idb';
import type { DocumentDiff } from '../core/document/diff';
import type { DocRecord, DocumentSnapshot } from '../core/document/records';
import { encodeRecord } from '../core/document/serialize';
import type { BvhSignature, SessionModelRef, SessionSettings } from '../core/session/sessionFile';

export const DB_NAME = 'draw2vector';
const DB_VERSION = 1;

/** Models opened from disk are kept in IndexedDB up to this size (all their files together). */
export const MAX_STORED_FILE_BYTES = 256 * 1024 ** 2;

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
}

export interface StoredRecord {
  drawing: string;
  id: string;
  json: Record<string, unknown>;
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

  /** The drawing's row and records (as JSON), or null when nothing is stored under `key`. */
  async loadDrawing(key: string): Promise<{ drawing: StoredDrawing; records: Record<string, unknown>[] } | null> {
    const tx = this.db.transaction(['drawings', 'records'], 'readonly');
    const drawing = await tx.objectStore('drawings').get(key);
    if (!drawing) return null;
    const rows = await tx.objectStore('records').index('byDrawing').getAll(key);
    await tx.done;
    return { drawing, records: rows.map((r) => r.json) };
  }

  /** The row only (for "Reopen outcrop.glb (37 strokes)" offers). */
  getDrawing(key: string): Promise<StoredDrawing | undefined> {
    return this.db.get('drawings', key);
  }

  /**
   * Writes one change: the records the diff added or updated, deletes the removed ones, and the drawing's
   * row — one transaction, started synchronously (so that writes land in the order of the changes).
   */
  writeDiff(drawing: StoredDrawing, diff: DocumentDiff): Promise<void> {
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    const records = tx.objectStore('records');
    for (const record of Object.values(diff.added)) void records.put(row(drawing.key, record));
    for (const [, to] of Object.values(diff.updated)) void records.put(row(drawing.key, to));
    for (const id of Object.keys(diff.removed)) void records.delete([drawing.key, id]);
    void tx.objectStore('drawings').put(drawing);
    return tx.done;
  }

  /** Replaces the whole drawing (first save, an opened session, a re-projection, recovery after a failed write). */
  writeSnapshot(drawing: StoredDrawing, snapshot: DocumentSnapshot): Promise<void> {
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    const records = tx.objectStore('records');
    void records.delete(IDBKeyRange.bound([drawing.key, ''], [drawing.key, '\uffff']));
    for (const record of snapshot.records) void records.put(row(drawing.key, record));
    void tx.objectStore('drawings').put(drawing);
    return tx.done;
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
    const rows = await tx.objectStore('records').index('byDrawing').getAll(key);
    for (const r of rows) void tx.objectStore('records').put({ ...r, drawing: backup });
    void tx.objectStore('drawings').put({ ...drawing, key: backup });
    await tx.done;
    return backup;
  }

  /** Forgets a drawing (Start over). */
  async deleteDrawing(key: string): Promise<void> {
    const tx = this.db.transaction(['drawings', 'records'], 'readwrite', { durability: 'strict' });
    void tx.objectStore('records').delete(IDBKeyRange.bound([key, ''], [key, '\uffff']));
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

function row(drawing: string, record: DocRecord): StoredRecord {
  return { drawing, id: record.id, json: encodeRecord(record) };
}
