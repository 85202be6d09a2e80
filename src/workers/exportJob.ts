/**
 * The export worker's job: turns a document snapshot into the files of the text formats (strokes CSV,
 * curves CSV, DXF, GeoJSON) and, for Export all, zips them with the files the main thread made (PNG and GLB need
 * the GPU; metrics need the surface; the session file is already text). Pure and synchronous: the worker runs it
 * off the main thread, Node tests run it inline.
 */
import { writeZip } from '../core/bundle/zipBundle';
import { coordinateDecimals } from '../core/csv/numberFormat';
import { curveLength } from '../core/curves/measure';
import type { CurveId } from '../core/document/ids';
import type { DocumentSnapshot } from '../core/document/records';
import { curveRows, writeCurvesCsv } from '../core/export/curvesCsv';
import { exportableRecords, exportDocumentCsv } from '../core/export/documentCsv';
import { writeDxf } from '../core/export/dxf';
import type { ExportCurve, ExportStroke } from '../core/export/exportGeometry';
import { writeGeoJson } from '../core/export/geojson';
import { exportFileName } from '../core/files/fileNames';
import type { ModelFrame } from '../core/georef/modelFrame';
import { meanKeyNormal, orientationAxesOf } from '../core/orientation/curveOrientation';
import { strokeInputFromSamples } from '../core/vectorize/strokeInput';
import { KEY_STRIDE } from '../core/vectorize/types';

/** The text formats the worker writes. */
export type TextFormat = 'strokes-csv' | 'curves-csv' | 'dxf' | 'geojson';

export interface ExportFile {
  name: string;
  data: Uint8Array;
}

export interface ExportJobRequest {
  snapshot: DocumentSnapshot;
  frame: ModelFrame;
  modelName: string;
  units: 'm' | null;
  /** The model's bounding-box diagonal D, model units (coordinate decimals follow it). */
  diagonal: number;
  includeHidden: boolean;
  /** Also put freehand strokes into the DXF, on "<layer>_freehand" layers. */
  freehandInDxf: boolean;
  /** Enclosed areas the app measured on the surface, by curve id (closed curves). */
  areas: Record<string, number | null>;
  /** ms since the epoch: names the files. */
  date: number;
  formats: readonly TextFormat[];
  /** When set, everything goes into one ZIP of this name, with these files too (PNG, GLB, metrics, session). */
  zip: { name: string; extraFiles: ExportFile[] } | null;
}

export interface ExportJobResult {
  files: ExportFile[];
  /** Formats left out, with why (GeoJSON without a CRS; nothing to export). */
  skipped: string[];
}

const encoder = new TextEncoder();

export function runExportJob(
  request: ExportJobRequest,
  progress: (fraction: number) => void = () => {},
): ExportJobResult {
  const { snapshot, frame, includeHidden, modelName } = request;
  const date = new Date(request.date);
  const name = (suffix: string, ext: string) => exportFileName(modelName, date, suffix, ext);
  const files: ExportFile[] = [];
  const skipped: string[] = [];
  const { strokes, curves, layerName } = exportableRecords(snapshot, includeHidden);
  const exportCurves: ExportCurve[] = curves.map((c) => ({
    id: c.id,
    layer: layerName(c.layerId) ?? 'Layer',
    color: c.color,
    closed: c.closed,
    points: c.points,
    keyCount: c.keys.length / KEY_STRIDE,
    length: curveLength(c.points),
    area: c.closed ? (request.areas[c.id] ?? null) : null,
    sourceStroke: c.sourceStrokeId,
    surfaceNormal: meanKeyNormal(c.keys),
  }));
  const wants = new Set(request.formats);
  const steps = wants.size + (request.zip ? 1 : 0);
  let done = 0;
  const step = () => progress(++done / Math.max(1, steps));

  if (wants.has('strokes-csv')) {
    if (strokes.length + curves.length === 0) skipped.push('strokes CSV: nothing is drawn');
    else
      files.push(
        text(
          name('strokes', 'csv'),
          exportDocumentCsv(snapshot, { includeHidden, frame, modelDiagonal: request.diagonal }),
        ),
      );
    step();
  }
  if (wants.has('curves-csv')) {
    if (curves.length === 0) skipped.push('curves CSV: there are no curves');
    else {
      const rows = curveRows(snapshot, {
        includeHidden,
        axes: orientationAxesOf(frame),
        areaOf: (id: CurveId) => request.areas[id] ?? null,
      });
      files.push(text(name('curves', 'csv'), writeCurvesCsv(rows, { decimals: coordinateDecimals(request.diagonal) })));
    }
    step();
  }
  if (wants.has('dxf')) {
    const dxfStrokes: ExportStroke[] | null = request.freehandInDxf
      ? strokes.map((s) => ({
          id: s.id,
          layer: layerName(s.layerId) ?? 'Layer',
          color: s.color,
          points: strokeInputFromSamples(s.samples).points,
        }))
      : null;
    if (exportCurves.length === 0 && !dxfStrokes?.length) skipped.push('DXF: there are no curves');
    else
      files.push(
        text(
          name('curves', 'dxf'),
          writeDxf(exportCurves, dxfStrokes, frame, { metres: request.units === 'm' || undefined }),
        ),
      );
    step();
  }
  if (wants.has('geojson')) {
    if (!frame.georeference?.epsg) skipped.push('GeoJSON: the model has no georeference with an EPSG code');
    else if (exportCurves.length === 0) skipped.push('GeoJSON: there are no curves');
    else files.push(text(name('curves', 'geojson'), writeGeoJson(exportCurves, frame)));
    step();
  }
  if (request.zip) {
    const entries = [...files, ...request.zip.extraFiles];
    const zipped = writeZip(entries, (doneBytes, total) => progress((done + doneBytes / Math.max(1, total)) / steps));
    step();
    return { files: [{ name: request.zip.name, data: zipped }], skipped };
  }
  return { files, skipped };
}

function text(name: string, content: string): ExportFile {
  return { name, data: encoder.encode(content) };
}
