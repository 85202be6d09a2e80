/**
 * Document records as values of a shared Yjs document (live collaboration, issue 16).
 *
 * Every record is ONE plain value in the `records` Y.Map, keyed by its id and replaced whole on every change, so
 * that two people changing one record at once resolve last-writer-wins, identically on every client (Yjs orders
 * concurrent writes of a key by client id). Sample, key and point arrays travel as `Uint8Array`s of their
 * little-endian float64 bytes (int32 for `keyIndex`): lib0 writes those as binary, not as lists of numbers, and the
 * bytes round-trip bit for bit (NaN UVs included).
 *
 * Values that come from the room are untrusted: {@link decodeRecordValue} reads only the fields a record has,
 * checks them with the document's own validation and returns a reason instead of throwing.
 */
import type * as Y from 'yjs';
import { isIdOfKind } from '../document/ids';
import {
  type CurveRecord,
  checkLayer,
  checkRecordFields,
  DOC_TYPE_NAMES,
  type DocRecord,
  type DocTypeName,
  describeValue,
  type StrokeRecord,
} from '../document/records';
import { decodeStoredRecords, SCHEMA_VERSION } from '../document/serialize';

/** A record as the shared map holds it: its fields, with typed arrays as their bytes. */
export type RecordValue = Readonly<Record<string, unknown>>;

/** The name of the shared map of records in the room's Y.Doc. */
export const RECORDS_MAP = 'records';

/** The room's map of records, keyed by record id. */
export function recordsMap(ydoc: Y.Doc): Y.Map<RecordValue> {
  return ydoc.getMap<RecordValue>(RECORDS_MAP);
}

export type DecodedRecord =
  | { readonly ok: true; readonly record: DocRecord }
  | { readonly ok: false; readonly reason: string };

const LITTLE_ENDIAN = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;

/** The record as a shared value (a plain object Yjs stores as is). */
export function encodeRecordValue(record: DocRecord): RecordValue {
  switch (record.typeName) {
    case 'layer':
      return { ...record };
    case 'stroke':
      return { ...record, color: [...record.color], samples: bytesOf(record.samples) };
    case 'curve':
      return {
        ...record,
        color: [...record.color],
        keys: bytesOf(record.keys),
        points: bytesOf(record.points),
        keyIndex: bytesOf(record.keyIndex),
      };
  }
}

/**
 * The record that a shared value under `key` stands for, validated as a document would validate it, or the reason
 * it is refused (not an object, unknown typeName, an id that is not `key`, arrays that are not whole binary values,
 * any field the record checks refuse). Never throws. The record owns fresh, aligned copies of its arrays.
 */
export function decodeRecordValue(key: string, value: unknown): DecodedRecord {
  const at = `record ${describeValue(key)}`;
  try {
    if (typeof value !== 'object' || value === null || Array.isArray(value) || ArrayBuffer.isView(value))
      return refuse(`${at}: must be an object (got ${describeValue(value)})`);
    // Own fields only: lib0 decodes a "__proto__" key into the object's prototype.
    const own = (field: string): unknown => (Object.hasOwn(value, field) ? (value as RecordValue)[field] : undefined);
    const typeName = own('typeName') as DocTypeName;
    if (!DOC_TYPE_NAMES.includes(typeName))
      return refuse(`${at}: typeName must be one of ${DOC_TYPE_NAMES.join(', ')} (got ${describeValue(typeName)})`);
    if (own('id') !== key)
      return refuse(`${at}: id must be the key it is stored under (got ${describeValue(own('id'))})`);
    if (!isIdOfKind(key, typeName)) return refuse(`${at}: the id of a ${typeName} must read "${typeName}:…"`);
    const fields: Record<string, unknown> = {};
    for (const field of FIELDS[typeName]) fields[field] = own(field);
    for (const field of FLOAT_FIELDS[typeName]) {
      const values = float64sOf(fields[field]);
      if (!values)
        return refuse(
          `${at}: ${field} must be the bytes of whole float64 values (got ${describeValue(fields[field])})`,
        );
      fields[field] = values;
    }
    if (typeName === 'curve') {
      const keyIndex = int32sOf(fields.keyIndex);
      if (!keyIndex)
        return refuse(
          `${at}: keyIndex must be the bytes of whole int32 values (got ${describeValue(fields.keyIndex)})`,
        );
      fields.keyIndex = keyIndex;
    }
    // The autosave's decoding (typed arrays stay typed): it picks the fields and freezes them; then the checks.
    const [record] = decodeStoredRecords([fields], SCHEMA_VERSION, at, 0);
    if (record.typeName === 'layer') {
      checkLayer(record, at);
      if (!Number.isInteger(record.order))
        return refuse(`${at}: order must be an integer (got ${describeValue(record.order)})`);
    } else checkRecordFields(record, at);
    return { ok: true, record };
  } catch (error) {
    return refuse(error instanceof Error ? error.message : `${at}: ${String(error)}`);
  }
}

function refuse(reason: string): DecodedRecord {
  return { ok: false, reason };
}

/** The fields of each record type, in the order records list them. */
const FIELDS: Readonly<Record<DocTypeName, readonly string[]>> = {
  layer: ['typeName', 'id', 'name', 'visible', 'order'],
  stroke: Object.keys({
    typeName: 0,
    id: 0,
    layerId: 0,
    color: 0,
    radius: 0,
    projection: 0,
    device: 0,
    samples: 0,
    createdAt: 0,
    erase: 0,
    visible: 0,
  } satisfies Record<keyof StrokeRecord, 0>),
  curve: Object.keys({
    typeName: 0,
    id: 0,
    layerId: 0,
    color: 0,
    width: 0,
    visible: 0,
    closed: 0,
    smoothing: 0,
    follow: 0,
    spline: 0,
    keys: 0,
    points: 0,
    keyIndex: 0,
    sourceStrokeId: 0,
    createdAt: 0,
  } satisfies Record<keyof CurveRecord, 0>),
};

const FLOAT_FIELDS: Readonly<Record<DocTypeName, readonly string[]>> = {
  layer: [],
  stroke: ['samples'],
  curve: ['keys', 'points'],
};

/**
 * The little-endian bytes of `values`. On little-endian platforms (every one the app runs on) a view, not a copy:
 * records' arrays are never written to.
 */
function bytesOf(values: Float64Array | Int32Array): Uint8Array {
  if (LITTLE_ENDIAN) return new Uint8Array(values.buffer, values.byteOffset, values.byteLength);
  const bytes = new Uint8Array(values.byteLength);
  const view = new DataView(bytes.buffer);
  const float = values instanceof Float64Array;
  for (let i = 0; i < values.length; i++) {
    if (float) view.setFloat64(i * 8, values[i], true);
    else view.setInt32(i * 4, values[i], true);
  }
  return bytes;
}

/** A fresh Float64Array of the little-endian bytes, or undefined if `bytes` is not binary of whole values. */
function float64sOf(bytes: unknown): Float64Array | undefined {
  if (!(bytes instanceof Uint8Array) || bytes.byteLength % 8 !== 0) return undefined;
  const values = new Float64Array(bytes.byteLength / 8);
  // A copy in any case: lib0 hands out views into the update, at any alignment.
  if (LITTLE_ENDIAN) new Uint8Array(values.buffer).set(bytes);
  else {
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    for (let i = 0; i < values.length; i++) values[i] = view.getFloat64(i * 8, true);
  }
  return values;
}

function int32sOf(bytes: unknown): Int32Array | undefined {
  if (!(bytes instanceof Uint8Array) || bytes.byteLength % 4 !== 0) return undefined;
  const values = new Int32Array(bytes.byteLength / 4);
  if (LITTLE_ENDIAN) new Uint8Array(values.buffer).set(bytes);
  else {
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    for (let i = 0; i < values.length; i++) values[i] = view.getInt32(i * 4, true);
  }
  return values;
}
