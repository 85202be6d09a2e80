import DxfParser from 'dxf-parser';
import { describe, expect, it } from 'vitest';
import {
  buildDxf,
  DXF_APP_NAME,
  DXF_DECIMALS,
  DXF_LABEL_HEIGHT_FRACTION,
  nearestAci,
  trueColor,
  writeDxf,
} from '../../../src/core/export/dxf';
import type { ExportCurve, ExportStroke } from '../../../src/core/export/exportGeometry';
import { LayerNameAllocator, sanitizeLayerName } from '../../../src/core/export/layerNames';
import { type ModelFrame, plainFrame } from '../../../src/core/georef/modelFrame';

/** A glTF (Y-up) model georeferenced at UTM 33N (500 000, 5 000 000, 300). */
const UTM_FRAME: ModelFrame = {
  offset: [0, 0, 0],
  up: 'y',
  georeference: { origin: [500000, 5000000, 300], epsg: 32633, source: 'gltf-extras' },
};

/** A Z-up OBJ whose coordinates were re-centred by the loader: file = model + offset, no georeference. */
const OFFSET_FRAME: ModelFrame = { offset: [512000, 5401000, 250], up: 'z', georeference: null };

function curve(id: string, layer: string, color: readonly [number, number, number], points: number[], closed = false) {
  const c: ExportCurve = {
    id,
    layer,
    color,
    closed,
    points: new Float64Array(points),
    keyCount: 2,
    length: 1,
    area: closed ? 0.5 : null,
    sourceStroke: null,
  };
  return c;
}

const OPEN = curve('c1', 'Faults', [1, 0, 0], [0.123456789, 1.5, -2.25, 1, 2, 3, 2.000000049, -0.5, 0.75]);
const LOOP = curve('c2', 'Bedding', [0.2, 0.4, 0.6], [0, 0, 0, 1, 0, 0, 1, 1, 0.5, 0, 0, 0], true);
const SAME_LAYER_OTHER_CASE = curve('c3', 'faults', [0, 0, 1], [5, 5, 5, 6, 6, 6]);
const ODD_NAME = curve('c4', 'Joints: set <A>/B', [1, 1, 1], [0, 0, 0, 0, 0, 1]);
const CURVES = [OPEN, LOOP, SAME_LAYER_OTHER_CASE, ODD_NAME];

const STROKES: ExportStroke[] = [
  { id: 's1', layer: 'Faults', color: [1, 0.5, 0], points: new Float64Array([0, 0, 0, 0.1, 0.2, 0.3, 0.2, 0.1, 0]) },
  { id: 'tap', layer: 'Faults', color: [1, 0.5, 0], points: new Float64Array([1, 1, 1]) },
];

interface ParsedVertex {
  x: number;
  y: number;
  z: number;
}
interface ParsedPolyline {
  type: string;
  layer: string;
  vertices: ParsedVertex[];
  shape: boolean;
  is3dPolyline: boolean;
  colorIndex: number;
  handle: string;
  extendedData?: { applicationName: string; customStrings?: string[] };
  /** TEXT entities. */
  text?: string;
  startPoint?: ParsedVertex;
  endPoint?: ParsedVertex;
  textHeight?: number;
}

function parse(text: string) {
  const parsed = new DxfParser().parseSync(text);
  if (!parsed) throw new Error('dxf-parser returned nothing');
  return parsed as unknown as {
    header: Record<string, unknown>;
    entities: ParsedPolyline[];
    tables: { layer: { layers: Record<string, { name: string; colorIndex: number }> } };
  };
}

/** The file as (group code, value) pairs, to check what dxf-parser does not report (true colours, handles). */
function groups(text: string): [number, string][] {
  const lines = text.split(/\r?\n/);
  const out: [number, string][] = [];
  for (let i = 0; i + 1 < lines.length; i += 2) out.push([Number(lines[i].trim()), lines[i + 1]]);
  return out;
}

/** The group values of each record starting with `0 <type>`, in file order. */
function records(text: string, type: string): [number, string][][] {
  const out: [number, string][][] = [];
  let current: [number, string][] | null = null;
  for (const [code, value] of groups(text)) {
    if (code === 0) {
      current = value === type ? [] : null;
      if (current) out.push(current);
    } else current?.push([code, value]);
  }
  return out;
}

const groupValue = (record: [number, string][], code: number) => record.find(([c]) => c === code)?.[1];

const polylinesOf = (dxf: ReturnType<typeof parse>) => dxf.entities.filter((e) => e.type === 'POLYLINE');

/** XDATA `name=value` strings as a map. */
function xdataFields(entity: ParsedPolyline): Map<string, string> {
  const strings = entity.extendedData?.customStrings ?? [];
  return new Map(strings.map((s) => [s.slice(0, s.indexOf('=')), s.slice(s.indexOf('=') + 1)]));
}

/** The point halfway along a polyline (xyz stride 3), by length. */
function halfwayAlong(p: Float64Array): [number, number, number] {
  const at = (i: number): [number, number, number] => [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
  const lengths = Array.from({ length: p.length / 3 - 1 }, (_, i) =>
    Math.hypot(...at(i + 1).map((v, k) => v - at(i)[k])),
  );
  let rest = lengths.reduce((a, b) => a + b, 0) / 2;
  for (const [i, length] of lengths.entries()) {
    if (rest <= length)
      return at(i).map((v, k) => v + (rest / length) * (at(i + 1)[k] - v)) as [number, number, number];
    rest -= length;
  }
  return at(p.length / 3 - 1);
}

const rad = (deg: number) => (deg * Math.PI) / 180;

/**
 * East-north-up points of the trace a plane dipping `dip` towards `dipDirection` leaves on a vertical cylinder
 * of radius 1 (an arc from azimuth 0 to 120°, counter-clockwise from east).
 */
function pillarTrace(dip: number, dipDirection: number, count = 40): [number, number, number][] {
  const n = [Math.sin(rad(dip)) * Math.sin(rad(dipDirection)), Math.sin(rad(dip)) * Math.cos(rad(dipDirection))];
  const up = Math.cos(rad(dip));
  return Array.from({ length: count }, (_, i) => {
    const a = rad((120 * i) / (count - 1));
    const [x, y] = [Math.cos(a), Math.sin(a)];
    return [x, y, -(n[0] * x + n[1] * y) / up];
  });
}

/** World coordinates of a Y-up model point at the UTM origin, written out (not through modelFrame). */
const utmWorld = (x: number, y: number, z: number): ParsedVertex => ({ x: x + 500000, y: -z + 5000000, z: y + 300 });

function expectVertex(actual: ParsedVertex, expected: ParsedVertex) {
  for (const axis of ['x', 'y', 'z'] as const) {
    const tolerance = 1e-6 * Math.max(1, Math.abs(expected[axis]));
    expect(
      Math.abs(actual[axis] - expected[axis]),
      `${axis}: ${actual[axis]} vs ${expected[axis]}`,
    ).toBeLessThanOrEqual(tolerance);
    // Written with DXF_DECIMALS decimals: within half a step whatever the magnitude.
    expect(Math.abs(actual[axis] - expected[axis])).toBeLessThanOrEqual(0.5 * 10 ** -DXF_DECIMALS + 1e-9);
  }
}

describe('writeDxf', () => {
  it('writes every curve as a 3D polyline in world coordinates that dxf-parser reads back', () => {
    const text = writeDxf(CURVES, null, UTM_FRAME);
    const dxf = parse(text);
    const polylines = dxf.entities.filter((e) => e.type === 'POLYLINE');
    expect(polylines).toHaveLength(CURVES.length);
    for (const [i, c] of CURVES.entries()) {
      const p = polylines[i];
      expect(p.is3dPolyline).toBe(true);
      expect(p.shape).toBe(c.closed);
      const count = c.points.length / 3 - (c.closed ? 1 : 0); // a closed one does not repeat its first point
      expect(p.vertices).toHaveLength(count);
      for (let k = 0; k < count; k++) {
        expectVertex(p.vertices[k], utmWorld(c.points[k * 3], c.points[k * 3 + 1], c.points[k * 3 + 2]));
      }
    }
    expect(text).not.toMatch(/^\s*-?\d+(\.\d+)?e[+-]?\d+\s*$/im); // no exponent notation anywhere
    expect(dxf.header.$INSUNITS).toBe(6);
    expect(String(dxf.header.$ACADVER) >= 'AC1018').toBe(true);
  });

  it('adds the offset of a re-centred model in float64 and stays unitless without a georeference', () => {
    const far = curve('far', 'Outcrop', [0, 1, 0], [0.1234567, -0.25, 12.5, 3, 4, 5]);
    const dxf = parse(writeDxf([far], null, OFFSET_FRAME));
    const [p] = dxf.entities;
    expectVertex(p.vertices[0], { x: 512000.1234567, y: 5400999.75, z: 262.5 });
    expectVertex(p.vertices[1], { x: 512003, y: 5401004, z: 255 });
    expect(dxf.header.$INSUNITS).toBe(0);
    expect(parse(writeDxf([far], null, OFFSET_FRAME, { metres: true })).header.$INSUNITS).toBe(6);
  });

  it('keeps the digits that matter at UTM magnitudes (sub-micrometre, not float32)', () => {
    const c = curve('precise', 'L', [1, 1, 1], [0.000001, 0.0000004, 0, 0.5, 0.5, 0.5]);
    const text = writeDxf([c], null, UTM_FRAME);
    const [vertex] = records(text, 'VERTEX');
    expect(groupValue(vertex, 10)).toBe('500000.000001');
    expect(groupValue(vertex, 20)).toBe('5000000');
    expect(groupValue(vertex, 30)).toBe('300');
  });

  it('puts curves on sanitized layers, unique regardless of case, with the layer colours in the LAYER table', () => {
    const { text, layers } = buildDxf(CURVES, null, UTM_FRAME);
    expect(layers.map((l) => l.name)).toEqual(['Faults', 'Bedding', 'faults_2', 'Joints_ set _A__B']);
    const dxf = parse(text);
    expect(polylinesOf(dxf).map((e) => e.layer)).toEqual(['Faults', 'Bedding', 'faults_2', 'Joints_ set _A__B']);
    const table = dxf.tables.layer.layers;
    expect(Object.keys(table).sort()).toEqual(['0', 'Bedding', 'Faults', 'Joints_ set _A__B', 'faults_2'].sort());
    expect(table.Faults.colorIndex).toBe(1);
    expect(table.faults_2.colorIndex).toBe(5);
    const layerTrueColors = new Map(records(text, 'LAYER').map((r) => [groupValue(r, 2), groupValue(r, 420)]));
    expect(layerTrueColors.get('Bedding')).toBe(String(0x336699));
    expect(layerTrueColors.get('Joints_ set _A__B')).toBe(String(0xffffff));

    const given = buildDxf(CURVES, null, UTM_FRAME, { layerColors: new Map([['Faults', [0, 1, 0] as const]]) }).text;
    expect(parse(given).tables.layer.layers.Faults.colorIndex).toBe(3);
    const faults = records(given, 'LAYER').find((r) => groupValue(r, 2) === 'Faults')!;
    expect(groupValue(faults, 420)).toBe(String(0x00ff00));
  });

  it('gives each entity the nearest indexed colour and the exact true colour', () => {
    const text = writeDxf(CURVES, null, UTM_FRAME);
    const dxf = parse(text);
    expect(polylinesOf(dxf).map((e) => e.colorIndex)).toEqual([1, nearestAci([51, 102, 153]), 5, 7]);
    const polylines = records(text, 'POLYLINE');
    expect(polylines.map((r) => Number(groupValue(r, 420)))).toEqual([0xff0000, 0x336699, 0x0000ff, 0xffffff]);
  });

  it('writes freehand strokes on their own layers only when asked, skipping single samples', () => {
    expect(parse(writeDxf([OPEN], null, UTM_FRAME, { orientationLabels: false })).entities).toHaveLength(1);
    const { text, layers } = buildDxf([OPEN], STROKES, UTM_FRAME);
    expect(layers.map((l) => [l.name, l.freehand])).toEqual([
      ['Faults', false],
      ['Faults_freehand', true],
    ]);
    const dxf = parse(text);
    expect(polylinesOf(dxf)).toHaveLength(2); // the one-sample "tap" has no polyline
    const stroke = polylinesOf(dxf)[1];
    expect(stroke.layer).toBe('Faults_freehand');
    expect(stroke.shape).toBe(false);
    expect(stroke.vertices).toHaveLength(3);
    expectVertex(stroke.vertices[1], utmWorld(0.1, 0.2, 0.3));
    expect(Number(groupValue(records(text, 'POLYLINE')[1], 420))).toBe(0xff8000);
  });

  it('writes a well-formed database: unique handles below $HANDSEED, owned vertices, required tables', () => {
    const text = writeDxf(CURVES, STROKES, UTM_FRAME);
    const all = groups(text);
    const headerEnd = all.findIndex(([code, v]) => code === 0 && v === 'ENDSEC'); // $HANDSEED is a group 5 too
    const handles = all
      .slice(headerEnd)
      .filter(([code]) => code === 5 || code === 105)
      .map(([, v]) => Number.parseInt(v, 16));
    expect(handles.length).toBeGreaterThan(20);
    expect(new Set(handles).size).toBe(handles.length);
    const seedIndex = all.findIndex(([code, v]) => code === 9 && v === '$HANDSEED');
    expect(Number.parseInt(all[seedIndex + 1][1], 16)).toBeGreaterThan(Math.max(...handles));
    const tables = all.filter(([code], i) => code === 2 && all[i - 1]?.[1] === 'TABLE').map(([, v]) => v);
    for (const t of ['VPORT', 'LTYPE', 'LAYER', 'STYLE', 'VIEW', 'UCS', 'APPID', 'DIMSTYLE', 'BLOCK_RECORD']) {
      expect(tables).toContain(t);
    }
    const sections = all.filter(([code], i) => code === 2 && all[i - 1]?.[1] === 'SECTION').map(([, v]) => v);
    expect(sections).toEqual(['HEADER', 'CLASSES', 'TABLES', 'BLOCKS', 'ENTITIES', 'OBJECTS']);
    const polylineHandles = records(text, 'POLYLINE').map((r) => groupValue(r, 5));
    const vertexOwners = new Set(records(text, 'VERTEX').map((r) => groupValue(r, 330)));
    expect([...vertexOwners].sort()).toEqual([...polylineHandles].sort());
    expect(all.at(-1)).toEqual([0, 'EOF']);
  });

  it('refuses a curve that is not a polyline, naming it', () => {
    expect(() => writeDxf([curve('short', 'L', [1, 1, 1], [0, 0, 0])], null, UTM_FRAME)).toThrow(
      /curve "short": 1 points, at least 2/,
    );
    expect(() => writeDxf([curve('nan', 'L', [1, 1, 1], [0, 0, 0, 1, Number.NaN, 0])], null, UTM_FRAME)).toThrow(
      /curve "nan": point 1 has the coordinate NaN/,
    );
    const ragged = { ...STROKES[0], id: 'ragged', points: new Float64Array(4) };
    expect(() => writeDxf([], [ragged], plainFrame('y'))).toThrow(/stroke "ragged": 4 coordinates/);
  });

  it("attaches each curve's orientation as XDATA that dxf-parser reads, and labels planes at their middle", () => {
    // A bed dipping 60° → 098° on a pillar of a glTF model at UTM (east +X, up +Y, north −Z), and a straight one.
    const bed = curve(
      'bed',
      'Bedding',
      [0.2, 0.4, 0.6],
      pillarTrace(60, 98).flatMap(([e, n, u]) => [e, u, -n]),
    );
    const straight = curve('straight', 'Faults', [1, 0, 0], [0, 0, 0, 1, 0.5, 0.25, 2, 1, 0.5, 3, 1.5, 0.75]);
    const text = writeDxf([bed, straight], null, UTM_FRAME);
    const dxf = parse(text);
    const [bedLine, straightLine] = polylinesOf(dxf);
    expect(bedLine.extendedData?.applicationName).toBe(DXF_APP_NAME);
    const fields = xdataFields(bedLine);
    expect([...fields.keys()]).toEqual([
      'curve_id',
      'dip_deg',
      'dip_direction_deg',
      'planarity',
      'linearity',
      'plane_strength',
      'orientation_note',
    ]);
    expect(fields.get('curve_id')).toBe('bed');
    expect(Number(fields.get('dip_deg'))).toBeCloseTo(60, 2);
    expect(Number(fields.get('dip_direction_deg'))).toBeCloseTo(98, 2);
    expect(fields.get('orientation_note')).toBe('');
    const flagged = xdataFields(straightLine);
    expect(flagged.get('curve_id')).toBe('straight');
    expect(flagged.get('dip_deg')).toBe('');
    expect(flagged.get('orientation_note')).toMatch(/nearly straight/);
    expect(Number(flagged.get('linearity'))).toBeGreaterThan(0.99);

    // One label, for the bed: on its layer, in its colour, at the point halfway along it, 2 % of the extent high.
    const texts = dxf.entities.filter((e) => e.type === 'TEXT');
    expect(texts).toHaveLength(1);
    const [label] = texts;
    expect(label.text).toBe('60/098');
    expect(label.layer).toBe('Bedding');
    expect(label.colorIndex).toBe(bedLine.colorIndex);
    const middle = utmWorld(...halfwayAlong(bed.points));
    expectVertex(label.endPoint!, middle);
    expectVertex(label.startPoint!, middle);
    const all = [...bed.points, ...straight.points];
    const extent = (axis: number) =>
      Math.max(...all.filter((_, i) => i % 3 === axis)) - Math.min(...all.filter((_, i) => i % 3 === axis));
    expect(label.textHeight).toBeCloseTo(DXF_LABEL_HEIGHT_FRACTION * Math.hypot(extent(0), extent(1), extent(2)), 5);

    // XDATA where DXF wants it: the POLYLINE's last groups, before its first VERTEX; never on the SEQEND.
    const all2 = groups(text);
    const app = all2.findIndex(([code, v]) => code === 1001 && v === DXF_APP_NAME);
    const polylineStart = all2.findIndex(([code, v]) => code === 0 && v === 'POLYLINE');
    const firstVertex = all2.findIndex(([code, v], i) => i > polylineStart && code === 0 && v === 'VERTEX');
    expect(app).toBeGreaterThan(polylineStart);
    expect(app).toBeLessThan(firstVertex);
    expect(records(text, 'SEQEND').every((r) => r.every(([code]) => code < 1000))).toBe(true);
    const appIds = records(text, 'APPID').map((r) => groupValue(r, 2));
    expect(appIds).toContain(DXF_APP_NAME);
  });

  it('gives the same orientation for a georeferenced Z-up scan as for the same rock in glTF axes', () => {
    const trace = pillarTrace(35, 310);
    const zUp = curve('z', 'Bedding', [1, 1, 1], trace.flat());
    const yUp = curve(
      'y',
      'Bedding',
      [1, 1, 1],
      trace.flatMap(([e, n, u]) => [e, u, -n]),
    );
    const georeferencedZUp: ModelFrame = {
      ...OFFSET_FRAME,
      georeference: { origin: [0, 0, 0], epsg: 32632, source: 'user' },
    };
    const a = xdataFields(polylinesOf(parse(writeDxf([zUp], null, georeferencedZUp)))[0]);
    const b = xdataFields(polylinesOf(parse(writeDxf([yUp], null, UTM_FRAME)))[0]);
    expect(a.get('dip_deg')).toBe('35');
    expect(a.get('dip_direction_deg')).toBe('310');
    for (const key of ['dip_deg', 'dip_direction_deg', 'planarity', 'linearity']) expect(a.get(key)).toBe(b.get(key));
  });

  it('flags a trace on the flat face it was drawn on (its surface normal), and can leave out the labels', () => {
    // A curvy trace in the vertical plane x = 0 of a Z-up model, drawn on a face facing east.
    const points: number[] = [];
    for (let i = 0; i < 30; i++) points.push(0, i / 29, 0.3 * Math.sin((6 * i) / 29));
    const onFace: ExportCurve = { ...curve('face', 'Faults', [1, 0, 0], points), surfaceNormal: [1, 0, 0] };
    const unknown: ExportCurve = { ...onFace, id: 'unknown', surfaceNormal: null };
    const dxf = parse(writeDxf([onFace, unknown], null, OFFSET_FRAME));
    const [face, free] = polylinesOf(dxf).map(xdataFields);
    expect(face.get('orientation_note')).toMatch(/surface's own plane/);
    expect(free.get('dip_deg')).toBe('90');
    expect(dxf.entities.filter((e) => e.type === 'TEXT').map((t) => t.text)).toEqual(['90/090']);
    const quiet = parse(writeDxf([onFace, unknown], null, OFFSET_FRAME, { orientationLabels: false }));
    expect(quiet.entities.map((e) => e.type)).toEqual(['POLYLINE', 'POLYLINE']);
  });

  it('writes an empty drawing that still parses', () => {
    const dxf = parse(writeDxf([], [], plainFrame('y')));
    expect(dxf.entities).toEqual([]);
  });
});

describe('nearestAci and trueColor', () => {
  it('maps the standard colours to their indices and packs 0xRRGGBB', () => {
    expect(nearestAci([255, 0, 0])).toBe(1);
    expect(nearestAci([255, 255, 0])).toBe(2);
    expect(nearestAci([0, 255, 0])).toBe(3);
    expect(nearestAci([0, 0, 255])).toBe(5);
    expect(nearestAci([255, 255, 255])).toBe(7);
    expect(nearestAci([250, 5, 3])).toBe(1);
    expect(trueColor([0x12, 0x34, 0x56])).toBe(0x123456);
  });
});

describe('DXF layer names', () => {
  it('removes the characters CAD programs refuse, and bounds the length', () => {
    expect(sanitizeLayerName('a<b>c/d\\e"f:g;h?i*j|k=l`m')).toBe('a_b_c_d_e_f_g_h_i_j_k_l_m');
    expect(sanitizeLayerName('  tab\there ')).toBe('tab_here');
    expect(sanitizeLayerName('')).toBe('Layer');
    expect(sanitizeLayerName('x'.repeat(300))).toHaveLength(255);
    expect(sanitizeLayerName('Störungen')).toBe('Störungen');
  });

  it('hands out unique names case-insensitively, never 0 or Defpoints, stable per source', () => {
    const names = new LayerNameAllocator();
    expect(names.nameFor('Faults')).toBe('Faults');
    expect(names.nameFor('FAULTS')).toBe('FAULTS_2');
    expect(names.nameFor('Faults?')).toBe('Faults_'); // sanitized, and still free
    expect(names.nameFor('Faults_2')).toBe('Faults_2_2');
    expect(names.nameFor('Faults')).toBe('Faults');
    expect(names.nameFor('0')).toBe('0_2');
    expect(names.nameFor('defpoints')).toBe('defpoints_2');
    expect(names.nameFor('Faults', '_freehand')).toBe('Faults_freehand');
    const long = 'y'.repeat(255);
    expect(names.nameFor(long)).toBe(long);
    const second = names.nameFor(`${long}!`); // cut to the same 255 characters
    expect(second).toHaveLength(255);
    expect(second.endsWith('_2')).toBe(true);
  });
});
