/**
 * Undo/redo for a {@link DrawingDocument}, recorded from the diffs the document reports (after tldraw's
 * HistoryManager): every user change is one step, except inside a gesture, where all changes until the
 * gesture ends squash into one step (a whole drag is one undo). A cancelled gesture is rolled back and
 * leaves no trace. Undo and redo apply reversed/recorded diffs through `applyDiff`, so views rebuild from
 * the document as after any change. Selection is not in the document, so selecting never clears redo.
 *
 * Undo is per person in a shared drawing: remote changes (source `remote`) are not recorded, and a step whose
 * records someone else changed since is rebased ({@link rebaseDiff}): only the records still as the step left them
 * are reverted, so the other person's later change wins; a step with nothing left is dropped.
 *
 * Memory is bounded: steps hold the records they replaced or removed by reference, and the oldest steps
 * are dropped once the steps' estimated size exceeds `maxBytes` or their count `maxSteps`.
 */
import type { DiffSource, DrawingDocument } from '../document/DrawingDocument';
import { type DocumentDiff, emptyDiff, isEmptyDiff, reverseDiff, squashDiffInto } from '../document/diff';
import { type DocRecord, type LayerRecord, recordsEqual } from '../document/records';

export interface HistoryOptions {
  /** Upper bound on the estimated bytes held by undo + redo steps. @default 256 MiB */
  maxBytes?: number;
  /** Upper bound on the number of undo steps. @default 1000 */
  maxSteps?: number;
}

export const DEFAULT_HISTORY_MAX_BYTES = 256 * 1024 * 1024;
export const DEFAULT_HISTORY_MAX_STEPS = 1000;

interface Step {
  diff: DocumentDiff;
  bytes: number;
  label: string;
}

/** A gesture in progress, as returned by {@link History.beginGesture}. */
export interface Gesture {
  readonly label: string;
}

export class History {
  private readonly undoStack: Step[] = [];
  private readonly redoStack: Step[] = [];
  private gesture: { token: Gesture; diff: DocumentDiff } | null = null;
  /** Set while history itself writes to the document (undo, redo, rollback), so it does not record itself. */
  private replaying = false;
  private bytes = 0;
  private readonly maxBytes: number;
  private readonly maxSteps: number;
  private readonly unsubscribe: () => void;
  private readonly listeners = new Set<() => void>();

  constructor(
    private readonly doc: DrawingDocument,
    options: HistoryOptions = {},
  ) {
    this.maxBytes = options.maxBytes ?? DEFAULT_HISTORY_MAX_BYTES;
    this.maxSteps = options.maxSteps ?? DEFAULT_HISTORY_MAX_STEPS;
    this.unsubscribe = doc.subscribe((diff, source) => this.record(diff, source));
  }

  get canUndo(): boolean {
    return this.gesture === null && this.undoStack.length > 0;
  }

  get canRedo(): boolean {
    return this.gesture === null && this.redoStack.length > 0;
  }

  get undoCount(): number {
    return this.undoStack.length;
  }

  get redoCount(): number {
    return this.redoStack.length;
  }

  /** Estimated bytes held by the steps (records they keep alive). */
  get heldBytes(): number {
    return this.bytes;
  }

  get isInGesture(): boolean {
    return this.gesture !== null;
  }

  /** Labels of the undo steps, oldest first (for a history panel and tests). */
  undoLabels(): string[] {
    return this.undoStack.map((s) => s.label);
  }

  /**
   * Starts a gesture: changes until {@link endGesture} become one step. Starting one while another is open
   * ends the open one first (a tool that forgot to end its gesture loses nothing).
   */
  beginGesture(label: string): Gesture {
    if (this.gesture) this.endGesture(this.gesture.token);
    const token: Gesture = { label };
    this.gesture = { token, diff: emptyDiff() };
    return token;
  }

  /** Ends the gesture: its changes (if any) become one undo step. A stale token is ignored. */
  endGesture(token: Gesture): void {
    if (this.gesture?.token !== token) return;
    const { diff } = this.gesture;
    this.gesture = null;
    if (!isEmptyDiff(diff)) this.push(diff, token.label);
    this.notify();
  }

  /** Cancels the gesture: its changes are rolled back and leave no undo or redo trace. */
  cancelGesture(token: Gesture): void {
    if (this.gesture?.token !== token) return;
    const { diff } = this.gesture;
    this.gesture = null;
    const rollback = isEmptyDiff(diff) ? diff : rebaseDiff(this.doc, reverseDiff(diff));
    if (!isEmptyDiff(rollback)) this.replay(rollback, 'undo');
    this.notify();
  }

  /**
   * Undoes the last step; refused (false) during a gesture or with nothing to undo. Steps that remote changes
   * left nothing to undo of are dropped on the way.
   */
  undo(): boolean {
    return this.canUndo && this.travel(this.undoStack, this.redoStack, 'undo');
  }

  /** Redoes the last undone step; refused (false) during a gesture or with nothing to redo. */
  redo(): boolean {
    return this.canRedo && this.travel(this.redoStack, this.undoStack, 'redo');
  }

  /** Pops steps from `from` until one applies (rebased), and pushes what it applied onto `to`. */
  private travel(from: Step[], to: Step[], source: 'undo' | 'redo'): boolean {
    while (from.length > 0) {
      const step = from.pop() as Step;
      const wanted = source === 'undo' ? reverseDiff(step.diff) : step.diff;
      const applied = rebaseDiff(this.doc, wanted);
      if (isEmptyDiff(applied)) {
        this.bytes -= step.bytes;
        continue;
      }
      this.replay(applied, source);
      if (applied !== wanted) {
        // The other direction must undo what was applied, not what the step first held.
        this.bytes -= step.bytes;
        step.diff = source === 'undo' ? reverseDiff(applied) : applied;
        step.bytes = diffBytes(step.diff);
        this.bytes += step.bytes;
      }
      to.push(step);
      this.notify();
      return true;
    }
    this.notify();
    return false;
  }

  /** Forgets every step (a new document was loaded). */
  clear(): void {
    this.undoStack.length = 0;
    this.redoStack.length = 0;
    this.bytes = 0;
    this.gesture = null;
    this.notify();
  }

  /** Calls `listener` when what can be undone or redone changes; returns the unsubscribe function. */
  subscribe(listener: () => void): () => void {
    this.listeners.add(listener);
    return () => {
      this.listeners.delete(listener);
    };
  }

  dispose(): void {
    this.unsubscribe();
    this.listeners.clear();
  }

  private record(diff: DocumentDiff, source: DiffSource): void {
    if (this.replaying) return;
    if (source === 'load') {
      // A loaded document is a new starting point: earlier steps no longer apply to it.
      this.clear();
      return;
    }
    if (source !== 'user') return;
    if (this.gesture) {
      squashDiffInto(this.gesture.diff, diff);
      return;
    }
    this.push(diff, 'change');
    this.notify();
  }

  private push(diff: DocumentDiff, label: string): void {
    // A new change forks history: what was undone can no longer be redone.
    for (const step of this.redoStack) this.bytes -= step.bytes;
    this.redoStack.length = 0;
    const step = { diff, bytes: diffBytes(diff), label };
    this.undoStack.push(step);
    this.bytes += step.bytes;
    while (this.undoStack.length > 1 && (this.bytes > this.maxBytes || this.undoStack.length > this.maxSteps)) {
      this.bytes -= (this.undoStack.shift() as Step).bytes;
    }
  }

  private replay(diff: DocumentDiff, source: DiffSource): void {
    this.replaying = true;
    try {
      this.doc.applyDiff(diff, source);
    } finally {
      this.replaying = false;
    }
  }

  private notify(): void {
    for (const listener of [...this.listeners]) listener();
  }
}

/** Per record, beyond its typed arrays: ids, names, colours and object overhead. */
const RECORD_OVERHEAD_BYTES = 256;

/** Estimated bytes a diff keeps alive: its records' typed arrays plus a fixed overhead each. */
export function diffBytes(diff: DocumentDiff): number {
  let bytes = 0;
  const add = (record: DocRecord) => {
    bytes += RECORD_OVERHEAD_BYTES;
    if (record.typeName === 'stroke') bytes += record.samples.byteLength;
    else if (record.typeName === 'curve')
      bytes += record.keys.byteLength + record.points.byteLength + record.keyIndex.byteLength;
  };
  for (const record of Object.values(diff.added)) add(record);
  for (const record of Object.values(diff.removed)) add(record);
  for (const [from, to] of Object.values(diff.updated)) {
    add(from);
    add(to);
  }
  return bytes;
}

/**
 * `diff` (a step's reverse, or a step to redo) reduced to what still applies after other people's changes: an
 * added record only if its id is free, a removed or updated one only if it is still as the step left it (equal
 * fields). Then what consistency needs, so that the result always applies: a layer stays while a record not
 * removed here is on it (someone drew on it since) or when it would be the last; a stroke or curve whose layer
 * would be missing is left out; layer orders are renumbered 0..n−1 by (order, id), the only change made to
 * other people's records. Returns `diff` itself when it applies as it is (always, without remote changes).
 */
export function rebaseDiff(doc: DrawingDocument, diff: DocumentDiff): DocumentDiff {
  const out = emptyDiff();
  let changed = false;
  for (const [id, record] of Object.entries(diff.removed)) {
    const current = doc.getRecord(id as DocRecord['id']);
    if (current && recordsEqual(current, record)) out.removed[id] = current;
    else changed = true;
  }
  for (const [id, [from, to]] of Object.entries(diff.updated)) {
    const current = doc.getRecord(id as DocRecord['id']);
    if (current && recordsEqual(current, from)) out.updated[id] = [current, to];
    else changed = true;
  }
  for (const [id, record] of Object.entries(diff.added)) {
    if (!doc.has(id as DocRecord['id'])) out.added[id] = record;
    else changed = true;
  }
  // The layers after `out`, by id, and the stroke and curve layers they would carry.
  const after = (record: DocRecord): DocRecord | undefined =>
    record.id in out.removed ? undefined : (out.updated[record.id]?.[1] ?? record);
  const layers = new Map<string, LayerRecord>();
  for (const layer of doc.getLayers()) {
    const next = after(layer);
    if (next) layers.set(layer.id, next as LayerRecord);
  }
  for (const record of Object.values(out.added)) if (record.typeName === 'layer') layers.set(record.id, record);
  const removedLayers = Object.values(out.removed).filter((r) => r.typeName === 'layer');
  if (removedLayers.length > 0) {
    const inUse = new Set<string>();
    for (const record of [...doc.getStrokes(), ...doc.getCurves()]) {
      const next = after(record);
      if (next && next.typeName !== 'layer') inUse.add(next.layerId);
    }
    for (const layer of removedLayers) {
      if (!inUse.has(layer.id) && layers.size > 0) continue;
      delete out.removed[layer.id];
      layers.set(layer.id, layer);
      changed = true;
    }
  }
  for (const part of [out.added, out.updated] as const) {
    for (const [id, entry] of Object.entries(part)) {
      const record = (Array.isArray(entry) ? entry[1] : entry) as DocRecord;
      if (record.typeName !== 'layer' && !layers.has(record.layerId)) {
        delete part[id];
        changed = true;
      }
    }
  }
  const stack = [...layers.values()].sort((a, b) => a.order - b.order || (a.id < b.id ? -1 : a.id > b.id ? 1 : 0));
  stack.forEach((layer, order) => {
    if (layer.order === order) return;
    changed = true;
    const renumbered = Object.freeze({ ...layer, order });
    if (layer.id in out.added) out.added[layer.id] = renumbered;
    else out.updated[layer.id] = [doc.getLayer(layer.id) as LayerRecord, renumbered];
  });
  return changed ? out : diff;
}
