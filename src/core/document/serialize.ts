/**
 * Saving and loading documents as JSON.
 *
 * Samples are stored as base64 of their float64 bytes (little-endian), not as arrays of numbers: JSON has no
 * NaN (a sample's `u`/`v` is NaN on meshes without UVs, and `JSON.stringify` would write `null`), decimal text
 * would be ~70 % larger, and bytes round-trip bit for bit. The rest stays readable JSON.
 *
 * ```json
 * { "format": "draw2vector-document", "schemaVersion": 1, "activeLayerId": "layer:…",
 *   "records": [ { "typeName": "layer", "id": "layer:…", "name": "Layer 1", "visible": true, "order": 0 },
 *                { "typeName": "stroke", "id": "stroke:…", "layerId": "layer:…", "color": [1, 0, 0], "radius": 0.01,
 *                  "projection": "spraycan", "device": "mouse", "createdAt": 1765000000000, "samples": "AAAA…" } ] }
 * ```
 */
import { base64ToFloat64, float64ToBase64 } from './base64';
import type { DrawingDocument } from './DrawingDocument';
import {
  type CurveRecord,
  type DocRecord,
  type DocTypeName,
  DocumentError,
  type DocumentSnapshot,
  describeValue,
  type LayerRecord,
  type StrokeRecord,
  validateSnapshot,
} from './records';

/** The value of the `format` field of every saved document. */
export const DOCUMENT_FORMAT = 'draw2vector-document';

/**
 * The version of the saved layout (record fields, sample layout `SAMPLE_STRIDE`/`S`). Bump it when either
 * changes, and add a named migration from the previous version to {@link MIGRATIONS}.
 */
export const SCHEMA_VERSION = 4;

type Json = Record<string, unknown>;

/** `MIGRATIONS[i]` upgrades a parsed file from schemaVersion i + 1 to i + 2. */
const MIGRATIONS: readonly { readonly name: string; readonly up: (file: Json) => Json }[] = [
  {
    // Version 2 added eraser strokes, hidden strokes and curves: every version-1 stroke paints and shows.
    name: 'strokes gain erase = false and visible = true',
    up: (file) => ({
      ...file,
      records: Array.isArray(file.records)
        ? file.records.map((r: unknown) =>
            typeof r === 'object' && r !== null && (r as Json).typeName === 'stroke'
              ? { erase: false, visible: true, ...(r as Json) }
              : r,
          )
        : file.records,
    }),
  },
  {
    // Version 3 added feature-following curves (smoothing `follow` and its cost settings): none before.
    name: 'curves gain follow = null',
    up: (file) => ({
      ...file,
      records: Array.isArray(file.records)
        ? file.records.map((r: unknown) =>
            typeof r === 'object' && r !== null && (r as Json).typeName === 'curve'
              ? { follow: null, ...(r as Json) }
              : r,
          )
        : file.records,
    }),
  },
  {
    // Version 4 keeps a curve's own Catmull-Rom settings (live tuning): before, every curve had the defaults.
    name: 'curves gain spline = null',
    up: (file) => ({
      ...file,
      records: Array.isArray(file.records)
        ? file.records.map((r: unknown) =>
            typeof r === 'object' && r !== null && (r as Json).typeName === 'curve'
              ? { spline: null, ...(r as Json) }
              : r,
          )
        : file.records,
    }),
  },
];

/** The JSON text of the document (records in snapshot order, samples in base64). */
export function serializeDocument(doc: DrawingDocument | DocumentSnapshot): string {
  return JSON.stringify(encodeDocument(doc));
}

/** The document as a JSON-ready object (what {@link serializeDocument} stringifies; session files embed it). */
export function encodeDocument(doc: DrawingDocument | DocumentSnapshot): Json {
  const snapshot = 'getSnapshot' in doc ? doc.getSnapshot() : doc;
  return {
    format: DOCUMENT_FORMAT,
    schemaVersion: SCHEMA_VERSION,
    activeLayerId: snapshot.activeLayerId,
    records: snapshot.records.map(encodeRecord),
  };
}

/**
 * Reads a saved document, validating everything (see `validateSnapshot`), and returns its snapshot for
 * `new DrawingDocument({ snapshot })` or `doc.load(snapshot)`. Throws a {@link DocumentError} whose message
 * names the problem and its place (`records[3].radius`); never returns a partial document.
 */
export function parseDocument(text: string): DocumentSnapshot {
  const where = 'parseDocument';
  let file: unknown;
  try {
    file = JSON.parse(text);
  } catch (error) {
    throw new DocumentError(`${where}: not valid JSON (${(error as Error).message})`);
  }
  return decodeDocument(file, where);
}

/** {@link parseDocument} of an already parsed JSON value; `where` starts every message (e.g. "site.d2v.json: document"). */
export function decodeDocument(file: unknown, where: string): DocumentSnapshot {
  if (typeof file !== 'object' || file === null || Array.isArray(file)) {
    throw new DocumentError(`${where}: expected a JSON object (got ${describeValue(file)})`);
  }
  let json = file as Json;
  if (json.format !== DOCUMENT_FORMAT) {
    throw new DocumentError(
      `${where}: format must be "${DOCUMENT_FORMAT}" (got ${describeValue(json.format)}): not a Draw2Vector document`,
    );
  }
  const version = json.schemaVersion;
  if (typeof version !== 'number' || !Number.isInteger(version) || version < 1) {
    throw new DocumentError(`${where}: schemaVersion must be a positive integer (got ${describeValue(version)})`);
  }
  if (version > SCHEMA_VERSION) {
    throw new DocumentError(
      `${where}: schemaVersion ${version} was written by a newer Draw2Vector; this version reads up to ${SCHEMA_VERSION}`,
    );
  }
  for (let v = version; v < SCHEMA_VERSION; v++) json = MIGRATIONS[v - 1].up(json);
  if (!Array.isArray(json.records))
    throw new DocumentError(`${where}: records must be an array (got ${describeValue(json.records)})`);
  const records = json.records.map((record: unknown, i) => decodeRecord(record, `${where}: records[${i}]`));
  const activeLayerId = json.activeLayerId;
  if (activeLayerId !== undefined && typeof activeLayerId !== 'string') {
    throw new DocumentError(`${where}: activeLayerId must be a string (got ${describeValue(activeLayerId)})`);
  }
  const snapshot = { records, activeLayerId } as DocumentSnapshot;
  validateSnapshot(snapshot, where);
  return snapshot;
}

/** One record as JSON (samples, keys and points in base64): a session file's and the autosave's unit of storage. */
export function encodeRecord(record: DocRecord): Json {
  switch (record.typeName) {
    case 'layer':
      return { ...record };
    case 'stroke':
      return { ...record, color: [...record.color], samples: float64ToBase64(record.samples) };
    case 'curve':
      return {
        ...record,
        color: [...record.color],
        keys: float64ToBase64(record.keys),
        points: float64ToBase64(record.points),
        keyIndex: [...record.keyIndex],
      };
  }
}

/**
 * One record as the autosave stores it in IndexedDB: like {@link encodeRecord}, but sample, key and point arrays
 * stay typed arrays (IndexedDB's structured clone copies their bytes; base64 of a million samples takes seconds).
 * {@link decodeStoredRecords} reads both this and the base64 form of older autosaves.
 */
export function encodeStoredRecord(record: DocRecord): Json {
  return record.typeName === 'layer' ? { ...record } : { ...record, color: [...record.color] };
}

/**
 * Decodes a slice of stored records written in `schemaVersion` (migrated record by record, as
 * {@link decodeDocument} does); `first` is the slice's index in the document, for messages. The caller checks the
 * assembled document with `validateSnapshot`. Lets a big document be decoded a slice per task.
 */
export function decodeStoredRecords(
  records: readonly unknown[],
  schemaVersion: unknown,
  where: string,
  first: number,
): DocRecord[] {
  const version = schemaVersion;
  if (typeof version !== 'number' || !Number.isInteger(version) || version < 1)
    throw new DocumentError(`${where}: schemaVersion must be a positive integer (got ${describeValue(version)})`);
  if (version > SCHEMA_VERSION)
    throw new DocumentError(
      `${where}: schemaVersion ${version} was written by a newer Draw2Vector; this version reads up to ${SCHEMA_VERSION}`,
    );
  let json: Json = { records };
  for (let v = version; v < SCHEMA_VERSION; v++) json = MIGRATIONS[v - 1].up(json);
  return (json.records as unknown[]).map((record, i) => decodeRecord(record, `${where}: records[${first + i}]`));
}

/** A saved curve's follow settings, frozen (checkCurve validates them); anything else as it is, for the check to name. */
function followOf(value: unknown): unknown {
  if (typeof value !== 'object' || value === null || Array.isArray(value)) return value;
  const { measures, corridor } = value as Json;
  const frozenMeasures =
    typeof measures === 'object' && measures !== null ? Object.freeze({ ...(measures as Json) }) : measures;
  return Object.freeze({ measures: frozenMeasures, corridor });
}

/** A saved object, frozen (the record check validates it); anything else as it is, for the check to name. */
function frozenObject(value: unknown): unknown {
  return typeof value === 'object' && value !== null && !Array.isArray(value) ? Object.freeze({ ...value }) : value;
}

function decodeFloats(json: Json, field: string, at: string): Float64Array {
  const text = json[field];
  // The autosave stores the arrays themselves (see encodeStoredRecord); JSON text never holds one.
  if (text instanceof Float64Array) return text;
  if (typeof text !== 'string')
    throw new DocumentError(`${at}: ${field} must be a base64 string (got ${describeValue(text)})`);
  const values = base64ToFloat64(text);
  if (values === undefined) throw new DocumentError(`${at}: ${field} is not base64 of whole float64 values`);
  return values;
}

/**
 * Turns one JSON record into a frozen record, converting only what JSON cannot hold as-is (samples);
 * field checks are left to `validateSnapshot`, which names the field.
 */
function decodeRecord(value: unknown, at: string): DocRecord {
  if (typeof value !== 'object' || value === null || Array.isArray(value)) {
    throw new DocumentError(`${at} must be an object (got ${describeValue(value)})`);
  }
  const json = value as Json;
  switch (json.typeName as DocTypeName) {
    case 'layer': {
      const { typeName, id, name, visible, order } = json;
      return Object.freeze({ typeName, id, name, visible, order }) as LayerRecord;
    }
    case 'stroke': {
      const { typeName, id, layerId, color, radius, projection, device, createdAt, erase, visible } = json;
      const samples = decodeFloats(json, 'samples', at);
      const rgb = Array.isArray(color) ? Object.freeze([...color]) : color;
      return Object.freeze({
        typeName,
        id,
        layerId,
        color: rgb,
        radius,
        projection,
        device,
        samples,
        createdAt,
        erase,
        visible,
      }) as StrokeRecord;
    }
    case 'curve': {
      const { typeName, id, layerId, color, width, visible, closed, smoothing, follow, spline, sourceStrokeId } = json;
      const { createdAt } = json;
      const stored = json.keyIndex;
      const index = stored instanceof Int32Array ? Array.from(stored) : stored;
      if (!Array.isArray(index) || index.some((i) => !Number.isInteger(i) || i < 0 || i > 2 ** 31 - 1))
        throw new DocumentError(`${at}: keyIndex must be an array of point indices (got ${describeValue(index)})`);
      return Object.freeze({
        typeName,
        id,
        layerId,
        color: Array.isArray(color) ? Object.freeze([...color]) : color,
        width,
        visible,
        closed,
        smoothing,
        follow: followOf(follow),
        // Autosaved records (stored one by one) from before version 4 have none: the defaults.
        spline: spline === undefined ? null : frozenObject(spline),
        keys: decodeFloats(json, 'keys', at),
        points: decodeFloats(json, 'points', at),
        keyIndex: Int32Array.from(index as number[]),
        sourceStrokeId: sourceStrokeId ?? null,
        createdAt,
      }) as CurveRecord;
    }
    default:
      // validateSnapshot reports the unknown typeName with the list of known ones.
      return Object.freeze({ ...json }) as unknown as DocRecord;
  }
}
