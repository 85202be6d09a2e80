import { describe, expect, it } from 'vitest';
import { coordinateDecimals } from '../../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../../src/core/csv/parseStrokesCsv';
import type { CsvStroke } from '../../../src/core/csv/strokesCsvFormat';
import { hexToRgb, rgbToHex } from '../../../src/core/document/color';
import type { CurveRecord, DocumentSnapshot, StrokeRecord } from '../../../src/core/document/records';
import { S } from '../../../src/core/document/samples';
import { csvStrokesToImport, documentToCsvStrokes, exportDocumentCsv } from '../../../src/core/export/documentCsv';
import { type ModelFrame, plainFrame } from '../../../src/core/georef/modelFrame';
import { K, KEY_STRIDE } from '../../../src/core/vectorize/types';
import { curve, layer, ruleDocument, sampleField, stroke, type Xyz } from './csvExportFixtures';

const byId = (strokes: CsvStroke[]) => new Map(strokes.map((s) => [s.id, s]));
const recordOf = <T extends StrokeRecord | CurveRecord>(snapshot: DocumentSnapshot, id: string): T =>
  snapshot.records.find((r) => r.id === id) as T;

/** The xyz of a curve record's keys, stride 3. */
function keyXyz(c: CurveRecord): number[] {
  const out: number[] = [];
  for (let b = 0; b < c.keys.length; b += KEY_STRIDE) out.push(c.keys[b + K.x], c.keys[b + K.y], c.keys[b + K.z]);
  return out;
}

function samplePoints(s: StrokeRecord): number[] {
  const xs = sampleField(s, S.px);
  const ys = sampleField(s, S.py);
  const zs = sampleField(s, S.pz);
  return xs.flatMap((x, i) => [x, ys[i], zs[i]]);
}

function expectClose(actual: ArrayLike<number> | null | undefined, expected: ArrayLike<number>, tolerance: number) {
  expect(actual).toBeTruthy();
  expect(actual!.length).toBe(expected.length);
  let worst = 0;
  for (let i = 0; i < expected.length; i++) worst = Math.max(worst, Math.abs(actual![i] - expected[i]));
  expect(worst).toBeLessThanOrEqual(tolerance);
}

describe('documentToCsvStrokes: which records, under which ids', () => {
  it('leaves out eraser strokes and hidden records, and shares an id only with a sole curve on the same layer', () => {
    const strokes = documentToCsvStrokes(ruleDocument(), { includeHidden: false, frame: plainFrame('z') });
    expect(strokes.map((s) => s.id)).toEqual([
      'stroke:a',
      'stroke:b',
      'stroke:c',
      'stroke:d',
      'curve:b1',
      'curve:b2',
      'curve:d',
      'curve:h',
    ]);
    const s = byId(strokes);
    // stroke:a and its only curve, same colour: one id, both stages, no colour of the vector's own.
    expect(s.get('stroke:a')!.freehand).not.toBeNull();
    expect(s.get('stroke:a')!.vector!.keys.length).toBe(6);
    expect(s.get('stroke:a')!.vector!.color).toBeNull();
    // Two curves from stroke:b: each its own id, the stroke keeps only its freehand rows.
    expect(s.get('stroke:b')!.vector).toBeNull();
    expect(s.get('curve:b1')!.freehand).toBeNull();
    // curve:d was moved to another layer: the format has one layer per id, so it cannot share.
    expect(s.get('stroke:d')!.vector).toBeNull();
    expect(s.get('stroke:d')!.layer).toBe('Layer 1');
    expect(s.get('curve:d')!.layer).toBe('Layer 3');
    expect(s.get('curve:d')!.freehand).toBeNull();
    // Its source stroke is hidden, so not written: the curve has its own id.
    expect(s.get('curve:h')!.vector).not.toBeNull();
    expect(s.get('curve:h')!.radius).toBeNull();
  });

  it("gives a recoloured curve its stroke's id, the curve's colour on the vector", () => {
    const s = byId(documentToCsvStrokes(ruleDocument(), { includeHidden: false, frame: plainFrame('z') }));
    expect(s.has('curve:c')).toBe(false);
    const c = s.get('stroke:c')!;
    expect(c.color).toBe('#ff8000');
    expect(c.freehand!.points.length).toBe(9);
    expect(c.vector!.color).toBe('#008080');
    expectClose(c.vector!.keys, keyXyz(recordOf(ruleDocument(), 'curve:c')), 0);
    // A curve of its own id has its colour on the stroke, none of the vector's own.
    const d = s.get('curve:d')!;
    expect(d.color).toBe('#ff8000');
    expect(d.vector!.color ?? null).toBeNull();
  });

  it('writes hidden strokes and curves with includeHidden, never eraser strokes', () => {
    const strokes = documentToCsvStrokes(ruleDocument(), { includeHidden: true, frame: plainFrame('z') });
    expect(strokes.map((s) => s.id)).toEqual([
      'stroke:a',
      'stroke:b',
      'stroke:c',
      'stroke:d',
      'stroke:hidden',
      'stroke:onhidden',
      'curve:b1',
      'curve:b2',
      'curve:d',
      'curve:drawn',
      'curve:hidden',
    ]);
    const s = byId(strokes);
    // Now its source is written: curve:h is the vector stage of stroke:hidden.
    expect(s.get('stroke:hidden')!.vector).not.toBeNull();
    expect(s.get('stroke:onhidden')!.layer).toBe('Notes, "old"');
    expect(s.get('curve:drawn')!.vector!.closed).toBe(true);
  });

  it('leaves UVs out of a stroke with NaN UVs (the mesh has none) and keeps them elsewhere', () => {
    const s = byId(documentToCsvStrokes(ruleDocument(), { includeHidden: false, frame: plainFrame('z') }));
    expect(s.get('stroke:b')!.freehand!.uvs).toBeNull();
    expect([...s.get('stroke:a')!.freehand!.uvs!].slice(0, 4)).toEqual([0.1, 0.9, 0.11, 0.88]);
  });

  it('gives the header only for a document with nothing to write', () => {
    const snapshot: DocumentSnapshot = {
      records: [
        layer('layer:1', 'Layer 1', 0),
        stroke('stroke:e', 'layer:1', [[0, 0, 0]], { erase: true }),
        stroke('stroke:h', 'layer:1', [[0, 0, 0]], { visible: false }),
      ],
    };
    expect(exportDocumentCsv(snapshot, { includeHidden: false, frame: plainFrame('z'), modelDiagonal: 1 })).toBe(
      'stroke_id,stage,kind,point_index,x,y,z\n',
    );
  });
});

describe('exportDocumentCsv → parseStrokesCsv: a round trip', () => {
  const snapshot = ruleDocument();
  const D = 2.4;
  const text = exportDocumentCsv(snapshot, { includeHidden: true, frame: plainFrame('z'), modelDiagonal: D });
  const parsed = parseStrokesCsv(text, 'export.csv');

  it('writes every column with data, and no world columns for a model without georeference', () => {
    expect(coordinateDecimals(D)).toBe(6);
    expect(parsed.optionalColumns).toEqual([
      'nx',
      'ny',
      'nz',
      'u',
      'v',
      'ox',
      'oy',
      'oz',
      'dx',
      'dy',
      'dz',
      't_ms',
      'pressure',
      'color',
      'layer',
      'radius',
      'closed',
    ]);
    expect(parsed.warnings).toEqual([]);
  });

  it('keeps ids, colours, layers, radius and every sample field', () => {
    for (const id of ['stroke:a', 'stroke:b', 'stroke:c', 'stroke:d', 'stroke:hidden', 'stroke:onhidden']) {
      const record = recordOf<StrokeRecord>(snapshot, id);
      const s = parsed.strokes.get(id)!;
      expect(s.color).toBe(rgbToHex(record.color));
      expect(s.radius).toBe(record.radius);
      const f = s.freehand!;
      expectClose(f.points, samplePoints(record), 5e-7);
      expect([...f.t!]).toEqual(sampleField(record, S.t));
      expect([...f.pressure!]).toEqual(sampleField(record, S.pressure));
      expectClose(f.normals, f.points.length === 0 ? [] : Array.from(f.points, (_, i) => [0.6, 0, 0.8][i % 3]), 0);
      expect([...f.rayDirections!].every((v, i) => v === (i % 3 === 2 ? -1 : 0))).toBe(true);
      const ox = sampleField(record, S.ox);
      expect(f.rayOrigins![0]).toBeCloseTo(ox[0], 9);
    }
    expect(parsed.strokes.get('stroke:a')!.layer).toBe('Layer 1');
    expect(parsed.strokes.get('stroke:onhidden')!.layer).toBe('Notes, "old"');
    expect(parsed.strokes.get('stroke:b')!.freehand!.uvs).toBeNull();
    expect(parsed.strokes.get('stroke:a')!.freehand!.uvs).not.toBeNull();
  });

  it('keeps the curves: keys, key normals, dense points, closed, colour, and who shares which id', () => {
    const pairs: [string, string][] = [
      ['stroke:a', 'curve:a'],
      ['stroke:c', 'curve:c'],
      ['stroke:hidden', 'curve:h'],
      ['curve:b1', 'curve:b1'],
      ['curve:b2', 'curve:b2'],
      ['curve:d', 'curve:d'],
      ['curve:drawn', 'curve:drawn'],
      ['curve:hidden', 'curve:hidden'],
    ];
    expect([...parsed.strokes.keys()].filter((id) => id.startsWith('curve:'))).toEqual(
      pairs.filter(([csvId]) => csvId.startsWith('curve:')).map(([csvId]) => csvId),
    );
    for (const [csvId, curveId] of pairs) {
      const c = recordOf<CurveRecord>(snapshot, curveId);
      const v = parsed.strokes.get(csvId)!.vector!;
      expectClose(v.keys, keyXyz(c), 5e-7);
      expectClose(v.curve, c.points, 5e-7);
      expect(v.closed).toBe(c.closed);
      expect([...v.keyNormals!].slice(0, 3)).toEqual([0, 1, 0]);
      // The vector rows carry the curve's colour, whether or not it is its stroke's.
      expect(v.color).toBe(rgbToHex(c.color));
    }
    // The recoloured curve and its stroke: one id, a colour each.
    expect(parsed.strokes.get('stroke:c')!.color).toBe('#ff8000');
    expect(parsed.strokes.get('stroke:c')!.vector!.color).toBe('#008080');
    expect(parsed.strokes.get('curve:d')!.layer).toBe('Layer 3');
    expect(parsed.strokes.get('stroke:erase')).toBeUndefined();
    expect(parsed.strokes.get('stroke:b')!.vector).toBeNull();
    expect(parsed.strokes.get('stroke:d')!.vector).toBeNull();
  });

  it('reads back into the document model with csvStrokesToImport', () => {
    const imported = csvStrokesToImport(parsed, plainFrame('z'));
    expect(imported.map((s) => s.id)).toEqual([...parsed.strokes.keys()]);
    const a = imported.find((s) => s.id === 'stroke:a')!;
    expect(a.color).toEqual([1, 128 / 255, 0]);
    expect(a.layerName).toBe('Layer 1');
    expect(a.radius).toBe(0.0125);
    expectClose(a.freehand!.points, samplePoints(recordOf(snapshot, 'stroke:a')), 5e-7);
    expect(a.freehand!.t).not.toBeNull();
    expectClose(a.vector!.keys, keyXyz(recordOf(snapshot, 'curve:a')), 5e-7);
    const c = imported.find((s) => s.id === 'stroke:c')!;
    expect(c.color).toEqual([1, 128 / 255, 0]);
    expect(c.vector!.color).toEqual([0, 128 / 255, 128 / 255]);
    const drawn = imported.find((s) => s.id === 'curve:drawn')!;
    expect(drawn.freehand).toBeNull();
    expect(drawn.radius).toBeNull();
    expect(drawn.vector!.closed).toBe(true);
  });
});

describe('csvStrokesToImport: colours per stage', () => {
  it('gives the vector its own colour only when its rows have one', () => {
    const text = [
      'stroke_id,stage,kind,point_index,x,y,z,color',
      'plain,freehand,,0,0,0,0,#ff0000',
      'plain,vector,key,0,0,0,0,',
      'plain,vector,curve,0,0,0,0,',
      'green,freehand,,0,0,0,0,#ff0000',
      'green,vector,key,0,0,0,0,#00ff00',
      'green,vector,curve,0,0,0,0,#00ff00',
      '',
    ].join('\n');
    const [plain, green] = csvStrokesToImport(parseStrokesCsv(text), plainFrame('z'));
    expect(plain.color).toEqual([1, 0, 0]);
    expect(plain.vector!.color).toBeNull();
    expect(green.color).toEqual([1, 0, 0]);
    expect(green.vector!.color).toEqual([0, 1, 0]);
  });
});

describe('coordinates that survive: file space and world space', () => {
  const n = 20;
  // Model space (what float32 geometry holds): near the origin, with sub-millimetre detail.
  const model: Xyz[] = Array.from({ length: n }, (_, i) => [
    12.3456789 + 0.731 * i,
    -7.654321 + 0.417 * i,
    3.21 - 0.05 * i,
  ]);
  const snapshot: DocumentSnapshot = {
    records: [
      layer('layer:1', 'Layer 1', 0),
      stroke('stroke:s', 'layer:1', model),
      curve('curve:s', 'layer:1', model.slice(0, 5), { sourceStrokeId: 'stroke:s' }),
    ],
  };

  it('writes x, y, z within 1 mm of the float64 truth for an offset of (500 000, 5 000 000, 0)', () => {
    const frame: ModelFrame = { offset: [500_000, 5_000_000, 0], up: 'z', georeference: null };
    const truth = model.flatMap(([x, y, z]) => [x + 500_000, y + 5_000_000, z]);
    // The truth is beyond float32: rounding it there would lose far more than 1 mm.
    expect(Math.max(...truth.map((v) => Math.abs(Math.fround(v) - v)))).toBeGreaterThan(0.01);

    const text = exportDocumentCsv(snapshot, { includeHidden: false, frame, modelDiagonal: 50 });
    const s = parseStrokesCsv(text).strokes.get('stroke:s')!;
    expectClose(s.freehand!.points, truth, 1e-3);
    expectClose(
      s.freehand!.rayOrigins,
      model.flatMap(([x, y, z]) => [x + 0.25 + 500_000, y - 0.5 + 5_000_000, z + 1]),
      1e-3,
    );
    expectClose(s.vector!.keys, truth.slice(0, 15), 1e-3);
    expect(text).toMatch(/\nstroke:s,freehand,,0,500012\.34568,4999992\.34568,3\.21,/);

    // And back: file − offset, to model space.
    const back = csvStrokesToImport(parseStrokesCsv(text), frame)[0];
    expectClose(back.freehand!.points, model.flat(), 1e-3);
    expectClose(
      back.freehand!.rayOrigins,
      model.flatMap(([x, y, z]) => [x + 0.25, y - 0.5, z + 1]),
      1e-3,
    );
    expectClose(back.vector!.curve, recordOf<CurveRecord>(snapshot, 'curve:s').points, 1e-3);
  });

  it('writes world = (x, −z, y) + origin for a Y-up georeferenced model, on every row, 3 decimals', () => {
    const origin: Xyz = [600_000, 5_100_000, 250];
    const frame: ModelFrame = {
      offset: [1000, 0, -2000],
      up: 'y',
      georeference: { origin, epsg: 32632, source: 'gltf-extras' },
    };
    const text = exportDocumentCsv(snapshot, { includeHidden: false, frame, modelDiagonal: 50 });
    const parsed = parseStrokesCsv(text);
    expect(parsed.optionalColumns).toContain('world_x');
    const s = parsed.strokes.get('stroke:s')!;
    const expectWorld = (file: Float64Array, world: Float64Array | null | undefined) => {
      const expected: number[] = [];
      for (let i = 0; i < file.length; i += 3)
        expected.push(file[i] + origin[0], -file[i + 2] + origin[1], file[i + 1] + origin[2]);
      // 3 decimals: half a millimetre, and the x, y, z rounding at 5 decimals.
      expectClose(world, expected, 5e-4 + 1e-5);
    };
    expectWorld(s.freehand!.points, s.freehand!.world);
    expectWorld(s.vector!.keys, s.vector!.keyWorld);
    expectWorld(s.vector!.curve, s.vector!.curveWorld);
    // x, y, z are the file's own (Y-up) coordinates: model + offset.
    expectClose(s.freehand!.points.subarray(0, 3), [1012.3456789, -7.654321, -1996.79], 1e-5);
    expect(text.split('\n')[1]).toMatch(/,601012\.346,5101996\.79,242\.346,/);
  });
});

describe('colours', () => {
  it('turns sRGB 0..1 into #rrggbb and back', () => {
    expect(rgbToHex([1, 0.5, 0])).toBe('#ff8000');
    expect(rgbToHex([0, 1 / 255, 254 / 255])).toBe('#0001fe');
    expect(hexToRgb('#FF8000')).toEqual([1, 128 / 255, 0]);
    expect(() => hexToRgb('red')).toThrow('"red" is not a colour of the form #rrggbb');
  });
});
