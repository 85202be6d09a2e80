import proj4 from 'proj4';
import { describe, expect, it } from 'vitest';
import type { ExportCurve } from '../../../src/core/export/exportGeometry';
import { curvesToGeoJson, writeGeoJson } from '../../../src/core/export/geojson';
import { type ModelFrame, plainFrame } from '../../../src/core/georef/modelFrame';
import { curveOrientation, orientationAxesOf } from '../../../src/core/orientation/curveOrientation';

const UTM33 = '+proj=utm +zone=33 +datum=WGS84 +units=m +no_defs';

/** A glTF (Y-up) model georeferenced at UTM 33N (500 000, 5 000 000, 300). */
const GLTF_UTM: ModelFrame = {
  offset: [0, 0, 0],
  up: 'y',
  georeference: { origin: [500000, 5000000, 300], epsg: 32633, source: 'gltf-extras' },
};

function curve(id: string, points: number[], closed: boolean, extra: Partial<ExportCurve> = {}): ExportCurve {
  return {
    id,
    layer: 'Faults',
    color: [1, 0.5, 0],
    closed,
    points: new Float64Array(points),
    keyCount: 3,
    length: 12.3456789,
    area: closed ? 4.5 : null,
    sourceStroke: 'stroke:7',
    ...extra,
  };
}

const OPEN = curve('curve:1', [0, 0, 0, 10.25, 1.5, -20.125, 35.5, -2, 14], false);
const LOOP = curve('curve:2', [0, 0, 0, 5, 0, 0, 5, 1, -5, 0, 0, 0], true, { layer: 'Bedding', color: [0, 0, 1] });

/** WGS84 of a world point by proj4 directly. */
function expected(x: number, y: number, z: number): [number, number, number] {
  const [lon, lat] = proj4(UTM33, 'WGS84', [x, y]);
  return [lon, lat, z];
}

function expectPosition(actual: number[], [lon, lat, h]: [number, number, number]) {
  expect(Math.abs(actual[0] - lon)).toBeLessThanOrEqual(5e-10 + 1e-12);
  expect(Math.abs(actual[1] - lat)).toBeLessThanOrEqual(5e-10 + 1e-12);
  expect(Math.abs(actual[2] - h)).toBeLessThanOrEqual(5e-5 + 1e-9);
}

describe('writeGeoJson', () => {
  it('writes WGS84 positions that match proj4 for a Y-up model at UTM 33N', () => {
    const collection = curvesToGeoJson([OPEN, LOOP], GLTF_UTM);
    expect(collection.type).toBe('FeatureCollection');
    expect(collection.features).toHaveLength(2);
    const [open, loop] = collection.features;
    expect(open.geometry.type).toBe('LineString');
    expect(open.geometry.coordinates).toHaveLength(3);
    for (let i = 0; i < 3; i++) {
      const [x, y, z] = OPEN.points.subarray(i * 3, i * 3 + 3);
      // Y-up glTF: east = x, north = −z, up = y.
      expectPosition(open.geometry.coordinates[i], expected(500000 + x, 5000000 - z, 300 + y));
    }
    expect(open.geometry.coordinates[0][0]).toBe(15); // the central meridian, exactly
    // A closed curve keeps its repeated first position (a closed LineString, not a Polygon).
    expect(loop.geometry.type).toBe('LineString');
    expect(loop.geometry.coordinates).toHaveLength(4);
    expect(loop.geometry.coordinates[3]).toEqual(loop.geometry.coordinates[0]);
    expectPosition(loop.geometry.coordinates[2], expected(500005, 5000005, 301));
  });

  it('rounds positions to 1e-9 degrees and heights to 0.1 mm', () => {
    const [feature] = curvesToGeoJson([OPEN], GLTF_UTM).features;
    for (const [lon, lat, h] of feature.geometry.coordinates) {
      expect(Math.abs(lon * 1e9 - Math.round(lon * 1e9))).toBeLessThan(1e-3);
      expect(Math.abs(lat * 1e9 - Math.round(lat * 1e9))).toBeLessThan(1e-3);
      expect(Math.abs(h * 1e4 - Math.round(h * 1e4))).toBeLessThan(1e-6);
    }
  });

  it('carries the curves.csv properties, an id, and no crs member', () => {
    const text = writeGeoJson([OPEN, LOOP], GLTF_UTM);
    expect(text.endsWith('\n')).toBe(true);
    const parsed = JSON.parse(text);
    expect(parsed).toEqual(JSON.parse(JSON.stringify(curvesToGeoJson([OPEN, LOOP], GLTF_UTM))));
    expect(parsed).not.toHaveProperty('crs');
    expect(parsed.features[0].id).toBe('curve:1');
    const { dip_deg, dip_direction_deg, planarity, linearity, plane_strength, orientation_note, ...csv } =
      parsed.features[0].properties;
    expect(csv).toEqual({
      curve_id: 'curve:1',
      layer: 'Faults',
      color: '#ff8000',
      closed: false,
      length: 12.345679,
      area: null,
      key_count: 3,
      source_stroke: 'stroke:7',
    });
    // Its orientation, as curves.csv has it: three points give the plane through them exactly.
    const axes = orientationAxesOf(GLTF_UTM);
    const o = curveOrientation(OPEN.points, axes);
    if (o.undefinedReason !== undefined) throw new Error(o.undefinedReason);
    expect(dip_deg).toBeCloseTo(o.dip, 2);
    expect(dip_direction_deg).toBeCloseTo(o.dipDirection, 2);
    expect([planarity, linearity, plane_strength].every((v) => typeof v === 'number')).toBe(true);
    expect(orientation_note).toBeNull();
    // A straight curve has no plane: numbers null, the reason in the note.
    const straight = curvesToGeoJson([curve('curve:9', [0, 0, 0, 1, 0, 0, 2, 0, 0], false)], GLTF_UTM).features[0];
    expect(straight.properties).toMatchObject({ dip_deg: null, dip_direction_deg: null });
    expect(straight.properties.orientation_note).toMatch(/straight|single point/);
    expect(parsed.features[1].properties).toMatchObject({
      layer: 'Bedding',
      color: '#0000ff',
      closed: true,
      area: 4.5,
    });
  });

  it('closes a closed curve that does not repeat its first point', () => {
    const unrepeated = curve('curve:3', [0, 0, 0, 1, 0, 0, 1, 0, -1], true);
    const [feature] = curvesToGeoJson([unrepeated], GLTF_UTM).features;
    expect(feature.geometry.coordinates).toHaveLength(4);
    expect(feature.geometry.coordinates[3]).toEqual(feature.geometry.coordinates[0]);
  });

  it('takes a user CRS for a model whose file coordinates are UTM (re-centred Z-up OBJ, no georeference)', () => {
    const obj: ModelFrame = { offset: [612000, 5432000, 1200], up: 'z', georeference: null };
    const far = curve('curve:far', [0.345678, 0.109876, 34.5, 1, 1, 1], false);
    const [feature] = curvesToGeoJson([far], obj, 'EPSG:32633').features;
    expectPosition(feature.geometry.coordinates[0], expected(612000.345678, 5432000.109876, 1234.5));
    const [byDefinition] = curvesToGeoJson([far], obj, UTM33).features;
    expect(byDefinition.geometry.coordinates).toEqual(feature.geometry.coordinates);
  });

  it('converts an Earth-centred (EPSG:4978) georeference with ellipsoidal heights', () => {
    const ecef: ModelFrame = {
      offset: [0, 0, 0],
      up: 'z',
      georeference: { origin: [4198944.6, 174747.2, 4781068.1], epsg: 4978, source: 'cesium-rtc' },
    };
    const [feature] = curvesToGeoJson([curve('c', [0, 0, 0, 1, 0, 0], false)], ecef).features;
    const [lon, lat, h] = feature.geometry.coordinates[0];
    expect(lon).toBeCloseTo(2.3830994871, 9); // PROJ: cs2cs EPSG:4978 EPSG:4979
    expect(lat).toBeCloseTo(48.8751578086, 9);
    expect(h).toBeCloseTo(-492.2923, 4);
  });

  it('refuses a model without a CRS, an unknown code, a geographic CRS and bad curves', () => {
    expect(() => writeGeoJson([OPEN], plainFrame('y'))).toThrow(/no coordinate reference system/);
    const noEpsg: ModelFrame = { ...GLTF_UTM, georeference: { ...GLTF_UTM.georeference!, epsg: null } };
    expect(() => writeGeoJson([OPEN], noEpsg)).toThrow(/no coordinate reference system/);
    const unknown: ModelFrame = { ...GLTF_UTM, georeference: { ...GLTF_UTM.georeference!, epsg: 2100 } };
    expect(() => writeGeoJson([OPEN], unknown)).toThrow('EPSG:2100 is not built in; give its proj4 definition');
    expect(() => writeGeoJson([OPEN], GLTF_UTM, 4326)).toThrow(/EPSG:4326 is geographic/);
    expect(() => writeGeoJson([curve('short', [1, 2, 3], false)], GLTF_UTM)).toThrow(/curve "short": 1 points/);
    expect(() => writeGeoJson([curve('bad', [0, 0, 0, 1, 1, 1], false, { length: Number.NaN })], GLTF_UTM)).toThrow(
      /curve "bad": length is NaN/,
    );
  });
});
