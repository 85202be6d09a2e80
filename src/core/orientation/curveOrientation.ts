/**
 * The structural orientation of one curve, as every export states it (curves.csv, DXF, GLB extras, the metrics
 * report and the CLI): the best-fit plane of its dense points (`planeFit.ts`) in the model's own up and north,
 * or the reason it defines none. One place for the axes of a model frame and for the wording, so that every
 * file says the same.
 *
 * Pure: no three.js, no DOM.
 */
import { formatNumber } from '../csv/numberFormat';
import { axisVector, type ModelFrame, type UpAxis } from '../georef/modelFrame';
import { K, KEY_STRIDE } from '../vectorize/types';
import { fitPlane, type OrientationAxes, type Vec3, Y_UP_AXES, Z_UP_AXES } from './planeFit';

/** How well the points pick out a plane (the covariance eigenvalue ratios of {@link fitPlane}). */
export interface OrientationQuality {
  /** (λ2 − λ3) / λ1: near 1 for points spread over a plane. */
  planarity: number;
  /** (λ1 − λ2) / λ1: near 1 for a straight line. */
  linearity: number;
  /** ln(λ2 / λ3): how much better the plane fits than any other through the trace's main direction. */
  strength: number;
  /** The points the fit used (a closed curve's repeated end point counted once). */
  pointCount: number;
}

export interface DefinedOrientation extends OrientationQuality {
  /** Degrees 0–90 from the horizontal. */
  dip: number;
  /** Degrees 0–360 clockwise from north: where the plane goes down. */
  dipDirection: number;
  undefinedReason?: undefined;
}

export interface UndefinedOrientation extends OrientationQuality {
  /** Why the curve gives no plane (too few points, straight, or lying in the surface's own plane). */
  undefinedReason: string;
}

export type CurveOrientation = DefinedOrientation | UndefinedOrientation;

/** EPSG:4978, WGS84 Earth-centred: world axes are the Earth's, not east-north-up. */
const GEOCENTRIC_EPSG = 4978;

/**
 * Key normals spread wider than this (mean resultant length below its cosine) are not one face: the trace
 * then follows curved ground, and its plane is not the surface's own (a level ring round a dome is level
 * bedding, although the mean normal of the dome under it is vertical too).
 */
const ONE_FACE_SPREAD_DEG = 20;

/**
 * The orientation of the curve through `points` (xyz stride 3, model space) in `axes`. A last point equal to
 * the first (a closed curve's) is counted once. `surfaceNormal`: the mean normal of the surface under the curve
 * ({@link meanKeyNormal}); without it, a trace on a flat face is not recognized as the face's own plane.
 * Throws only on non-finite coordinates.
 */
export function curveOrientation(
  points: Float64Array,
  axes: OrientationAxes,
  surfaceNormal?: Vec3 | null,
): CurveOrientation {
  let n = Math.floor(points.length / 3);
  const last = 3 * (n - 1);
  if (n >= 2 && points[0] === points[last] && points[1] === points[last + 1] && points[2] === points[last + 2]) n--;
  if (n < 3) {
    const distinct = n === 2 && (points[0] !== points[3] || points[1] !== points[4] || points[2] !== points[5]);
    return {
      undefinedReason: `the trace has ${n} point${n === 1 ? '' : 's'}: a plane needs at least 3`,
      planarity: 0,
      linearity: distinct ? 1 : 0,
      strength: 0,
      pointCount: n,
    };
  }
  const fit = fitPlane(points.subarray(0, 3 * n), axes, surfaceNormal ? { surfaceNormal } : {});
  const quality: OrientationQuality = {
    planarity: fit.planarity,
    linearity: fit.linearity,
    strength: fit.strength,
    pointCount: n,
  };
  if (fit.undefinedReason !== null) return { undefinedReason: fit.undefinedReason, ...quality };
  return { dip: fit.dip, dipDirection: fit.dipDirection, ...quality };
}

/**
 * The mean unit normal of key records (stride {@link KEY_STRIDE}; keys without a normal, such as CSV keys
 * without nx, ny, nz, are skipped), or null when no key has one or they spread over more than about
 * {@link ONE_FACE_SPREAD_DEG}° (the surface under the curve is not one face).
 */
export function meanKeyNormal(keys: Float64Array): Vec3 | null {
  let sx = 0;
  let sy = 0;
  let sz = 0;
  let count = 0;
  for (let b = 0; b + KEY_STRIDE <= keys.length; b += KEY_STRIDE) {
    const x = keys[b + K.nx];
    const y = keys[b + K.ny];
    const z = keys[b + K.nz];
    const length = Math.hypot(x, y, z);
    if (!(length > 0) || !Number.isFinite(length)) continue;
    sx += x / length;
    sy += y / length;
    sz += z / length;
    count++;
  }
  const resultant = Math.hypot(sx, sy, sz);
  if (count === 0 || resultant < count * Math.cos((ONE_FACE_SPREAD_DEG * Math.PI) / 180)) return null;
  return [sx / resultant, sy / resultant, sz / resultant];
}

/**
 * Up and north in model space for a model in `frame` (`userAxes`, when the user set them, win). World space is
 * east-north-up (`georef/modelFrame.ts`), so up is world +Z and north world +Y, brought back to the file's
 * axes: +Y up and −Z north for a Y-up file (glTF, the generated rock), +Z up and +Y north for a Z-up one. The
 * offset does not turn anything. North is the CRS's grid north (for UTM, off true north by the meridian
 * convergence). In an Earth-centred georeference (EPSG:4978) up is the WGS84 ellipsoid normal at the
 * georeference origin and north points along its meridian towards the pole.
 */
export function orientationAxesOf(frame: ModelFrame, userAxes?: OrientationAxes | null): OrientationAxes {
  if (userAxes) return userAxes;
  if (frame.north) return { up: frame.up === 'y' ? [0, 1, 0] : [0, 0, 1], north: axisVector(frame.north) };
  const g = frame.georeference;
  if (g && g.epsg === GEOCENTRIC_EPSG) {
    const local = geocentricAxes(g.origin);
    if (local)
      return { up: worldToFileDirection(frame.up, local.up), north: worldToFileDirection(frame.up, local.north) };
  }
  return frame.up === 'y' ? Y_UP_AXES : Z_UP_AXES;
}

/** A world-space (Z-up) direction in the file's (= model's) axes: the inverse of `fileToZUp`, no offset. */
function worldToFileDirection(up: UpAxis, w: Vec3): Vec3 {
  return up === 'y' ? [w[0], w[2], -w[1]] : w;
}

/**
 * Local up (the WGS84 ellipsoid normal) and north at an Earth-centred point, or null near the Earth's centre
 * or on its axis (no meridian there). Geodetic latitude by fixed-point iteration, converged far below 1e-12
 * rad after a few steps at any height a model can have.
 */
function geocentricAxes(p: Vec3): { up: Vec3; north: Vec3 } | null {
  const a = 6378137;
  const f = 1 / 298.257223563;
  const e2 = f * (2 - f);
  const horizontal = Math.hypot(p[0], p[1]);
  if (!(Math.hypot(horizontal, p[2]) > 1000) || horizontal < 1e-3) return null;
  const lon = Math.atan2(p[1], p[0]);
  let lat = Math.atan2(p[2], horizontal * (1 - e2));
  for (let i = 0; i < 8; i++) {
    const sin = Math.sin(lat);
    const N = a / Math.sqrt(1 - e2 * sin * sin);
    const height = horizontal / Math.cos(lat) - N;
    lat = Math.atan2(p[2], horizontal * (1 - (e2 * N) / (N + height)));
  }
  const cosLat = Math.cos(lat);
  const sinLat = Math.sin(lat);
  const cosLon = Math.cos(lon);
  const sinLon = Math.sin(lon);
  return {
    up: [cosLat * cosLon, cosLat * sinLon, sinLat],
    north: [-sinLat * cosLon, -sinLat * sinLon, cosLat],
  };
}

/** Whole degrees, the dip direction 0–359 (a direction that rounds to 360 is north, 0). */
function wholeDegrees(o: DefinedOrientation): { dip: number; direction: number } {
  return { dip: Math.round(o.dip), direction: Math.round(o.dipDirection) % 360 };
}

/**
 * The orientation in words: "dip 60° → 098°" (dip, then dip direction, whole degrees), "dip 0° (horizontal)",
 * or the reason there is none. curves.csv's note, the DXF's XDATA note and the CLI say it this way.
 */
export function formatOrientation(o: CurveOrientation): string {
  if (o.undefinedReason !== undefined) return o.undefinedReason;
  const { dip, direction } = wholeDegrees(o);
  if (dip === 0) return 'dip 0° (horizontal)';
  return `dip ${dip}° → ${String(direction).padStart(3, '0')}°`;
}

/**
 * The short dip / dip-direction label of CAD and field notebooks, "60/098" ("00/000" when level), or null when
 * there is no plane.
 */
export function orientationLabel(o: CurveOrientation): string | null {
  if (o.undefinedReason !== undefined) return null;
  const { dip, direction } = wholeDegrees(o);
  // A level plane has no dip direction worth a number.
  return `${String(dip).padStart(2, '0')}/${String(dip === 0 ? 0 : direction).padStart(3, '0')}`;
}

/** Decimals of the written angles (0.01°: far below what a hand-drawn trace can tell). */
export const ORIENTATION_ANGLE_DECIMALS = 2;
/** Decimals of planarity, linearity and strength. */
export const ORIENTATION_RATIO_DECIMALS = 4;

/** The orientation columns of curves.csv (also the keys of the DXF XDATA), in order. */
export const ORIENTATION_COLUMNS = [
  'dip_deg',
  'dip_direction_deg',
  'planarity',
  'linearity',
  'plane_strength',
  'orientation_note',
] as const;

export type OrientationColumn = (typeof ORIENTATION_COLUMNS)[number];

/**
 * The orientation as text fields by {@link ORIENTATION_COLUMNS} name: angles and quality when there is a plane
 * (the note empty), the quality and the reason in the note when there is none (the angles empty). Quality
 * figures are always given: they say why (a linearity near 1 is a straight trace).
 */
export function orientationFields(o: CurveOrientation): Record<OrientationColumn, string> {
  const angle = (value: number) => formatNumber(value, ORIENTATION_ANGLE_DECIMALS);
  const ratio = (value: number) => formatNumber(value, ORIENTATION_RATIO_DECIMALS);
  const defined = o.undefinedReason === undefined;
  return {
    dip_deg: defined ? angle(o.dip) : '',
    // 359.996 is written as 360 at 2 decimals: that is north, 0.
    dip_direction_deg: defined ? angle(o.dipDirection).replace(/^360$/, '0') : '',
    planarity: ratio(o.planarity),
    linearity: ratio(o.linearity),
    plane_strength: ratio(o.strength),
    orientation_note: defined ? '' : o.undefinedReason,
  };
}

/** The orientation as JSON extras (GLB): angles and quality, or the reason with the quality. Full precision. */
export type OrientationJson =
  | { dipDeg: number; dipDirectionDeg: number; planarity: number; linearity: number; strength: number }
  | { undefinedReason: string; planarity: number; linearity: number; strength: number };

export function orientationJson(o: CurveOrientation): OrientationJson {
  const { planarity, linearity, strength } = o;
  if (o.undefinedReason !== undefined) return { undefinedReason: o.undefinedReason, planarity, linearity, strength };
  return { dipDeg: o.dip, dipDirectionDeg: o.dipDirection, planarity, linearity, strength };
}
