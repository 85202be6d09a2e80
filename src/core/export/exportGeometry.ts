/**
 * What the CAD and GIS writers (DXF, GeoJSON) take: curves and freehand strokes as plain data, in model
 * space, with their layer name and colour. The caller builds them from the document (visible records only,
 * unless the user asked for hidden ones).
 *
 * Pure: no three.js, no DOM.
 */

/** sRGB colour, channels 0..1. */
export type ExportRgb = readonly [r: number, g: number, b: number];

export interface ExportCurve {
  id: string;
  /** Name of the curve's document layer. */
  layer: string;
  color: ExportRgb;
  closed: boolean;
  /** Dense on-surface polyline, model space, x, y, z stride 3; a closed curve repeats its first point at the end. */
  points: Float64Array;
  keyCount: number;
  /** Length along the surface, model units. */
  length: number;
  /** Enclosed surface area of a closed curve, model units², or null (open, or unknown). */
  area: number | null;
  /** Id of the freehand stroke the curve was vectorized from, or null. */
  sourceStroke: string | null;
  /**
   * Mean unit normal of the surface under the curve, model space (`meanKeyNormal` of its keys), or null/absent
   * when unknown: with it, a trace on a flat face is not taken for a structure's plane.
   */
  surfaceNormal?: readonly [number, number, number] | null;
}

export interface ExportStroke {
  id: string;
  /** Name of the stroke's document layer. */
  layer: string;
  color: ExportRgb;
  /** Freehand samples, model space, x, y, z stride 3. */
  points: Float64Array;
}

/**
 * Checks that `points` is a polyline: a multiple of 3 finite coordinates, at least `minPoints` points. Throws an
 * Error naming `what` ("writeDxf: curve \"c1\"") and the problem.
 */
export function checkPolyline(points: Float64Array, minPoints: number, what: string): void {
  if (points.length % 3 !== 0) throw new Error(`${what}: ${points.length} coordinates is not a multiple of 3`);
  if (points.length / 3 < minPoints)
    throw new Error(`${what}: ${points.length / 3} points, at least ${minPoints} needed`);
  for (let i = 0; i < points.length; i++) {
    if (!Number.isFinite(points[i]))
      throw new Error(`${what}: point ${Math.floor(i / 3)} has the coordinate ${points[i]}`);
  }
}

/** True when the last point of a closed curve repeats its first (the document's convention). */
export function repeatsFirstPoint(points: Float64Array): boolean {
  const n = points.length;
  return n >= 6 && points[0] === points[n - 3] && points[1] === points[n - 2] && points[2] === points[n - 1];
}
