/**
 * Session files (`<model>.d2v.json`): a whole drawing with what it was drawn on, so that it can be reopened
 * on the same model — or knowingly re-projected onto another one.
 *
 * ```json
 * { "format": "draw2vector-session", "version": 1, "savedAt": "2026-12-18T16:40:00.000Z", "app": "0.1.0",
 *   "model": { "kind": "library", "libraryId": "rock-slab", "name": "Rock slab", "contentHash": "9f2c…",
 *              "triangleCount": 524288, "diagonal": 2.83 },
 *   "bvh": { "library": "three-mesh-bvh@0.9.18", "options": "default", "triangleCount": 524288 },
 *   "settings": { "brushRadius": 0.01, "color": [1, 0, 0], "projection": "spraycan" },
 *   "document": { "format": "draw2vector-document", "schemaVersion": 2, … } }
 * ```
 *
 * The document inside is the versioned document JSON (`serialize.ts`), with its own validation and
 * migrations. Face indices in samples and keys follow the BVH's reordering of each mesh's triangles, so the
 * file records how that BVH was built: when the signature differs, faces must be re-derived from the points.
 *
 * Pure: no three.js, no DOM.
 */
import { DocumentError, type DocumentSnapshot, describeValue } from '../document/records';
import { decodeDocument, encodeDocument } from '../document/serialize';
import { MAX_ABS_COORDINATE, outOfRangeValue } from '../files/drawingLimits';
import { SIGNED_AXES, type SignedAxis, type UpAxis } from '../georef/modelFrame';

export const SESSION_FORMAT = 'draw2vector-session';
export const SESSION_VERSION = 1;
/** The file extension of session files. */
export const SESSION_EXTENSION = '.d2v.json';

/** Session files larger than this are refused before parsing (a drawing of 10⁶ samples is ~200 MB). */
export const MAX_SESSION_BYTES = 512 * 1024 * 1024;

/** What a drawing was made on. `contentHash` (SHA-256 hex of the model file) is the identity that counts. */
export interface SessionModelRef {
  /** How the model was opened: from the library, a URL, a local file, or generated. */
  readonly kind: 'library' | 'url' | 'file' | 'generated';
  readonly libraryId?: string;
  readonly url?: string;
  /** The file's name (local files) or the model's display name. */
  readonly name: string;
  readonly contentHash: string;
  readonly triangleCount: number;
  /** Bounding-box diagonal, model units: the scale the 1 % re-projection tolerance is taken from. */
  readonly diagonal: number;
}

/** How the model's BVHs were built; face indices in the document are only valid under the same signature. */
export interface BvhSignature {
  /** Package and version, e.g. "three-mesh-bvh@0.9.18". */
  readonly library: string;
  /** Build options that change the triangle order ("default" = three-mesh-bvh's defaults). */
  readonly options: string;
  readonly triangleCount: number;
}

/** Drawing settings restored with the session (all optional: older or foreign files may lack them). */
export interface SessionSettings {
  readonly brushRadius?: number;
  readonly eraserRadius?: number;
  readonly color?: readonly [number, number, number];
  readonly projection?: string;
  /** A georeference the user entered (a file's own one is re-read from the file), and the up axis they chose. */
  readonly georeference?: {
    readonly origin: readonly [number, number, number];
    readonly epsg: number | null;
    readonly up: UpAxis;
    /** The file axis the user said points north (structural orientation); absent: the convention. */
    readonly north?: SignedAxis;
  };
}

export interface SessionFile {
  readonly savedAt: string;
  readonly app: string;
  readonly model: SessionModelRef;
  readonly bvh: BvhSignature;
  readonly settings: SessionSettings;
  readonly document: DocumentSnapshot;
}

/** The JSON text of a session file. */
export function writeSessionFile(session: SessionFile): string {
  return JSON.stringify({
    format: SESSION_FORMAT,
    version: SESSION_VERSION,
    savedAt: session.savedAt,
    app: session.app,
    model: session.model,
    bvh: session.bvh,
    settings: session.settings,
    document: encodeDocument(session.document),
  });
}

type Json = Record<string, unknown>;

/**
 * Reads a session file, validating all of it (the document through `decodeDocument`). Throws a
 * {@link DocumentError} whose message starts with `fileName` and names the field; never returns a partial session.
 */
export function parseSessionFile(text: string, fileName: string): SessionFile {
  checkSessionSize(text.length, fileName);
  let value: unknown;
  try {
    value = JSON.parse(text);
  } catch (error) {
    throw new DocumentError(`${fileName}: not valid JSON (${(error as Error).message})`);
  }
  const file = object(value, fileName, 'the file');
  if (file.format !== SESSION_FORMAT)
    throw new DocumentError(
      `${fileName}: not a Draw2Vector session (format must be "${SESSION_FORMAT}", got ${describeValue(file.format)})`,
    );
  const version = file.version;
  if (typeof version !== 'number' || !Number.isInteger(version) || version < 1)
    throw new DocumentError(`${fileName}: version must be a positive integer (got ${describeValue(version)})`);
  if (version > SESSION_VERSION)
    throw new DocumentError(
      `${fileName}: version ${version} was written by a newer Draw2Vector; this one reads up to ${SESSION_VERSION}`,
    );
  const model = object(file.model, fileName, 'model');
  const kind = model.kind;
  if (kind !== 'library' && kind !== 'url' && kind !== 'file' && kind !== 'generated')
    throw new DocumentError(
      `${fileName}: model.kind must be library, url, file or generated (got ${describeValue(kind)})`,
    );
  const bvh = object(file.bvh, fileName, 'bvh');
  const settings = file.settings === undefined ? {} : object(file.settings, fileName, 'settings');
  return {
    savedAt: text_(file.savedAt, fileName, 'savedAt'),
    app: text_(file.app, fileName, 'app'),
    model: {
      kind,
      ...(model.libraryId !== undefined && { libraryId: text_(model.libraryId, fileName, 'model.libraryId') }),
      ...(model.url !== undefined && { url: text_(model.url, fileName, 'model.url') }),
      name: text_(model.name, fileName, 'model.name'),
      contentHash: text_(model.contentHash, fileName, 'model.contentHash'),
      triangleCount: count(model.triangleCount, fileName, 'model.triangleCount'),
      diagonal: positive(model.diagonal, fileName, 'model.diagonal'),
    },
    bvh: {
      library: text_(bvh.library, fileName, 'bvh.library'),
      options: text_(bvh.options, fileName, 'bvh.options'),
      triangleCount: count(bvh.triangleCount, fileName, 'bvh.triangleCount'),
    },
    settings: readSettings(settings, fileName),
    document: documentInRange(decodeDocument(file.document, `${fileName}: document`), fileName),
  };
}

/** The document, unless a point of it is absurdly far (see `MAX_ABS_COORDINATE`). */
function documentInRange(document: DocumentSnapshot, fileName: string): DocumentSnapshot {
  const problem = outOfRangeValue(document);
  if (problem) throw new DocumentError(`${fileName}: document: ${problem}, beyond ±${MAX_ABS_COORDINATE}`);
  return document;
}

/** Throws a {@link DocumentError} for a session file over {@link MAX_SESSION_BYTES}: check a file's size before reading it. */
export function checkSessionSize(size: number, fileName: string): void {
  if (size > MAX_SESSION_BYTES)
    throw new DocumentError(`${fileName}: the file is larger than ${MAX_SESSION_BYTES / 1024 ** 2} MiB`);
}

/** Whether a session's faces can be used as they are on a model with this hash and BVH signature. */
export function sessionMatchesModel(
  session: SessionFile,
  contentHash: string,
  bvh: BvhSignature,
): 'same' | 'rebuild-faces' | 'other-model' {
  if (session.model.contentHash !== contentHash) return 'other-model';
  const b = session.bvh;
  return b.library === bvh.library && b.options === bvh.options && b.triangleCount === bvh.triangleCount
    ? 'same'
    : 'rebuild-faces';
}

function readSettings(s: Json, fileName: string): SessionSettings {
  const out: { -readonly [K in keyof SessionSettings]: SessionSettings[K] } = {};
  if (s.brushRadius !== undefined) out.brushRadius = positive(s.brushRadius, fileName, 'settings.brushRadius');
  if (s.eraserRadius !== undefined) out.eraserRadius = positive(s.eraserRadius, fileName, 'settings.eraserRadius');
  if (s.color !== undefined) {
    const c = s.color;
    if (!Array.isArray(c) || c.length !== 3 || c.some((x) => typeof x !== 'number' || !(x >= 0 && x <= 1)))
      throw new DocumentError(`${fileName}: settings.color must be [r, g, b] in 0..1 (got ${describeValue(c)})`);
    out.color = [c[0], c[1], c[2]];
  }
  if (s.projection !== undefined) out.projection = text_(s.projection, fileName, 'settings.projection');
  if (s.georeference !== undefined) {
    const g = object(s.georeference, fileName, 'settings.georeference');
    const origin = g.origin;
    if (
      !Array.isArray(origin) ||
      origin.length !== 3 ||
      origin.some((x) => typeof x !== 'number' || !Number.isFinite(x))
    )
      throw new DocumentError(
        `${fileName}: settings.georeference.origin must be [E, N, H], three finite numbers (got ${describeValue(origin)})`,
      );
    const epsg = g.epsg ?? null;
    if (epsg !== null && (typeof epsg !== 'number' || !Number.isInteger(epsg) || epsg <= 0))
      throw new DocumentError(
        `${fileName}: settings.georeference.epsg must be a positive integer (got ${describeValue(epsg)})`,
      );
    if (g.up !== 'y' && g.up !== 'z')
      throw new DocumentError(`${fileName}: settings.georeference.up must be "y" or "z" (got ${describeValue(g.up)})`);
    const north = g.north;
    if (north !== undefined && !SIGNED_AXES.includes(north as SignedAxis))
      throw new DocumentError(
        `${fileName}: settings.georeference.north must be one of ${SIGNED_AXES.join(', ')} (got ${describeValue(north)})`,
      );
    if (north !== undefined && (north as string)[1] === g.up)
      throw new DocumentError(`${fileName}: settings.georeference.north (${north}) cannot be the up axis`);
    out.georeference = {
      origin: [origin[0], origin[1], origin[2]],
      epsg,
      up: g.up,
      ...(north !== undefined && { north: north as SignedAxis }),
    };
  }
  return out;
}

function object(value: unknown, fileName: string, field: string): Json {
  if (typeof value !== 'object' || value === null || Array.isArray(value))
    throw new DocumentError(`${fileName}: ${field} must be an object (got ${describeValue(value)})`);
  return value as Json;
}

function text_(value: unknown, fileName: string, field: string): string {
  if (typeof value !== 'string' || value.length > 4096)
    throw new DocumentError(`${fileName}: ${field} must be a string (got ${describeValue(value)})`);
  return value;
}

function count(value: unknown, fileName: string, field: string): number {
  if (typeof value !== 'number' || !Number.isInteger(value) || value < 0)
    throw new DocumentError(`${fileName}: ${field} must be a whole number ≥ 0 (got ${describeValue(value)})`);
  return value;
}

function positive(value: unknown, fileName: string, field: string): number {
  if (typeof value !== 'number' || !Number.isFinite(value) || value <= 0)
    throw new DocumentError(`${fileName}: ${field} must be a finite number > 0 (got ${describeValue(value)})`);
  return value;
}
