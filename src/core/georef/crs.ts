/**
 * Coordinate reference systems: EPSG codes the app knows without a network, user-given proj4 definitions, and
 * the conversion of world coordinates (see `modelFrame.ts`) to WGS84 longitude, latitude and height.
 *
 * Never fetches anything: a code that is not built in must come with its proj4 definition. The built-in
 * definitions were checked against PROJ 9.1's database (`gdalsrsinfo -o proj4 EPSG:…`); where PROJ prefers a
 * grid that is not available offline (British National Grid: OSTN15), the published 7-parameter Helmert
 * (EPSG transformation "OSGB36 to WGS 84 (6)", about 2 m) is used instead.
 *
 * Pure: no three.js, no DOM.
 */
import proj4 from 'proj4';

/** An EPSG code (32633), "EPSG:32633", or a proj4 definition ("+proj=utm +zone=33 +datum=WGS84 …"). */
export type CrsInput = number | string;

/** A resolved CRS: its proj4 definition and, when known, its EPSG code. */
export interface Crs {
  readonly epsg: number | null;
  readonly proj4: string;
  /** What the axes hold: projected (metres), geographic (degrees) or geocentric (Earth-centred metres). */
  readonly kind: CrsKind;
  /** A short label for messages and file metadata: "EPSG:32633" or "custom proj4 definition". */
  readonly label: string;
}

export type CrsKind = 'projected' | 'geographic' | 'geocentric';

const NATIONAL_GRIDS: ReadonlyMap<number, string> = new Map([
  [
    2056, // CH1903+ / LV95 (Switzerland)
    '+proj=somerc +lat_0=46.9524055555556 +lon_0=7.43958333333333 +k_0=1 +x_0=2600000 +y_0=1200000 +ellps=bessel ' +
      '+towgs84=674.374,15.056,405.346,0,0,0,0 +units=m +no_defs',
  ],
  [
    27700, // OSGB36 / British National Grid
    '+proj=tmerc +lat_0=49 +lon_0=-2 +k=0.9996012717 +x_0=400000 +y_0=-100000 +ellps=airy ' +
      '+towgs84=446.448,-125.157,542.06,0.15,0.247,0.842,-20.489 +units=m +no_defs',
  ],
  [
    31467, // DHDN / 3-degree Gauss-Kruger zone 3 (Germany)
    '+proj=tmerc +lat_0=0 +lon_0=9 +k=1 +x_0=3500000 +y_0=0 +ellps=bessel ' +
      '+towgs84=598.1,73.7,418.2,0.202,0.045,-2.455,6.7 +units=m +no_defs',
  ],
  [
    31468, // DHDN / 3-degree Gauss-Kruger zone 4 (Germany)
    '+proj=tmerc +lat_0=0 +lon_0=12 +k=1 +x_0=4500000 +y_0=0 +ellps=bessel ' +
      '+towgs84=598.1,73.7,418.2,0.202,0.045,-2.455,6.7 +units=m +no_defs',
  ],
  [
    2154, // RGF93 / Lambert-93 (France)
    '+proj=lcc +lat_0=46.5 +lon_0=3 +lat_1=49 +lat_2=44 +x_0=700000 +y_0=6600000 +ellps=GRS80 ' +
      '+towgs84=0,0,0,0,0,0,0 +units=m +no_defs',
  ],
  [
    2180,
    '+proj=tmerc +lat_0=0 +lon_0=19 +k=0.9993 +x_0=500000 +y_0=-5300000 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs',
  ], // ETRF2000-PL / CS92 (Poland)
  [
    2193, // NZGD2000 / New Zealand Transverse Mercator
    '+proj=tmerc +lat_0=0 +lon_0=173 +k=0.9996 +x_0=1600000 +y_0=10000000 +ellps=GRS80 ' +
      '+towgs84=0,0,0,0,0,0,0 +units=m +no_defs',
  ],
  [3006, '+proj=utm +zone=33 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs'], // SWEREF99 TM (Sweden)
  [3067, '+proj=utm +zone=35 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs'], // ETRS89 / TM35FIN (Finland)
]);

/**
 * The built-in proj4 definition of an EPSG code, or null when it is not built in: 4326 (WGS84), 3857 (Web
 * Mercator), 4978 (WGS84 Earth-centred), WGS84 UTM 32601–32660 (north) and 32701–32760 (south), ETRS89 UTM
 * 25828–25838, NAD83 UTM 26901–26923, and the national grids 2056, 27700, 31467, 31468, 2154, 2180, 2193, 3006,
 * 3067.
 */
export function builtInProj4(epsg: number): string | null {
  if (!Number.isInteger(epsg)) return null;
  if (epsg === 4326) return '+proj=longlat +datum=WGS84 +no_defs';
  if (epsg === 3857) {
    return '+proj=merc +a=6378137 +b=6378137 +lat_ts=0 +lon_0=0 +x_0=0 +y_0=0 +k=1 +units=m +nadgrids=@null +no_defs';
  }
  if (epsg === 4978) return '+proj=geocent +datum=WGS84 +units=m +no_defs';
  if (epsg >= 32601 && epsg <= 32660) return `+proj=utm +zone=${epsg - 32600} +datum=WGS84 +units=m +no_defs`;
  if (epsg >= 32701 && epsg <= 32760) return `+proj=utm +zone=${epsg - 32700} +south +datum=WGS84 +units=m +no_defs`;
  if (epsg >= 25828 && epsg <= 25838) {
    return `+proj=utm +zone=${epsg - 25800} +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs`;
  }
  if (epsg >= 26901 && epsg <= 26923) return `+proj=utm +zone=${epsg - 26900} +datum=NAD83 +units=m +no_defs`;
  return NATIONAL_GRIDS.get(epsg) ?? null;
}

/**
 * Resolves an EPSG code or a proj4 definition. Throws an Error naming the input when the code is not built in
 * ("EPSG:2100 is not built in; give its proj4 definition") or the definition does not parse.
 */
export function resolveCrs(input: CrsInput): Crs {
  const epsg = epsgCode(input);
  if (epsg !== null) {
    const definition = builtInProj4(epsg);
    if (definition === null) throw new Error(`EPSG:${epsg} is not built in; give its proj4 definition`);
    return { epsg, proj4: definition, kind: kindOf(definition), label: `EPSG:${epsg}` };
  }
  const definition = String(input).trim();
  if (!definition.startsWith('+')) {
    throw new Error(
      `CRS "${shorten(definition)}": expected an EPSG code (e.g. EPSG:32633) or a proj4 definition (+proj=…)`,
    );
  }
  try {
    proj4(definition, WGS84);
  } catch (error) {
    const reason = error instanceof Error && error.message ? error.message : 'proj4 cannot read it';
    throw new Error(`CRS "${shorten(definition)}": not a valid proj4 definition (${reason})`);
  }
  return { epsg: null, proj4: definition, kind: kindOf(definition), label: 'custom proj4 definition' };
}

/**
 * Converts world coordinates (x, y, z stride 3, in the CRS's axes: easting, northing, height for projected
 * CRSs; Earth-centred X, Y, Z for geocentric ones) to WGS84 longitude, latitude (degrees) and height, stride 3.
 *
 * Heights: a geocentric input yields the height above the WGS84 ellipsoid; for projected and geographic CRSs
 * the input height is carried over unchanged, as PROJ does for 2D CRSs (no geoid model offline), so it stays in
 * the model's own vertical datum. Throws an Error naming the point when it is not finite or its result is not on
 * the globe (a point far outside the projection's domain).
 */
export function toWgs84(crs: CrsInput | Crs, points: Float64Array | readonly number[]): Float64Array {
  const resolved = isCrs(crs) ? crs : resolveCrs(crs);
  if (points.length % 3 !== 0) throw new Error(`toWgs84: ${points.length} coordinates is not a multiple of 3`);
  const out = new Float64Array(points.length);
  const converter = proj4(resolved.proj4, WGS84);
  const geocentric = resolved.kind === 'geocentric';
  for (let i = 0; i < points.length; i += 3) {
    const x = points[i];
    const y = points[i + 1];
    const z = points[i + 2];
    const outside = () => new Error(`toWgs84: point ${i / 3} (${x}, ${y}, ${z}) is outside ${resolved.label}`);
    let result: number[];
    try {
      result = converter.forward([x, y, z]) as number[];
    } catch {
      throw outside(); // proj4 throws on non-finite input
    }
    const [lon, lat, height] = result;
    const h = geocentric ? height : z;
    // Infinite or beyond the globe: a point far outside the projection's zone (Web Mercator does not wrap).
    if (!(Math.abs(lon) <= 360 && Math.abs(lat) <= 90 && Number.isFinite(h))) throw outside();
    out[i] = lon;
    out[i + 1] = lat;
    out[i + 2] = h;
  }
  return out;
}

const WGS84 = '+proj=longlat +datum=WGS84 +no_defs';

/** The EPSG code in `input` (32633, "32633", "EPSG:32633", "epsg:32633"), or null when it is a definition. */
function epsgCode(input: CrsInput): number | null {
  if (typeof input === 'number') {
    if (!Number.isInteger(input) || input <= 0) throw new Error(`CRS ${input}: an EPSG code is a positive integer`);
    return input;
  }
  const match = /^\s*(?:epsg:)?(\d+)\s*$/i.exec(input);
  return match ? Number(match[1]) : null;
}

function kindOf(definition: string): CrsKind {
  const projection = /\+proj=(\w+)/.exec(definition)?.[1];
  if (projection === 'geocent') return 'geocentric';
  if (projection === 'longlat' || projection === 'latlong' || projection === 'lonlat' || projection === 'latlon') {
    return 'geographic';
  }
  return 'projected';
}

function isCrs(value: CrsInput | Crs): value is Crs {
  return typeof value === 'object' && value !== null && 'proj4' in value;
}

function shorten(text: string): string {
  return text.length > 80 ? `${text.slice(0, 77)}…` : text;
}
