import Papa from 'papaparse';
import { describe, expect, it } from 'vitest';
import { curveLength } from '../../../src/core/curves/measure';
import type { CurveRecord } from '../../../src/core/document/records';
import { CURVES_CSV_COLUMNS, type CurveCsvRow, curveRows, writeCurvesCsv } from '../../../src/core/export/curvesCsv';
import { ruleDocument } from './csvExportFixtures';

describe('curveRows', () => {
  const snapshot = ruleDocument();

  it('lists the visible curves in document order, with layer, colour, length, key count and source', () => {
    const rows = curveRows(snapshot, { includeHidden: false });
    expect(rows.map((r) => r.curveId)).toEqual(['curve:a', 'curve:b1', 'curve:b2', 'curve:c', 'curve:d', 'curve:h']);
    const a = rows[0];
    const record = snapshot.records.find((r) => r.id === 'curve:a') as CurveRecord;
    expect(a).toEqual({
      curveId: 'curve:a',
      layer: 'Layer 1',
      color: '#ff8000',
      closed: false,
      length: curveLength(record.points),
      area: null,
      keyCount: 2,
      sourceStroke: 'stroke:a',
    });
    // p(0) → p(0.5): (0.5, 0.25, −0.05) long.
    expect(a.length).toBeCloseTo(Math.hypot(0.5, 0.25, 0.05), 12);
    expect(rows[3].color).toBe('#008080');
  });

  it('adds hidden curves when asked, and asks for areas of closed curves only', () => {
    const asked: string[] = [];
    const rows = curveRows(snapshot, {
      includeHidden: true,
      lengthOf: (c) => c.points.length,
      areaOf: (id) => {
        asked.push(id);
        return 0.125;
      },
    });
    expect(rows.map((r) => r.curveId)).toEqual([
      'curve:a',
      'curve:b1',
      'curve:b2',
      'curve:c',
      'curve:d',
      'curve:h',
      'curve:drawn',
      'curve:hidden',
    ]);
    expect(asked).toEqual(['curve:drawn']);
    const drawn = rows.find((r) => r.curveId === 'curve:drawn')!;
    expect(drawn).toMatchObject({ closed: true, area: 0.125, keyCount: 3, sourceStroke: null, length: 21 });
    expect(drawn.layer).toBe('Notes, "old"');
    expect(rows.find((r) => r.curveId === 'curve:a')!.area).toBeNull();
  });
});

describe('writeCurvesCsv', () => {
  const rows: CurveCsvRow[] = [
    {
      curveId: 'curve:a',
      layer: 'Layer 1',
      color: '#FF8000',
      closed: false,
      length: 0.5612486080160912,
      area: null,
      keyCount: 2,
      sourceStroke: 'stroke:a',
    },
    {
      curveId: 'curve:drawn',
      layer: 'Notes, "old"',
      color: '#008080',
      closed: true,
      length: 3.25,
      area: 0.1250004,
      keyCount: 3,
      sourceStroke: null,
    },
    {
      curveId: 'curve:unmeasured',
      layer: null,
      color: '#000000',
      closed: true,
      length: 0,
      area: null,
      keyCount: 1,
      sourceStroke: null,
    },
  ];

  it('writes one row per curve (inline snapshot)', () => {
    expect(writeCurvesCsv(rows, { decimals: 4 })).toMatchInlineSnapshot(`
      "curve_id,layer,color,closed,length,area,key_count,source_stroke
      curve:a,Layer 1,#ff8000,0,0.5612,,2,stroke:a
      curve:drawn,"Notes, ""old""",#008080,1,3.25,0.125,3,
      curve:unmeasured,,#000000,1,0,,1,
      "
    `);
  });

  it('reads back with an RFC 4180 parser: the same fields, 6 decimals by default', () => {
    const text = writeCurvesCsv(rows);
    const parsed = Papa.parse<string[]>(text.trim(), { delimiter: ',' });
    expect(parsed.errors).toEqual([]);
    expect(parsed.data[0]).toEqual([...CURVES_CSV_COLUMNS]);
    expect(parsed.data[2]).toEqual(['curve:drawn', 'Notes, "old"', '#008080', '1', '3.25', '0.125', '3', '']);
    expect(Number(parsed.data[1][4])).toBe(0.561249);
  });

  it('writes the header only when there are no curves', () => {
    expect(writeCurvesCsv([])).toBe(`${CURVES_CSV_COLUMNS.join(',')}\n`);
  });

  it('refuses values that are not measures, naming the curve', () => {
    expect(() => writeCurvesCsv([{ ...rows[0], length: Number.NaN }])).toThrow(
      'writeCurvesCsv: curve "curve:a": length is NaN',
    );
    expect(() => writeCurvesCsv([{ ...rows[1], area: -1 }])).toThrow('writeCurvesCsv: curve "curve:drawn": area is -1');
    expect(() => writeCurvesCsv([{ ...rows[1], color: 'teal' }])).toThrow(
      'writeCurvesCsv: curve "curve:drawn": the colour "teal" is not #rrggbb',
    );
  });
});
