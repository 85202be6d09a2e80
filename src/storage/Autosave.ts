/**
 * Autosave: every committed change of the open drawing starts its IndexedDB write at once (one transaction
 * per change, holding only what changed), so that at most the stroke in progress can be lost. Restores the
 * drawing when its model is opened again. Reports its state for the UI and QA (`state().autosave`).
 *
 * A failed write (a full quota, a closed database) never stops drawing: the document lives on in memory,
 * the UI warns once, and the next change tries again with the whole document (the stored copy may have
 * missed a change, so increments would no longer add up).
 *
 * A whole write is staged over several transactions (see `AutosaveStore.writeSnapshot`); changes committed
 * meanwhile are written after it, in order, so that none lands in the generation it is about to replace.
 */
import type { DiffSource, DrawingDocument } from '../core/document/DrawingDocument';
import type { DocumentDiff } from '../core/document/diff';
import { DocumentError, type DocumentSnapshot } from '../core/document/records';
import { SCHEMA_VERSION } from '../core/document/serialize';
import { phaseTimes } from '../core/perf/phaseTimes';
import type { BvhSignature, SessionModelRef, SessionSettings } from '../core/session/sessionFile';
import { type AutosaveStore, STORAGE_FORMAT, type StoredDrawing } from './AutosaveStore';
import { decodeStoredDrawing } from './decodeStoredDrawing';

export interface AutosaveState {
  /** Committed changes of the open drawing since it was opened (or restored). */
  revision: number;
  /** The highest revision known to be on disk. */
  savedRevision: number;
  /** Writes started and not yet finished. */
  pending: number;
  /** The last write's failure ("QuotaExceededError: …"), null once a write succeeds again. */
  lastError: string | null;
  /** `navigator.storage.persist()`'s answer: true granted, false refused, null not asked / unavailable. */
  persisted: boolean | null;
  /** False when this tab only shows the drawing: another tab holds it (Web Locks). */
  writable: boolean;
  /** The drawing's storage key (`library:…`, `url:…`, `file:<sha-256>`), null before a model is open. */
  key: string | null;
  /**
   * The last successful write: ms from the change's commit (the write starts in the same task) to the
   * transaction's `complete` (on disk: strict durability), and whether it wrote the whole drawing. For the bench.
   */
  lastWrite: { ms: number; whole: boolean } | null;
}

/** The drawing being autosaved: its document and what is stored beside the records. */
export interface AutosaveTarget {
  key: string;
  doc: DrawingDocument;
  model: SessionModelRef;
  bvh: BvhSignature;
  settings: () => SessionSettings;
  /**
   * Adapts a stored drawing before it is restored, e.g. re-derives faces when it was stored under another BVH
   * signature (face indices follow the BVH's triangle order). Default: as stored.
   */
  prepare?: (snapshot: DocumentSnapshot, stored: StoredDrawing) => DocumentSnapshot;
}

export interface AutosaveEvents {
  /** A write failed for the first time since the last success (the UI warns once). */
  onFailure(message: string): void;
  /** A write succeeded after failures. */
  onRecovered(): void;
  /** The state changed (for a status indicator). */
  onState(state: AutosaveState): void;
}

/** What this tab knows of a stored drawing: the row it last wrote or read, and whether a write of it failed since. */
interface KnownDrawing {
  updatedAt: number;
  /** The sequence number of the first failed write not yet covered by a later whole write; null: all saved. */
  failedSince: number | null;
}

/** A held Web Lock: `release` lets it go; `released` settles once it is free again. */
interface HeldLock {
  ok: boolean;
  release: () => void;
  released: Promise<unknown>;
}

/** How long after a failed write the whole drawing is tried again (doubling up to the maximum). */
const RETRY_MS = 5000;
const MAX_RETRY_MS = 60_000;

export class Autosave {
  readonly state: AutosaveState = {
    revision: 0,
    savedRevision: 0,
    pending: 0,
    lastError: null,
    persisted: null,
    writable: true,
    key: null,
    lastWrite: null,
  };
  private target: AutosaveTarget | null = null;
  private unsubscribe: (() => void) | null = null;
  /** Set after a failed write: the next one writes the whole drawing. */
  private needsSnapshot = false;
  /** The lowest revision whose write failed and that no whole write has covered yet (savedRevision stays below it). */
  private failedRevision: number | null = null;
  private retryTimer: ReturnType<typeof setTimeout> | null = null;
  private retryDelay = RETRY_MS;
  private lock: HeldLock | null = null;
  private persistAsked = false;
  /** Per storage key: survives model switches, so a drawing that failed to save is written whole when it returns. */
  private readonly known = new Map<string, KnownDrawing>();
  /** Writes in flight, with the target each belongs to (`pending` counts the current target's). */
  private readonly inFlight = new Map<Promise<void>, AutosaveTarget>();
  /** Numbers every write across attaches: a whole write covers the failed writes started before it. */
  private writeSequence = 0;
  /**
   * Per storage key, the last write queued behind a whole write still in flight (absent: none, writes start at
   * once). Later writes of that drawing wait for it, so that they land in the order of the changes.
   */
  private readonly queueTail = new Map<string, { done: Promise<void>; settled: boolean }>();

  constructor(
    private readonly store: AutosaveStore | null,
    private readonly events: AutosaveEvents,
  ) {
    if (!store) this.state.lastError = 'IndexedDB is unavailable: drawings are kept in memory only';
  }

  get isAvailable(): boolean {
    return this.store !== null;
  }

  /**
   * Starts autosaving a drawing. Takes the drawing's Web Lock (without it, another tab holds the drawing: this one
   * autosaves nothing and reports `writable: false`), then reconciles the document with what is stored under its
   * key: an empty document (a fresh page) is restored; a document this tab holds in memory is written whole if a
   * write of it failed, and replaced by the stored copy if another tab saved it since. Returns what was restored.
   */
  async attach(target: AutosaveTarget): Promise<{ restored: DocumentSnapshot | null; stored: StoredDrawing | null }> {
    const previous = this.lock;
    this.detach();
    this.target = target;
    // Not writable until the lock says so: nothing may be written before the stored copy is read.
    Object.assign(this.state, { revision: 0, savedRevision: 0, pending: 0, key: target.key, writable: false });
    this.needsSnapshot = false;
    this.failedRevision = null;
    const store = this.store;
    if (!store) {
      this.state.writable = true;
      this.listen(target);
      this.emit();
      return { restored: null, stored: null };
    }
    // The previous drawing's lock is released on a later microtask; wait, or reopening the same drawing would
    // find its own lock taken.
    if (previous) await previous.released;
    const lock = await takeLock(target.key);
    if (this.target !== target) {
      lock.release();
      return { restored: null, stored: null };
    }
    this.lock = lock;
    this.state.writable = lock.ok;
    // Asked up front, so that the indicator says at once whether the drawings may be evicted.
    this.askPersistence();
    let restored: DocumentSnapshot | null = null;
    let stored: StoredDrawing | null = null;
    try {
      const saved = await store.loadDrawing(target.key);
      if (this.target !== target) return { restored: null, stored: null };
      if (saved) {
        stored = saved.drawing;
        const decoded = await decodeStoredDrawing(
          saved.drawing,
          saved.records,
          `the autosaved drawing of ${target.model.name}`,
          () => this.target === target,
        );
        if (!decoded || this.target !== target) return { restored: null, stored: null };
        restored = target.prepare ? target.prepare(decoded, saved.drawing) : decoded;
        // Migrated or re-derived records must be stored as restored, or the row would describe records it does not
        // hold; a format 1 drawing is moved to the current storage format.
        const transformed =
          restored !== decoded ||
          saved.drawing.schemaVersion !== SCHEMA_VERSION ||
          saved.drawing.storageFormat !== STORAGE_FORMAT;
        const known = this.known.get(target.key);
        if (isEmptyDocument(target.doc) || !known || known.updatedAt !== saved.drawing.updatedAt) {
          // A fresh page, or another tab saved this drawing after this tab last wrote or read it: the stored copy wins.
          if (!isEmptyDocument(target.doc) && known?.failedSince != null)
            this.events.onFailure(
              `${target.model.name} was saved by another tab meanwhile; its copy replaces changes this tab could not save`,
            );
          const loadedAt = phaseTimes.start('documentLoad');
          target.doc.load(restored);
          phaseTimes.end('documentLoad', loadedAt);
          this.known.set(target.key, { updatedAt: saved.drawing.updatedAt, failedSince: null });
          this.needsSnapshot = transformed;
        } else {
          restored = null;
          this.needsSnapshot = known.failedSince !== null || transformed;
        }
      } else this.needsSnapshot = true;
    } catch (error) {
      if (this.target !== target) return { restored: null, stored: null };
      // An unreadable stored drawing: keep its rows aside (never overwrite them silently), then save anew.
      const backup = await store.backupDrawing(target.key).catch(() => null);
      this.events.onFailure(
        `the autosaved drawing of ${target.model.name} could not be read (${describeError(error)})${backup ? `; it is kept as "${backup}"` : ''}`,
      );
      restored = null;
      stored = null;
      this.needsSnapshot = true;
    }
    this.listen(target);
    if (this.needsSnapshot && this.state.writable) void this.write(null);
    this.emit();
    return { restored, stored };
  }

  /** Stops autosaving (model closed); the stored drawing stays. */
  detach(): void {
    this.unsubscribe?.();
    this.unsubscribe = null;
    const lock = this.lock;
    const target = this.target;
    this.lock = null;
    // The lock is held until this drawing's writes have landed: a staged whole write runs for seconds, and another
    // tab taking the drawing meanwhile would read the old generation, then lose its changes to this write's switch.
    if (lock) void this.settledFor(target).then(() => lock.release());
    if (this.retryTimer) clearTimeout(this.retryTimer);
    this.retryTimer = null;
    this.target = null;
  }

  /** Writes the whole drawing now (e.g. a georeference entered: drawing settings changed, no record did). */
  saveAll(): Promise<void> {
    this.state.revision++;
    return this.write(null);
  }

  /** Resolves once no write of `target` is in flight (writes queued behind a whole write included). */
  private async settledFor(target: AutosaveTarget | null): Promise<void> {
    const of = () => [...this.inFlight].filter(([, t]) => t === target).map(([write]) => write);
    for (let writes = of(); writes.length > 0; writes = of()) await Promise.allSettled(writes);
  }

  /** Resolves once every write started so far has finished (success or failure). */
  async flush(): Promise<void> {
    while (this.inFlight.size > 0) await Promise.allSettled([...this.inFlight.keys()]);
  }

  /** Start over: forgets the stored drawing `key` if it is the open one (the caller empties the document). */
  async forget(key: string): Promise<void> {
    await this.flush();
    if (this.store && this.target?.key === key && this.state.writable) await this.store.deleteDrawing(key);
  }

  private listen(target: AutosaveTarget): void {
    this.unsubscribe = target.doc.subscribe((diff: DocumentDiff, source: DiffSource) => {
      this.state.revision++;
      if (!this.state.writable) return this.emit();
      // A load (an opened session, a re-projection, Start over) replaces the document: write it whole.
      void this.write(source === 'load' ? null : diff);
    });
  }

  /** Starts one write: the diff, or the whole document when `diff` is null or an earlier write failed. */
  private write(diff: DocumentDiff | null): Promise<void> {
    const target = this.target;
    const store = this.store;
    if (!target || !store || !this.state.writable) return Promise.resolve();
    const revision = this.state.revision;
    const drawing = this.drawingRow(target, revision);
    const whole = diff === null || this.needsSnapshot;
    const sequence = ++this.writeSequence;
    const startedAt = performance.now();
    // Taken now: the write holds the document as of this change even when it starts later.
    const snapshot = whole ? target.doc.getSnapshot() : null;
    const start = (): Promise<void> => {
      try {
        return snapshot ? store.writeSnapshot(drawing, snapshot) : store.writeDiff(drawing, diff as DocumentDiff);
      } catch (error) {
        return Promise.reject(error);
      }
    };
    const ahead = this.queueTail.get(target.key);
    // Behind a whole write: wait for it. A change after a failed one fails too (its base is not on disk; the
    // failure makes the next write whole); a whole write starts anyway.
    const started =
      ahead && !ahead.settled
        ? ahead.done.then(start, (error: unknown) => (snapshot ? start() : Promise.reject(error)))
        : start();
    if (snapshot || (ahead && !ahead.settled)) {
      const tail = { done: started, settled: false };
      this.queueTail.set(target.key, tail);
      const settle = () => {
        tail.settled = true;
        if (this.queueTail.get(target.key) === tail) this.queueTail.delete(target.key);
      };
      started.then(settle, settle);
    }
    this.needsSnapshot = false;
    this.askPersistence();
    const known = this.known;
    const done = started.then(
      () => {
        const failedSince = known.get(target.key)?.failedSince ?? null;
        // Only a whole write started after a failed one covers it (it holds every change committed before it).
        const covered = whole && failedSince !== null && sequence > failedSince;
        known.set(target.key, { updatedAt: drawing.updatedAt, failedSince: covered ? null : failedSince });
        if (this.target !== target) return;
        if (whole && (this.failedRevision === null || revision >= this.failedRevision)) this.failedRevision = null;
        const ceiling = this.failedRevision === null ? revision : Math.min(revision, this.failedRevision - 1);
        this.state.savedRevision = Math.max(this.state.savedRevision, ceiling);
        this.state.lastWrite = { ms: performance.now() - startedAt, whole };
        if (this.state.lastError !== null && this.failedRevision === null) {
          this.state.lastError = null;
          this.retryDelay = RETRY_MS;
          this.events.onRecovered();
        }
      },
      (error: unknown) => {
        const entry = known.get(target.key);
        const failedSince = Math.min(entry?.failedSince ?? sequence, sequence);
        known.set(target.key, { updatedAt: entry?.updatedAt ?? -1, failedSince });
        if (this.target !== target) return;
        const first = this.state.lastError === null;
        this.state.lastError = describeError(error);
        this.failedRevision = Math.min(this.failedRevision ?? revision, revision);
        this.needsSnapshot = true;
        if (first) this.events.onFailure(this.state.lastError);
        this.scheduleRetry(target);
      },
    );
    const tracked: Promise<void> = done.finally(() => {
      this.inFlight.delete(tracked);
      this.countPending();
      this.emit();
    });
    this.inFlight.set(tracked, target);
    this.countPending();
    this.emit();
    return tracked;
  }

  /** After a failure, tries the whole drawing again later (storage may have been freed) without waiting for a change. */
  private scheduleRetry(target: AutosaveTarget): void {
    if (this.retryTimer) return;
    this.retryTimer = setTimeout(() => {
      this.retryTimer = null;
      if (this.target === target && this.needsSnapshot) void this.write(null);
    }, this.retryDelay);
    this.retryDelay = Math.min(MAX_RETRY_MS, this.retryDelay * 2);
  }

  private countPending(): void {
    let n = 0;
    for (const t of this.inFlight.values()) if (t === this.target) n++;
    this.state.pending = n;
  }

  private drawingRow(target: AutosaveTarget, revision: number): StoredDrawing {
    const doc = target.doc;
    return {
      key: target.key,
      model: target.model,
      bvh: target.bvh,
      settings: target.settings(),
      activeLayerId: doc.activeLayerId,
      schemaVersion: SCHEMA_VERSION,
      revision,
      // Strictly increasing per tab, so that a reattach can tell its own last write from another tab's.
      updatedAt: Math.max(Date.now(), (this.known.get(target.key)?.updatedAt ?? 0) + 1),
      strokeCount: doc.getStrokes().filter((s) => !s.erase).length,
      curveCount: doc.getCurves().length,
    };
  }

  /** Asks once for persistent storage (else the browser may evict the drawings under storage pressure). */
  private askPersistence(): void {
    if (this.persistAsked) return;
    this.persistAsked = true;
    const storage = typeof navigator !== 'undefined' ? navigator.storage : undefined;
    if (!storage?.persist) return;
    void storage
      .persist()
      .then((granted) => {
        this.state.persisted = granted;
        this.emit();
      })
      .catch(() => {});
  }

  private emit(): void {
    this.events.onState(this.state);
  }
}

/**
 * Takes the drawing's exclusive Web Lock if no other tab holds it (`ok` false otherwise); without Web Locks
 * (old browsers, Node) every tab may write.
 */
function takeLock(key: string): Promise<HeldLock> {
  const locks = typeof navigator !== 'undefined' ? navigator.locks : undefined;
  if (!locks) return Promise.resolve({ ok: true, release: () => {}, released: Promise.resolve() });
  return new Promise((resolve) => {
    let release: () => void = () => {};
    const held = new Promise<void>((r) => {
      release = r;
    });
    const released = locks
      .request(`draw2vector:${key}`, { ifAvailable: true }, (lock) => {
        if (!lock) {
          resolve({ ok: false, release: () => {}, released: Promise.resolve() });
          return undefined;
        }
        resolve({ ok: true, release: () => release(), released });
        // Held until released (or the tab closes).
        return held;
      })
      .catch(() => resolve({ ok: true, release: () => {}, released: Promise.resolve() }));
  });
}

function isEmptyDocument(doc: DrawingDocument): boolean {
  return doc.getStrokes().length === 0 && doc.getCurves().length === 0 && doc.getLayers().length <= 1;
}

function describeError(error: unknown): string {
  if (error instanceof DOMException) return `${error.name}: ${error.message}`;
  if (error instanceof DocumentError) return error.message;
  return error instanceof Error ? error.message : String(error);
}
