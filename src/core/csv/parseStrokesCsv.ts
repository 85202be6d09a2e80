import Papa from 'papaparse';
import {
  MAX_ABS_COORDINATE,
  MAX_CSV_CHARS,
  MAX_CSV_COLUMNS,
  MAX_CSV_ROWS,
  MAX_CSV_TEXT_CELL,
  MAX_UNKNOWN_COLUMN_WARNINGS,
} from '../files/drawingLimits';
import { CsvFormatError } from './CsvFormatError';
import { unescapeFormula } from './formulaCells';
import {
  type CsvFreehand,
  type CsvStroke,
  type CsvVector,
  emptyFreehand,
  GROUPS_OF_ROW,
  KNOWN_COLUMNS,
  OPTIONAL_COLUMNS,
  type ParsedStrokesCsv,
  POINT_GROUP_LABELS,
  POINT_GROUP_NAMES,
  POINT_GROUPS,
  type PointGroup,
  REQUIRED_COLUMNS,
  STAGES,
  type Stage,
  VECTOR_KINDS,
  type VectorKind,
} from './strokesCsvFormat';

/**
 * Reads a strokes CSV (see `strokesCsvFormat.ts`) into strokes by id, checking everything: a problem throws
 * a {@link CsvFormatError} naming the file, the row and the column. Unknown columns are ignored with a
 * warning. Accepts a UTF-8 byte order mark and CRLF line endings; blank rows are skipped.
 *
 * Splitting is papaparse's (RFC 4180 quoting, embedded commas, quotes and newlines); the checks are ours.
 *
 * @param text the file's contents.
 * @param fileName the name messages start with.
 */
export function parseStrokesCsv(text: string, fileName = 'strokes.csv'): ParsedStrokesCsv {
  const fail = (row: number | null, column: string | null, problem: string): never => {
    throw new CsvFormatError(fileName, row, column, problem);
  };
  if (text.length > MAX_CSV_CHARS) fail(null, null, `the file is larger than ${MAX_CSV_CHARS / 1024 ** 2} MiB`);
  const body = text.charCodeAt(0) === 0xfeff ? text.slice(1) : text;
  if (body.trim() === '') fail(null, null, 'the file is empty');

  // Row by row (papaparse's step), so that no array of every row is held: the rows' memory is the limit.
  // No header mode and no skipping of empty lines: the n-th record is row n, as the messages count.
  let read: { header: Header; builder: StrokesBuilder } | null = null;
  let row = 0;
  let dataRows = 0;
  Papa.parse<string[]>(body, {
    delimiter: ',',
    header: false,
    skipEmptyLines: false,
    step: (result) => {
      row++;
      if (row > MAX_CSV_ROWS) fail(row, null, `the file has more than ${MAX_CSV_ROWS.toLocaleString('en-US')} rows`);
      const quoteError = result.errors.find((e) => e.type === 'Quotes');
      if (quoteError) fail(row, null, `a quoted field is not closed (${quoteError.message})`);
      const fields = result.data;
      if (isBlank(fields)) return;
      if (!read) {
        const header = readHeader(fields, row, fail);
        read = { header, builder: new StrokesBuilder(header, fail) };
        return;
      }
      dataRows++;
      read.builder.addRow(fields, row);
    },
  });
  if (!read) return fail(null, null, 'the file is empty');
  const { header, builder } = read as { header: Header; builder: StrokesBuilder };
  if (dataRows === 0) fail(null, null, 'the file has a header row but no data rows');
  const warnings = unknownColumnWarnings(header.unknown, fileName);

  return {
    fileName,
    strokes: builder.finish(),
    optionalColumns: OPTIONAL_COLUMNS.filter((c) => header.index.has(c)),
    warnings,
  };
}

type Fail = (row: number | null, column: string | null, problem: string) => never;

interface Header {
  row: number;
  /** Lower-case column name → field position. */
  index: Map<string, number>;
  width: number;
  unknown: string[];
  groups: PointGroup[];
}

/** One warning per unknown column, or one for all of them when there are many (a file must not flood the messages). */
function unknownColumnWarnings(unknown: readonly string[], fileName: string): string[] {
  if (unknown.length <= MAX_UNKNOWN_COLUMN_WARNINGS)
    return unknown.map(
      (name) => `${fileName}: column "${clip(name)}" is not part of the strokes CSV format and is ignored`,
    );
  const shown = unknown.slice(0, MAX_UNKNOWN_COLUMN_WARNINGS).map((name) => `"${clip(name)}"`);
  return [
    `${fileName}: ${unknown.length} columns (${shown.join(', ')}, …) are not part of the strokes CSV format and are ignored`,
  ];
}

function readHeader(fields: string[], row: number, fail: Fail): Header {
  if (fields.length > MAX_CSV_COLUMNS)
    fail(
      row,
      null,
      `the header has ${fields.length.toLocaleString('en-US')} columns; at most ${MAX_CSV_COLUMNS} are read`,
    );
  const index = new Map<string, number>();
  const unknown: string[] = [];
  fields.forEach((raw, position) => {
    const name = raw.trim().toLowerCase();
    if (name === '') fail(row, null, `the header's column ${position + 1} has no name`);
    const previous = index.get(name);
    if (previous !== undefined) {
      fail(row, name, `the header names this column twice (columns ${previous + 1} and ${position + 1})`);
    }
    index.set(name, position);
    if (!KNOWN_COLUMNS.includes(name)) unknown.push(raw.trim());
  });
  const missing = REQUIRED_COLUMNS.filter((c) => !index.has(c));
  if (missing.length === 1) fail(row, missing[0], 'required column is missing from the header');
  if (missing.length > 1) {
    fail(row, null, `required columns ${missing.map((c) => `"${c}"`).join(', ')} are missing from the header`);
  }
  const groups: PointGroup[] = [];
  for (const group of POINT_GROUP_NAMES) {
    const columns: readonly string[] = POINT_GROUPS[group];
    const present = columns.filter((c) => index.has(c));
    if (present.length === 0) continue;
    const absent = columns.find((c) => !index.has(c));
    if (absent)
      fail(
        row,
        absent,
        `missing from the header, which has ${present.join(', ')}: ${columns.join(', ')} come together`,
      );
    groups.push(group);
  }
  return { row, index, width: fields.length, unknown, groups };
}

/** One point row, kept until its group is complete and can be sorted by point_index. */
interface PointRow {
  row: number;
  index: number;
  x: number;
  y: number;
  z: number;
  /** Values of the optional groups this row has (absent: the row leaves the group's cells empty). */
  values: Partial<Record<PointGroup, number[]>>;
}

/** A stroke-level value (color, layer, closed) and the row it was first seen on, to name both in a conflict. */
interface Seen<T> {
  value: T;
  row: number;
}

interface StrokeRows {
  id: string;
  firstRow: number;
  freehand: PointRow[];
  key: PointRow[];
  curve: PointRow[];
  /** The freehand rows' colour, and the vector rows' (a curve may have its own). */
  color: Seen<string> | null;
  vectorColor: Seen<string> | null;
  layer: Seen<string> | null;
  radius: Seen<number> | null;
  closed: Seen<boolean> | null;
}

/** Collects rows per stroke and stage, then checks and packs them (sorting by point_index). */
class StrokesBuilder {
  private readonly strokes = new Map<string, StrokeRows>();

  constructor(
    private readonly header: Header,
    private readonly fail: Fail,
  ) {}

  addRow(fields: string[], row: number): void {
    const { header, fail } = this;
    if (fields.length !== header.width) {
      fail(row, null, `${fields.length} fields, but the header (row ${header.row}) has ${header.width} columns`);
    }
    const cell = (column: string): string => {
      const position = header.index.get(column);
      return position === undefined ? '' : fields[position];
    };
    // Text cells may carry the writer's formula escape (a leading '): see formulaCells.ts.
    const id = unescapeFormula(cell('stroke_id'));
    if (id.trim() === '') fail(row, 'stroke_id', 'is empty: every row needs a stroke id');
    if (id.length > MAX_CSV_TEXT_CELL) fail(row, 'stroke_id', `is longer than ${MAX_CSV_TEXT_CELL} characters`);
    const stage = cell('stage').trim().toLowerCase();
    if (!(STAGES as readonly string[]).includes(stage)) {
      fail(row, 'stage', `${quoteOrEmpty(cell('stage'))} is not a stage: use ${STAGES.join(' or ')}`);
    }
    const kind = this.readKind(stage as Stage, cell, row);
    const point: PointRow = {
      row,
      index: this.readIndex(cell('point_index'), row),
      x: this.readNumber(cell('x'), row, 'x'),
      y: this.readNumber(cell('y'), row, 'y'),
      z: this.readNumber(cell('z'), row, 'z'),
      values: {},
    };
    // Groups are read on the rows they apply to, and ignored on the others.
    const groups = this.groupsOf(kind === '' ? 'freehand' : kind);
    for (const group of groups) {
      const values = this.readGroup(group, cell, row);
      if (values) point.values[group] = values;
    }

    let stroke = this.strokes.get(id);
    if (!stroke) {
      stroke = {
        id,
        firstRow: row,
        freehand: [],
        key: [],
        curve: [],
        color: null,
        vectorColor: null,
        layer: null,
        radius: null,
        closed: null,
      };
      this.strokes.set(id, stroke);
    }
    (stage === 'freehand' ? stroke.freehand : kind === 'key' ? stroke.key : stroke.curve).push(point);

    const color = cell('color').trim();
    if (color !== '') {
      if (!/^#[0-9a-f]{6}$/i.test(color)) fail(row, 'color', `"${color}" is not a colour of the form #rrggbb`);
      if (stage === 'vector')
        stroke.vectorColor = this.agree(stroke, stroke.vectorColor, color.toLowerCase(), row, 'color');
      else stroke.color = this.agree(stroke, stroke.color, color.toLowerCase(), row, 'color');
    }
    const layer = unescapeFormula(cell('layer'));
    if (layer.length > MAX_CSV_TEXT_CELL) fail(row, 'layer', `is longer than ${MAX_CSV_TEXT_CELL} characters`);
    if (layer !== '') stroke.layer = this.agree(stroke, stroke.layer, layer, row, 'layer');
    const radius = cell('radius');
    if (stage === 'freehand' && radius.trim() !== '') {
      const value = this.readNumber(radius, row, 'radius');
      if (!(value > 0)) fail(row, 'radius', `${radius.trim()} is not a brush radius: it must be > 0 (model units)`);
      stroke.radius = this.agree(stroke, stroke.radius, value, row, 'radius');
    }
    const closed = cell('closed').trim();
    if (stage === 'vector' && closed !== '') {
      if (closed !== '0' && closed !== '1') fail(row, 'closed', `"${closed}" is not 0 or 1`);
      stroke.closed = this.agree(stroke, stroke.closed, closed === '1', row, 'closed');
    }
  }

  finish(): Map<string, CsvStroke> {
    const out = new Map<string, CsvStroke>();
    for (const s of this.strokes.values()) {
      out.set(s.id, {
        id: s.id,
        color: s.color?.value ?? s.vectorColor?.value ?? null,
        layer: s.layer?.value ?? null,
        radius: s.radius?.value ?? null,
        freehand: s.freehand.length > 0 ? this.packFreehand(s) : null,
        vector: s.key.length > 0 || s.curve.length > 0 ? this.packVector(s) : null,
      });
    }
    return out;
  }

  /** The header's groups that rows of this kind read. */
  private groupsOf(kind: 'freehand' | VectorKind): PointGroup[] {
    return this.header.groups.filter((g) => GROUPS_OF_ROW[kind].includes(g));
  }

  private readKind(stage: Stage, cell: (c: string) => string, row: number): VectorKind | '' {
    const raw = cell('kind');
    const kind = raw.trim().toLowerCase();
    if (stage === 'freehand') {
      if (kind !== '') this.fail(row, 'kind', `is "${raw}" on a freehand row: freehand rows leave kind empty`);
      return '';
    }
    if (!this.header.index.has('kind')) {
      this.fail(row, 'kind', 'vector rows need a kind (key or curve), and the header has no "kind" column');
    }
    if (!(VECTOR_KINDS as readonly string[]).includes(kind)) {
      this.fail(row, 'kind', `${quoteOrEmpty(raw)} is not a kind of vector row: use ${VECTOR_KINDS.join(' or ')}`);
    }
    return kind as VectorKind;
  }

  private readIndex(raw: string, row: number): number {
    const text = raw.trim();
    if (!/^\d+$/.test(text)) {
      this.fail(row, 'point_index', `${quoteOrEmpty(raw)} is not a point index (a whole number from 0)`);
    }
    const index = Number(text);
    if (!Number.isSafeInteger(index)) this.fail(row, 'point_index', `${text} is too large`);
    return index;
  }

  private readNumber(raw: string, row: number, column: string): number {
    const text = raw.trim();
    if (text === '') return this.fail(row, column, 'is empty: a number is needed');
    if (!NUMBER.test(text)) {
      if (NON_FINITE.test(text)) return this.fail(row, column, `"${text}" is not a finite number`);
      return this.fail(row, column, `"${raw}" is not a number`);
    }
    const value = Number(text);
    if (!Number.isFinite(value)) this.fail(row, column, `"${text}" is out of range (not a finite number)`);
    if (Math.abs(value) > MAX_ABS_COORDINATE) this.fail(row, column, `${text} is out of range (beyond ±1e12)`);
    return value;
  }

  /** The group's values, or null when the row leaves all its cells empty; half-filled is an error. */
  private readGroup(group: PointGroup, cell: (c: string) => string, row: number): number[] | null {
    const columns = POINT_GROUPS[group];
    const raws = columns.map((c) => cell(c));
    const filled = raws.findIndex((r) => r.trim() !== '');
    if (filled < 0) return null;
    const empty = raws.findIndex((r) => r.trim() === '');
    if (empty >= 0) {
      this.fail(
        row,
        columns[empty],
        `is empty while "${columns[filled]}" is given: ${columns.join(', ')} come together`,
      );
    }
    return raws.map((r, k) => this.readNumber(r, row, columns[k]));
  }

  private agree<T>(stroke: StrokeRows, seen: Seen<T> | null, value: T, row: number, column: string): Seen<T> {
    if (seen && seen.value !== value) {
      const shown = (v: T) => (typeof v === 'boolean' ? (v ? '1' : '0') : typeof v === 'number' ? String(v) : `"${v}"`);
      this.fail(
        row,
        column,
        `${shown(value)} differs from ${shown(seen.value)} on row ${seen.row}: stroke "${stroke.id}" has one ${column}`,
      );
    }
    return seen ?? { value, row };
  }

  private packFreehand(s: StrokeRows): CsvFreehand {
    const rows = this.ordered(s.freehand, s.id, 'freehand');
    const groups = this.consistentGroups(rows, s.id, 'freehand', this.groupsOf('freehand'));
    const f = emptyFreehand(rows.length, groups);
    rows.forEach((r, i) => {
      f.points[3 * i] = r.x;
      f.points[3 * i + 1] = r.y;
      f.points[3 * i + 2] = r.z;
      for (const g of groups) {
        const values = r.values[g]!;
        f[g]!.set(values, values.length * i);
      }
    });
    return f;
  }

  private packVector(s: StrokeRows): CsvVector {
    if (s.key.length === 0 || s.curve.length === 0) {
      const [has, lacks] = s.key.length > 0 ? ['key', 'curve'] : ['curve', 'key'];
      const first = (s.key.length > 0 ? s.key : s.curve)[0].row;
      this.fail(first, 'kind', `stroke "${s.id}" has ${has} rows but no ${lacks} rows: a vector stroke needs both`);
    }
    const keys = this.ordered(s.key, s.id, 'key');
    const keyGroups = this.consistentGroups(keys, s.id, 'key', this.groupsOf('key'));
    const curve = this.ordered(s.curve, s.id, 'curve');
    const curveGroups = this.consistentGroups(curve, s.id, 'curve', this.groupsOf('curve'));
    return {
      keys: xyzOf(keys),
      keyNormals: keyGroups.includes('normals') ? groupOf(keys, 'normals') : null,
      keyWorld: keyGroups.includes('world') ? groupOf(keys, 'world') : null,
      curve: xyzOf(curve),
      curveWorld: curveGroups.includes('world') ? groupOf(curve, 'world') : null,
      closed: s.closed?.value ?? false,
      color: s.vectorColor?.value ?? null,
    };
  }

  /** The rows sorted by point_index, which must run 0, 1, 2, … without repeats or gaps. */
  private ordered(rows: PointRow[], id: string, what: string): PointRow[] {
    const sorted = [...rows].sort((a, b) => a.index - b.index || a.row - b.row);
    for (let i = 0; i < sorted.length; i++) {
      const r = sorted[i];
      if (i > 0 && r.index === sorted[i - 1].index) {
        this.fail(
          r.row,
          'point_index',
          `stroke "${id}" ${what} point ${r.index} is given twice (also on row ${sorted[i - 1].row})`,
        );
      }
      if (r.index !== i) {
        const problem =
          i === 0
            ? `stroke "${id}" ${what} starts at point ${r.index}: point_index counts from 0`
            : `stroke "${id}" ${what} has no point ${i} (this row is point ${r.index}, the previous is ${i - 1})`;
        this.fail(r.row, 'point_index', problem);
      }
    }
    return sorted;
  }

  /** The optional groups all rows of a stroke stage have; a group on some rows only is an error. */
  private consistentGroups(
    rows: PointRow[],
    id: string,
    what: string,
    candidates: readonly PointGroup[],
  ): PointGroup[] {
    const inFileOrder = [...rows].sort((a, b) => a.row - b.row);
    const first = inFileOrder[0];
    if (!first) return [];
    for (const group of candidates) {
      const odd = inFileOrder.find((r) => (r.values[group] !== undefined) !== (first.values[group] !== undefined));
      if (!odd) continue;
      const [has, lacks] = first.values[group] ? [first, odd] : [odd, first];
      this.fail(
        lacks.row,
        POINT_GROUPS[group][0],
        `stroke "${id}" has ${POINT_GROUP_LABELS[group]} on its ${what} row ${has.row} but not on this one: give them on every ${what} row of a stroke or on none`,
      );
    }
    return candidates.filter((g) => first.values[g] !== undefined);
  }
}

/** Plain decimal numbers with an optional exponent; what `Number()` would also accept (hex, "") is refused. */
const NUMBER = /^[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?$/;
const NON_FINITE = /^[+-]?(?:nan|inf|infinity)$/i;

function xyzOf(rows: PointRow[]): Float64Array {
  const out = new Float64Array(3 * rows.length);
  rows.forEach((r, i) => {
    out[3 * i] = r.x;
    out[3 * i + 1] = r.y;
    out[3 * i + 2] = r.z;
  });
  return out;
}

/** The values of one group of rows that all have it, packed in row order. */
function groupOf(rows: PointRow[], group: PointGroup): Float64Array {
  const size = POINT_GROUPS[group].length;
  const out = new Float64Array(size * rows.length);
  rows.forEach((r, i) => {
    out.set(r.values[group]!, size * i);
  });
  return out;
}

function isBlank(fields: string[]): boolean {
  return fields.every((f) => f.trim() === '');
}

function quoteOrEmpty(raw: string): string {
  return raw.trim() === '' ? '(empty)' : `"${raw}"`;
}

/** A column name as a message quotes it: a hostile one can be megabytes long. */
function clip(name: string): string {
  return name.length > 40 ? `${name.slice(0, 40)}…` : name;
}
