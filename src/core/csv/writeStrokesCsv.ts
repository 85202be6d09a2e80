import { escapeFormula } from './formulaCells';
import { MINIMAL_COLUMNS } from './minimalRows';
import { formatNumber } from './numberFormat';
import {
  type CsvStroke,
  OPTIONAL_COLUMNS,
  type OptionalColumn,
  POINT_GROUP_NAMES,
  POINT_GROUPS,
  type PointGroup,
} from './strokesCsvFormat';

/** Decimals of unit vectors (normals, ray directions) and texture coordinates: steps of 1e-6. */
export const UNIT_DECIMALS = 6;
/** Decimals of t_ms: microseconds. */
export const TIME_DECIMALS = 3;
/** Decimals of pressure (0…1). */
export const PRESSURE_DECIMALS = 4;
/** Decimals of world_x, world_y, world_z: millimetres when the CRS is in metres. */
export const WORLD_DECIMALS = 3;
/** Significant digits `radius` keeps at least (a small brush must not round to 0, which is no radius). */
export const RADIUS_DIGITS = 4;

export interface WriteStrokesCsvOptions {
  /**
   * Decimals of coordinates (x, y, z, ox, oy, oz): `coordinateDecimals(modelDiagonal)`, as the exporter and
   * the data-size metric use. `radius` gets as many, or more to keep {@link RADIUS_DIGITS} significant digits.
   */
  decimals: number;
  /**
   * Optional columns to write after the minimal ones (always in the format's order, whatever the order
   * here); groups (nx, ny, nz …) must be complete. Default: none, the minimal format.
   */
  columns?: readonly OptionalColumn[];
}

/**
 * Writes strokes as a strokes CSV: the header, then per stroke its freehand rows, key rows and curve rows.
 * The minimal columns come out byte for byte as `minimalRowsBytes` counts them (same order, same
 * {@link formatNumber}); optional cells a stroke has no data for are left empty. "\n" line endings, a
 * field is quoted only when it holds a comma, a quote or a line break.
 *
 * Throws an Error naming the stroke when a value cannot be written (a non-finite number, a malformed colour),
 * so that no file is written that `parseStrokesCsv` would refuse.
 */
export function writeStrokesCsv(
  strokes: Iterable<CsvStroke> | ReadonlyMap<string, CsvStroke>,
  options: WriteStrokesCsvOptions,
): string {
  const { decimals } = options;
  const requested = new Set(options.columns ?? []);
  for (const c of requested) {
    if (!(OPTIONAL_COLUMNS as readonly string[]).includes(c)) throw new Error(`writeStrokesCsv: unknown column "${c}"`);
  }
  const groups = POINT_GROUP_NAMES.filter((g) => POINT_GROUPS[g].some((c) => requested.has(c)));
  for (const g of groups) {
    const absent = POINT_GROUPS[g].filter((c) => !requested.has(c));
    if (absent.length > 0) {
      throw new Error(
        `writeStrokesCsv: columns ${POINT_GROUPS[g].join(', ')} come together (${absent.join(', ')} missing)`,
      );
    }
  }
  const columns = OPTIONAL_COLUMNS.filter((c) => requested.has(c));
  const withColor = requested.has('color');
  const withLayer = requested.has('layer');
  const withRadius = requested.has('radius');
  const withClosed = requested.has('closed');

  const lines: string[] = [[...MINIMAL_COLUMNS, ...columns].join(',')];
  const list = isMap(strokes) ? strokes.values() : strokes;
  for (const stroke of list) {
    if (stroke.id.trim() === '') throw new Error('writeStrokesCsv: a stroke has an empty id');
    const id = quoteField(escapeFormula(stroke.id));
    for (const c of [stroke.color, stroke.vector?.color ?? null]) {
      if (c !== null && !/^#[0-9a-fA-F]{6}$/.test(c))
        throw new Error(`writeStrokesCsv: stroke "${stroke.id}" has the colour "${c}", not #rrggbb`);
    }
    const number = (value: number, places: number, what: string): string => {
      if (!Number.isFinite(value)) throw new Error(`writeStrokesCsv: stroke "${stroke.id}": ${what} is ${value}`);
      return formatNumber(value, places);
    };
    if (stroke.radius !== null && !(stroke.radius > 0 && Number.isFinite(stroke.radius))) {
      throw new Error(`writeStrokesCsv: stroke "${stroke.id}" has the radius ${stroke.radius}, not a number > 0`);
    }
    // The radius is the freehand stroke's brush: written on freehand rows only.
    const radius =
      stroke.radius === null ? '' : number(stroke.radius, radiusDecimals(stroke.radius, decimals), 'radius');
    const strokeCells = (stage: 'freehand' | 'vector', closed: string): string => {
      let s = '';
      // Vector rows carry the curve's own colour when it has one: a vectorized stroke keeps both colours.
      const color = stage === 'vector' ? (stroke.vector?.color ?? stroke.color) : stroke.color;
      if (withColor) s += `,${color?.toLowerCase() ?? ''}`;
      if (withLayer) s += `,${quoteField(escapeFormula(stroke.layer ?? ''))}`;
      if (withRadius) s += `,${stage === 'freehand' ? radius : ''}`;
      if (withClosed) s += `,${closed}`;
      return s;
    };
    const xyz = (points: Float64Array, i: number, what: string): string =>
      `${number(points[3 * i], decimals, `${what} x`)},${number(points[3 * i + 1], decimals, `${what} y`)},${number(points[3 * i + 2], decimals, `${what} z`)}`;
    const groupCells = (group: PointGroup, data: Float64Array | null, i: number, what: string): string => {
      const size = POINT_GROUPS[group].length;
      if (!data) return ','.repeat(size);
      let s = '';
      for (let k = 0; k < size; k++)
        s += `,${number(data[size * i + k], decimalsOf(group, decimals), `${what} ${POINT_GROUPS[group][k]}`)}`;
      return s;
    };

    const f = stroke.freehand;
    if (f) {
      const cells = strokeCells('freehand', '');
      for (let i = 0, n = f.points.length / 3; i < n; i++) {
        const what = `freehand point ${i}`;
        let line = `${id},freehand,,${i},${xyz(f.points, i, what)}`;
        for (const g of groups) line += groupCells(g, f[g], i, what);
        lines.push(line + cells);
      }
    }
    const v = stroke.vector;
    if (v) {
      const cells = strokeCells('vector', v.closed ? '1' : '0');
      const keyData = (g: PointGroup) => (g === 'normals' ? v.keyNormals : g === 'world' ? (v.keyWorld ?? null) : null);
      for (let i = 0, n = v.keys.length / 3; i < n; i++) {
        const what = `key ${i}`;
        let line = `${id},vector,key,${i},${xyz(v.keys, i, what)}`;
        for (const g of groups) line += groupCells(g, keyData(g), i, what);
        lines.push(line + cells);
      }
      for (let i = 0, n = v.curve.length / 3; i < n; i++) {
        const what = `curve point ${i}`;
        let line = `${id},vector,curve,${i},${xyz(v.curve, i, what)}`;
        for (const g of groups) line += groupCells(g, g === 'world' ? (v.curveWorld ?? null) : null, i, what);
        lines.push(line + cells);
      }
    }
  }
  return `${lines.join('\n')}\n`;
}

/** The optional columns for which `strokes` hold data (so that writing them loses nothing). */
export function columnsWithData(strokes: Iterable<CsvStroke> | ReadonlyMap<string, CsvStroke>): OptionalColumn[] {
  const found = new Set<OptionalColumn>();
  for (const s of isMap(strokes) ? strokes.values() : strokes) {
    for (const g of POINT_GROUP_NAMES) {
      const onVector =
        (g === 'normals' && s.vector?.keyNormals) || (g === 'world' && (s.vector?.keyWorld || s.vector?.curveWorld));
      if (s.freehand?.[g] || onVector) for (const c of POINT_GROUPS[g]) found.add(c);
    }
    if (s.color !== null || (s.vector?.color ?? null) !== null) found.add('color');
    if (s.layer !== null) found.add('layer');
    if (s.radius !== null && s.freehand) found.add('radius');
    if (s.vector) found.add('closed');
  }
  return OPTIONAL_COLUMNS.filter((c) => found.has(c));
}

/** `decimals`, or more when the radius would keep fewer than {@link RADIUS_DIGITS} significant digits. */
export function radiusDecimals(radius: number, decimals: number): number {
  return Math.min(20, Math.max(decimals, RADIUS_DIGITS - 1 - Math.floor(Math.log10(radius))));
}

function decimalsOf(group: PointGroup, decimals: number): number {
  if (group === 'rayOrigins') return decimals;
  if (group === 't') return TIME_DECIMALS;
  if (group === 'pressure') return PRESSURE_DECIMALS;
  if (group === 'world') return WORLD_DECIMALS;
  return UNIT_DECIMALS;
}

/** Minimal quoting: only a field holding a comma, a quote or a line break is quoted (quotes doubled). */
export function quoteField(text: string): string {
  return /[",\r\n]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
}

function isMap(x: Iterable<CsvStroke> | ReadonlyMap<string, CsvStroke>): x is ReadonlyMap<string, CsvStroke> {
  return x instanceof Map;
}
