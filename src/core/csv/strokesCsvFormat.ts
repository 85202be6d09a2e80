/**
 * The strokes CSV format: one row per point, a header row naming the columns (in any order).
 *
 * Required: `stroke_id, stage, point_index, x, y, z` (and `kind` as soon as there are vector rows). x, y, z
 * are in the model file's own coordinates and units. `stage` is `freehand` or `vector`; vector rows say
 * `kind` = `key` (the editable control points) or `curve` (the dense on-surface polyline), freehand rows
 * leave it empty. `point_index` counts from 0 within each (stroke_id, stage, kind).
 *
 * Optional per point, read on freehand rows: `nx, ny, nz` (unit surface normal; also read on key rows),
 * `u, v` (texture coordinates), `ox, oy, oz` and `dx, dy, dz` (pointer ray origin and unit direction),
 * `t_ms` (time since the stroke began), `pressure` (0…1). Optional per point on every row (freehand, key
 * and curve): `world_x, world_y, world_z`, the point in world space (east-north-up, Z up, plus the
 * georeference origin; see `georef/modelFrame.ts`), written for a georeferenced model only. Optional per
 * stroke, on any row: `color` (`#rrggbb`), `layer`; `radius` (brush radius, model units, > 0) on freehand
 * rows; and `closed` (`0`/`1`) on vector rows.
 *
 * Pure: no three.js, no DOM. Parsing is `parseStrokesCsv.ts`, writing `writeStrokesCsv.ts`.
 */
import type { Stage } from './minimalRows';

export type { Stage } from './minimalRows';

export const STAGES: readonly Stage[] = ['freehand', 'vector'];
export type VectorKind = 'key' | 'curve';
export const VECTOR_KINDS: readonly VectorKind[] = ['key', 'curve'];

/** Columns every file has (`kind` only needs to be there when there are vector rows). */
export const REQUIRED_COLUMNS = ['stroke_id', 'stage', 'point_index', 'x', 'y', 'z'] as const;

/**
 * Optional per-point values, in groups that are given together: a row has all columns of a group
 * or none, and all rows of one kind of a stroke (its freehand, key or curve rows) agree on which groups
 * they have. Which groups each kind of row reads: {@link GROUPS_OF_ROW}.
 */
export const POINT_GROUPS = {
  normals: ['nx', 'ny', 'nz'],
  uvs: ['u', 'v'],
  rayOrigins: ['ox', 'oy', 'oz'],
  rayDirections: ['dx', 'dy', 'dz'],
  t: ['t_ms'],
  pressure: ['pressure'],
  world: ['world_x', 'world_y', 'world_z'],
} as const;
export type PointGroup = keyof typeof POINT_GROUPS;
export const POINT_GROUP_NAMES = Object.keys(POINT_GROUPS) as PointGroup[];

/** Words for messages: "stroke "a" has normals on some freehand rows only". */
export const POINT_GROUP_LABELS: Record<PointGroup, string> = {
  normals: 'normals (nx, ny, nz)',
  uvs: 'texture coordinates (u, v)',
  rayOrigins: 'ray origins (ox, oy, oz)',
  rayDirections: 'ray directions (dx, dy, dz)',
  t: 'times (t_ms)',
  pressure: 'pressures (pressure)',
  world: 'world coordinates (world_x, world_y, world_z)',
};

/** The groups read on each kind of row (the others are ignored there). */
export const GROUPS_OF_ROW: Record<'freehand' | VectorKind, readonly PointGroup[]> = {
  freehand: ['normals', 'uvs', 'rayOrigins', 'rayDirections', 't', 'pressure', 'world'],
  key: ['normals', 'world'],
  curve: ['world'],
};

/** Optional per-stroke values. */
export const STROKE_COLUMNS = ['color', 'layer', 'radius', 'closed'] as const;

/** Every optional column, in the order the writer puts them after the minimal ones. */
export const OPTIONAL_COLUMNS = [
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
  'world_x',
  'world_y',
  'world_z',
  'color',
  'layer',
  'radius',
  'closed',
] as const;
export type OptionalColumn = (typeof OPTIONAL_COLUMNS)[number];

/** Every column the format knows, minimal ones first (the order the writer uses). */
export const KNOWN_COLUMNS: readonly string[] = [
  'stroke_id',
  'stage',
  'kind',
  'point_index',
  'x',
  'y',
  'z',
  ...OPTIONAL_COLUMNS,
];

/** A recorded freehand stroke: all arrays in point_index order; null where the file has no such column. */
export interface CsvFreehand {
  /** Surface points xyz, stride 3. */
  points: Float64Array;
  /** Unit surface normals xyz, stride 3. */
  normals: Float64Array | null;
  /** Texture coordinates uv, stride 2. */
  uvs: Float64Array | null;
  /** Pointer ray origins xyz, stride 3. */
  rayOrigins: Float64Array | null;
  /** Unit pointer ray directions xyz, stride 3. */
  rayDirections: Float64Array | null;
  /** Milliseconds since the stroke began, one per point. */
  t: Float64Array | null;
  /** Pen pressure 0…1, one per point. */
  pressure: Float64Array | null;
  /** World coordinates (east-north-up) xyz, stride 3. */
  world: Float64Array | null;
}

/** A vectorized stroke: key points and the dense curve, xyz stride 3, in point_index order. */
export interface CsvVector {
  keys: Float64Array;
  /** Unit surface normals at the keys, xyz stride 3, or null. */
  keyNormals: Float64Array | null;
  /**
   * World coordinates (east-north-up) of the keys, xyz stride 3; null or absent when there are none
   * (optional, so that vectors made before the world columns existed still type-check; the parser sets null).
   */
  keyWorld?: Float64Array | null;
  curve: Float64Array;
  /** World coordinates (east-north-up) of the curve points, xyz stride 3; null or absent when none. */
  curveWorld?: Float64Array | null;
  closed: boolean;
  /**
   * `#rrggbb` of the vector rows when they have their own (a curve keeps its colour, usually not its stroke's);
   * null or absent: the stroke's `color`.
   */
  color?: string | null;
}

export interface CsvStroke {
  id: string;
  /** `#rrggbb` (lower case), or null. */
  color: string | null;
  layer: string | null;
  /** Brush radius of the freehand stroke, model units (> 0), or null. */
  radius: number | null;
  freehand: CsvFreehand | null;
  vector: CsvVector | null;
}

export interface ParsedStrokesCsv {
  /** The name used in messages. */
  fileName: string;
  /** Strokes by id, in the order their first row appears. */
  strokes: Map<string, CsvStroke>;
  /** The optional columns the header has (known ones only), in the writer's order. */
  optionalColumns: OptionalColumn[];
  /** Problems that did not stop the parse (unknown columns), each naming the file. */
  warnings: string[];
}

/** An empty freehand record of `n` points with the given groups allocated. */
export function emptyFreehand(n: number, groups: Iterable<PointGroup> = []): CsvFreehand {
  const f: CsvFreehand = {
    points: new Float64Array(3 * n),
    normals: null,
    uvs: null,
    rayOrigins: null,
    rayDirections: null,
    t: null,
    pressure: null,
    world: null,
  };
  for (const g of groups) f[g] = new Float64Array(POINT_GROUPS[g].length * n);
  return f;
}
