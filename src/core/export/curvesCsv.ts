/**
 * `curves.csv`: one row per curve, for spreadsheets and GIS attribute tables (the GeoJSON export uses the
 * same properties):
 *
 * `curve_id, layer, color, closed, length, area, key_count, source_stroke, dip_deg, dip_direction_deg, planarity,
 * linearity, plane_strength, orientation_note`
 *
 * `length` is along the dense on-surface polyline, `area` the surface area a closed curve encloses (empty
 * for open curves, or when it could not be measured), both in model units (units²): the file's units,
 * which the offset and the Z-up turn of world space do not change. `source_stroke` is the id of the
 * freehand stroke the curve was vectorized from (its `stroke_id` in the strokes CSV), or empty.
 *
 * The orientation columns (`orientation/curveOrientation.ts`): the best-fit plane of the dense polyline, dip
 * 0–90° and dip direction 0–360° clockwise from north in the model's up and north (0.01°), and its quality:
 * planarity, linearity and strength ln(λ2/λ3) (4 decimals). When the curve defines no plane (straight, fewer
 * than 3 points, or lying in the flat face it was drawn on) the angles are empty and `orientation_note` says
 * why; otherwise the note is empty.
 *
 * Pure: no three.js, no DOM.
 */
import { escapeFormula } from '../csv/formulaCells';
import { formatNumber } from '../csv/numberFormat';
import { quoteField } from '../csv/writeStrokesCsv';
import { curveLength } from '../curves/measure';
import { rgbToHex } from '../document/color';
import type { CurveId } from '../document/ids';
import type { CurveRecord, DocumentSnapshot } from '../document/records';
import {
  type CurveOrientation,
  curveOrientation,
  meanKeyNormal,
  ORIENTATION_COLUMNS,
  orientationFields,
} from '../orientation/curveOrientation';
import type { OrientationAxes } from '../orientation/planeFit';
import { KEY_STRIDE } from '../vectorize/types';
import { exportableRecords } from './documentCsv';

/** The columns of `curves.csv`, in order. */
export const CURVES_CSV_COLUMNS = [
  'curve_id',
  'layer',
  'color',
  'closed',
  'length',
  'area',
  'key_count',
  'source_stroke',
  ...ORIENTATION_COLUMNS,
] as const;

/** Decimals of `length` and `area` unless told otherwise. */
export const CURVES_CSV_DECIMALS = 6;

export interface CurveCsvRow {
  curveId: string;
  /** Layer name, or null. */
  layer: string | null;
  /** `#rrggbb`. */
  color: string;
  closed: boolean;
  /** Length along the surface, model units. */
  length: number;
  /** Enclosed surface area, model units²; null for an open curve or when unknown. */
  area: number | null;
  keyCount: number;
  /** The freehand stroke the curve was vectorized from, or null. */
  sourceStroke: string | null;
  /** The best-fit plane of the curve's points, or why there is none. */
  orientation: CurveOrientation;
}

export interface CurveRowsOptions {
  /** Also list hidden curves (hidden themselves or on a hidden layer). */
  includeHidden: boolean;
  /** Up and north in model space (`orientationAxesOf(frame)`), for dip and dip direction. */
  axes: OrientationAxes;
  /** The curve's length, model units. Default: the length of its dense polyline (`curveLength`). */
  lengthOf?: (curve: CurveRecord) => number;
  /**
   * The enclosed area of a closed curve, model units², or null when unknown (measuring needs the surface,
   * which the caller has). Not asked for open curves. Default: unknown.
   */
  areaOf?: (curveId: CurveId) => number | null;
}

/** The rows of `curves.csv` for the document's curves, in document order (hidden ones only if asked). */
export function curveRows(snapshot: DocumentSnapshot, options: CurveRowsOptions): CurveCsvRow[] {
  const { curves, layerName } = exportableRecords(snapshot, options.includeHidden);
  const lengthOf = options.lengthOf ?? ((curve: CurveRecord) => curveLength(curve.points));
  return curves.map((curve) => ({
    curveId: curve.id,
    layer: layerName(curve.layerId),
    color: rgbToHex(curve.color),
    closed: curve.closed,
    length: lengthOf(curve),
    area: curve.closed ? (options.areaOf?.(curve.id) ?? null) : null,
    keyCount: curve.keys.length / KEY_STRIDE,
    sourceStroke: curve.sourceStrokeId,
    orientation: curveOrientation(curve.points, options.axes, meanKeyNormal(curve.keys)),
  }));
}

/**
 * Writes `curves.csv`: the header, then one row per curve. `closed` is `0`/`1`; `length` and `area` with
 * `decimals` decimals (trailing zeros dropped); the orientation as `orientationFields` gives it; a text field is quoted only when it holds a comma, a quote
 * or a line break, as in the strokes CSV. "\n" line endings.
 *
 * Throws an Error naming the curve when a value cannot be written (a non-finite or negative measure, a
 * malformed colour).
 */
export function writeCurvesCsv(rows: Iterable<CurveCsvRow>, options: { decimals?: number } = {}): string {
  const decimals = options.decimals ?? CURVES_CSV_DECIMALS;
  const lines: string[] = [CURVES_CSV_COLUMNS.join(',')];
  for (const row of rows) {
    const fail = (problem: string): never => {
      throw new Error(`writeCurvesCsv: curve "${row.curveId}": ${problem}`);
    };
    if (row.curveId.trim() === '') throw new Error('writeCurvesCsv: a curve has an empty id');
    if (!/^#[0-9a-fA-F]{6}$/.test(row.color)) fail(`the colour "${row.color}" is not #rrggbb`);
    const measure = (value: number, what: string) =>
      Number.isFinite(value) && value >= 0 ? formatNumber(value, decimals) : fail(`${what} is ${value}`);
    if (!Number.isInteger(row.keyCount) || row.keyCount < 0) fail(`key count is ${row.keyCount}`);
    lines.push(
      [
        quoteField(row.curveId),
        quoteField(escapeFormula(row.layer ?? '')), // a layer name could be a formula to a spreadsheet
        row.color.toLowerCase(),
        row.closed ? '1' : '0',
        measure(row.length, 'length'),
        row.area === null ? '' : measure(row.area, 'area'),
        String(row.keyCount),
        quoteField(row.sourceStroke ?? ''),
        ...orientationCells(row.orientation),
      ].join(','),
    );
  }
  return `${lines.join('\n')}\n`;
}

/** The orientation columns' cells, in {@link ORIENTATION_COLUMNS} order (the note quoted when it must be). */
function orientationCells(orientation: CurveOrientation): string[] {
  const fields = orientationFields(orientation);
  return ORIENTATION_COLUMNS.map((column) => quoteField(fields[column]));
}
