/**
 * Autosave: every committed change of the open drawing starts its IndexedDB write at once (one transaction
 * per change, holding only what changed), so that at most the stroke in progress can be lost. Restores the
 * drawing when its model is opened again. Reports its state for the UI and QA (`state().autosave`).
 *
 * A failed write (a full quota, a closed database) never stops drawing: the document lives on in memory,
 * the UI warns once, and the next change tries again with the whole document (the stored copy may have
 * missed a change, so increments would no longer add up).
 */
import type { DiffSource, DrawingDocument } from '../core/document/DrawingDocument';
import type { DocumentDiff } from '../core/document/diff';
import { DocumentError, type DocumentSnapshot } from '../core/document/records';
import { DOCUMENT_FORMAT, decodeDocument, SCHEMA_VERSION } from '../core/document/serialize';
import type { BvhSignature, SessionModelRef, SessionSettings } from '../core/session/sessionFile';
import type { AutosaveStore, StoredDrawing } from './AutosaveStore';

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
}

/** The drawing being autosaved: its document and what is stored beside the records. */
export interface AutosaveTarget {
  key: string;
  doc: DrawingDocument;
  model: SessionModelRef;
  bvh: BvhSignature;
  settings: () => SessionSettings;
}

export interface AutosaveEvents {
  /** A write failed for the first time since the last success (the UI warns once). */
  onFailure(message: string): void;
  /** A write succeeded after failures. */
  onRecovered(): void;
  /** The state changed (for a status indicator). */
  onState(state: AutosaveState): void;
}

export class Autosave {
  readonly state: AutosaveState = {
    revision: 0,
    savedRevision: 0,
    pending: 0,
    lastError: null,
    persisted: null,
    writable: true,
    key: null,
  };
  private target: AutosaveTarget | null = null;
  private unsubscribe: (() => void) | null = null;
  /** Set after a failed write: the next one writes the whole document. */
  private needsSnapshot = false;
  private releaseLock: (() => void) | null = null;
  private persistAsked = false;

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
   * Starts autosaving a drawing. Restores what is stored under its key into `doc` when `doc` is empty (a fresh
   * page) and returns what was restored; takes the drawing's Web Lock, and without it (another tab holds the
   * drawing) autosaves nothing and reports `writable: false`.
   */
  async attach(target: AutosaveTarget): Promise<{ restored: DocumentSnapshot | null; stored: StoredDrawing | null }> {
    this.detach();
    this.target = target;
    Object.assign(this.state, { revision: 0, savedRevision: 0, pending: 0, key: target.key, writable: true });
    this.needsSnapshot = false;
    const store = this.store;
    if (!store) {
      this.listen(target);
      this.emit();
      return { restored: null, stored: null };
    }
    this.state.writable = await this.lock(target.key);
    if (this.target !== target) return { restored: null, stored: null };
    let restored: DocumentSnapshot | null = null;
    let stored: StoredDrawing | null = null;
    const saved = await store.loadDrawing(target.key);
    if (this.target !== target) return { restored: null, stored: null };
    if (saved) {
      stored = saved.drawing;
      restored = decodeDocument(
        {
          format: DOCUMENT_FORMAT,
          schemaVersion: saved.drawing.schemaVersion,
          activeLayerId: saved.drawing.activeLayerId,
          records: saved.records,
        },
        `the autosaved drawing of ${target.model.name}`,
      );
    }
    if (restored && isEmptyDocument(target.doc)) target.doc.load(restored);
    else if (!saved || !restored) this.needsSnapshot = true;
    this.listen(target);
    // A drawing that is not stored yet, or that this tab holds in memory beyond what is stored: write it whole.
    if (this.needsSnapshot && this.state.writable) this.write(null);
    this.emit();
    return { restored, stored };
  }

  /** Stops autosaving (model closed); the stored drawing stays. */
  detach(): void {
    this.unsubscribe?.();
    this.unsubscribe = null;
    this.releaseLock?.();
    this.releaseLock = null;
    this.target = null;
  }

  /** Writes the whole drawing now (an opened session file or a re-projection replaced it). */
  saveAll(): Promise<void> {
    this.state.revision++;
    return this.write(null);
  }

  /** Resolves once every write started so far has finished (success or failure). */
  async flush(): Promise<void> {
    while (this.inFlight.size > 0) await Promise.allSettled([...this.inFlight]);
  }

  /** Start over: forgets the stored drawing (the caller empties the document). */
  async forget(): Promise<void> {
    const key = this.target?.key;
    await this.flush();
    if (key && this.store && this.state.writable) await this.store.deleteDrawing(key);
  }

  private readonly inFlight = new Set<Promise<void>>();

  private listen(target: AutosaveTarget): void {
    this.unsubscribe = target.doc.subscribe((diff: DocumentDiff, source: DiffSource) => {
      // A load is either the restore itself or an opened session, whose caller writes it whole (saveAll).
      if (source === 'load') return;
      this.state.revision++;
      if (!this.state.writable) return this.emit();
      this.write(diff);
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
    let started: Promise<void>;
    try {
      started = whole ? store.writeSnapshot(drawing, target.doc.getSnapshot()) : store.writeDiff(drawing, diff);
    } catch (error) {
      started = Promise.reject(error);
    }
    this.needsSnapshot = false;
    this.state.pending++;
    this.askPersistence();
    const done = started.then(
      () => {
        if (this.target !== target) return;
        this.state.savedRevision = Math.max(this.state.savedRevision, revision);
        if (this.state.lastError !== null && this.store) {
          this.state.lastError = null;
          this.events.onRecovered();
        }
      },
      (error: unknown) => {
        if (this.target !== target) return;
        const first = this.state.lastError === null;
        this.state.lastError = describeError(error);
        this.needsSnapshot = true;
        if (first) this.events.onFailure(this.state.lastError);
      },
    );
    const tracked = done.finally(() => {
      this.state.pending--;
      this.inFlight.delete(tracked);
      this.emit();
    });
    this.inFlight.add(tracked);
    this.emit();
    return tracked;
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
      updatedAt: Date.now(),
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

  /** Takes the drawing's exclusive Web Lock if no other tab holds it; true when taken (or locks are unavailable). */
  private lock(key: string): Promise<boolean> {
    const locks = typeof navigator !== 'undefined' ? navigator.locks : undefined;
    if (!locks) return Promise.resolve(true);
    return new Promise((resolve) => {
      void locks
        .request(`draw2vector:${key}`, { ifAvailable: true }, (lock) => {
          if (!lock) {
            resolve(false);
            return undefined;
          }
          resolve(true);
          // Held until detach releases it (or the tab closes).
          return new Promise<void>((release) => {
            this.releaseLock = release;
          });
        })
        .catch(() => resolve(true));
    });
  }

  private emit(): void {
    this.events.onState(this.state);
  }
}

function isEmptyDocument(doc: DrawingDocument): boolean {
  return doc.getStrokes().length === 0 && doc.getCurves().length === 0 && doc.getLayers().length <= 1;
}

function describeError(error: unknown): string {
  if (error instanceof DOMException) return `${error.name}: ${error.message}`;
  if (error instanceof DocumentError) return error.message;
  return error instanceof Error ? error.message : String(error);
}
