import type { BufferGeometry } from 'three';
import type { SerializedBVH } from 'three-mesh-bvh';
import type { UVGroups } from '../../core/surface/uvGroups';
import type { SurfaceJobResult } from '../../workers/surfaceJob';

/**
 * What the surface worker prepared for a geometry while its model loaded, kept here for the main-thread
 * code that would otherwise compute it in the task that shows the model: the paint engine (surface area,
 * UV-bounds groups) and the vectorizer (its own copy of the positions and the BVH). Each fact holds the
 * arrays it was made from, so it is only used while the geometry still has them (else it is recomputed).
 */
interface Prepared {
  positions: ArrayLike<number>;
  index: ArrayLike<number>;
  surfaceArea: number;
  /** With the UV array they were made from. */
  uvGroups: { uvs: ArrayLike<number>; groups: UVGroups[] } | null;
  copy: { positions: Float32Array; bvh: SerializedBVH } | null;
}

const prepared = new WeakMap<BufferGeometry, Prepared>();

/** Keeps a worker result's facts for `geometry`, whose position, index and uv arrays are the final ones. */
export function keepPreparedMesh(geometry: BufferGeometry, result: SurfaceJobResult): void {
  const index = geometry.index?.array;
  const position = geometry.getAttribute('position')?.array;
  if (!result.facts || !index || !position) return;
  const uv = geometry.getAttribute('uv')?.array;
  const groups = result.facts.uvGroups;
  prepared.set(geometry, {
    positions: position,
    index,
    surfaceArea: result.facts.surfaceArea,
    uvGroups: groups && uv ? { uvs: uv, groups } : null,
    copy: result.copy,
  });
}

function current(geometry: BufferGeometry): Prepared | null {
  const p = prepared.get(geometry);
  if (!p) return null;
  if (geometry.index?.array !== p.index || geometry.getAttribute('position')?.array !== p.positions) {
    prepared.delete(geometry);
    return null;
  }
  return p;
}

/** The area of the geometry's triangles in its own units, when the worker measured it. */
export function preparedSurfaceArea(geometry: BufferGeometry): number | null {
  return current(geometry)?.surfaceArea ?? null;
}

/** The paint engine's UV-bounds groups of the geometry's BVH, when the worker made them from its UVs. */
export function preparedUVGroups(geometry: BufferGeometry): UVGroups[] | null {
  const groups = current(geometry)?.uvGroups;
  return groups && geometry.getAttribute('uv')?.array === groups.uvs ? groups.groups : null;
}

/**
 * The worker's copy of the positions and the serialized BVH, once: the caller transfers its buffers
 * away (to the vectorize worker).
 */
export function takeSurfaceCopy(geometry: BufferGeometry): { positions: Float32Array; bvh: SerializedBVH } | null {
  const p = current(geometry);
  const copy = p?.copy ?? null;
  if (p) p.copy = null;
  return copy;
}
