import { BufferAttribute, BufferGeometry } from 'three';
import { MeshBVH, type SerializedBVH } from 'three-mesh-bvh';
import { type Bounds3, inspectTriangleMesh, type MeshInspection, unionBounds } from '../core/model/inspectMesh';
import { generateUVAtlas } from './uvAtlas';

/**
 * The heavy part of accepting a model, run off the main thread: check every mesh (non-finite
 * coordinates, out-of-range indices, degenerate triangles), measure its bounds in model space,
 * give meshes without texture coordinates a UV atlas (so they can be painted), and build each
 * mesh's BVH. The worker shell (surface.worker.ts) only forwards messages to this.
 */
export interface SurfaceJobMesh {
  /** Local-space positions, xyz. Transferred to the worker and back. */
  positions: Float32Array;
  /** Triangle indices, or null for a triangle soup (one is then created). */
  index: Uint32Array | Uint16Array | null;
  groups: { start: number; count: number; materialIndex: number }[];
  /** Mesh-local → model space, column-major 4×4 (three's Matrix4.elements). */
  matrix: number[];
  /** The geometry has no 'uv' attribute: generate a UV atlas before building the BVH. */
  needsUVs: boolean;
}

/** A generated atlas: the mesh's vertices were split along chart seams. */
export interface SurfaceUVAtlas {
  /** New vertex → original vertex: every vertex attribute is remapped through it. */
  vertexMap: Uint32Array;
  /** u, v per new vertex, in [0, 1]. */
  uvs: Float32Array;
  chartCount: number;
  /** The texture size the atlas's padding between charts was made for. */
  atlasWidth: number;
  atlasHeight: number;
  milliseconds: number;
}

export interface SurfaceJobResult {
  inspection: MeshInspection;
  /** Bounds of the mesh's vertices in model space (the file's own coordinates). */
  modelBounds: Bounds3 | null;
  /**
   * Null when the mesh was refused; the main thread reports why from the inspection. With an
   * atlas, its index (reordered by the build) refers to the new vertices.
   */
  bvh: SerializedBVH | null;
  /** The lent positions handed back; with an atlas, new positions (one per new vertex). */
  positions: Float32Array;
  uvAtlas: SurfaceUVAtlas | null;
  /** Why a mesh that needed UVs has no atlas (too big, or generation failed); null otherwise. */
  uvAtlasSkipped: string | null;
}

/**
 * Atlas generation costs about 0.1 ms per triangle, in Node and in Chromium alike (2-core VM:
 * Stanford bunny, 69 k triangles, 8–11 s; Lucy, 100 k, 10 s). Past this many triangles (all the
 * meshes without UVs of a model together, ~25 s) a model loads without one and cannot be painted.
 */
export const MAX_ATLAS_TRIANGLES = 250_000;
/** Progress weight of atlas generation per corner, relative to the BVH build (measured ~250×). */
const ATLAS_WEIGHT = 250;

export function isUsable(i: MeshInspection): boolean {
  return i.triangleCount > 0 && i.nonFiniteVertexCount === 0 && i.outOfRangeIndexCount === 0;
}

export function prepareSurfaces(
  meshes: SurfaceJobMesh[],
  onProgress: (fraction: number) => void = () => {},
): { meshes: SurfaceJobResult[]; bounds: Bounds3 | null } {
  const cornersOf = (m: SurfaceJobMesh) => (m.index ? m.index.length : m.positions.length / 3);
  const atlasTriangles = meshes.reduce((n, m) => n + (m.needsUVs ? Math.floor(cornersOf(m) / 3) : 0), 0);
  const atlasAllowed = atlasTriangles <= MAX_ATLAS_TRIANGLES;
  const weightOf = (m: SurfaceJobMesh) => cornersOf(m) * (m.needsUVs && atlasAllowed ? 1 + ATLAS_WEIGHT : 1);
  const total = meshes.reduce((n, m) => n + weightOf(m), 0) || 1;
  let done = 0;
  let bounds: Bounds3 | null = null;
  const results: SurfaceJobResult[] = [];
  for (const m of meshes) {
    const corners = cornersOf(m);
    const inspection = inspectTriangleMesh(m.positions, m.index);
    const modelBounds = isUsable(inspection) ? transformedBounds(m.positions, m.matrix) : null;
    bounds = unionBounds(bounds, modelBounds);
    let bvh: SerializedBVH | null = null;
    let positions = m.positions;
    let index = m.index;
    let uvAtlas: SurfaceUVAtlas | null = null;
    let uvAtlasSkipped: string | null = null;
    let bvhStart = done;
    if (isUsable(inspection) && m.needsUVs) {
      if (!atlasAllowed) {
        uvAtlasSkipped = `${atlasTriangles.toLocaleString('en-US')} triangles, more than the ${MAX_ATLAS_TRIANGLES.toLocaleString('en-US')} for which a UV atlas is generated while loading`;
      } else {
        const started = performance.now();
        try {
          const atlas = generateUVAtlas(m.positions, m.index, {
            onProgress: (p) => onProgress((done + p * corners * ATLAS_WEIGHT) / total),
          });
          positions = remapPositions(m.positions, atlas.vertexMap);
          index = atlas.index;
          uvAtlas = {
            vertexMap: atlas.vertexMap,
            uvs: atlas.uvs,
            chartCount: atlas.chartCount,
            atlasWidth: atlas.atlasWidth,
            atlasHeight: atlas.atlasHeight,
            milliseconds: performance.now() - started,
          };
        } catch (error) {
          uvAtlasSkipped = `generating a UV atlas failed (${error instanceof Error ? error.message : String(error)})`;
        }
        bvhStart = done + corners * ATLAS_WEIGHT;
      }
    }
    if (isUsable(inspection)) {
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(positions, 3));
      geometry.setIndex(new BufferAttribute(index ?? sequentialIndex(positions.length / 3), 1));
      for (const g of m.groups) geometry.addGroup(g.start, g.count, g.materialIndex);
      const built = new MeshBVH(geometry, {
        onProgress: (p: number) => onProgress((bvhStart + p * corners) / total),
      });
      bvh = MeshBVH.serialize(built, { cloneBuffers: false });
    }
    done += weightOf(m);
    onProgress(Math.min(1, done / total));
    results.push({ inspection, modelBounds, bvh, positions, uvAtlas, uvAtlasSkipped });
  }
  return { meshes: results, bounds };
}

/** Positions of the new vertices of an atlas (each takes its original vertex's position). */
function remapPositions(positions: Float32Array, vertexMap: Uint32Array): Float32Array {
  const out = new Float32Array(3 * vertexMap.length);
  for (let v = 0; v < vertexMap.length; v++) {
    const o = 3 * vertexMap[v];
    out[3 * v] = positions[o];
    out[3 * v + 1] = positions[o + 1];
    out[3 * v + 2] = positions[o + 2];
  }
  return out;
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
    if (r.uvAtlas) {
      if (r.uvAtlas.vertexMap.buffer instanceof ArrayBuffer) out.add(r.uvAtlas.vertexMap.buffer);
      if (r.uvAtlas.uvs.buffer instanceof ArrayBuffer) out.add(r.uvAtlas.uvs.buffer);
    }
    if (r.bvh) {
      for (const root of r.bvh.roots) if (root instanceof ArrayBuffer) out.add(root);
      if (r.bvh.index && r.bvh.index.buffer instanceof ArrayBuffer) out.add(r.bvh.index.buffer);
    }
  }
  return [...out];
}
