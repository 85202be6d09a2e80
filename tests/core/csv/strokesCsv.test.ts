import Papa from 'papaparse';
import { describe, expect, it } from 'vitest';
import { CsvFormatError } from '../../../src/core/csv/CsvFormatError';
import { minimalRowsBytes } from '../../../src/core/csv/minimalRows';
import { formatNumber } from '../../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../../src/core/csv/parseStrokesCsv';
import { type CsvStroke, emptyFreehand, OPTIONAL_COLUMNS } from '../../../src/core/csv/strokesCsvFormat';
import {
  columnsWithData,
  PRESSURE_DECIMALS,
  radiusDecimals,
  TIME_DECIMALS,
  UNIT_DECIMALS,
  WORLD_DECIMALS,
  writeStrokesCsv,
} from '../../../src/core/csv/writeStrokesCsv';

const lines = (...rows: string[]) => `${rows.join('\n')}\n`;

/** A small file with both stages, rays on the freehand rows and stroke attributes. */
const FIXTURE = lines(
  'stroke_id,stage,kind,point_index,x,y,z,ox,oy,oz,dx,dy,dz,color,closed',
  'a,freehand,,0,0,0,0,0,0,1,0,0,-1,#FF8800,',
  'a,freehand,,1,1,0.5,0,1,0.5,1,0,0,-1,,',
  'a,freehand,,2,2,0,0,2,0,1,0,0,-1,,',
  'a,vector,key,0,0,0,0,,,,,,,,0',
  'a,vector,key,1,2,0,0,,,,,,,,0',
  'a,vector,curve,0,0,0,0,,,,,,,,0',
  'a,vector,curve,1,1,0.4,0,,,,,,,,0',
  'a,vector,curve,2,2,0,0,,,,,,,,0',
  'b,freehand,,1,5,5,5,0,0,0,0,0,1,,',
  'b,freehand,,0,4,4,4,0,0,0,0,0,1,,',
);

function parseError(text: string, fileName = 'strokes.csv'): CsvFormatError {
  try {
    parseStrokesCsv(text, fileName);
  } catch (error) {
    expect(error).toBeInstanceOf(CsvFormatError);
    return error as CsvFormatError;
  }
  throw new Error('expected a CsvFormatError');
}

const HEADER = 'stroke_id,stage,kind,point_index,x,y,z';

describe('parseStrokesCsv: a good file', () => {
  it('reads strokes by id, both stages, in point_index order', () => {
    const parsed = parseStrokesCsv(FIXTURE, 'fixture.csv');
    expect([...parsed.strokes.keys()]).toEqual(['a', 'b']);
    expect(parsed.warnings).toEqual([]);
    expect(parsed.optionalColumns).toEqual(['ox', 'oy', 'oz', 'dx', 'dy', 'dz', 'color', 'closed']);
    const a = parsed.strokes.get('a')!;
    expect(a.color).toBe('#ff8800');
    expect(a.layer).toBeNull();
    expect([...a.freehand!.points]).toEqual([0, 0, 0, 1, 0.5, 0, 2, 0, 0]);
    expect([...a.freehand!.rayOrigins!]).toEqual([0, 0, 1, 1, 0.5, 1, 2, 0, 1]);
    expect([...a.freehand!.rayDirections!]).toEqual([0, 0, -1, 0, 0, -1, 0, 0, -1]);
    expect(a.freehand!.normals).toBeNull();
    expect(a.freehand!.t).toBeNull();
    expect([...a.vector!.keys]).toEqual([0, 0, 0, 2, 0, 0]);
    expect([...a.vector!.curve]).toEqual([0, 0, 0, 1, 0.4, 0, 2, 0, 0]);
    expect(a.vector!.closed).toBe(false);
    expect(a.vector!.keyNormals).toBeNull();
    // The colour is on a freehand row only: the vector rows have none of their own.
    expect(a.vector!.color).toBeNull();
    // Rows of b came in reverse order.
    const b = parsed.strokes.get('b')!;
    expect([...b.freehand!.points]).toEqual([4, 4, 4, 5, 5, 5]);
    expect(b.vector).toBeNull();
  });

  it('does not depend on the order of the columns', () => {
    const rows = FIXTURE.trim()
      .split('\n')
      .map((l) => l.split(','));
    // Reverse the columns and move x to the front.
    const order = rows[0].map((_, i) => i).reverse();
    order.unshift(...order.splice(order.indexOf(4), 1));
    const shuffled = lines(...rows.map((r) => order.map((i) => r[i]).join(',')));
    expect(shuffled.split('\n')[0]).toBe('x,closed,color,dz,dy,dx,oz,oy,ox,z,y,point_index,kind,stage,stroke_id');
    expect(parseStrokesCsv(shuffled).strokes).toEqual(parseStrokesCsv(FIXTURE).strokes);
  });

  it('reads CRLF line endings and a UTF-8 byte order mark', () => {
    const crlf = `\uFEFF${FIXTURE.replace(/\n/g, '\r\n')}`;
    expect(parseStrokesCsv(crlf).strokes).toEqual(parseStrokesCsv(FIXTURE).strokes);
    // The BOM must not end up in the first column's name.
    expect(parseStrokesCsv(`\uFEFF${HEADER}\r\ns,freehand,,0,1,2,3`).strokes.get('s')).toBeTruthy();
  });

  it('accepts header names in any case, blank rows, spaces around numbers, quoted fields', () => {
    const text = lines(
      'Stroke_ID, STAGE ,kind,point_index,x,y,z',
      '',
      '"id, with ""comma""",freehand,,0, 1.5 ,-2e-3,+3',
      ',,,,,,',
      '"id, with ""comma""",freehand,,1,.5,2.,0',
    );
    const s = parseStrokesCsv(text).strokes.get('id, with "comma"')!;
    expect([...s.freehand!.points]).toEqual([1.5, -0.002, 3, 0.5, 2, 0]);
  });

  it('ignores unknown columns with a warning naming the file', () => {
    const parsed = parseStrokesCsv(lines(`${HEADER},Comment,extra`, 's,freehand,,0,1,2,3,hello,'), 'mine.csv');
    expect(parsed.warnings).toEqual([
      'mine.csv: column "Comment" is not part of the strokes CSV format and is ignored',
      'mine.csv: column "extra" is not part of the strokes CSV format and is ignored',
    ]);
    expect(parsed.strokes.get('s')!.freehand!.points).toEqual(new Float64Array([1, 2, 3]));
  });

  it('does not need a kind column when there are only freehand rows', () => {
    const parsed = parseStrokesCsv(lines('stroke_id,stage,point_index,x,y,z', 's,freehand,0,1,2,3'));
    expect(parsed.strokes.get('s')!.freehand!.points).toEqual(new Float64Array([1, 2, 3]));
  });

  it('reads all optional point columns, key normals, layer and closed', () => {
    const text = lines(
      `${HEADER},nx,ny,nz,u,v,t_ms,pressure,layer,closed`,
      's,freehand,,0,1,2,3,0,0,1,0.25,0.75,0,0.5,Layer 1,',
      's,freehand,,1,4,5,6,0,1,0,0.5,1,16.667,1,Layer 1,',
      's,vector,key,0,1,2,3,0,0,1,,,,,,1',
      's,vector,curve,0,1,2,3,,,,,,,,,1',
    );
    const s = parseStrokesCsv(text).strokes.get('s')!;
    expect(s.layer).toBe('Layer 1');
    expect([...s.freehand!.normals!]).toEqual([0, 0, 1, 0, 1, 0]);
    expect([...s.freehand!.uvs!]).toEqual([0.25, 0.75, 0.5, 1]);
    expect([...s.freehand!.t!]).toEqual([0, 16.667]);
    expect([...s.freehand!.pressure!]).toEqual([0.5, 1]);
    expect(s.freehand!.rayDirections).toBeNull();
    expect([...s.vector!.keyNormals!]).toEqual([0, 0, 1]);
    expect(s.vector!.closed).toBe(true);
    // A file without the newer columns: no radius, no world coordinates.
    expect(s.radius).toBeNull();
    expect(s.freehand!.world).toBeNull();
    expect(s.vector!.keyWorld).toBeNull();
    expect(s.vector!.curveWorld).toBeNull();
  });

  it('reads a colour per stage: the freehand rows on the stroke, the vector rows on the vector', () => {
    const text = lines(
      `${HEADER},color,closed`,
      's,freehand,,0,1,2,3,#FF0000,',
      's,freehand,,1,4,5,6,,',
      's,vector,key,0,1,2,3,#00ff00,0',
      's,vector,curve,0,1,2,3,#00ff00,0',
      's,vector,curve,1,4,5,6,#00ff00,0',
      // A curve alone: its colour is the stroke's too.
      'c,vector,key,0,1,2,3,#0000ff,1',
      'c,vector,curve,0,1,2,3,,1',
    );
    const parsed = parseStrokesCsv(text);
    expect(parsed.warnings).toEqual([]);
    const s = parsed.strokes.get('s')!;
    expect(s.color).toBe('#ff0000');
    expect(s.vector!.color).toBe('#00ff00');
    const c = parsed.strokes.get('c')!;
    expect(c.color).toBe('#0000ff');
    expect(c.vector!.color).toBe('#0000ff');
    // Written back, each stage has its own colour again, on every row.
    expect(writeStrokesCsv(parsed.strokes, { decimals: 3, columns: parsed.optionalColumns })).toBe(
      lines(
        `${HEADER},color,closed`,
        's,freehand,,0,1,2,3,#ff0000,',
        's,freehand,,1,4,5,6,#ff0000,',
        's,vector,key,0,1,2,3,#00ff00,0',
        's,vector,curve,0,1,2,3,#00ff00,0',
        's,vector,curve,1,4,5,6,#00ff00,0',
        'c,vector,key,0,1,2,3,#0000ff,1',
        'c,vector,curve,0,1,2,3,#0000ff,1',
      ),
    );
  });

  it('reads radius on freehand rows and world coordinates on every kind of row', () => {
    const text = lines(
      `${HEADER},world_x,world_y,world_z,radius,closed`,
      's,freehand,,0,1,2,3,500001,4999997,2,0.02,',
      's,freehand,,1,4,5,6,500004,4999994,5,0.02,',
      // Radius is the brush's: ignored on vector rows, whatever they say.
      's,vector,key,0,1,2,3,500001,4999997,2,9,0',
      's,vector,curve,0,1,2,3,500001,4999997,2,,0',
      's,vector,curve,1,4,5,6,500004,4999994,5,,0',
      // World coordinates on the keys only.
      'c,vector,key,0,1,2,3,1,2,3,,0',
      'c,vector,curve,0,1,2,3,,,,,0',
    );
    const parsed = parseStrokesCsv(text);
    expect(parsed.optionalColumns).toEqual(['world_x', 'world_y', 'world_z', 'radius', 'closed']);
    const s = parsed.strokes.get('s')!;
    expect(s.radius).toBe(0.02);
    expect([...s.freehand!.world!]).toEqual([500001, 4999997, 2, 500004, 4999994, 5]);
    expect([...s.vector!.keyWorld!]).toEqual([500001, 4999997, 2]);
    expect([...s.vector!.curveWorld!]).toEqual([500001, 4999997, 2, 500004, 4999994, 5]);
    const c = parsed.strokes.get('c')!;
    expect(c.radius).toBeNull();
    expect([...c.vector!.keyWorld!]).toEqual([1, 2, 3]);
    expect(c.vector!.curveWorld).toBeNull();
    expect(writeStrokesCsv(parsed.strokes, { decimals: 3, columns: parsed.optionalColumns })).toBe(
      text.replace(',9,0', ',,0'),
    );
  });
});

describe('parseStrokesCsv: precise errors', () => {
  const cases: [string, string, string][] = [
    ['an empty file', '', 'strokes.csv: the file is empty'],
    ['a file of blank lines', '\n  \r\n', 'strokes.csv: the file is empty'],
    ['a header only', lines(HEADER), 'strokes.csv: the file has a header row but no data rows'],
    [
      'a missing required column',
      lines('stroke_id,stage,kind,point_index,x,z', 's,freehand,,0,1,2'),
      'strokes.csv: row 1, column "y": required column is missing from the header',
    ],
    [
      'several missing required columns',
      lines('stroke_id,stage,x', 's,freehand,1'),
      'strokes.csv: row 1: required columns "point_index", "y", "z" are missing from the header',
    ],
    [
      'a column named twice',
      lines(`${HEADER},X`, 's,freehand,,0,1,2,3,4'),
      'strokes.csv: row 1, column "x": the header names this column twice (columns 5 and 8)',
    ],
    [
      'a column without a name',
      lines(`${HEADER},`, 's,freehand,,0,1,2,3,4'),
      "strokes.csv: row 1: the header's column 8 has no name",
    ],
    [
      'an incomplete group in the header',
      lines(`${HEADER},dx,dz`, 's,freehand,,0,1,2,3,0,1'),
      'strokes.csv: row 1, column "dy": missing from the header, which has dx, dz: dx, dy, dz come together',
    ],
    [
      'a non-numeric coordinate',
      lines(HEADER, 's,freehand,,0,1,2,3', 's,freehand,,1,1,abc,3'),
      'strokes.csv: row 3, column "y": "abc" is not a number',
    ],
    ['NaN', lines(HEADER, 's,freehand,,0,NaN,2,3'), 'strokes.csv: row 2, column "x": "NaN" is not a finite number'],
    [
      'Infinity',
      lines(HEADER, 's,freehand,,0,1,-Infinity,3'),
      'strokes.csv: row 2, column "y": "-Infinity" is not a finite number',
    ],
    [
      'an overflowing number',
      lines(HEADER, 's,freehand,,0,1,2,1e999'),
      'strokes.csv: row 2, column "z": "1e999" is out of range (not a finite number)',
    ],
    [
      'an empty coordinate',
      lines(HEADER, 's,freehand,,0,1,,3'),
      'strokes.csv: row 2, column "y": is empty: a number is needed',
    ],
    ['hex', lines(HEADER, 's,freehand,,0,0x10,2,3'), 'strokes.csv: row 2, column "x": "0x10" is not a number'],
    [
      'a fractional point index',
      lines(HEADER, 's,freehand,,1.5,1,2,3'),
      'strokes.csv: row 2, column "point_index": "1.5" is not a point index (a whole number from 0)',
    ],
    [
      'a negative point index',
      lines(HEADER, 's,freehand,,-1,1,2,3'),
      'strokes.csv: row 2, column "point_index": "-1" is not a point index (a whole number from 0)',
    ],
    [
      'a duplicate point index',
      lines(HEADER, 's,freehand,,0,1,2,3', 's,freehand,,1,1,2,3', 's,freehand,,1,1,2,3'),
      'strokes.csv: row 4, column "point_index": stroke "s" freehand point 1 is given twice (also on row 3)',
    ],
    [
      'a gap in the point indices',
      lines(HEADER, 's,freehand,,0,1,2,3', 's,freehand,,1,1,2,3', 's,freehand,,3,1,2,3'),
      'strokes.csv: row 4, column "point_index": stroke "s" freehand has no point 2 (this row is point 3, the previous is 1)',
    ],
    [
      'indices not starting at 0',
      lines(HEADER, 's,freehand,,1,1,2,3', 's,freehand,,2,1,2,3'),
      'strokes.csv: row 2, column "point_index": stroke "s" freehand starts at point 1: point_index counts from 0',
    ],
    [
      'a gap in the curve rows',
      lines(HEADER, 's,vector,key,0,1,2,3', 's,vector,curve,0,1,2,3', 's,vector,curve,2,1,2,3'),
      'strokes.csv: row 4, column "point_index": stroke "s" curve has no point 1 (this row is point 2, the previous is 0)',
    ],
    [
      'an unknown stage',
      lines(HEADER, 's,sketch,,0,1,2,3'),
      'strokes.csv: row 2, column "stage": "sketch" is not a stage: use freehand or vector',
    ],
    [
      'an empty stage',
      lines(HEADER, 's,,,0,1,2,3'),
      'strokes.csv: row 2, column "stage": (empty) is not a stage: use freehand or vector',
    ],
    [
      'an unknown kind',
      lines(HEADER, 's,vector,control,0,1,2,3'),
      'strokes.csv: row 2, column "kind": "control" is not a kind of vector row: use key or curve',
    ],
    [
      'a kind on a freehand row',
      lines(HEADER, 's,freehand,key,0,1,2,3'),
      'strokes.csv: row 2, column "kind": is "key" on a freehand row: freehand rows leave kind empty',
    ],
    [
      'vector rows without a kind column',
      lines('stroke_id,stage,point_index,x,y,z', 's,vector,0,1,2,3'),
      'strokes.csv: row 2, column "kind": vector rows need a kind (key or curve), and the header has no "kind" column',
    ],
    [
      'keys without a curve',
      lines(HEADER, 's,vector,key,0,1,2,3'),
      'strokes.csv: row 2, column "kind": stroke "s" has key rows but no curve rows: a vector stroke needs both',
    ],
    [
      'rays on some rows only',
      lines(`${HEADER},dx,dy,dz`, 's,freehand,,0,1,2,3,0,0,1', 's,freehand,,1,1,2,3,,,', 't,freehand,,0,1,2,3,,,'),
      'strokes.csv: row 3, column "dx": stroke "s" has ray directions (dx, dy, dz) on its freehand row 2 but not on this one: give them on every freehand row of a stroke or on none',
    ],
    [
      'rays missing on the first row only',
      lines(`${HEADER},t_ms`, 's,freehand,,0,1,2,3,', 's,freehand,,1,1,2,3,5'),
      'strokes.csv: row 2, column "t_ms": stroke "s" has times (t_ms) on its freehand row 3 but not on this one: give them on every freehand row of a stroke or on none',
    ],
    [
      'a half-filled group',
      lines(`${HEADER},nx,ny,nz`, 's,freehand,,0,1,2,3,0,,1'),
      'strokes.csv: row 2, column "ny": is empty while "nx" is given: nx, ny, nz come together',
    ],
    [
      'too few fields',
      lines(HEADER, 's,freehand,,0,1,2'),
      'strokes.csv: row 2: 6 fields, but the header (row 1) has 7 columns',
    ],
    [
      'too many fields',
      lines(HEADER, 's,freehand,,0,1,2,3,'),
      'strokes.csv: row 2: 8 fields, but the header (row 1) has 7 columns',
    ],
    [
      'an empty stroke id',
      lines(HEADER, ',freehand,,0,1,2,3'),
      'strokes.csv: row 2, column "stroke_id": is empty: every row needs a stroke id',
    ],
    [
      'a malformed colour',
      lines(`${HEADER},color`, 's,freehand,,0,1,2,3,red'),
      'strokes.csv: row 2, column "color": "red" is not a colour of the form #rrggbb',
    ],
    [
      'two colours for one stroke',
      lines(`${HEADER},color`, 's,freehand,,0,1,2,3,#ff0000', 's,freehand,,1,1,2,3,#00FF00'),
      'strokes.csv: row 3, column "color": "#00ff00" differs from "#ff0000" on row 2: stroke "s" has one color',
    ],
    [
      'two colours within the vector rows',
      lines(
        `${HEADER},color`,
        's,freehand,,0,1,2,3,#ff0000',
        's,vector,key,0,1,2,3,#00ff00',
        's,vector,curve,0,1,2,3,#00ff00',
        's,vector,curve,1,1,2,3,#0000ff',
      ),
      'strokes.csv: row 5, column "color": "#0000ff" differs from "#00ff00" on row 3: stroke "s" has one color',
    ],
    [
      'closed not 0 or 1',
      lines(`${HEADER},closed`, 's,vector,key,0,1,2,3,yes', 's,vector,curve,0,1,2,3,yes'),
      'strokes.csv: row 2, column "closed": "yes" is not 0 or 1',
    ],
    [
      'world columns incomplete in the header',
      lines(`${HEADER},world_x,world_y`, 's,freehand,,0,1,2,3,4,5'),
      'strokes.csv: row 1, column "world_z": missing from the header, which has world_x, world_y: world_x, world_y, world_z come together',
    ],
    [
      'a half-filled world group on a curve row',
      lines(`${HEADER},world_x,world_y,world_z`, 's,vector,key,0,1,2,3,4,5,6', 's,vector,curve,0,1,2,3,4,,6'),
      'strokes.csv: row 3, column "world_y": is empty while "world_x" is given: world_x, world_y, world_z come together',
    ],
    [
      'world coordinates on some key rows only',
      lines(
        `${HEADER},world_x,world_y,world_z`,
        's,vector,key,0,1,2,3,4,5,6',
        's,vector,key,1,1,2,3,,,',
        's,vector,curve,0,1,2,3,,,',
      ),
      'strokes.csv: row 3, column "world_x": stroke "s" has world coordinates (world_x, world_y, world_z) on its key row 2 but not on this one: give them on every key row of a stroke or on none',
    ],
    [
      'a non-numeric world coordinate',
      lines(`${HEADER},world_x,world_y,world_z`, 's,freehand,,0,1,2,3,4,north,6'),
      'strokes.csv: row 2, column "world_y": "north" is not a number',
    ],
    [
      'a non-numeric radius',
      lines(`${HEADER},radius`, 's,freehand,,0,1,2,3,0.01', 's,freehand,,1,1,2,3,wide'),
      'strokes.csv: row 3, column "radius": "wide" is not a number',
    ],
    [
      'a radius of 0',
      lines(`${HEADER},radius`, 's,freehand,,0,1,2,3,0'),
      'strokes.csv: row 2, column "radius": 0 is not a brush radius: it must be > 0 (model units)',
    ],
    [
      'two radii for one stroke',
      lines(`${HEADER},radius`, 's,freehand,,0,1,2,3,0.5', 's,freehand,,1,1,2,3,0.25'),
      'strokes.csv: row 3, column "radius": 0.25 differs from 0.5 on row 2: stroke "s" has one radius',
    ],
    [
      'an unclosed quote',
      lines(HEADER, 's,freehand,,0,1,2,3', '"s,freehand,,1,1,2,3'),
      'strokes.csv: row 3: a quoted field is not closed (Quoted field unterminated)',
    ],
  ];
  for (const [what, text, message] of cases) {
    it(`refuses ${what}`, () => {
      expect(parseError(text).message).toBe(message);
    });
  }

  it('keeps file, row and column apart on the error', () => {
    const error = parseError(lines(HEADER, 's,freehand,,0,1,abc,3'), 'data/strokes.csv');
    expect(error.fileName).toBe('data/strokes.csv');
    expect(error.row).toBe(2);
    expect(error.column).toBe('y');
    expect(error.message).toBe('data/strokes.csv: row 2, column "y": "abc" is not a number');
  });

  it('counts blank rows, so rows are the lines an editor shows', () => {
    const error = parseError(`${HEADER}\r\n\r\ns,freehand,,0,1,2,3\r\n\r\ns,freehand,,1,1,x,3\r\n`);
    expect(error.message).toBe('strokes.csv: row 5, column "y": "x" is not a number');
  });
});

describe('writeStrokesCsv', () => {
  const stroke = (id: string, n: number, seed: number): CsvStroke => {
    const value = (i: number) => Math.sin(seed * 12.9898 + i * 78.233) * 43.758;
    const array = (size: number, offset: number) =>
      Float64Array.from({ length: size * n }, (_, i) => value(i + offset));
    return {
      id,
      color: '#a1b2c3',
      layer: 'sketch, "first"',
      radius: 0.0123 * (seed + 1),
      freehand: {
        points: array(3, 0),
        normals: array(3, 100).map((x) => x / 50),
        uvs: array(2, 200).map((x) => Math.abs(x) / 50),
        rayOrigins: array(3, 300),
        rayDirections: array(3, 400).map((x) => x / 50),
        t: Float64Array.from({ length: n }, (_, i) => i * 16.6667),
        pressure: Float64Array.from({ length: n }, (_, i) => (i % 7) / 7),
        world: array(3, 800).map((x) => x * 1e4 + 5e6),
      },
      vector: {
        keys: array(3, 500).subarray(0, 6),
        keyNormals: array(3, 600).subarray(0, 6),
        keyWorld: array(3, 900).subarray(0, 6),
        curve: array(3, 700),
        curveWorld: array(3, 1000).map((x) => x - 3e5),
        closed: true,
      },
    };
  };

  it('writes the minimal format (inline snapshot)', () => {
    const strokes = parseStrokesCsv(FIXTURE).strokes;
    expect(writeStrokesCsv(strokes, { decimals: 3 })).toMatchInlineSnapshot(`
      "stroke_id,stage,kind,point_index,x,y,z
      a,freehand,,0,0,0,0
      a,freehand,,1,1,0.5,0
      a,freehand,,2,2,0,0
      a,vector,key,0,0,0,0
      a,vector,key,1,2,0,0
      a,vector,curve,0,0,0,0
      a,vector,curve,1,1,0.4,0
      a,vector,curve,2,2,0,0
      b,freehand,,0,4,4,4
      b,freehand,,1,5,5,5
      "
    `);
  });

  it('writes optional columns (inline snapshot)', () => {
    const s: CsvStroke = {
      id: 'x,1',
      color: '#00AAff',
      layer: null,
      radius: null,
      freehand: {
        points: new Float64Array([0.12345, -1.5, 2, 3, 4, 5]),
        normals: null,
        uvs: null,
        rayOrigins: new Float64Array([0, 0, 10, 3, 4, 10]),
        rayDirections: new Float64Array([0.1234567, 0, -1, 0, 0, -1]),
        t: new Float64Array([0, 8.33333]),
        pressure: null,
        world: null,
      },
      vector: {
        keys: new Float64Array([0, 0, 0]),
        keyNormals: null,
        curve: new Float64Array([0, 0, 0, 1, 1, 1]),
        closed: false,
      },
    };
    expect(writeStrokesCsv([s], { decimals: 2, columns: columnsWithData([s]) })).toMatchInlineSnapshot(`
      "stroke_id,stage,kind,point_index,x,y,z,ox,oy,oz,dx,dy,dz,t_ms,color,closed
      "x,1",freehand,,0,0.12,-1.5,2,0,0,10,0.123457,0,-1,0,#00aaff,
      "x,1",freehand,,1,3,4,5,3,4,10,0,0,-1,8.333,#00aaff,
      "x,1",vector,key,0,0,0,0,,,,,,,,#00aaff,0
      "x,1",vector,curve,0,0,0,0,,,,,,,,#00aaff,0
      "x,1",vector,curve,1,1,1,1,,,,,,,,#00aaff,0
      "
    `);
  });

  it('writes layer names and ids a spreadsheet would run as formulas after a quote, and reads them back', () => {
    const risky = { ...stroke('=1+1', 2, 1), layer: '=HYPERLINK("http://x","y")', vector: null };
    const quoted = { ...stroke("'kept", 2, 2), layer: '@SUM(A1)', vector: null };
    const text = writeStrokesCsv([risky, quoted], { decimals: 3, columns: ['layer'] });
    const cells = text
      .split('\n')
      .slice(1)
      .filter(Boolean)
      .map((line) => Papa.parse<string[]>(line).data[0]);
    // No cell starts as a formula: the id (first) and the layer (last) begin with the quote.
    for (const row of cells) {
      expect(row[0].startsWith("'")).toBe(true);
      expect(row.at(-1)!.startsWith("'")).toBe(true);
    }
    const parsed = parseStrokesCsv(text);
    expect([...parsed.strokes.keys()]).toEqual(['=1+1', "'kept"]);
    expect(parsed.strokes.get('=1+1')!.layer).toBe('=HYPERLINK("http://x","y")');
    expect(parsed.strokes.get("'kept")!.layer).toBe('@SUM(A1)');
    // A quote that escapes nothing (another tool's text) is the text's own.
    const foreign = parseStrokesCsv("stroke_id,stage,kind,point_index,x,y,z,layer\n'A,freehand,,0,0,0,0,'B\n");
    expect(foreign.strokes.get("'A")!.layer).toBe("'B");
  });

  it('writes minimal rows byte for byte as minimalRowsBytes counts them', () => {
    const s = stroke('s7', 25, 1);
    const text = writeStrokesCsv([s], { decimals: 4 });
    const body = new TextEncoder().encode(text.slice(text.indexOf('\n') + 1)).length;
    const f = s.freehand!;
    const v = s.vector!;
    expect(body).toBe(
      minimalRowsBytes('s7', 'freehand', '', f.points, 3, 4) +
        minimalRowsBytes('s7', 'vector', 'key', v.keys, 3, 4) +
        minimalRowsBytes('s7', 'vector', 'curve', v.curve, 3, 4),
    );
  });

  for (const decimals of [0, 3, 6, 9]) {
    it(`round-trips exactly at ${decimals} decimals, all columns`, () => {
      const first = stroke('first', 30, 1);
      first.vector!.color = '#00ff7f';
      const strokes = [first, stroke('second "quoted"', 5, 2), { ...stroke('third', 1, 3), vector: null }];
      const text = writeStrokesCsv(strokes, { decimals, columns: OPTIONAL_COLUMNS });
      const parsed = parseStrokesCsv(text);
      const round = (a: Float64Array | null, places: number) =>
        a ? a.map((x) => Number(formatNumber(x, places))) : null;
      for (const s of strokes) {
        const p = parsed.strokes.get(s.id)!;
        expect(p.color).toBe(s.color);
        expect(p.layer).toBe(s.layer);
        const f = s.freehand!;
        expect(p.freehand).toEqual({
          points: round(f.points, decimals),
          normals: round(f.normals, UNIT_DECIMALS),
          uvs: round(f.uvs, UNIT_DECIMALS),
          rayOrigins: round(f.rayOrigins, decimals),
          rayDirections: round(f.rayDirections, UNIT_DECIMALS),
          t: round(f.t, TIME_DECIMALS),
          pressure: round(f.pressure, PRESSURE_DECIMALS),
          world: round(f.world, WORLD_DECIMALS),
        });
        expect(p.radius).toBe(Number(formatNumber(s.radius!, radiusDecimals(s.radius!, decimals))));
        expect(Math.abs(p.radius! - s.radius!)).toBeLessThanOrEqual(5e-4 * s.radius!);
        if (s.vector) {
          expect(p.vector).toEqual({
            keys: round(s.vector.keys, decimals),
            keyNormals: round(s.vector.keyNormals, UNIT_DECIMALS),
            keyWorld: round(s.vector.keyWorld!, WORLD_DECIMALS),
            curve: round(s.vector.curve, decimals),
            curveWorld: round(s.vector.curveWorld!, WORLD_DECIMALS),
            closed: true,
            // The vector rows are written in the curve's own colour, else in the stroke's.
            color: s.vector.color ?? s.color,
          });
        } else {
          expect(p.vector).toBeNull();
        }
      }
      // Writing what was read gives the same text again.
      expect(writeStrokesCsv(parsed.strokes, { decimals, columns: parsed.optionalColumns })).toBe(text);
    });
  }

  it('writes radius and world columns (inline snapshot), minimal rows unchanged', () => {
    const s: CsvStroke = {
      id: 'g',
      color: null,
      layer: 'dip',
      radius: 0.00012345,
      freehand: {
        ...emptyFreehand(2),
        points: new Float64Array([500000.1234, 5000000.5, 0, 500001, 5000001, 1]),
        world: new Float64Array([500000.12345, 5000000.00049, 100, 500001, 4999999, 101.0006]),
      },
      vector: {
        keys: new Float64Array([500000.1234, 5000000.5, 0]),
        keyNormals: null,
        keyWorld: new Float64Array([500000.1234, 5000000.5, 0]),
        curve: new Float64Array([500000.1234, 5000000.5, 0]),
        curveWorld: null,
        closed: false,
      },
    };
    const text = writeStrokesCsv([s], { decimals: 2, columns: columnsWithData([s]) });
    expect(text).toMatchInlineSnapshot(`
      "stroke_id,stage,kind,point_index,x,y,z,world_x,world_y,world_z,layer,radius,closed
      g,freehand,,0,500000.12,5000000.5,0,500000.123,5000000,100,dip,0.0001234,
      g,freehand,,1,500001,5000001,1,500001,4999999,101.001,dip,0.0001234,
      g,vector,key,0,500000.12,5000000.5,0,500000.123,5000000.5,0,dip,,0
      g,vector,curve,0,500000.12,5000000.5,0,,,,dip,,0
      "
    `);
    const minimal = writeStrokesCsv([s], { decimals: 2 });
    const body = (t: string) => t.split('\n').map((l) => l.split(',').slice(0, 7).join(','));
    expect(body(text).slice(1)).toEqual(body(minimal).slice(1));
  });

  it('refuses values it could not read back', () => {
    const s = stroke('bad', 3, 1);
    s.freehand!.points[4] = Number.NaN;
    expect(() => writeStrokesCsv([s], { decimals: 3 })).toThrow(
      'writeStrokesCsv: stroke "bad": freehand point 1 y is NaN',
    );
    expect(() =>
      writeStrokesCsv([{ ...stroke('c', 1, 1), color: 'red' }], { decimals: 3, columns: ['color'] }),
    ).toThrow('stroke "c" has the colour "red", not #rrggbb');
    const greenVector = stroke('v', 1, 1);
    greenVector.vector!.color = 'green';
    expect(() => writeStrokesCsv([greenVector], { decimals: 3, columns: ['color'] })).toThrow(
      'writeStrokesCsv: stroke "v" has the colour "green", not #rrggbb',
    );
    expect(() => writeStrokesCsv([{ ...stroke('r', 1, 1), radius: -1 }], { decimals: 3 })).toThrow(
      'writeStrokesCsv: stroke "r" has the radius -1, not a number > 0',
    );
    expect(() => writeStrokesCsv([], { decimals: 3, columns: ['nx', 'ny'] })).toThrow(
      'nx, ny, nz come together (nz missing)',
    );
  });
});
