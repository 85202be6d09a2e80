/**
 * Where the study's state is autosaved (after every attempt and answer): IndexedDB, in a small database of its
 * own (`draw2vector-study`, one row per key), so that the drawings' database and its schema version stay as they
 * are; localStorage under a versioned key where IndexedDB is unavailable. Writes are durable (`strict`): a
 * crash right after an attempt keeps it.
 */
import { type DBSchema, type IDBPDatabase, openDB } from 'idb';

const DB_NAME = 'draw2vector-study';
const DB_VERSION = 1;
/** The current study, as JSON text. */
export const STUDY_KEY = 'study:v1';
const LOCAL_PREFIX = 'draw2vector-study:';

interface Schema extends DBSchema {
  study: { key: string; value: string };
}

export interface StudyStorage {
  /** Where the text is kept, for messages. */
  readonly where: string;
  load(key: string): Promise<string | null>;
  save(key: string, text: string): Promise<void>;
}

class IdbStudyStorage implements StudyStorage {
  readonly where = 'IndexedDB';
  constructor(private readonly db: IDBPDatabase<Schema>) {}

  async load(key: string): Promise<string | null> {
    return (await this.db.get('study', key)) ?? null;
  }

  async save(key: string, text: string): Promise<void> {
    const tx = this.db.transaction('study', 'readwrite', { durability: 'strict' });
    void tx.store.put(text, key);
    await tx.done;
  }
}

class LocalStudyStorage implements StudyStorage {
  readonly where = 'localStorage';
  async load(key: string): Promise<string | null> {
    return localStorage.getItem(LOCAL_PREFIX + key);
  }

  async save(key: string, text: string): Promise<void> {
    localStorage.setItem(LOCAL_PREFIX + key, text);
  }
}

/** IndexedDB when the browser offers it, else localStorage; null when neither works (private modes). */
export async function openStudyStorage(): Promise<StudyStorage | null> {
  try {
    if (typeof indexedDB === 'undefined') throw new Error('no IndexedDB');
    const db = await openDB<Schema>(DB_NAME, DB_VERSION, {
      upgrade(database) {
        database.createObjectStore('study');
      },
      blocking() {
        db.close();
      },
    });
    return new IdbStudyStorage(db);
  } catch {
    try {
      localStorage.setItem(`${LOCAL_PREFIX}probe`, '1');
      localStorage.removeItem(`${LOCAL_PREFIX}probe`);
      return new LocalStudyStorage();
    } catch {
      return null;
    }
  }
}
