import type { Georeference, Vec3 } from '../../core/georef/modelFrame';

/**
 * Where a glTF file says it sits in the world. Two sources, read from the file's JSON:
 *
 * - `asset.extras.georeference = { "origin": [E, N, H], "epsg": 32632 }`: Draw2Vector's own convention.
 *   `origin` is the world position (easting, northing, height in the CRS's units) of the file's origin;
 *   the file's Y-up axes turn east-north-up as world = (x, −z, y) + origin. `epsg` is optional (a positive
 *   integer; without it there is no GeoJSON).
 * - the `CESIUM_RTC` extension (3D Tiles): `extensions.CESIUM_RTC.center = [X, Y, Z]`, Earth-centred
 *   (EPSG:4978), relative to which all positions are given. three.js ignores the extension, so the meshes
 *   stay relative to the centre and the centre becomes the origin.
 *
 * When both are there, `asset.extras.georeference` wins (it is the explicit statement), with a warning.
 * A malformed entry is a warning, never a failed load: the model is still usable without a place.
 */
export interface GltfGeoreferenceResult {
  georeference: Georeference | null;
  warnings: string[];
}

/** EPSG code of the Earth-centred, Earth-fixed CRS that CESIUM_RTC centres are in. */
export const ECEF_EPSG = 4978;

/** Reads the georeference of a parsed glTF JSON document; `fileName` names the file in warnings. */
export function readGltfGeoreference(json: unknown, fileName: string): GltfGeoreferenceResult {
  const warnings: string[] = [];
  const root = isObject(json) ? json : {};
  const extras = isObject(root.asset) && isObject(root.asset.extras) ? root.asset.extras : null;
  const rtc = isObject(root.extensions) ? root.extensions.CESIUM_RTC : undefined;

  let fromExtras: Georeference | null = null;
  if (extras && extras.georeference !== undefined) {
    const problem = georeferenceProblem(extras.georeference);
    if (problem) {
      warnings.push(`${fileName}: asset.extras.georeference is ignored: ${problem}.`);
    } else {
      const g = extras.georeference as { origin: number[]; epsg?: number | null };
      fromExtras = {
        origin: [g.origin[0], g.origin[1], g.origin[2]],
        epsg: g.epsg ?? null,
        source: 'gltf-extras',
      };
    }
  }

  let fromRtc: Georeference | null = null;
  if (rtc !== undefined) {
    const center = isObject(rtc) ? rtc.center : undefined;
    const origin = finiteTriple(center);
    if (origin) fromRtc = { origin, epsg: ECEF_EPSG, source: 'cesium-rtc' };
    else
      warnings.push(
        `${fileName}: the CESIUM_RTC extension is ignored: its "center" is ${quoted(center)}, not three finite numbers.`,
      );
  }

  if (fromExtras && fromRtc) {
    warnings.push(
      `${fileName}: both asset.extras.georeference and a CESIUM_RTC centre are given; asset.extras.georeference is used.`,
    );
  }
  return { georeference: fromExtras ?? fromRtc, warnings };
}

/** Why a value is not a valid `asset.extras.georeference`, or null when it is. */
function georeferenceProblem(value: unknown): string | null {
  if (!isObject(value)) return `it is ${quoted(value)}, not an object { origin: [E, N, H], epsg }`;
  if (!finiteTriple(value.origin)) return `"origin" is ${quoted(value.origin)}, not three finite numbers`;
  const epsg = value.epsg;
  if (epsg !== undefined && epsg !== null && !(Number.isInteger(epsg) && (epsg as number) > 0)) {
    return `"epsg" is ${quoted(epsg)}, not a positive integer`;
  }
  return null;
}

function finiteTriple(value: unknown): Vec3 | null {
  if (!Array.isArray(value) || value.length !== 3) return null;
  if (!value.every((v) => typeof v === 'number' && Number.isFinite(v))) return null;
  return [value[0], value[1], value[2]];
}

function isObject(value: unknown): value is Record<string, unknown> {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}

/** A short description of a JSON value for messages. */
function quoted(value: unknown): string {
  if (value === undefined) return 'missing';
  const text = JSON.stringify(value);
  return text.length > 60 ? `${text.slice(0, 57)}...` : text;
}
