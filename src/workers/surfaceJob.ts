import { BufferAttribute, BufferGeometry } from 'three';
import { MeshBVH, type SerializedBVH } from 'three-mesh-bvh';
import { type Bounds3, inspectTriangleMesh, type MeshInspection, unionBounds } from '../core/model/inspectMesh';

/**
 * The heavy part of accepting a model, run off the main thread: check every mesh (non-finite
 * coordinates, out-of-range indices, degenerate triangles), measure its bounds in model space,
 * and build its BVH. The worker shell (surface.worker.ts) only forwards messages to this.
 */
export interface SurfaceJobMesh {
  /** Local-space positions, xyz. Transferred to the worker and back. */
  positions: Float32Array;
  /** Triangle indices, or null for a triangle soup (one is then created). */
  index: Uint32Array | Uint16Array | null;
  groups: { start: number; count: number; materialIndex: number }[];
  /** Mesh-local → model space, column-major 4×4 (three's Matrix4.elements). */
  matrix: number[];
}

export interface SurfaceJobResult {
  inspection: MeshInspection;
  /** Bounds of the mesh's vertices in model space (the file's own coordinates). */
  modelBounds: Bounds3 | null;
  /** Null when the mesh was refused; the main thread reports why from the inspection. */
  bvh: SerializedBVH | null;
  positions: Float32Array;
}

export function isUsable(i: MeshInspection): boolean {
  return i.triangleCount > 0 && i.nonFiniteVertexCount === 0 && i.outOfRangeIndexCount === 0;
}

export function prepareSurfaces(
  meshes: SurfaceJobMesh[],
  onProgress: (fraction: number) => void = () => {},
): { meshes: SurfaceJobResult[]; bounds: Bounds3 | null } {
  const total = meshes.reduce((n, m) => n + (m.index ? m.index.length : m.positions.length / 3), 0) || 1;
  let done = 0;
  let bounds: Bounds3 | null = null;
  const results: SurfaceJobResult[] = [];
  for (const m of meshes) {
    const corners = m.index ? m.index.length : m.positions.length / 3;
    const inspection = inspectTriangleMesh(m.positions, m.index);
    const modelBounds = isUsable(inspection) ? transformedBounds(m.positions, m.matrix) : null;
    bounds = unionBounds(bounds, modelBounds);
    let bvh: SerializedBVH | null = null;
    if (isUsable(inspection)) {
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(m.positions, 3));
      const index = m.index ?? sequentialIndex(m.positions.length / 3);
      geometry.setIndex(new BufferAttribute(index, 1));
      for (const g of m.groups) geometry.addGroup(g.start, g.count, g.materialIndex);
      const built = new MeshBVH(geometry, {
        onProgress: (p: number) => onProgress((done + p * corners) / total),
      });
      bvh = MeshBVH.serialize(built, { cloneBuffers: false });
    }
    done += corners;
    onProgress(done / total);
    results.push({ inspection, modelBounds, bvh, positions: m.positions });
  }
  return { meshes: results, bounds };
}

function sequentialIndex(vertexCount: number): Uint32Array {
  const index = new Uint32Array(vertexCount);
  for (let i = 0; i < vertexCount; i++) index[i] = i;
  return index;
}

/** Exact model-space bounds of the vertices (a transformed box would overestimate rotated meshes). */
function transformedBounds(p: Float32Array, e: number[]): Bounds3 | null {
  const min: [number, number, number] = [Infinity, Infinity, Infinity];
  const max: [number, number, number] = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.length; i += 3) {
    const x = p[i];
    const y = p[i + 1];
    const z = p[i + 2];
    const w = e[3] * x + e[7] * y + e[11] * z + e[15] || 1;
    const tx = (e[0] * x + e[4] * y + e[8] * z + e[12]) / w;
    const ty = (e[1] * x + e[5] * y + e[9] * z + e[13]) / w;
    const tz = (e[2] * x + e[6] * y + e[10] * z + e[14]) / w;
    if (tx < min[0]) min[0] = tx;
    if (ty < min[1]) min[1] = ty;
    if (tz < min[2]) min[2] = tz;
    if (tx > max[0]) max[0] = tx;
    if (ty > max[1]) max[1] = ty;
    if (tz > max[2]) max[2] = tz;
  }
  return min[0] <= max[0] ? { min, max } : null;
}

/** Buffers a result can hand back without copying. */
export function surfaceResultTransferables(results: SurfaceJobResult[]): ArrayBuffer[] {
  const out = new Set<ArrayBuffer>();
  for (const r of results) {
    if (r.positions.buffer instanceof ArrayBuffer) out.add(r.positions.buffer);
    if (r.bvh) {
      for (const root of r.bvh.roots) if (root instanceof ArrayBuffer) out.add(root);
      if (r.bvh.index && r.bvh.index.buffer instanceof ArrayBuffer) out.add(r.bvh.index.buffer);
    }
  }
  return [...out];
}
