/**
 * Mirrors a {@link DrawingDocument} into a shared Yjs document and back (live collaboration, issue 16).
 *
 * - Local changes (every diff the document reports, from the user, undo, redo or a load) go into ONE Yjs
 *   transaction with origin {@link DocumentMirror.localOrigin}: added and updated records are set whole (see
 *   `yRecords.ts`), removed ids deleted.
 * - Every other Yjs transaction (a remote update, whatever its origin) comes back as ONE
 *   `doc.applyDiff(diff, 'remote')`, which History does not record.
 *
 * After every remote transaction the document is exactly {@link sanitizeRecords} of the shared map, a pure
 * function of the Yjs state, so every client that has seen the same updates holds the same document:
 * - a value that fails decoding is left out (and reported once, through `onRejected`);
 * - a stroke or curve whose layer is missing is left out but stays in the map: when its layer comes back (its
 *   remover undoes), it shows again, on every client;
 * - layers are renumbered densely by (stored order, id): concurrent adds both get a place;
 * - with no layer left (two people removed the last two at once), the fixed {@link FALLBACK_LAYER} stands in, and
 *   each client that sees this writes it to the map (the same value everywhere, so the writes agree).
 *
 * Local writes keep the map in step with the document: when a change touches layers, every layer whose stored order
 * differs from the document's is written too, so the stored orders rank the layers as the document does.
 */
import type * as Y from 'yjs';
import type { DrawingDocument } from '../document/DrawingDocument';
import { type DocumentDiff, diffRecordSets, emptyDiff, isEmptyDiff } from '../document/diff';
import type { DocId, LayerId } from '../document/ids';
import {
  type CurveRecord,
  type DocRecord,
  type LayerRecord,
  recordsEqual,
  type StrokeRecord,
} from '../document/records';
import { decodeRecordValue, encodeRecordValue, type RecordValue, recordsMap } from './yRecords';

export interface DocumentMirrorOptions {
  /** Called once per refused shared value (malformed or hostile), with the record id and why. */
  onRejected?: (id: string, reason: string) => void;
  /**
   * Called when bringing a remote change into the document fails (a document listener threw): the Yjs update
   * itself is never failed. @default rethrown from a microtask (reported as uncaught, nothing is swallowed)
   */
  onError?: (error: unknown) => void;
  /**
   * A view-only participant's mirror: it never writes into the shared document (the server would refuse it, and
   * the refused change would stay in this client's Y.Doc only, a drawing nobody else has). Joining takes the room's
   * drawing, an empty one included; a local change is undone by taking the room's state again.
   */
  readOnly?: boolean;
}

/** The layer a room falls back on when no valid layer is left in it: fixed, so that every client picks the same. */
export const FALLBACK_LAYER: LayerRecord = Object.freeze({
  typeName: 'layer',
  id: 'layer:room-default' as LayerId,
  name: 'Layer 1',
  visible: true,
  order: 0,
});

/** What a shared value decodes to, kept until the value under its key changes (decoding copies arrays). */
interface Decoded {
  readonly value: unknown;
  readonly record: DocRecord | null;
}

export class DocumentMirror {
  /** The origin of the mirror's own Yjs transactions (a provider may use it to tell local changes apart). */
  readonly localOrigin: object = Object.freeze({ name: 'DocumentMirror' });
  private readonly map: Y.Map<RecordValue>;
  private readonly decoded = new Map<string, Decoded>();
  private readonly onRejected: (id: string, reason: string) => void;
  private readonly onError: (error: unknown) => void;
  private readonly unsubscribe: () => void;
  private readonly observer: (event: Y.YMapEvent<RecordValue>, transaction: Y.Transaction) => void;
  private joined = false;
  private readonly readOnly: boolean;
  private disposed = false;
  /** Set while the mirror writes a remote change into the document, so that it does not send it back. */
  private applyingRemote = false;

  constructor(
    private readonly doc: DrawingDocument,
    private readonly ydoc: Y.Doc,
    options: DocumentMirrorOptions = {},
  ) {
    this.map = recordsMap(ydoc);
    this.readOnly = options.readOnly ?? false;
    this.onRejected = options.onRejected ?? (() => {});
    this.onError =
      options.onError ??
      ((error) =>
        queueMicrotask(() => {
          throw error;
        }));
    this.unsubscribe = doc.subscribe((diff) => this.pushLocal(diff));
    this.observer = (event, transaction) => {
      if (this.joined && transaction.origin !== this.localOrigin) this.pull(event.keysChanged);
    };
    this.map.observe(this.observer);
  }

  get isJoined(): boolean {
    return this.joined;
  }

  /**
   * Starts mirroring (once the room's state has arrived). An empty room receives the document (this client hosts);
   * otherwise the document becomes the room's, as one `remote` diff (not an undo step).
   */
  join(): void {
    if (this.joined || this.disposed) return;
    this.joined = true;
    if (this.map.size === 0 && !this.readOnly) this.write(this.doc.getSnapshot().records, []);
    else this.pull();
  }

  /** Stops mirroring both ways; the document and the Y.Doc keep their contents. */
  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    this.unsubscribe();
    this.map.unobserve(this.observer);
    this.decoded.clear();
  }

  private pushLocal(diff: DocumentDiff): void {
    if (!this.joined || this.disposed || this.applyingRemote) return;
    if (this.readOnly) {
      // Back to the room's drawing, in a microtask: the change that got here is still being reported.
      queueMicrotask(() => {
        if (!this.disposed) this.pull();
      });
      return;
    }
    const put: DocRecord[] = [...Object.values(diff.added)];
    for (const [, to] of Object.values(diff.updated)) put.push(to);
    let layers = false;
    let addsLayer = false;
    for (const record of put) {
      layers ||= record.typeName === 'layer';
      addsLayer ||= record.typeName === 'layer' && record.id in diff.added;
    }
    for (const record of Object.values(diff.removed)) layers ||= record.typeName === 'layer';
    if (layers) {
      // Layers whose stored order is stale (renumbered by sanitizing) would rank differently once some are rewritten.
      for (const layer of this.doc.getLayers()) {
        if (diff.added[layer.id] || diff.updated[layer.id]) continue;
        if (this.map.get(layer.id)?.order !== layer.order) put.push(layer);
      }
    }
    this.write(put, Object.keys(diff.removed));
    // A layer that comes back (undo of its removal, a load) revives strokes others drew on it meanwhile, which the
    // map kept; bring them in once the current change has reached every listener.
    if (addsLayer)
      queueMicrotask(() => {
        if (!this.disposed) this.pull();
      });
  }

  /** One local Yjs transaction: sets `put` whole, deletes `removed`. */
  private write(put: readonly DocRecord[], removed: readonly string[]): void {
    this.ydoc.transact(() => {
      for (const id of removed) {
        this.map.delete(id);
        this.decoded.delete(id);
      }
      for (const record of put) {
        const value = encodeRecordValue(record);
        this.map.set(record.id, value);
        this.decoded.set(record.id, { value, record });
      }
    }, this.localOrigin);
  }

  /**
   * Makes the document {@link sanitizeRecords} of the map, as one `remote` diff. Never throws. `changed`: the keys
   * the remote transaction changed; when no layer is among them, only those are looked at (the same result).
   */
  private pull(changed?: ReadonlySet<string>): void {
    try {
      let diff = changed && this.drawnDiff(changed);
      let fallback = false;
      if (!diff) {
        const sanitized = sanitizeRecords(this.map, (id, value) => this.decode(id, value));
        fallback = sanitized.fallback;
        if (this.decoded.size > this.map.size) {
          for (const id of this.decoded.keys()) if (!this.map.has(id)) this.decoded.delete(id);
        }
        diff = diffRecordSets(this.doc.getSnapshot().records, sanitized.records);
      }
      if (!isEmptyDiff(diff)) {
        this.applyingRemote = true;
        try {
          this.doc.applyDiff(diff, 'remote');
        } finally {
          this.applyingRemote = false;
        }
      }
      if (fallback && !this.readOnly) this.write([FALLBACK_LAYER], []);
    } catch (error) {
      this.onError(error);
    }
  }

  /**
   * The remote diff for `keys` alone, or undefined if a layer is among them (before or after: then the stack and
   * which strokes show may change, and everything is sanitized again). With the layers unchanged, the document's
   * layers are the sanitized ones, so a stroke or curve shows exactly when its layer is in the document.
   */
  private drawnDiff(keys: ReadonlySet<string>): DocumentDiff | undefined {
    const diff = emptyDiff();
    for (const id of keys) {
      const current = this.doc.getRecord(id as DocId);
      if (current?.typeName === 'layer') return undefined;
      const present = this.map.has(id);
      const record = present ? this.decode(id, this.map.get(id)) : null;
      if (!present) this.decoded.delete(id);
      if (record?.typeName === 'layer') return undefined;
      const shown = record && this.doc.getLayer(record.layerId) ? record : null;
      if (shown && current) {
        if (!recordsEqual(current, shown)) diff.updated[id] = [current, shown];
      } else if (shown) diff.added[id] = shown;
      else if (current) diff.removed[id] = current;
    }
    return diff;
  }

  private decode(id: string, value: unknown): DocRecord | null {
    const known = this.decoded.get(id);
    if (known && known.value === value) return known.record;
    const result = decodeRecordValue(id, value);
    this.decoded.set(id, { value, record: result.ok ? result.record : null });
    if (!result.ok) this.onRejected(id, result.reason);
    return result.ok ? result.record : null;
  }
}

/**
 * The valid document that the shared records stand for, deterministically (see {@link DocumentMirror}): layers
 * bottom to top, renumbered 0..n−1 by (stored order, id), then the strokes and curves that are on one of them.
 * `decode` turns a value into its record, or null to leave it out. `fallback`: no layer was valid, so the result
 * holds {@link FALLBACK_LAYER}.
 */
export function sanitizeRecords(
  entries: Iterable<[string, unknown]>,
  decode: (id: string, value: unknown) => DocRecord | null = (id, value) => {
    const result = decodeRecordValue(id, value);
    return result.ok ? result.record : null;
  },
): { records: DocRecord[]; fallback: boolean } {
  const layers: LayerRecord[] = [];
  const drawn: (StrokeRecord | CurveRecord)[] = [];
  for (const [id, value] of entries) {
    const record = decode(id, value);
    if (record === null) continue;
    if (record.typeName === 'layer') layers.push(record);
    else drawn.push(record);
  }
  layers.sort((a, b) => (a.order !== b.order ? (a.order < b.order ? -1 : 1) : a.id < b.id ? -1 : a.id > b.id ? 1 : 0));
  const fallback = layers.length === 0;
  if (fallback) layers.push(FALLBACK_LAYER);
  const layerIds = new Set<string>();
  const records: DocRecord[] = layers.map((layer, order) => {
    layerIds.add(layer.id);
    return layer.order === order ? layer : Object.freeze({ ...layer, order });
  });
  for (const record of drawn) if (layerIds.has(record.layerId)) records.push(record);
  return { records, fallback };
}
