/**
 * GeoJSON export for GIS (RFC 7946): every curve as a Feature in WGS84 longitude, latitude and height, with
 * the `curves.csv` properties.
 *
 * - Model space → world space (`georef/modelFrame.ts`) → WGS84 through proj4 (`georef/crs.ts`), float64 all
 *   the way. Longitude and latitude are rounded to 1e-9° (about 0.1 mm), heights to 0.1 mm. No `crs` member:
 *   RFC 7946 fixes WGS84.
 * - Heights: see `toWgs84` (unchanged for projected CRSs: the model's own vertical datum).
 * - A closed curve is a LineString whose last position repeats the first, not a Polygon: a trace on a rough
 *   3D surface is not planar, and GIS tools would drape, clip or fill a Polygon by its 2D shadow (a ring that
 *   crosses itself in plan view is an invalid Polygon). `closed: true` says it is a loop.
 *
 * Pure: no three.js, no DOM.
 */

import { rgbToHex } from '../document/color';
import { type CrsInput, resolveCrs, toWgs84 } from '../georef/crs';
import { type ModelFrame, modelToWorld } from '../georef/modelFrame';
import {
  curveOrientation,
  ORIENTATION_ANGLE_DECIMALS,
  ORIENTATION_RATIO_DECIMALS,
  orientationAxesOf,
} from '../orientation/curveOrientation';
import type { OrientationAxes } from '../orientation/planeFit';
import { checkPolyline, type ExportCurve, repeatsFirstPoint } from './exportGeometry';

/** Decimals of longitude and latitude: 1e-9° ≈ 0.1 mm. */
export const GEOJSON_DEGREE_DECIMALS = 9;
/** Decimals of heights (metres): 0.1 mm. */
export const GEOJSON_HEIGHT_DECIMALS = 4;
/** Decimals of `length` and `area`, as in `curves.csv`. */
export const GEOJSON_MEASURE_DECIMALS = 6;

/** The `curves.csv` columns, as Feature properties. */
export interface CurveFeatureProperties {
  curve_id: string;
  layer: string;
  /** `#rrggbb`. */
  color: string;
  closed: boolean;
  /** Model units. */
  length: number;
  /** Model units², or null (open, or unknown). */
  area: number | null;
  key_count: number;
  source_stroke: string | null;
  /** The best-fit plane's dip and dip direction (degrees, 0.01°) and quality, as in curves.csv; null without a plane. */
  dip_deg: number | null;
  dip_direction_deg: number | null;
  planarity: number;
  linearity: number;
  plane_strength: number;
  /** Why the curve defines no plane, or null. */
  orientation_note: string | null;
}

export interface CurveFeature {
  type: 'Feature';
  id: string;
  geometry: { type: 'LineString'; coordinates: [lon: number, lat: number, height: number][] };
  properties: CurveFeatureProperties;
}

export interface CurveFeatureCollection {
  type: 'FeatureCollection';
  features: CurveFeature[];
}

/**
 * The curves as an RFC 7946 FeatureCollection. The CRS of world space is `crs` (an EPSG code or a proj4
 * definition) when given, else the frame's georeference EPSG code.
 *
 * Throws an Error saying what is missing when there is no CRS, the EPSG code is not built in, the CRS is
 * geographic (degrees: a model's metres cannot be added to them), or a curve is not a polyline.
 */
export function curvesToGeoJson(
  curves: readonly ExportCurve[],
  frame: ModelFrame,
  crs: CrsInput | null = null,
): CurveFeatureCollection {
  const input = crs ?? frame.georeference?.epsg ?? null;
  if (input === null) {
    throw new Error(
      'writeGeoJson: the model has no coordinate reference system; GeoJSON is in WGS84, so give the ' +
        "georeference's EPSG code or a proj4 definition",
    );
  }
  const resolved = resolveCrs(input);
  if (resolved.kind === 'geographic') {
    throw new Error(
      `writeGeoJson: ${resolved.label} is geographic (degrees), and the model's coordinates are metres east, ` +
        'north and up; georeference it in a projected CRS (such as UTM) or in EPSG:4978',
    );
  }
  const axes = orientationAxesOf(frame);
  const features = curves.map((curve): CurveFeature => {
    checkPolyline(curve.points, 2, `writeGeoJson: curve "${curve.id}"`);
    const closeIt = curve.closed && !repeatsFirstPoint(curve.points);
    const count = curve.points.length / 3;
    const world = new Float64Array((count + (closeIt ? 1 : 0)) * 3);
    const point = new Float64Array(3);
    for (let i = 0; i < count; i++) {
      modelToWorld(frame, curve.points[i * 3], curve.points[i * 3 + 1], curve.points[i * 3 + 2], point);
      world.set(point, i * 3);
    }
    if (closeIt) world.copyWithin(count * 3, 0, 3);
    const wgs84 = toWgs84(resolved, world);
    const coordinates: [number, number, number][] = [];
    for (let i = 0; i < wgs84.length; i += 3) {
      coordinates.push([
        round(wgs84[i], GEOJSON_DEGREE_DECIMALS),
        round(wgs84[i + 1], GEOJSON_DEGREE_DECIMALS),
        round(wgs84[i + 2], GEOJSON_HEIGHT_DECIMALS),
      ]);
    }
    return {
      type: 'Feature',
      id: curve.id,
      geometry: { type: 'LineString', coordinates },
      properties: {
        curve_id: curve.id,
        layer: curve.layer,
        color: rgbToHex(curve.color),
        closed: curve.closed,
        length: measure(curve.length, curve.id, 'length'),
        area: curve.area === null ? null : measure(curve.area, curve.id, 'area'),
        key_count: curve.keyCount,
        source_stroke: curve.sourceStroke,
        ...orientationProperties(curve, axes),
      },
    };
  });
  return { type: 'FeatureCollection', features };
}

/** {@link curvesToGeoJson} as the text of a `.geojson` file (compact JSON, "\n" at the end). */
export function writeGeoJson(curves: readonly ExportCurve[], frame: ModelFrame, crs: CrsInput | null = null): string {
  return `${JSON.stringify(curvesToGeoJson(curves, frame, crs))}\n`;
}

function orientationProperties(
  curve: ExportCurve,
  axes: OrientationAxes,
): Pick<
  CurveFeatureProperties,
  'dip_deg' | 'dip_direction_deg' | 'planarity' | 'linearity' | 'plane_strength' | 'orientation_note'
> {
  const o = curveOrientation(curve.points, axes, curve.surfaceNormal ?? null);
  const quality = {
    planarity: round(o.planarity, ORIENTATION_RATIO_DECIMALS),
    linearity: round(o.linearity, ORIENTATION_RATIO_DECIMALS),
    plane_strength: round(o.strength, ORIENTATION_RATIO_DECIMALS),
  };
  if (o.undefinedReason !== undefined)
    return { dip_deg: null, dip_direction_deg: null, ...quality, orientation_note: o.undefinedReason };
  return {
    dip_deg: round(o.dip, ORIENTATION_ANGLE_DECIMALS),
    dip_direction_deg: round(o.dipDirection, ORIENTATION_ANGLE_DECIMALS),
    ...quality,
    orientation_note: null,
  };
}

function measure(value: number, curveId: string, what: string): number {
  if (!Number.isFinite(value) || value < 0) throw new Error(`writeGeoJson: curve "${curveId}": ${what} is ${value}`);
  return round(value, GEOJSON_MEASURE_DECIMALS);
}

function round(value: number, decimals: number): number {
  const scale = 10 ** decimals;
  const rounded = Math.round(value * scale) / scale;
  return rounded === 0 ? 0 : rounded;
}
