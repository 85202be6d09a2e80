import proj4 from 'proj4';
import { describe, expect, it } from 'vitest';
import { builtInProj4, resolveCrs, toWgs84 } from '../../../src/core/georef/crs';

/**
 * Reference conversions by PROJ 9.1 (`cs2cs EPSG:<code> EPSG:4326|4979 -f %.10f`, easting before northing), so
 * that each built-in definition is checked against an independent implementation, not against proj4 itself.
 * DHDN (31467) is against PROJ with the same Helmert parameters: PROJ's own choice uses the BETA2007 grid and
 * lands about 0.4 m away.
 */
const PROJ_REFERENCES: [code: number, input: [number, number, number], lat: number, lon: number][] = [
  [32633, [500000, 5000000, 300], 45.1534771834, 15],
  [32633, [612345.678, 5432109.876, 1234.5], 49.0316301282, 16.5369821705],
  [32733, [400000, 7000000, 10], -27.1188458263, 13.9910576381],
  [25832, [690000, 5335000, 500], 48.1398577332, 11.5540727041],
  [26910, [550000, 4180000, 20], 37.7659598367, -122.4323083478],
  [3857, [1000000, 6000000, 5], 47.3537047024, 8.9831528412],
  [2056, [2600000, 1200000, 500], 46.9510828757, 7.4386324953],
  [27700, [530000, 180000, 20], 51.5039908258, -0.1283539349],
  [31467, [3500000, 5500000, 100], 49.6367106595, 8.9989635685],
  [2154, [700000, 6600000, 0], 46.5, 3],
  [2180, [600000, 450000, 0], 51.9072926799, 20.4541252873],
  [2193, [1600000, 5500000, 0], -40.6508565166, 173],
  [3006, [500000, 6500000, 0], 58.6402969414, 15],
  [3067, [500000, 7000000, 0], 63.1293397129, 27],
];

describe('builtInProj4', () => {
  it('covers the UTM families exactly to their last zone', () => {
    expect(builtInProj4(32601)).toBe('+proj=utm +zone=1 +datum=WGS84 +units=m +no_defs');
    expect(builtInProj4(32660)).toContain('+zone=60 +datum=WGS84');
    expect(builtInProj4(32701)).toContain('+zone=1 +south');
    expect(builtInProj4(32760)).toContain('+zone=60 +south');
    expect(builtInProj4(25828)).toContain('+zone=28 +ellps=GRS80');
    expect(builtInProj4(25838)).toContain('+zone=38 +ellps=GRS80');
    expect(builtInProj4(26901)).toContain('+zone=1 +datum=NAD83');
    expect(builtInProj4(26923)).toContain('+zone=23 +datum=NAD83');
    for (const outside of [32600, 32661, 32700, 32761, 25827, 25839, 26900, 26924, 1, 32633.5]) {
      expect(builtInProj4(outside)).toBeNull();
    }
    expect(builtInProj4(4978)).toContain('+proj=geocent');
  });
});

describe('resolveCrs', () => {
  it('reads an EPSG code as a number, digits or "EPSG:n", and a proj4 definition', () => {
    for (const input of [32633, '32633', 'EPSG:32633', ' epsg:32633 ']) {
      const crs = resolveCrs(input);
      expect(crs.epsg).toBe(32633);
      expect(crs.kind).toBe('projected');
      expect(crs.label).toBe('EPSG:32633');
    }
    const custom = resolveCrs('+proj=utm +zone=33 +datum=WGS84 +units=m +no_defs');
    expect(custom.epsg).toBeNull();
    expect(custom.kind).toBe('projected');
    expect(resolveCrs(4326).kind).toBe('geographic');
    expect(resolveCrs(4978).kind).toBe('geocentric');
  });

  it('asks for the definition of a code that is not built in, and refuses what is neither', () => {
    expect(() => resolveCrs(2100)).toThrow('EPSG:2100 is not built in; give its proj4 definition');
    expect(() => resolveCrs('EPSG:28992')).toThrow('EPSG:28992 is not built in; give its proj4 definition');
    expect(() => resolveCrs('+proj=nonsense +x=1')).toThrow(
      /CRS "\+proj=nonsense \+x=1": not a valid proj4 definition/,
    );
    expect(() => resolveCrs('UTM 33')).toThrow(/CRS "UTM 33": expected an EPSG code/);
    expect(() => resolveCrs(-5)).toThrow(/positive integer/);
  });
});

describe('toWgs84', () => {
  it.each(PROJ_REFERENCES)('EPSG:%i matches PROJ', (code, input, lat, lon) => {
    const [outLon, outLat, height] = toWgs84(code, input);
    const tolerance = code === 27700 ? 1e-8 : 2e-9; // degrees; 1e-8° ≈ 1 mm
    expect(Math.abs(outLon - lon)).toBeLessThan(tolerance);
    expect(Math.abs(outLat - lat)).toBeLessThan(tolerance);
    expect(height).toBe(input[2]); // projected CRS: the height is carried over
  });

  it('turns Earth-centred coordinates into ellipsoidal heights', () => {
    const [lon, lat, height] = toWgs84('EPSG:4978', [4198944.6, 174747.2, 4781068.1]);
    expect(lon).toBeCloseTo(2.3830994871, 9);
    expect(lat).toBeCloseTo(48.8751578086, 9);
    expect(height).toBeCloseTo(-492.2923304355, 4);
  });

  it('converts many points at once, as proj4 does one by one', () => {
    const definition = '+proj=utm +zone=33 +datum=WGS84 +units=m +no_defs';
    const points = new Float64Array([500000, 5000000, 300, 500010.5, 5000020.25, 301, 499000, 4999000, 0]);
    const out = toWgs84(definition, points);
    for (let i = 0; i < 3; i++) {
      const [lon, lat] = proj4(definition, 'WGS84', [points[i * 3], points[i * 3 + 1]]);
      expect(out[i * 3]).toBeCloseTo(lon, 12);
      expect(out[i * 3 + 1]).toBeCloseTo(lat, 12);
      expect(out[i * 3 + 2]).toBe(points[i * 3 + 2]);
    }
  });

  it('refuses a ragged array and points proj4 cannot convert', () => {
    expect(() => toWgs84(32633, [1, 2])).toThrow(/2 coordinates is not a multiple of 3/);
    expect(() => toWgs84(32633, [500000, Number.NaN, 0])).toThrow(/point 0 .* is outside EPSG:32633/);
    expect(() => toWgs84(32633, [500000, 5000000, 0, 1e9, 1e9, 0])).toThrow(/point 1 .* is outside EPSG:32633/);
    expect(() => toWgs84(3857, [1e12, 0, 0])).toThrow(/point 0 .* is outside EPSG:3857/);
  });
});
