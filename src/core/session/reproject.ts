/**
 * Putting a drawing onto a surface it was not (exactly) made on: every stroke sample and curve key goes to its
 * closest surface point, which gives it a new point, normal, mesh, face and UV. Used when a session's model
 * differs (the user confirmed), and when only the BVH differs (the same points; faces re-derived).
 *
 * Points farther than `maxDistance` from the surface are dropped and counted; a stroke or curve left with no
 * point is dropped. Curves' dense points are re-laid by the caller (they need the surface's path projection),
 * or kept as closest points here when no `relayCurve` is given.
 *
 * Pure: the surface comes in as a {@link SurfaceQuery}; UVs through `uvAt` (the adapter knows the meshes' UVs).
 */
import type { CurveRecord, DocRecord, DocumentSnapshot, StrokeRecord } from '../document/records';
import { S, SAMPLE_STRIDE } from '../document/samples';
import { createSurfacePoint, type SurfacePoint } from '../surface/SurfaceQuery';
import { K, KEY_STRIDE } from '../vectorize/types';

export interface ReprojectOptions {
  /** Farther than this (model units) from the surface, a point is dropped. The app uses 1 % of D. */
  maxDistance: number;
  /** Writes the UV at a surface point into `out` ([NaN, NaN] when its mesh has none). */
  uvAt(point: SurfacePoint, out: [number, number]): void;
  /** Lays a curve's dense on-surface polyline again from its new keys; null keeps the old curve's shape by closest points. */
  relayCurve?: (keys: Float64Array, curve: CurveRecord) => { points: Float64Array; keyIndex: Int32Array } | null;
}

export interface ReprojectResult {
  snapshot: DocumentSnapshot;
  /** Samples and keys moved onto the surface. */
  movedPoints: number;
  /** Samples and keys dropped: farther than `maxDistance`. */
  droppedPoints: number;
  /** Strokes and curves dropped because none of their points was near the surface. */
  droppedRecords: number;
  /** The largest distance a kept point moved, model units. */
  maxMoved: number;
}

export function reprojectSnapshot(
  snapshot: DocumentSnapshot,
  surface: { closestPoint(x: number, y: number, z: number, maxDistance: number, out: SurfacePoint): boolean },
  options: ReprojectOptions,
): ReprojectResult {
  const hit = createSurfacePoint();
  const uv: [number, number] = [Number.NaN, Number.NaN];
  let movedPoints = 0;
  let droppedPoints = 0;
  let droppedRecords = 0;
  let maxMoved = 0;
  const place = (x: number, y: number, z: number): boolean => {
    if (!surface.closestPoint(x, y, z, options.maxDistance, hit)) {
      droppedPoints++;
      return false;
    }
    movedPoints++;
    maxMoved = Math.max(maxMoved, Math.hypot(hit.x - x, hit.y - y, hit.z - z));
    return true;
  };
  const records: DocRecord[] = [];
  for (const record of snapshot.records) {
    if (record.typeName === 'layer') {
      records.push(record);
      continue;
    }
    if (record.typeName === 'stroke') {
      const next = reprojectStroke(record, place, hit, uv, options);
      if (next) records.push(next);
      else droppedRecords++;
      continue;
    }
    const keys: number[] = [];
    const from = record.keys;
    for (let k = 0; k < from.length; k += KEY_STRIDE) {
      if (!place(from[k + K.x], from[k + K.y], from[k + K.z])) continue;
      keys.push(hit.x, hit.y, hit.z, hit.nx, hit.ny, hit.nz, hit.mesh, hit.face);
    }
    const keyCount = keys.length / KEY_STRIDE;
    if (keyCount === 0 || (record.closed && keyCount < 3)) {
      droppedRecords++;
      continue;
    }
    const newKeys = Float64Array.from(keys);
    const relaid = options.relayCurve?.(newKeys, record) ?? null;
    const laid = relaid ?? keysAsPolyline(newKeys, record.closed);
    records.push(Object.freeze({ ...record, keys: newKeys, points: laid.points, keyIndex: laid.keyIndex }));
  }
  return {
    snapshot: { records, activeLayerId: snapshot.activeLayerId },
    movedPoints,
    droppedPoints,
    droppedRecords,
    maxMoved,
  };
}

function reprojectStroke(
  stroke: StrokeRecord,
  place: (x: number, y: number, z: number) => boolean,
  hit: SurfacePoint,
  uv: [number, number],
  options: ReprojectOptions,
): StrokeRecord | null {
  const from = stroke.samples;
  const out = new Float64Array(from.length);
  let n = 0;
  for (let base = 0; base < from.length; base += SAMPLE_STRIDE) {
    if (!place(from[base + S.px], from[base + S.py], from[base + S.pz])) continue;
    const o = n * SAMPLE_STRIDE;
    out.set(from.subarray(base, base + SAMPLE_STRIDE), o);
    out[o + S.px] = hit.x;
    out[o + S.py] = hit.y;
    out[o + S.pz] = hit.z;
    // Keep the normal facing the pointer, as recorded: flip the surface's if it faces the other way.
    const facing = hit.nx * from[base + S.nx] + hit.ny * from[base + S.ny] + hit.nz * from[base + S.nz];
    const sign = facing < 0 ? -1 : 1;
    out[o + S.nx] = sign * hit.nx;
    out[o + S.ny] = sign * hit.ny;
    out[o + S.nz] = sign * hit.nz;
    options.uvAt(hit, uv);
    out[o + S.u] = uv[0];
    out[o + S.v] = uv[1];
    out[o + S.mesh] = hit.mesh;
    out[o + S.face] = hit.face;
    n++;
  }
  if (n === 0) return null;
  return Object.freeze({ ...stroke, samples: out.slice(0, n * SAMPLE_STRIDE) });
}

/** A curve through its keys only (straight chords), for when no surface path projection is at hand. */
function keysAsPolyline(keys: Float64Array, closed: boolean): { points: Float64Array; keyIndex: Int32Array } {
  const count = keys.length / KEY_STRIDE;
  const points = new Float64Array(3 * (count + (closed ? 1 : 0)));
  const keyIndex = new Int32Array(count);
  for (let k = 0; k < count; k++) {
    points.set(keys.subarray(k * KEY_STRIDE, k * KEY_STRIDE + 3), 3 * k);
    keyIndex[k] = k;
  }
  if (closed) points.set(keys.subarray(0, 3), 3 * count);
  return { points, keyIndex };
}
