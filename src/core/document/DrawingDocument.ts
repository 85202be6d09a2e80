/**
 * The drawing document: the source of truth for everything the user draws. Every change goes through
 * {@link DrawingDocument.apply} (user operations) or {@link DrawingDocument.applyDiff} (undo, redo, load), and
 * each returns or publishes the {@link DocumentDiff} it made, so that a history can record and reverse it.
 */

import type { FollowSettings } from '../follow/followSettings';
import type { CurveSmoothing } from '../vectorize/options';
import { type DocumentDiff, diffRecordSets, emptyDiff, isEmptyDiff, reverseDiff, squashDiffInto } from './diff';
import {
  type CurveId,
  createIdFactory,
  type DocId,
  type IdFactory,
  type IdKind,
  type IdOf,
  isIdOfKind,
  type LayerId,
  type StrokeId,
} from './ids';
import {
  type CurveRecord,
  type CurveSpline,
  checkCurve,
  checkLayerName,
  checkStroke,
  compareStrokes,
  type DocRecord,
  DocumentError,
  type DocumentSnapshot,
  describeValue,
  type InputDevice,
  type LayerRecord,
  type ProjectionMode,
  type Rgb,
  recordsEqual,
  type StrokeRecord,
  validateSnapshot,
} from './records';

/** A stroke to add. `id` and `createdAt` default to a fresh id and the document's clock. */
export interface NewStroke {
  readonly id?: StrokeId;
  readonly layerId: LayerId;
  readonly color: Rgb;
  /** Brush sphere radius, model units. */
  readonly radius: number;
  readonly projection: ProjectionMode;
  readonly device: InputDevice;
  /** Compact samples (stride `SAMPLE_STRIDE`), for example `SampleBuffer.toArray()`. The document keeps a copy. */
  readonly samples: Float64Array;
  /** ms since the Unix epoch. */
  readonly createdAt?: number;
  /** An eraser stroke (removes paint, paints nothing). @default false */
  readonly erase?: boolean;
  /** @default true */
  readonly visible?: boolean;
}

/** A curve to add. `id` and `createdAt` default as for strokes; the arrays are copied. */
export interface NewCurve {
  readonly id?: CurveId;
  readonly layerId: LayerId;
  readonly color: Rgb;
  /** CSS pixels. */
  readonly width: number;
  readonly closed: boolean;
  readonly smoothing: CurveSmoothing;
  /** @default null; required with smoothing `follow`. */
  readonly follow?: FollowSettings | null;
  /** @default null (the vectorizer's Catmull-Rom defaults) */
  readonly spline?: CurveSpline | null;
  readonly keys: Float64Array;
  readonly points: Float64Array;
  readonly keyIndex: Int32Array;
  /** @default null */
  readonly sourceStrokeId?: StrokeId | null;
  /** @default true */
  readonly visible?: boolean;
  readonly createdAt?: number;
}

/** The fields of a curve an edit may change (the arrays are copied). A change of `keys` must come with its `points` and `keyIndex`. */
export type CurveChanges = Partial<
  Pick<
    CurveRecord,
    | 'layerId'
    | 'color'
    | 'width'
    | 'visible'
    | 'closed'
    | 'smoothing'
    | 'follow'
    | 'spline'
    | 'keys'
    | 'points'
    | 'keyIndex'
  >
>;

/**
 * The user operations. Invalid input throws a {@link DocumentError}; an op on a record that no longer exists
 * (rename, hide, remove, move, clear, removeStrokes' missing ids) does nothing, quietly.
 */
export type DocOp =
  /** Adds a visible layer on top. Pass `id` (from {@link DrawingDocument.createId}) to add strokes to it in the same call. */
  | { readonly type: 'addLayer'; readonly name: string; readonly id?: LayerId }
  | { readonly type: 'renameLayer'; readonly id: LayerId; readonly name: string }
  | { readonly type: 'setLayerVisible'; readonly id: LayerId; readonly visible: boolean }
  /** Removes a layer, its strokes and its curves; the last layer cannot be removed (throws). */
  | { readonly type: 'removeLayer'; readonly id: LayerId }
  /** Moves a layer to display index `toIndex` (0 = bottom; clamped to the stack), renumbering the others. */
  | { readonly type: 'moveLayer'; readonly id: LayerId; readonly toIndex: number }
  /** Adds a finished stroke; its layer must exist (throws otherwise). */
  | { readonly type: 'addStroke'; readonly stroke: NewStroke }
  | { readonly type: 'removeStrokes'; readonly ids: readonly StrokeId[] }
  /** Shows or hides the paint of strokes (missing ids are skipped). */
  | { readonly type: 'setStrokesVisible'; readonly ids: readonly StrokeId[]; readonly visible: boolean }
  /** Removes every stroke (the paint) of a layer, keeping the layer and its curves. */
  | { readonly type: 'clearLayer'; readonly layerId: LayerId }
  /** Adds a curve; its layer must exist (throws otherwise). */
  | { readonly type: 'addCurve'; readonly curve: NewCurve }
  /** Changes fields of a curve (validated as a whole; throws on invalid fields). */
  | { readonly type: 'updateCurve'; readonly id: CurveId; readonly changes: CurveChanges }
  | { readonly type: 'removeCurves'; readonly ids: readonly CurveId[] };

/**
 * Who made a change: `user` for {@link DrawingDocument.apply}, the others for {@link DrawingDocument.applyDiff};
 * `remote`: another participant's change, brought in by the collaboration mirror (`core/collab`).
 */
export type DiffSource = 'user' | 'undo' | 'redo' | 'load' | 'remote';
export type DocumentListener = (diff: DocumentDiff, source: DiffSource) => void;

export interface DrawingDocumentOptions {
  /** @default createIdFactory() (random prefix); pass `createIdFactory('t')` for deterministic ids. */
  ids?: IdFactory;
  /** Clock for `createdAt`, ms since the Unix epoch. @default Date.now */
  now?: () => number;
  /** Initial contents (validated). @default one visible layer, "Layer 1" */
  snapshot?: DocumentSnapshot;
}

export class DrawingDocument {
  private readonly records = new Map<string, DocRecord>();
  private readonly listeners = new Set<DocumentListener>();
  private readonly ids: IdFactory;
  private readonly now: () => number;
  private active: LayerId;
  // Sorted views, rebuilt lazily after a change.
  private layerList: readonly LayerRecord[] | null = null;
  private strokeList: readonly StrokeRecord[] | null = null;
  private curveList: readonly CurveRecord[] | null = null;

  constructor(options: DrawingDocumentOptions = {}) {
    this.ids = options.ids ?? createIdFactory();
    this.now = options.now ?? Date.now;
    const snapshot = options.snapshot ?? {
      records: [
        Object.freeze<LayerRecord>({
          typeName: 'layer',
          id: this.ids.next('layer'),
          name: 'Layer 1',
          visible: true,
          order: 0,
        }),
      ],
    };
    validateSnapshot(snapshot, 'DrawingDocument');
    for (const record of snapshot.records) this.records.set(record.id, Object.freeze(record));
    this.active = snapshot.activeLayerId ?? this.topLayer().id;
  }

  // ---- reads ----

  /** Layers, bottom to top. */
  getLayers(): readonly LayerRecord[] {
    this.layerList ??= [...this.records.values()]
      .filter((r): r is LayerRecord => r.typeName === 'layer')
      .sort((a, b) => a.order - b.order);
    return this.layerList;
  }

  getLayer(id: LayerId): LayerRecord | undefined {
    const record = this.records.get(id);
    return record?.typeName === 'layer' ? record : undefined;
  }

  /** Strokes in creation order (`createdAt`, then id), all of them or those of one layer. */
  getStrokes(layerId?: LayerId): readonly StrokeRecord[] {
    this.strokeList ??= [...this.records.values()]
      .filter((r): r is StrokeRecord => r.typeName === 'stroke')
      .sort(compareStrokes);
    return layerId === undefined ? this.strokeList : this.strokeList.filter((s) => s.layerId === layerId);
  }

  getStroke(id: StrokeId): StrokeRecord | undefined {
    const record = this.records.get(id);
    return record?.typeName === 'stroke' ? record : undefined;
  }

  /** Curves in creation order (`createdAt`, then id), all of them or those of one layer. */
  getCurves(layerId?: LayerId): readonly CurveRecord[] {
    this.curveList ??= [...this.records.values()]
      .filter((r): r is CurveRecord => r.typeName === 'curve')
      .sort(compareStrokes);
    return layerId === undefined ? this.curveList : this.curveList.filter((c) => c.layerId === layerId);
  }

  getCurve(id: CurveId): CurveRecord | undefined {
    const record = this.records.get(id);
    return record?.typeName === 'curve' ? record : undefined;
  }

  /** Whether a stroke or curve shows: it is visible and so is its layer. */
  isShown(record: { visible: boolean; layerId: LayerId }): boolean {
    return record.visible && this.getLayer(record.layerId)?.visible === true;
  }

  getRecord(id: DocId): DocRecord | undefined {
    return this.records.get(id);
  }

  has(id: DocId): boolean {
    return this.records.has(id);
  }

  get recordCount(): number {
    return this.records.size;
  }

  get layerCount(): number {
    return this.getLayers().length;
  }

  get strokeCount(): number {
    return this.getStrokes().length;
  }

  get curveCount(): number {
    return this.getCurves().length;
  }

  /**
   * The layer new strokes go to: selection-like state, not a record, never in a diff. Always names an existing
   * layer: when a change removes it, the layer below takes over (the bottom one if it was the bottom).
   */
  get activeLayerId(): LayerId {
    return this.active;
  }

  /** Makes `id` the active layer; throws if there is no such layer. Does not notify listeners. */
  setActiveLayer(id: LayerId): void {
    if (!this.getLayer(id)) throw new DocumentError(`DrawingDocument.setActiveLayer: no layer ${describeValue(id)}`);
    this.active = id;
  }

  /** The whole document as plain data (layers bottom to top, then strokes, then curves, in creation order); records are shared. */
  getSnapshot(): DocumentSnapshot {
    return { records: [...this.getLayers(), ...this.getStrokes(), ...this.getCurves()], activeLayerId: this.active };
  }

  /** A fresh id of the given kind that this document does not hold. */
  createId<K extends IdKind>(kind: K): IdOf<K> {
    let id = this.ids.next(kind);
    while (this.records.has(id)) id = this.ids.next(kind);
    return id;
  }

  /** "Layer n", one past the highest "Layer n" in use. */
  suggestLayerName(): string {
    let highest = 0;
    for (const layer of this.getLayers())
      highest = Math.max(highest, Number(/^Layer (\d+)$/.exec(layer.name)?.[1] ?? 0));
    return `Layer ${highest + 1}`;
  }

  // ---- changes ----

  /**
   * The one mutation path for user changes. Applies the ops in order, atomically: if any op throws, nothing
   * changes and the error propagates. Returns the combined diff (empty when nothing changed) and, unless it is
   * empty, notifies listeners with source `user`.
   */
  apply(ops: DocOp | readonly DocOp[]): DocumentDiff {
    const list: readonly DocOp[] = Array.isArray(ops) ? ops : [ops as DocOp];
    const total = emptyDiff();
    try {
      for (const op of list) {
        const diff = this.diffFor(op);
        this.write(diff);
        squashDiffInto(total, diff);
      }
    } catch (error) {
      this.write(reverseDiff(total));
      throw error;
    }
    this.commit(total, 'user');
    return total;
  }

  /**
   * Applies a recorded diff (undo: its reverse; redo: itself). Every `removed` record and every update's `from`
   * must equal the current record, and no `added` id may exist; the result must stay consistent (a layer left,
   * dense orders, strokes on existing layers). Otherwise throws a {@link DocumentError} and changes nothing.
   */
  applyDiff(diff: DocumentDiff, source: DiffSource): void {
    const where = `DrawingDocument.applyDiff(${source})`;
    for (const [id, record] of Object.entries(diff.removed)) this.expectCurrent(id, record, where, 'removed');
    for (const [id, [from]] of Object.entries(diff.updated)) this.expectCurrent(id, from, where, 'updated');
    for (const id of Object.keys(diff.added)) {
      if (this.records.has(id)) throw new DocumentError(`${where}: cannot add "${id}": it already exists`);
    }
    this.write(diff);
    const problem = this.integrityProblem(diff);
    if (problem) {
      this.write(reverseDiff(diff));
      throw new DocumentError(`${where}: ${problem}`);
    }
    this.commit(diff, source);
  }

  /**
   * Replaces the whole document with a (validated) snapshot, as one diff with source `load`, and returns it.
   * The active layer becomes the snapshot's, else stays if it still exists, else the top layer.
   */
  load(snapshot: DocumentSnapshot): DocumentDiff {
    validateSnapshot(snapshot, 'DrawingDocument.load');
    const diff = diffRecordSets(
      this.records.values(),
      snapshot.records.map((r) => Object.freeze(r)),
    );
    this.write(diff);
    if (snapshot.activeLayerId !== undefined) this.active = snapshot.activeLayerId;
    this.commit(diff, 'load');
    return diff;
  }

  /** Calls `listener` after every non-empty change; returns the unsubscribe function. */
  subscribe(listener: DocumentListener): () => void {
    this.listeners.add(listener);
    return () => {
      this.listeners.delete(listener);
    };
  }

  // ---- internals ----

  /** The diff of one op against the current state; throws on invalid input, changes nothing. */
  private diffFor(op: DocOp): DocumentDiff {
    if (typeof op !== 'object' || op === null)
      throw new DocumentError(`DrawingDocument.apply: an op must be an object (got ${describeValue(op)})`);
    const where = `DrawingDocument.apply(${op.type})`;
    const diff = emptyDiff();
    switch (op.type) {
      case 'addLayer': {
        checkLayerName(op.name, where);
        const id = op.id ?? this.createId('layer');
        this.checkNewId(id, 'layer', where);
        diff.added[id] = Object.freeze<LayerRecord>({
          typeName: 'layer',
          id,
          name: op.name,
          visible: true,
          order: this.layerCount,
        });
        return diff;
      }
      case 'renameLayer': {
        checkLayerName(op.name, where);
        const layer = this.getLayer(op.id);
        if (layer && layer.name !== op.name)
          diff.updated[layer.id] = [layer, Object.freeze({ ...layer, name: op.name })];
        return diff;
      }
      case 'setLayerVisible': {
        if (typeof op.visible !== 'boolean')
          throw new DocumentError(`${where}: visible must be true or false (got ${describeValue(op.visible)})`);
        const layer = this.getLayer(op.id);
        if (layer && layer.visible !== op.visible)
          diff.updated[layer.id] = [layer, Object.freeze({ ...layer, visible: op.visible })];
        return diff;
      }
      case 'removeLayer': {
        const layer = this.getLayer(op.id);
        if (!layer) return diff;
        if (this.layerCount === 1) throw new DocumentError(`${where}: cannot remove the last layer`);
        diff.removed[layer.id] = layer;
        for (const stroke of this.getStrokes(layer.id)) diff.removed[stroke.id] = stroke;
        for (const curve of this.getCurves(layer.id)) diff.removed[curve.id] = curve;
        for (const other of this.getLayers()) {
          if (other.order > layer.order)
            diff.updated[other.id] = [other, Object.freeze({ ...other, order: other.order - 1 })];
        }
        return diff;
      }
      case 'moveLayer': {
        if (!Number.isInteger(op.toIndex))
          throw new DocumentError(`${where}: toIndex must be an integer (got ${describeValue(op.toIndex)})`);
        const layer = this.getLayer(op.id);
        if (!layer) return diff;
        const stack = this.getLayers().filter((l) => l !== layer);
        stack.splice(Math.min(Math.max(op.toIndex, 0), stack.length), 0, layer);
        stack.forEach((l, order) => {
          if (l.order !== order) diff.updated[l.id] = [l, Object.freeze({ ...l, order })];
        });
        return diff;
      }
      case 'addStroke': {
        const s = op.stroke;
        if (typeof s !== 'object' || s === null)
          throw new DocumentError(`${where}: stroke must be an object (got ${describeValue(s)})`);
        const fields = {
          ...s,
          createdAt: s.createdAt ?? this.now(),
          erase: s.erase ?? false,
          visible: s.visible ?? true,
        };
        checkStroke(fields, where);
        this.checkLayerExists(s.layerId, where);
        const id = s.id ?? this.createId('stroke');
        this.checkNewId(id, 'stroke', where);
        diff.added[id] = Object.freeze<StrokeRecord>({
          typeName: 'stroke',
          id,
          layerId: s.layerId,
          color: Object.freeze([s.color[0], s.color[1], s.color[2]] as const),
          radius: s.radius,
          projection: s.projection,
          device: s.device,
          samples: s.samples.slice(),
          createdAt: fields.createdAt,
          erase: fields.erase,
          visible: fields.visible,
        });
        return diff;
      }
      case 'setStrokesVisible': {
        if (!Array.isArray(op.ids))
          throw new DocumentError(`${where}: ids must be an array (got ${describeValue(op.ids)})`);
        if (typeof op.visible !== 'boolean')
          throw new DocumentError(`${where}: visible must be true or false (got ${describeValue(op.visible)})`);
        for (const id of op.ids) {
          const stroke = this.getStroke(id);
          if (stroke && stroke.visible !== op.visible)
            diff.updated[id] = [stroke, Object.freeze({ ...stroke, visible: op.visible })];
        }
        return diff;
      }
      case 'addCurve': {
        const c = op.curve;
        if (typeof c !== 'object' || c === null)
          throw new DocumentError(`${where}: curve must be an object (got ${describeValue(c)})`);
        const id = c.id ?? this.createId('curve');
        this.checkNewId(id, 'curve', where);
        const record = freezeCurve({
          typeName: 'curve',
          id,
          layerId: c.layerId,
          color: c.color,
          width: c.width,
          visible: c.visible ?? true,
          closed: c.closed,
          smoothing: c.smoothing,
          follow: c.follow ?? null,
          spline: c.spline ?? null,
          keys: c.keys,
          points: c.points,
          keyIndex: c.keyIndex,
          sourceStrokeId: c.sourceStrokeId ?? null,
          createdAt: c.createdAt ?? this.now(),
        });
        checkCurve(record, where);
        this.checkLayerExists(record.layerId, where);
        diff.added[id] = record;
        return diff;
      }
      case 'updateCurve': {
        const curve = this.getCurve(op.id);
        if (!curve) return diff;
        if (typeof op.changes !== 'object' || op.changes === null)
          throw new DocumentError(`${where}: changes must be an object (got ${describeValue(op.changes)})`);
        const { keys, points, keyIndex } = op.changes;
        if ((keys !== undefined || points !== undefined || keyIndex !== undefined) && !(keys && points && keyIndex))
          throw new DocumentError(`${where}: keys, points and keyIndex change together`);
        const next = freezeCurve({ ...curve, ...op.changes, typeName: 'curve', id: curve.id });
        checkCurve(next, where);
        this.checkLayerExists(next.layerId, where);
        if (!recordsEqual(curve, next)) diff.updated[curve.id] = [curve, next];
        return diff;
      }
      case 'removeCurves': {
        if (!Array.isArray(op.ids))
          throw new DocumentError(`${where}: ids must be an array (got ${describeValue(op.ids)})`);
        for (const id of op.ids) {
          const curve = this.getCurve(id);
          if (curve) diff.removed[id] = curve;
        }
        return diff;
      }
      case 'removeStrokes': {
        if (!Array.isArray(op.ids))
          throw new DocumentError(`${where}: ids must be an array (got ${describeValue(op.ids)})`);
        for (const id of op.ids) {
          const stroke = this.getStroke(id);
          if (stroke) diff.removed[id] = stroke;
        }
        return diff;
      }
      case 'clearLayer': {
        for (const stroke of this.getStrokes(op.layerId)) diff.removed[stroke.id] = stroke;
        return diff;
      }
      default:
        throw new DocumentError(
          `DrawingDocument.apply: unknown op type ${describeValue((op as { type?: unknown }).type)}`,
        );
    }
  }

  private checkLayerExists(layerId: LayerId, where: string): void {
    if (!this.getLayer(layerId))
      throw new DocumentError(`${where}: layerId names no layer of this document (got ${describeValue(layerId)})`);
  }

  private checkNewId(id: unknown, kind: IdKind, where: string): void {
    if (!isIdOfKind(id, kind))
      throw new DocumentError(`${where}: id must be a ${kind} id ("${kind}:…") (got ${describeValue(id)})`);
    if (this.records.has(id)) throw new DocumentError(`${where}: id ${describeValue(id)} is already in use`);
  }

  private expectCurrent(id: string, expected: DocRecord, where: string, what: string): void {
    const current = this.records.get(id);
    if (current === undefined) throw new DocumentError(`${where}: "${id}" is ${what} by the diff but does not exist`);
    if (!recordsEqual(current, expected))
      throw new DocumentError(`${where}: "${id}" differs from the diff's starting state`);
  }

  /** Why the state after `diff` is inconsistent, or undefined. Checks only what the diff could have broken. */
  private integrityProblem(diff: DocumentDiff): string | undefined {
    const layers = this.getLayers();
    if (layers.length === 0) return 'it would remove every layer';
    if (layers.some((l, i) => l.order !== i)) return 'layer orders would not be 0..n−1';
    const touched = [...Object.values(diff.added), ...Object.values(diff.updated).map(([, to]) => to)];
    const removedLayer = Object.values(diff.removed).some((r) => r.typeName === 'layer');
    for (const record of removedLayer ? [...this.getStrokes(), ...this.getCurves()] : touched) {
      if (record.typeName !== 'layer' && !this.getLayer(record.layerId))
        return `${record.typeName} "${record.id}" would be on a missing layer`;
    }
    return undefined;
  }

  /** Writes a diff into the maps, unchecked. */
  private write(diff: DocumentDiff): void {
    for (const id of Object.keys(diff.removed)) this.records.delete(id);
    for (const [id, [, to]] of Object.entries(diff.updated)) this.records.set(id, to);
    for (const [id, record] of Object.entries(diff.added)) this.records.set(id, record);
    this.layerList = null;
    this.strokeList = null;
    this.curveList = null;
  }

  /** After a successful change: keeps the active layer valid, then notifies (all listeners run; the first error is rethrown). */
  private commit(diff: DocumentDiff, source: DiffSource): void {
    if (!this.getLayer(this.active)) {
      const was = diff.removed[this.active];
      const layers = this.getLayers();
      const below = source !== 'load' && was?.typeName === 'layer' ? layers[was.order - 1] : undefined;
      this.active = (below ?? (source === 'load' ? this.topLayer() : layers[0])).id;
    }
    if (isEmptyDiff(diff)) return;
    let failure: { error: unknown } | undefined;
    for (const listener of [...this.listeners]) {
      try {
        listener(diff, source);
      } catch (error) {
        failure ??= { error };
      }
    }
    if (failure) throw failure.error;
  }

  private topLayer(): LayerRecord {
    const layers = this.getLayers();
    return layers[layers.length - 1];
  }
}

/** A frozen curve record owning copies of its arrays (callers may reuse theirs). */
function freezeCurve(c: CurveRecord): CurveRecord {
  const copy = <T extends Float64Array | Int32Array>(a: T): T => (ArrayBuffer.isView(a) ? (a.slice() as T) : a);
  const color = Array.isArray(c.color) ? Object.freeze([c.color[0], c.color[1], c.color[2]] as const) : c.color;
  const follow =
    c.follow && typeof c.follow === 'object'
      ? Object.freeze({ measures: Object.freeze({ ...c.follow.measures }), corridor: c.follow.corridor })
      : c.follow;
  const spline = c.spline && typeof c.spline === 'object' ? Object.freeze({ ...c.spline }) : c.spline;
  return Object.freeze({
    ...c,
    color,
    follow,
    spline,
    keys: copy(c.keys),
    points: copy(c.points),
    keyIndex: copy(c.keyIndex),
  });
}
