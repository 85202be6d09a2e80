import Papa from 'papaparse';
import { describe, expect, it } from 'vitest';
import { curveLength } from '../../../src/core/curves/measure';
import type { CurveRecord, DocumentSnapshot } from '../../../src/core/document/records';
import { CURVES_CSV_COLUMNS, type CurveCsvRow, curveRows, writeCurvesCsv } from '../../../src/core/export/curvesCsv';
import { orientationAxesOf } from '../../../src/core/orientation/curveOrientation';
import { Y_UP_AXES, Z_UP_AXES } from '../../../src/core/orientation/planeFit';
import { curve, layer, ruleDocument, type Xyz } from './csvExportFixtures';

const rad = (deg: number) => (deg * Math.PI) / 180;

/** Keys along the trace a bed dipping `dip` towards `dipDirection` leaves on a vertical pillar (east-north-up). */
function pillarKeys(dip: number, dipDirection: number): Xyz[] {
  const ne = Math.sin(rad(dip)) * Math.sin(rad(dipDirection));
  const nn = Math.sin(rad(dip)) * Math.cos(rad(dipDirection));
  return Array.from({ length: 12 }, (_, i): Xyz => {
    const a = rad(15 + 10 * i);
    return [Math.cos(a), Math.sin(a), -(ne * Math.cos(a) + nn * Math.sin(a)) / Math.cos(rad(dip))];
  });
}

describe('curveRows', () => {
  const snapshot = ruleDocument();

  it('lists the visible curves in document order, with layer, colour, length, key count and source', () => {
    const rows = curveRows(snapshot, { includeHidden: false, axes: Y_UP_AXES });
    expect(rows.map((r) => r.curveId)).toEqual(['curve:a', 'curve:b1', 'curve:b2', 'curve:c', 'curve:d', 'curve:h']);
    const { orientation, ...a } = rows[0];
    const record = snapshot.records.find((r) => r.id === 'curve:a') as CurveRecord;
    // A straight curve: no plane, and why.
    expect(orientation.undefinedReason).toMatch(/nearly straight/);
    expect(orientation.pointCount).toBe(3);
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
      axes: Y_UP_AXES,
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

  it("gives each curve's dip and dip direction in the model's own axes (glTF Y-up, georeferenced Z-up)", () => {
    const keys = pillarKeys(60, 98);
    const yUpKeys = keys.map(([e, n, u]): Xyz => [e, u, -n]);
    const doc = (points: Xyz[]): DocumentSnapshot => ({
      records: [layer('layer:1', 'Beds', 0), curve('curve:bed', 'layer:1', points)],
    });
    const gltfAxes = orientationAxesOf({ offset: [0, 0, 0], up: 'y', georeference: null });
    const [gltf] = curveRows(doc(yUpKeys), { includeHidden: false, axes: gltfAxes });
    const [scan] = curveRows(doc(keys), {
      includeHidden: false,
      axes: orientationAxesOf({
        offset: [500_000, 5_000_000, 0],
        up: 'z',
        georeference: { origin: [0, 0, 0], epsg: 32633, source: 'user' },
      }),
    });
    for (const row of [gltf, scan]) {
      const o = row.orientation;
      if (o.undefinedReason !== undefined) throw new Error(o.undefinedReason);
      expect(o.dip).toBeCloseTo(60, 9);
      expect(o.dipDirection).toBeCloseTo(98, 9);
      expect(o.pointCount).toBe(23); // 12 keys and the 11 midpoints between them
    }
    // The same numbers read in the wrong axes are another plane.
    const [wrong] = curveRows(doc(yUpKeys), { includeHidden: false, axes: Z_UP_AXES });
    expect(wrong.orientation.undefinedReason === undefined && Math.abs(wrong.orientation.dip - 60) > 1).toBe(true);
    const csv = Papa.parse<Record<string, string>>(writeCurvesCsv([gltf, scan]).trim(), { header: true });
    expect(csv.data.map((r) => [r.dip_deg, r.dip_direction_deg, r.orientation_note])).toEqual([
      ['60', '98', ''],
      ['60', '98', ''],
    ]);
    expect(Number(csv.data[0].plane_strength)).toBeGreaterThan(10);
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
      orientation: {
        dip: 59.99999,
        dipDirection: 98.123456,
        planarity: 0.31,
        linearity: 0.6,
        strength: 2.5,
        pointCount: 9,
      },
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
      orientation: {
        undefinedReason:
          "the trace lies in the surface's own plane (2.0° from it): that is the face's orientation, not the structure's",
        planarity: 0.5,
        linearity: 0.25,
        strength: 6,
        pointCount: 7,
      },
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
      orientation: {
        undefinedReason: 'the trace has 1 point: a plane needs at least 3',
        planarity: 0,
        linearity: 0,
        strength: 0,
        pointCount: 1,
      },
    },
  ];

  it('writes one row per curve (inline snapshot)', () => {
    expect(writeCurvesCsv(rows, { decimals: 4 })).toMatchInlineSnapshot(`
      "curve_id,layer,color,closed,length,area,key_count,source_stroke,dip_deg,dip_direction_deg,planarity,linearity,plane_strength,orientation_note
      curve:a,Layer 1,#ff8000,0,0.5612,,2,stroke:a,60,98.12,0.31,0.6,2.5,
      curve:drawn,"Notes, ""old""",#008080,1,3.25,0.125,3,,,,0.5,0.25,6,"the trace lies in the surface's own plane (2.0° from it): that is the face's orientation, not the structure's"
      curve:unmeasured,,#000000,1,0,,1,,,,0,0,0,the trace has 1 point: a plane needs at least 3
      "
    `);
  });

  it('reads back with an RFC 4180 parser: the same fields, 6 decimals by default', () => {
    const text = writeCurvesCsv(rows);
    const parsed = Papa.parse<string[]>(text.trim(), { delimiter: ',' });
    expect(parsed.errors).toEqual([]);
    expect(parsed.data[0]).toEqual([...CURVES_CSV_COLUMNS]);
    expect(parsed.data[2]).toEqual([
      'curve:drawn',
      'Notes, "old"',
      '#008080',
      '1',
      '3.25',
      '0.125',
      '3',
      '',
      '',
      '',
      '0.5',
      '0.25',
      '6',
      rows[1].orientation.undefinedReason,
    ]);
    // The existing columns keep their places; the orientation ones follow.
    expect(CURVES_CSV_COLUMNS.slice(8)).toEqual([
      'dip_deg',
      'dip_direction_deg',
      'planarity',
      'linearity',
      'plane_strength',
      'orientation_note',
    ]);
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
