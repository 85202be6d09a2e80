import { BufferAttribute, BufferGeometry } from 'three';
import { MeshBVH, type SerializedBVH } from 'three-mesh-bvh';
import { type Bounds3, inspectTriangleMesh, type MeshInspection, unionBounds } from '../core/model/inspectMesh';
import { type UVGroups, uvGroupsOf } from '../core/surface/uvGroups';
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
  /**
   * The geometry's plain float UVs, lent like the positions (null when it has none, or they are
   * normalized or interleaved): the paint engine's UV-bounds groups are made from them here.
   */
  uvs?: Float32Array | null;
  /**
   * Also return a copy of the positions and the BVH ({@link SurfaceJobResult.copy}), made here
   * rather than on the main thread: the vectorize worker takes it (~0.2 s of main thread at 1M triangles).
   */
  copyForWorkers?: boolean;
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
  /** The lent UVs handed back (null when none were lent). */
  uvs: Float32Array | null;
  /**
   * What the main thread would otherwise compute while it shows the model (null for a refused mesh):
   * the area of its triangles in mesh-local units, and the paint engine's UV-bounds groups of the
   * BVH (null without UVs: lent or from the atlas).
   */
  facts: { surfaceArea: number; uvGroups: UVGroups[] | null } | null;
  /** With `copyForWorkers`: a copy of the final positions and of the serialized BVH (its own buffers). */
  copy: { positions: Float32Array; bvh: SerializedBVH } | null;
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
    let facts: SurfaceJobResult['facts'] = null;
    let copy: SurfaceJobResult['copy'] = null;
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
      const finalIndex = geometry.index!.array;
      const uvs = uvAtlas?.uvs ?? m.uvs ?? null;
      facts = {
        surfaceArea: triangleArea(positions, finalIndex),
        uvGroups: uvs ? uvGroupsOf(built, finalIndex, uvs) : null,
      };
      if (m.copyForWorkers)
        copy = { positions: positions.slice(), bvh: MeshBVH.serialize(built, { cloneBuffers: true }) };
    }
    done += weightOf(m);
    onProgress(Math.min(1, done / total));
    results.push({ inspection, modelBounds, bvh, positions, uvAtlas, uvAtlasSkipped, uvs: m.uvs ?? null, facts, copy });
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

/** The area of the triangles, summed in their order, with the paint engine's arithmetic (three's Vector3). */
function triangleArea(p: Float32Array, index: ArrayLike<number>): number {
  let area = 0;
  for (let i = 0; i + 2 < index.length; i += 3) {
    const a = 3 * index[i];
    const b = 3 * index[i + 1];
    const c = 3 * index[i + 2];
    const ex = p[b] - p[a];
    const ey = p[b + 1] - p[a + 1];
    const ez = p[b + 2] - p[a + 2];
    const fx = p[c] - p[a];
    const fy = p[c + 1] - p[a + 1];
    const fz = p[c + 2] - p[a + 2];
    const nx = ey * fz - ez * fy;
    const ny = ez * fx - ex * fz;
    const nz = ex * fy - ey * fx;
    area += Math.sqrt(nx * nx + ny * ny + nz * nz) / 2;
  }
  return area;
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
    for (const bvh of [r.bvh, r.copy?.bvh]) {
      if (!bvh) continue;
      for (const root of bvh.roots) if (root instanceof ArrayBuffer) out.add(root);
      if (bvh.index && bvh.index.buffer instanceof ArrayBuffer) out.add(bvh.index.buffer);
    }
    if (r.copy && r.copy.positions.buffer instanceof ArrayBuffer) out.add(r.copy.positions.buffer);
    if (r.uvs && r.uvs.buffer instanceof ArrayBuffer) out.add(r.uvs.buffer);
    for (const g of r.facts?.uvGroups ?? []) {
      if (g.groupNodes.buffer instanceof ArrayBuffer) out.add(g.groupNodes.buffer);
      if (g.groupBounds.buffer instanceof ArrayBuffer) out.add(g.groupBounds.buffer);
    }
  }
  return [...out];
}
