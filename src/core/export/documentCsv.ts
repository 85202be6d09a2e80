/**
 * The drawing document as a strokes CSV (`csv/strokesCsvFormat.ts`) and back: what _Export CSV_ writes and
 * what "open a strokes CSV" reads.
 *
 * Export. One `stroke_id` per freehand stroke (its record id), with its samples as freehand rows; one per
 * curve, with its keys and dense points as vector rows. Coordinates go out in file space (model + the
 * frame's offset, float64), `world_*` only for a georeferenced frame. Eraser strokes are never written
 * (they paint nothing); hidden records (the record or its layer hidden) only with `includeHidden`.
 *
 * Which id a curve gets: a curve shares the `stroke_id` of the freehand stroke it was vectorized from when
 * (1) that stroke is written too, (2) the curve is the only written curve vectorized from it, and (3) it is on
 * the stroke's layer (the format holds one layer per id; colours are per stage: the vector rows carry the
 * curve's own colour when it differs from the stroke's). So a stroke with its curve reads as
 * the paper's freehand + vector pair, and `draw2vector metrics` pairs them. Any other curve gets its own
 * `stroke_id`: its curve id (`curve:…`), which never collides with a stroke id (`stroke:…`).
 *
 * Pure: no three.js, no DOM.
 */
import { coordinateDecimals } from '../csv/numberFormat';
import type { CsvFreehand, CsvStroke, CsvVector, ParsedStrokesCsv } from '../csv/strokesCsvFormat';
import { columnsWithData, writeStrokesCsv } from '../csv/writeStrokesCsv';
import { hexToRgb, rgbToHex } from '../document/color';
import type { LayerId } from '../document/ids';
import type { CurveRecord, DocumentSnapshot, LayerRecord, Rgb, StrokeRecord } from '../document/records';
import { S, SAMPLE_STRIDE } from '../document/samples';
import { isGeoreferenced, type ModelFrame, modelToWorld } from '../georef/modelFrame';
import { K, KEY_STRIDE } from '../vectorize/types';

export interface DocumentCsvOptions {
  /** Also write hidden strokes and curves (hidden themselves or on a hidden layer). */
  includeHidden: boolean;
  /** Where the model sits: its offset (model → file space) and georeference (→ world columns). */
  frame: ModelFrame;
}

/** The records an export writes, in document order, and the layer names they refer to. */
export interface ExportableRecords {
  /** Freehand strokes: never eraser strokes; hidden ones only with `includeHidden`. */
  strokes: StrokeRecord[];
  /** Curves: hidden ones only with `includeHidden`. */
  curves: CurveRecord[];
  /** The name of a layer, or null for an id the snapshot has no layer for. */
  layerName(id: LayerId): string | null;
}

/**
 * The strokes and curves of `snapshot` an export writes: eraser strokes never; a record that is hidden, or
 * whose layer is hidden (or missing), only when `includeHidden`.
 */
export function exportableRecords(snapshot: DocumentSnapshot, includeHidden: boolean): ExportableRecords {
  const layers = new Map<LayerId, LayerRecord>();
  for (const r of snapshot.records) if (r.typeName === 'layer') layers.set(r.id, r);
  const wanted = (r: { visible: boolean; layerId: LayerId }) =>
    includeHidden || (r.visible && layers.get(r.layerId)?.visible === true);
  const strokes: StrokeRecord[] = [];
  const curves: CurveRecord[] = [];
  for (const r of snapshot.records) {
    if (r.typeName === 'stroke' && !r.erase && wanted(r)) strokes.push(r);
    else if (r.typeName === 'curve' && wanted(r)) curves.push(r);
  }
  return { strokes, curves, layerName: (id) => layers.get(id)?.name ?? null };
}

/**
 * The document's strokes and curves as CSV strokes, in document order (a curve that shares its source
 * stroke's id is that stroke's vector stage; see the module comment for the rule). All coordinates in file
 * space (model + `frame.offset`, float64); normals and ray directions as recorded (model axes = file axes);
 * `world` arrays only when the frame is georeferenced. UVs are left out of a stroke unless every sample has
 * one (NaN = the mesh has none). Layer = the layer's name, colour = `#rrggbb` of the record's sRGB colour.
 */
export function documentToCsvStrokes(snapshot: DocumentSnapshot, options: DocumentCsvOptions): CsvStroke[] {
  const { frame } = options;
  const { strokes, curves, layerName } = exportableRecords(snapshot, options.includeHidden);
  const out = new Map<string, CsvStroke>();
  for (const stroke of strokes) {
    out.set(stroke.id, {
      id: stroke.id,
      color: rgbToHex(stroke.color),
      layer: layerName(stroke.layerId),
      radius: stroke.radius,
      freehand: freehandOf(stroke.samples, frame),
      vector: null,
    });
  }
  const curvesPerSource = new Map<string, number>();
  for (const c of curves) {
    if (c.sourceStrokeId !== null)
      curvesPerSource.set(c.sourceStrokeId, (curvesPerSource.get(c.sourceStrokeId) ?? 0) + 1);
  }
  for (const curve of curves) {
    const color = rgbToHex(curve.color);
    const layer = layerName(curve.layerId);
    const vector = vectorOf(curve, frame);
    const source = curve.sourceStrokeId;
    const stroke = source !== null && curvesPerSource.get(source) === 1 ? out.get(source) : undefined;
    // The vector rows carry the curve's own colour, so a curve of another colour still shares its stroke's id
    // (the metrics pair the stages by id); a curve on another layer gets its own.
    if (stroke && stroke.layer === layer) stroke.vector = { ...vector, color: color === stroke.color ? null : color };
    else out.set(curve.id, { id: curve.id, color, layer, radius: null, freehand: null, vector });
  }
  return [...out.values()];
}

/**
 * The whole _Export CSV_: {@link documentToCsvStrokes} written with `coordinateDecimals(modelDiagonal)`
 * decimals and every optional column that has data. A document with nothing to write gives the header only.
 *
 * @param options.modelDiagonal the model's bounding-box diagonal D, model units.
 */
export function exportDocumentCsv(
  snapshot: DocumentSnapshot,
  options: DocumentCsvOptions & { modelDiagonal: number },
): string {
  const strokes = documentToCsvStrokes(snapshot, options);
  return writeStrokesCsv(strokes, {
    decimals: coordinateDecimals(options.modelDiagonal),
    columns: columnsWithData(strokes),
  });
}

function freehandOf(samples: Float64Array, frame: ModelFrame): CsvFreehand {
  const n = samples.length / SAMPLE_STRIDE;
  const points = new Float64Array(3 * n);
  const normals = new Float64Array(3 * n);
  const rayOrigins = new Float64Array(3 * n);
  const rayDirections = new Float64Array(3 * n);
  const t = new Float64Array(n);
  const pressure = new Float64Array(n);
  let uvs: Float64Array | null = new Float64Array(2 * n);
  const world = isGeoreferenced(frame) ? new Float64Array(3 * n) : null;
  const [ox, oy, oz] = frame.offset;
  const scratch = [0, 0, 0];
  for (let i = 0; i < n; i++) {
    const b = i * SAMPLE_STRIDE;
    const px = samples[b + S.px];
    const py = samples[b + S.py];
    const pz = samples[b + S.pz];
    points[3 * i] = px + ox;
    points[3 * i + 1] = py + oy;
    points[3 * i + 2] = pz + oz;
    normals[3 * i] = samples[b + S.nx];
    normals[3 * i + 1] = samples[b + S.ny];
    normals[3 * i + 2] = samples[b + S.nz];
    rayOrigins[3 * i] = samples[b + S.ox] + ox;
    rayOrigins[3 * i + 1] = samples[b + S.oy] + oy;
    rayOrigins[3 * i + 2] = samples[b + S.oz] + oz;
    rayDirections[3 * i] = samples[b + S.dx];
    rayDirections[3 * i + 1] = samples[b + S.dy];
    rayDirections[3 * i + 2] = samples[b + S.dz];
    t[i] = samples[b + S.t];
    pressure[i] = samples[b + S.pressure];
    if (uvs) {
      const u = samples[b + S.u];
      const v = samples[b + S.v];
      // The format has UVs on every freehand row of a stroke or on none.
      if (Number.isFinite(u) && Number.isFinite(v)) {
        uvs[2 * i] = u;
        uvs[2 * i + 1] = v;
      } else uvs = null;
    }
    if (world) {
      modelToWorld(frame, px, py, pz, scratch);
      world.set(scratch, 3 * i);
    }
  }
  return { points, normals, uvs, rayOrigins, rayDirections, t, pressure, world };
}

function vectorOf(curve: CurveRecord, frame: ModelFrame): CsvVector {
  const n = curve.keys.length / KEY_STRIDE;
  const keys = new Float64Array(3 * n);
  const keyNormals = new Float64Array(3 * n);
  const modelKeys = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const b = i * KEY_STRIDE;
    modelKeys[3 * i] = curve.keys[b + K.x];
    modelKeys[3 * i + 1] = curve.keys[b + K.y];
    modelKeys[3 * i + 2] = curve.keys[b + K.z];
    keyNormals[3 * i] = curve.keys[b + K.nx];
    keyNormals[3 * i + 1] = curve.keys[b + K.ny];
    keyNormals[3 * i + 2] = curve.keys[b + K.nz];
  }
  offsetInto(modelKeys, frame.offset, 1, keys);
  const georeferenced = isGeoreferenced(frame);
  return {
    keys,
    keyNormals,
    keyWorld: georeferenced ? worldOf(modelKeys, frame) : null,
    curve: offsetInto(curve.points, frame.offset, 1, new Float64Array(curve.points.length)),
    curveWorld: georeferenced ? worldOf(curve.points, frame) : null,
    closed: curve.closed,
  };
}

/** `out` = `points` (xyz stride 3) + `sign` × `offset`, float64. */
function offsetInto(
  points: Float64Array,
  offset: readonly [number, number, number],
  sign: 1 | -1,
  out: Float64Array,
): Float64Array {
  for (let i = 0; i < points.length; i += 3) {
    out[i] = points[i] + sign * offset[0];
    out[i + 1] = points[i + 1] + sign * offset[1];
    out[i + 2] = points[i + 2] + sign * offset[2];
  }
  return out;
}

/** World coordinates of model-space points, xyz stride 3. */
function worldOf(points: Float64Array, frame: ModelFrame): Float64Array {
  const out = new Float64Array(points.length);
  const scratch = [0, 0, 0];
  for (let i = 0; i < points.length; i += 3) {
    modelToWorld(frame, points[i], points[i + 1], points[i + 2], scratch);
    out.set(scratch, i);
  }
  return out;
}

/** A freehand stroke from a CSV, model space, ready to be projected onto the model. */
export interface ImportedFreehand {
  /** Points xyz stride 3, model space (file − offset). */
  points: Float64Array;
  /** Unit normals xyz stride 3, or null. */
  normals: Float64Array | null;
  /** Texture coordinates uv stride 2, or null. */
  uvs: Float64Array | null;
  /** Pointer ray origins xyz stride 3, model space, or null. */
  rayOrigins: Float64Array | null;
  /** Unit pointer ray directions xyz stride 3, or null. */
  rayDirections: Float64Array | null;
  /** ms since the stroke began, one per point, or null. */
  t: Float64Array | null;
  /** Pressure 0…1, one per point, or null. */
  pressure: Float64Array | null;
}

/** A curve from a CSV, model space. */
export interface ImportedVector {
  /** Key points xyz stride 3, model space (no mesh or face: the projection finds them). */
  keys: Float64Array;
  /** Unit normals at the keys xyz stride 3, or null. */
  keyNormals: Float64Array | null;
  /** The dense polyline xyz stride 3, model space (closed: the last point repeats the first). */
  curve: Float64Array;
  closed: boolean;
  /** The curve's own colour, when its rows give one other than the stroke's. */
  color: Rgb | null;
}

/** One `stroke_id` of a CSV as plain data for the document: a freehand stroke, a curve, or both. */
export interface ImportedStroke {
  id: string;
  /** sRGB 0..1, or null (the file gives none: the caller picks one). */
  color: Rgb | null;
  /** The layer's name, or null. */
  layerName: string | null;
  /** Brush radius, model units, or null. */
  radius: number | null;
  freehand: ImportedFreehand | null;
  vector: ImportedVector | null;
}

/**
 * The strokes of a parsed strokes CSV in model space (x, y, z and ray origins minus `frame.offset`, float64),
 * in file order: what "open a strokes CSV" projects onto the model. The `world_*` columns are not used
 * (x, y, z are the file-space truth). Pure; the caller does the surface projection.
 */
export function csvStrokesToImport(parsed: ParsedStrokesCsv, frame: ModelFrame): ImportedStroke[] {
  const out: ImportedStroke[] = [];
  const toModel = (points: Float64Array) => offsetInto(points, frame.offset, -1, new Float64Array(points.length));
  for (const s of parsed.strokes.values()) {
    const f = s.freehand;
    const v = s.vector;
    out.push({
      id: s.id,
      color: s.color === null ? null : hexToRgb(s.color),
      layerName: s.layer,
      radius: s.radius,
      freehand: f && {
        points: toModel(f.points),
        normals: f.normals,
        uvs: f.uvs,
        rayOrigins: f.rayOrigins && toModel(f.rayOrigins),
        rayDirections: f.rayDirections,
        t: f.t,
        pressure: f.pressure,
      },
      vector: v && {
        keys: toModel(v.keys),
        keyNormals: v.keyNormals,
        curve: toModel(v.curve),
        closed: v.closed,
        color: v.color ? hexToRgb(v.color) : null,
      },
    });
  }
  return out;
}
