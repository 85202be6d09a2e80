/**
 * The records of a drawing document and their validation. Records are plain, frozen objects: a change
 * replaces a record, never edits it, so that diffs can hold the before and after states by reference.
 * All coordinates are in model space: the model file's own coordinates and units.
 */
import { checkFollowSettings, type FollowSettings } from '../follow/followSettings';
import { CATMULL_ROM_KINDS, type CatmullRomKind, CURVE_SMOOTHINGS, type CurveSmoothing } from '../vectorize/options';
import { K, KEY_STRIDE } from '../vectorize/types';
import { type CurveId, type IdKind, isIdOfKind, type LayerId, type StrokeId } from './ids';
import { S, SAMPLE_STRIDE } from './samples';

/** A drawing layer. Strokes belong to exactly one layer. */
export interface LayerRecord {
  readonly typeName: 'layer';
  readonly id: LayerId;
  /** Display name; never empty or only spaces. */
  readonly name: string;
  /** Hidden layers keep their strokes; views just do not show them. */
  readonly visible: boolean;
  /** Display position, bottom (0) to top (layer count − 1). The document keeps these dense: 0..n−1, no gaps. */
  readonly order: number;
}

/** sRGB colour, each channel 0..1. */
export type Rgb = readonly [r: number, g: number, b: number];

/**
 * How the pointer path was put onto the surface: `spraycan` casts each pointer ray onto the surface
 * (the desktop mouse); `mimicry` projects a mid-air path onto the surface keeping its shape
 * (Arora et al., "Mimicry", CHI 2018).
 */
export type ProjectionMode = 'spraycan' | 'mimicry';
export const PROJECTION_MODES: readonly ProjectionMode[] = ['spraycan', 'mimicry'];

/** The device that drew the stroke (the same names as the input adapters' `device`). */
export type InputDevice = 'mouse' | 'pen' | 'touch' | 'xr-controller' | 'xr-hand';
export const INPUT_DEVICES: readonly InputDevice[] = ['mouse', 'pen', 'touch', 'xr-controller', 'xr-hand'];

/** A finished freehand stroke: its recorded input samples (geometry is derived from them). */
export interface StrokeRecord {
  readonly typeName: 'stroke';
  readonly id: StrokeId;
  readonly layerId: LayerId;
  readonly color: Rgb;
  /** Brush sphere radius, model units; finite and > 0. */
  readonly radius: number;
  readonly projection: ProjectionMode;
  readonly device: InputDevice;
  /**
   * The samples, compact (length = sample count × {@link SAMPLE_STRIDE}, at least one sample), laid out as
   * in `samples.ts` (field offsets `S`). Typed arrays cannot be frozen: never write into it.
   */
  readonly samples: Float64Array;
  /** When the stroke was made, ms since the Unix epoch. Strokes are listed in (createdAt, id) order. */
  readonly createdAt: number;
  /**
   * An eraser stroke: it removes the paint of the strokes before it on its layer where its brush touched
   * (paint is replayed in creation order), and paints nothing itself. Never vectorized.
   */
  readonly erase: boolean;
  /** Hidden strokes keep their samples but paint nothing (the bitmap of a vectorized stroke can be hidden). */
  readonly visible: boolean;
}

/**
 * A vector curve on the surface: editable key points and the dense on-surface polyline derived from them
 * (stored, because deriving it needs the surface, and every reader — views, export, metrics — wants it).
 * Whoever changes `keys` (vectorizing, Tapline, editing, the eraser) lays `points` and `keyIndex` again.
 */
export interface CurveRecord {
  readonly typeName: 'curve';
  readonly id: CurveId;
  readonly layerId: LayerId;
  /** sRGB, each channel 0..1. */
  readonly color: Rgb;
  /** Line width in CSS pixels (screen space, so the line stays crisp at any zoom and model scale). */
  readonly width: number;
  readonly visible: boolean;
  /** Closed curves end where they start; `keys` does not repeat the first key, `points` does. */
  readonly closed: boolean;
  /**
   * How `points` follow from `keys`: Catmull-Rom through them, Chaikin corner cutting, straight surface lines,
   * or `follow`: each span the least-cost path along the visible feature between its keys.
   */
  readonly smoothing: CurveSmoothing;
  /** The cost settings a `follow` curve's spans are followed with (kept when Follow is toggled off); else null. */
  readonly follow: FollowSettings | null;
  /**
   * The Catmull-Rom spline a `catmull-rom` curve's points were laid with, so that an edit re-lays its spans the
   * same way; null: the vectorizer's defaults (centripetal, one point per span). Kept when the smoothing changes.
   */
  readonly spline: CurveSpline | null;
  /** Key points, stride {@link KEY_STRIDE} (x y z, normal, mesh, face), at least one. */
  readonly keys: Float64Array;
  /** The on-surface polyline, xyz stride 3, at least one point. */
  readonly points: Float64Array;
  /** For each key, the index of its point in `points` (non-decreasing). */
  readonly keyIndex: Int32Array;
  /** The freehand stroke this curve was vectorized from, or null (drawn in vector mode, or a piece left by the eraser). */
  readonly sourceStrokeId: StrokeId | null;
  /** ms since the Unix epoch. */
  readonly createdAt: number;
}

/** A curve's own Catmull-Rom settings (live tuning sets them; see {@link CurveRecord.spline}). */
export interface CurveSpline {
  readonly catmullRomKind: CatmullRomKind;
  /** Points inserted per span between two keys, 0..{@link MAX_SAMPLES_PER_SPAN}. */
  readonly samplesPerSpan: number;
}

/** The most points per span a curve may ask for (denser than any screen shows it). */
export const MAX_SAMPLES_PER_SPAN = 16;

/** Every record type. A new type joins this union and gets a case in each `switch` on `typeName`. */
export type DocRecord = LayerRecord | StrokeRecord | CurveRecord;
export type DocTypeName = DocRecord['typeName'];
export const DOC_TYPE_NAMES: readonly DocTypeName[] = ['layer', 'stroke', 'curve'];

/** Limits of a curve's screen-space line width, CSS pixels. */
export const CURVE_WIDTH_RANGE = { min: 0.5, max: 64 } as const;

/** The whole document as plain data: layers bottom to top, then strokes in creation order. */
export interface DocumentSnapshot {
  readonly records: readonly DocRecord[];
  /** The layer new strokes go to. Selection-like state: saved with a session, never in a diff. */
  readonly activeLayerId?: LayerId;
}

/** Refused input: an invalid op, an inconsistent diff, or a malformed saved document. The message names the field. */
export class DocumentError extends Error {
  override name = 'DocumentError';
}

/** Creation order of strokes: `createdAt`, then id (ids of one session sort in creation order). */
export function compareStrokes(
  a: { readonly createdAt: number; readonly id: string },
  b: { readonly createdAt: number; readonly id: string },
): number {
  return a.createdAt - b.createdAt || (a.id < b.id ? -1 : a.id > b.id ? 1 : 0);
}

/** Field-by-field equality of two records (samples element-wise, NaN equal to NaN). */
export function recordsEqual(a: DocRecord, b: DocRecord): boolean {
  return a === b || valuesEqual(a, b);
}

function valuesEqual(a: unknown, b: unknown): boolean {
  if (Object.is(a, b)) return true;
  if (typeof a !== 'object' || typeof b !== 'object' || a === null || b === null) return false;
  if (ArrayBuffer.isView(a) || ArrayBuffer.isView(b)) {
    if (!ArrayBuffer.isView(a) || !ArrayBuffer.isView(b) || a.constructor !== b.constructor) return false;
    const x = a as Float64Array;
    const y = b as Float64Array;
    if (x.length !== y.length) return false;
    for (let i = 0; i < x.length; i++) if (!Object.is(x[i], y[i])) return false;
    return true;
  }
  if (Array.isArray(a) !== Array.isArray(b)) return false;
  const keysA = Object.keys(a);
  if (keysA.length !== Object.keys(b).length) return false;
  const ra = a as Record<string, unknown>;
  const rb = b as Record<string, unknown>;
  return keysA.every((k) => Object.hasOwn(rb, k) && valuesEqual(ra[k], rb[k]));
}

/** Every field of T, of unknown type: what validation receives from callers it cannot trust. */
export type Untrusted<T> = { readonly [K in keyof T]?: unknown };

/** The names of the sample fields by offset, for messages. */
const SAMPLE_FIELD_NAMES: string[] = [];
for (const [name, offset] of Object.entries(S)) SAMPLE_FIELD_NAMES[offset] = name;

/** A short, readable rendering of an offending value for error messages. */
export function describeValue(value: unknown): string {
  if (value === undefined) return 'nothing';
  if (typeof value === 'number' || typeof value === 'boolean' || value === null) return String(value);
  if (typeof value === 'string') return JSON.stringify(value.length > 40 ? `${value.slice(0, 40)}…` : value);
  if (ArrayBuffer.isView(value)) return `${value.constructor.name}(${(value as Float64Array).length})`;
  if (Array.isArray(value)) return `an array of ${value.length}`;
  return typeof value === 'object' ? 'an object' : typeof value;
}

function fail(where: string, field: string, problem: string, value: unknown): never {
  throw new DocumentError(`${where}: ${field} ${problem} (got ${describeValue(value)})`);
}

/** Throws unless `name` is a usable layer name. */
export function checkLayerName(name: unknown, where: string): asserts name is string {
  if (typeof name !== 'string' || name.trim() === '') fail(where, 'name', 'must be a non-empty string', name);
}

/** Throws a {@link DocumentError} naming the first invalid field of a layer's fields (not `order`). */
export function checkLayer(layer: Untrusted<LayerRecord>, where: string): void {
  if (!isIdOfKind(layer.id, 'layer')) fail(where, 'id', 'must be a layer id ("layer:…")', layer.id);
  checkLayerName(layer.name, where);
  if (typeof layer.visible !== 'boolean') fail(where, 'visible', 'must be true or false', layer.visible);
}

/**
 * Throws a {@link DocumentError} naming the first invalid field of a stroke's fields (not `id`, and not
 * whether its layer exists): colour channels in 0..1, radius finite and > 0, a known projection and device,
 * finite createdAt, and compact samples whose fields are all finite, except `u`/`v`, which may be NaN (no UV).
 */
export function checkStroke(stroke: Untrusted<StrokeRecord>, where: string): void {
  const { layerId, color, radius, projection, device, samples, createdAt } = stroke;
  if (!isIdOfKind(layerId, 'layer')) fail(where, 'layerId', 'must be a layer id ("layer:…")', layerId);
  checkColor(color, where);
  checkFlag(stroke.erase, 'erase', where);
  checkFlag(stroke.visible, 'visible', where);
  if (typeof radius !== 'number' || !Number.isFinite(radius) || radius <= 0) {
    fail(where, 'radius', 'must be a finite number > 0 (model units)', radius);
  }
  if (!PROJECTION_MODES.includes(projection as ProjectionMode)) {
    fail(where, 'projection', `must be one of ${PROJECTION_MODES.join(', ')}`, projection);
  }
  if (!INPUT_DEVICES.includes(device as InputDevice))
    fail(where, 'device', `must be one of ${INPUT_DEVICES.join(', ')}`, device);
  checkCreatedAt(createdAt, where);
  if (!(samples instanceof Float64Array)) fail(where, 'samples', 'must be a Float64Array', samples);
  if (samples.length === 0) fail(where, 'samples', 'must hold at least one sample', samples);
  if (samples.length % SAMPLE_STRIDE !== 0) {
    fail(where, 'samples', `length must be a multiple of SAMPLE_STRIDE (${SAMPLE_STRIDE})`, samples.length);
  }
  for (let base = 0; base < samples.length; base += SAMPLE_STRIDE) {
    for (let f = 0; f < SAMPLE_STRIDE; f++) {
      const v = samples[base + f];
      const ok = f === S.u || f === S.v ? !(v === Infinity || v === -Infinity) : Number.isFinite(v);
      if (!ok) {
        const may = f === S.u || f === S.v ? 'must be finite or NaN' : 'must be finite';
        fail(where, `samples[${base / SAMPLE_STRIDE}].${SAMPLE_FIELD_NAMES[f]}`, may, v);
      }
    }
  }
}

function checkColor(color: unknown, where: string): void {
  if (!Array.isArray(color) || color.length !== 3) fail(where, 'color', 'must be [r, g, b]', color);
  color.forEach((c: unknown, i) => {
    if (typeof c !== 'number' || !(c >= 0 && c <= 1)) fail(where, `color[${i}]`, 'must be a number in 0..1', c);
  });
}

function checkFlag(value: unknown, field: string, where: string): void {
  if (typeof value !== 'boolean') fail(where, field, 'must be true or false', value);
}

function checkCreatedAt(createdAt: unknown, where: string): void {
  if (typeof createdAt !== 'number' || !Number.isFinite(createdAt))
    fail(where, 'createdAt', 'must be a finite number (ms)', createdAt);
}

/** Throws unless `width` is a usable curve line width (CSS pixels). */
export function checkCurveWidth(width: unknown, where: string): void {
  if (typeof width !== 'number' || !(width >= CURVE_WIDTH_RANGE.min && width <= CURVE_WIDTH_RANGE.max))
    fail(where, 'width', `must be a number in ${CURVE_WIDTH_RANGE.min}..${CURVE_WIDTH_RANGE.max} (CSS pixels)`, width);
}

/**
 * Throws a {@link DocumentError} naming the first invalid field of a curve's fields (not `id`, and not whether
 * its layer or source stroke exist): colour, width, flags, a known smoothing, finite keys (stride
 * {@link KEY_STRIDE}, at least one; mesh and face integers), finite points (xyz, at least one), one
 * non-decreasing in-range `keyIndex` per key, and a closed curve with at least three keys.
 */
export function checkCurve(curve: Untrusted<CurveRecord>, where: string): void {
  const { layerId, keys, points, keyIndex, sourceStrokeId } = curve;
  if (!isIdOfKind(layerId, 'layer')) fail(where, 'layerId', 'must be a layer id ("layer:…")', layerId);
  checkColor(curve.color, where);
  checkCurveWidth(curve.width, where);
  checkFlag(curve.visible, 'visible', where);
  checkFlag(curve.closed, 'closed', where);
  if (!CURVE_SMOOTHINGS.includes(curve.smoothing as CurveSmoothing))
    fail(where, 'smoothing', `must be one of ${CURVE_SMOOTHINGS.join(', ')}`, curve.smoothing);
  if (curve.follow !== null) {
    try {
      checkFollowSettings(curve.follow, 'follow');
    } catch (error) {
      fail(where, 'follow', `must be null or follow settings (${(error as Error).message})`, curve.follow);
    }
  } else if (curve.smoothing === 'follow') fail(where, 'follow', 'a follow curve needs its settings', curve.follow);
  checkSpline(curve.spline, where);
  if (sourceStrokeId !== null && !isIdOfKind(sourceStrokeId, 'stroke'))
    fail(where, 'sourceStrokeId', 'must be a stroke id ("stroke:…") or null', sourceStrokeId);
  checkCreatedAt(curve.createdAt, where);
  if (!(keys instanceof Float64Array) || keys.length === 0 || keys.length % KEY_STRIDE !== 0)
    fail(where, 'keys', `must be a non-empty Float64Array of whole keys (stride ${KEY_STRIDE})`, keys);
  for (let i = 0; i < keys.length; i++) {
    const v = keys[i];
    const f = i % KEY_STRIDE;
    const integral = f === K.mesh || f === K.face;
    if (!Number.isFinite(v) || (integral && !Number.isInteger(v)))
      fail(where, `keys[${(i - f) / KEY_STRIDE}]`, integral ? 'mesh/face must be integers' : 'must be finite', v);
  }
  if (!(points instanceof Float64Array) || points.length === 0 || points.length % 3 !== 0)
    fail(where, 'points', 'must be a non-empty Float64Array of xyz triples', points);
  for (let i = 0; i < points.length; i++)
    if (!Number.isFinite(points[i])) fail(where, `points[${Math.floor(i / 3)}]`, 'must be finite', points[i]);
  const keyCount = keys.length / KEY_STRIDE;
  if (!(keyIndex instanceof Int32Array) || keyIndex.length !== keyCount)
    fail(where, 'keyIndex', `must be an Int32Array with one entry per key (${keyCount})`, keyIndex);
  for (let k = 0; k < keyCount; k++) {
    const at = keyIndex[k];
    if (at < (k > 0 ? keyIndex[k - 1] : 0) || at >= points.length / 3)
      fail(where, `keyIndex[${k}]`, 'must be non-decreasing and index a point', at);
  }
  if (curve.closed && keyCount < 3) fail(where, 'closed', 'needs at least three keys', keyCount);
}

/**
 * Frozen snapshots (their record list and records frozen too) that passed {@link validateSnapshot}: they cannot
 * have changed since, so a second check (a restored drawing checked slice by slice, then loaded) is skipped.
 */
const validSnapshots = new WeakSet<DocumentSnapshot>();

/**
 * The field checks {@link validateSnapshot} makes of one record (stroke samples, curve geometry: the costly
 * part of a big document), so that a caller can make them a slice at a time and then call `validateSnapshot`
 * with `fieldsChecked`. Record types are checked there.
 */
export function checkRecordFields(record: Untrusted<DocRecord>, at: string): void {
  if (record.typeName === 'stroke') checkStroke(record as Untrusted<StrokeRecord>, at);
  else if (record.typeName === 'curve') checkCurve(record as Untrusted<CurveRecord>, at);
}

/**
 * Throws a {@link DocumentError} unless the snapshot is a whole, consistent document: known record types,
 * valid fields, unique ids of the right kind, at least one layer, layer orders exactly 0..n−1, every stroke
 * on an existing layer, and `activeLayerId` (if any) naming a layer. Record `i` is named `records[i]`.
 * `fieldsChecked`: the caller made {@link checkRecordFields} of every stroke and curve already.
 */
export function validateSnapshot(snapshot: DocumentSnapshot, where: string, fieldsChecked = false): void {
  if (validSnapshots.has(snapshot)) return;
  if (typeof snapshot !== 'object' || snapshot === null) fail(where, 'document', 'must be an object', snapshot);
  const records: unknown = snapshot.records;
  if (!Array.isArray(records)) fail(where, 'records', 'must be an array', records);
  const kinds = new Map<string, IdKind>();
  const orders: number[] = [];
  records.forEach((record: Untrusted<DocRecord> | null, i) => {
    const at = `${where}: records[${i}]`;
    if (typeof record !== 'object' || record === null) throw new DocumentError(`${at} must be an object`);
    const typeName = record.typeName as DocTypeName;
    if (!DOC_TYPE_NAMES.includes(typeName))
      fail(at, 'typeName', `must be one of ${DOC_TYPE_NAMES.join(', ')}`, typeName);
    if (!isIdOfKind(record.id, typeName)) fail(at, 'id', `must be a ${typeName} id ("${typeName}:…")`, record.id);
    if (kinds.has(record.id)) fail(at, 'id', 'is used by an earlier record', record.id);
    kinds.set(record.id, typeName);
    switch (typeName) {
      case 'layer': {
        const layer = record as Untrusted<LayerRecord>;
        checkLayer(layer, at);
        if (typeof layer.order !== 'number' || !Number.isInteger(layer.order))
          fail(at, 'order', 'must be an integer', layer.order);
        orders.push(layer.order);
        break;
      }
      case 'stroke':
        if (!fieldsChecked) checkStroke(record as Untrusted<StrokeRecord>, at);
        break;
      case 'curve':
        if (!fieldsChecked) checkCurve(record as Untrusted<CurveRecord>, at);
        break;
    }
  });
  if (orders.length === 0) throw new DocumentError(`${where}: a document needs at least one layer`);
  const sorted = [...orders].sort((a, b) => a - b);
  if (sorted.some((order, i) => order !== i)) {
    throw new DocumentError(
      `${where}: layer orders must be 0..${orders.length - 1} with no gaps or repeats (got ${sorted.join(', ')})`,
    );
  }
  records.forEach((record: DocRecord, i) => {
    if (record.typeName !== 'layer' && kinds.get(record.layerId) !== 'layer') {
      fail(`${where}: records[${i}]`, 'layerId', 'names no layer of this document', record.layerId);
    }
  });
  const active = snapshot.activeLayerId;
  if (active !== undefined && kinds.get(active) !== 'layer')
    fail(where, 'activeLayerId', 'names no layer of this document', active);
  if (Object.isFrozen(snapshot) && Object.isFrozen(records) && records.every((r) => Object.isFrozen(r)))
    validSnapshots.add(snapshot);
}

/** A curve's `spline`: null, or a known Catmull-Rom kind and a whole number of points per span. */
function checkSpline(spline: unknown, where: string): void {
  if (spline === null) return;
  const ok =
    typeof spline === 'object' &&
    CATMULL_ROM_KINDS.includes((spline as CurveSpline).catmullRomKind) &&
    Number.isInteger((spline as CurveSpline).samplesPerSpan) &&
    (spline as CurveSpline).samplesPerSpan >= 0 &&
    (spline as CurveSpline).samplesPerSpan <= MAX_SAMPLES_PER_SPAN;
  if (!ok)
    fail(
      where,
      'spline',
      `must be null or {catmullRomKind: ${CATMULL_ROM_KINDS.join(' | ')}, samplesPerSpan: 0..${MAX_SAMPLES_PER_SPAN}}`,
      spline,
    );
}
