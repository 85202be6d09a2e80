/**
 * Where a model's coordinates sit in the real world, and how to get back to them exactly.
 *
 * Three spaces, all float64 here (never through float32):
 * - **model space**: what the app draws in (the document, picking, painting). The loaded geometry's float32
 *   positions. Near the origin, so float32 keeps sub-millimetre precision.
 * - **file space**: the model file's own coordinates = model space + `offset`. The offset is non-zero only when
 *   the loader had to subtract a rounded origin from coordinates beyond 10⁵ (UTM northings lose ~0.5 m in
 *   float32). CSV `x, y, z` are in file space.
 * - **world space**: east-north-up, Z up, in the georeference's CRS = the file's axes turned Z-up, plus the
 *   georeference origin. For a Y-up file (glTF): world = (x, −z, y) + origin; for a Z-up file: (x, y, z) + origin.
 *   DXF, GeoJSON and the CSV `world_*` columns are in world space.
 *
 * Pure: no three.js, no DOM.
 */

export type Vec3 = readonly [x: number, y: number, z: number];

/** Which file axis points up. glTF is Y-up by specification; OBJ and PLY scans are Z-up by convention. */
export type UpAxis = 'y' | 'z';

/** Where a georeference came from. */
export type GeoreferenceSource = 'gltf-extras' | 'cesium-rtc' | 'user';

export interface Georeference {
  /**
   * World coordinates of the file's origin (easting, northing, height in the CRS's units; for EPSG:4978,
   * Earth-centred X, Y, Z).
   */
  readonly origin: Vec3;
  /** EPSG code of the CRS, or null when unknown (then there is no GeoJSON: it needs WGS84). */
  readonly epsg: number | null;
  readonly source: GeoreferenceSource;
}

/** A file axis with its sense, for the north the user chose. */
export type SignedAxis = '+x' | '-x' | '+y' | '-y' | '+z' | '-z';
export const SIGNED_AXES: readonly SignedAxis[] = ['+x', '-x', '+y', '-y', '+z', '-z'];

/** The unit vector of a signed axis. */
export function axisVector(axis: SignedAxis): Vec3 {
  const s = axis[0] === '-' ? -1 : 1;
  return axis[1] === 'x' ? [s, 0, 0] : axis[1] === 'y' ? [0, s, 0] : [0, 0, s];
}

export interface ModelFrame {
  /** Added to model-space coordinates to get file-space ones. [0, 0, 0] for almost every model. */
  readonly offset: Vec3;
  readonly up: UpAxis;
  readonly georeference: Georeference | null;
  /**
   * Which file axis points north, when the user said so (a scan in a local scanner frame); absent or null: the
   * convention (−Z for Y-up files, +Y for Z-up ones) or the georeference's. Structural orientation uses it.
   */
  readonly north?: SignedAxis | null;
}

/** The frame of a model loaded as-is: no offset, no georeference. */
export function plainFrame(up: UpAxis): ModelFrame {
  return { offset: [0, 0, 0], up, georeference: null };
}

/** Coordinates beyond this (in any axis) are re-centred before float32 conversion. */
export const OFFSET_THRESHOLD = 1e5;

/**
 * The offset to subtract from positions whose bounds are `min`..`max` (float64), or [0, 0, 0] when every
 * coordinate is within ±{@link OFFSET_THRESHOLD}. Each axis is the bounds' centre rounded to a whole 1000 units,
 * so that the offset is a readable number and model-space coordinates stay small.
 */
export function chooseOffset(min: Vec3, max: Vec3): Vec3 {
  const far = [0, 1, 2].some((i) => Math.abs(min[i]) > OFFSET_THRESHOLD || Math.abs(max[i]) > OFFSET_THRESHOLD);
  if (!far) return [0, 0, 0];
  const centre = (i: number) => Math.round((min[i] + max[i]) / 2 / 1000) * 1000;
  return [centre(0), centre(1), centre(2)];
}

/** Writes the file-space coordinates of a model-space point into `out` (float64; `out` may be reused). */
export function modelToFile(frame: ModelFrame, x: number, y: number, z: number, out: number[] | Float64Array): void {
  out[0] = x + frame.offset[0];
  out[1] = y + frame.offset[1];
  out[2] = z + frame.offset[2];
}

/** Turns file axes Z-up: (x, −z, y) for a Y-up file, unchanged for a Z-up one. */
export function fileToZUp(up: UpAxis, x: number, y: number, z: number, out: number[] | Float64Array): void {
  if (up === 'y') {
    out[0] = x;
    out[1] = -z;
    out[2] = y;
  } else {
    out[0] = x;
    out[1] = y;
    out[2] = z;
  }
}

/**
 * World (east-north-up) coordinates of a model-space point: file space turned Z-up, plus the georeference's
 * origin (none: the origin is 0, so CAD exports of plain models are still Z-up in the file's units).
 * The offset is added before the swap so that the sum stays float64 throughout.
 */
export function modelToWorld(frame: ModelFrame, x: number, y: number, z: number, out: number[] | Float64Array): void {
  const fx = x + frame.offset[0];
  const fy = y + frame.offset[1];
  const fz = z + frame.offset[2];
  fileToZUp(frame.up, fx, fy, fz, out);
  const origin = frame.georeference?.origin;
  if (origin) {
    out[0] += origin[0];
    out[1] += origin[1];
    out[2] += origin[2];
  }
}

/** The inverse of {@link modelToWorld}. */
export function worldToModel(frame: ModelFrame, x: number, y: number, z: number, out: number[] | Float64Array): void {
  const origin = frame.georeference?.origin ?? [0, 0, 0];
  const wx = x - origin[0];
  const wy = y - origin[1];
  const wz = z - origin[2];
  // Z-up back to the file's axes: for Y-up files (x, −z, y) ← (wx, wy, wz) means x = wx, y = wz, z = −wy.
  const fx = wx;
  const fy = frame.up === 'y' ? wz : wy;
  const fz = frame.up === 'y' ? -wy : wz;
  out[0] = fx - frame.offset[0];
  out[1] = fy - frame.offset[1];
  out[2] = fz - frame.offset[2];
}

/** True when the frame places the model in the world (world columns, GeoJSON). */
export function isGeoreferenced(frame: ModelFrame): boolean {
  return frame.georeference !== null;
}
