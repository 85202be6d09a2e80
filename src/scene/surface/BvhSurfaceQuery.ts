import { Box3, BufferAttribute, BufferGeometry, Matrix4, type Object3D } from 'three';
import { MeshBVH, type SerializedBVH, type ShapecastCallbacks } from 'three-mesh-bvh';
import type { SurfacePoint, SurfaceQuery } from '../../core/surface/SurfaceQuery';
import type { LoadedModel } from '../loading/loadModel';
import { takeSurfaceCopy } from '../loading/preparedMeshes';
import { ClosestMesh, ClosestOverMeshes } from './closestOverMeshes';
import { type AttributeReader, attributeReader } from './faceAttributes';
import { BvhHit, PackedBvh, RayQuery } from './packedBvh';

/**
 * {@link SurfaceQuery} over three-mesh-bvh BVHs: the adapter the app (main thread), the surface worker and
 * Node (CLI, tests) hand to the pure core. It needs geometries and matrices only, no scene graph and no
 * DOM. Everything it takes and returns is in model space (the LoadedModel root's space: the file's own
 * coordinates and units); each mesh is queried in its own local frame through its mesh → model matrix.
 *
 * Transforms are taken as affine (the projective row is ignored). Rigid and uniformly scaled transforms
 * are exact for every query. With a non-uniform scale, {@link BvhSurfaceQuery.closestPoint} searches the
 * local frame's nearest point, whose model-space distance is exact but which may not be the model-space
 * nearest (scans are placed with rigid or uniformly scaled transforms); raycast and sectionPath stay exact.
 *
 * Normals are a triangle's geometric normal (its local winding, carried to model space by the normal
 * matrix, as three.js renders mirrored meshes), unit length; a zero-area triangle reports (0, 0, 1).
 * Face indices are triangle indices of the geometry's (BVH-ordered) index, as three-mesh-bvh reports them.
 *
 * Allocation: our own code creates no arrays or objects per query once its scratch arrays have grown to
 * the largest section seen (sectionPath takes one typed-array view when it matches crossings by position).
 * closestPoint and raycast traverse the BVHs with {@link PackedBvh}, which allocates nothing; sectionPath
 * still uses three-mesh-bvh's shapecast, which allocates small short-lived garbage per query (callback
 * objects, typed-array views per traversal). Not re-entrant: queries share per-instance scratch state.
 *
 * sectionPath walks from a's triangle to b's across shared edges (a per-mesh triangle adjacency, built on
 * the first section: ≈ 0.2–0.3 s and 12 bytes per triangle at 1M triangles), so its cost follows the
 * crossings, not the triangles in the span's neighbourhood; where the walk cannot decide (a border, a
 * non-manifold edge, another mesh) it cuts every triangle of the neighbourhood and chains the pieces, with
 * the same result.
 *
 * Measured in Node 20 (2-core VM) on the generated 1M-triangle rock: closestPoint ≈ 9 µs, raycast ≈ 3.5 µs,
 * sectionPath over the vectorizer's spans (≈ 35 crossings) ≈ 6 µs with the mesh in cache, 15–30 µs cold,
 * against 25–40 µs cutting and chaining and ≈ 2 ms for a section over the whole mesh.
 */

/** One mesh of a model: its geometry with a built BVH, and where it sits in model space. */
export interface SurfaceMeshEntry {
  /** Must carry a three-mesh-bvh `MeshBVH` in `boundsTree` (built on this geometry). */
  geometry: BufferGeometry;
  /** Mesh-local → model space (copied: later changes to it are not seen). */
  matrix: Matrix4;
}

/** One mesh as it crosses to a worker: plain arrays only, structured-clonable. */
export interface SerializedSurfaceMesh {
  /** Mesh-local vertex positions, xyz (de-interleaved and de-normalized). */
  positions: Float32Array;
  /** `MeshBVH.serialize` output (BVH nodes and the BVH-ordered index), own copies. */
  bvh: SerializedBVH;
  /** Mesh-local → model space, column-major 4×4 (three's Matrix4.elements). */
  matrix: number[];
}

/** What {@link serializeSurfaces} produces and {@link BvhSurfaceQuery.fromSerialized} consumes. */
export interface SerializedSurfaces {
  meshes: SerializedSurfaceMesh[];
}

/** sectionPath's first try: the box around a and b grown by this fraction of |b − a|. */
const TIGHT_SECTION_SLACK = 0.15;

export interface BvhSurfaceQueryOptions {
  /**
   * sectionPath's neighbourhood: the box around a and b grows by this fraction of |b − a| on every side
   * (plus a small absolute epsilon). A tight box (0.15) is tried first. @default 0.5
   */
  sectionSlack?: number;
  /** sectionPath gives up after this many triangle-to-triangle steps in one direction. @default 100000 */
  maxSectionSteps?: number;
  /**
   * sectionPath walks the section from a's triangle across shared edges (a triangle adjacency built once per
   * mesh, on the first section: ≈ 0.1 s and 12 bytes per triangle at 1 M triangles) instead of cutting every
   * triangle in the neighbourhood and chaining the pieces. Same points; where the walk meets a mesh border,
   * a non-manifold edge, or another mesh, the section is cut and chained as before. Off: always cut. @default true
   */
  sectionWalk?: boolean;
}

/**
 * The entries of a loaded model: its meshes' geometries and mesh → model (root) matrices. Updates the
 * root's world matrices first (the relative matrix does not depend on where the root is displayed).
 */
export function surfaceEntriesOf(model: Pick<LoadedModel, 'root' | 'meshes'>): SurfaceMeshEntry[] {
  const root: Object3D = model.root;
  root.updateMatrixWorld(true);
  const rootInverse = new Matrix4().copy(root.matrixWorld).invert();
  return model.meshes.map((mesh) => ({
    geometry: mesh.geometry,
    matrix: new Matrix4().multiplyMatrices(rootInverse, mesh.matrixWorld),
  }));
}

/**
 * Copies the surfaces into a payload for `postMessage(payload, transfer)`. Everything is copied, so the
 * main thread keeps its own geometry and BVH and the transfer list can be handed over whole. Cost per
 * mesh: 12 bytes per vertex (Float32 positions), the index (4 bytes per corner for Uint32), and the BVH
 * nodes (32 bytes per node, roughly 0.2 nodes per triangle with the default leaf size): about 26 MB and
 * 0.1–0.2 s of main thread for a 1M-triangle scan (fresh memory), unless the surface worker made the
 * copy while the model loaded (preparedMeshes.ts), which is used once. Interleaved or normalized
 * positions are read through three's accessors (slower, ~10 ns per vertex).
 */
export function serializeSurfaces(entries: readonly SurfaceMeshEntry[]): {
  payload: SerializedSurfaces;
  transfer: ArrayBuffer[];
} {
  const transfer = new Set<ArrayBuffer>();
  const meshes = entries.map((entry, i): SerializedSurfaceMesh => {
    const bvh = bvhOf(entry.geometry, i);
    // The surface worker made this copy while the model loaded; else it is made here.
    const made = takeSurfaceCopy(entry.geometry);
    const serialized = made?.bvh ?? MeshBVH.serialize(bvh, { cloneBuffers: true });
    const positions = made?.positions ?? plainPositions(entry.geometry);
    transfer.add(positions.buffer as ArrayBuffer);
    for (const root of serialized.roots) if (root instanceof ArrayBuffer) transfer.add(root);
    if (serialized.index && serialized.index.buffer instanceof ArrayBuffer) transfer.add(serialized.index.buffer);
    if (serialized.indirectBuffer && serialized.indirectBuffer.buffer instanceof ArrayBuffer)
      transfer.add(serialized.indirectBuffer.buffer);
    return { positions, bvh: serialized, matrix: entry.matrix.toArray() };
  });
  return { payload: { meshes }, transfer: [...transfer] };
}

function bvhOf(geometry: BufferGeometry, i: number): MeshBVH {
  const bvh = geometry.boundsTree;
  if (!(bvh instanceof MeshBVH)) throw new Error(`BvhSurfaceQuery: mesh ${i} has no MeshBVH boundsTree.`);
  return bvh;
}

/** Float32 xyz copy of the position attribute, whatever its storage. */
function plainPositions(geometry: BufferGeometry): Float32Array {
  const a = geometry.getAttribute('position');
  if (a instanceof BufferAttribute && a.array instanceof Float32Array && a.itemSize === 3 && !a.normalized)
    return a.array.slice(0, a.count * 3);
  const out = new Float32Array(a.count * 3);
  for (let i = 0; i < a.count; i++) {
    out[3 * i] = a.getX(i);
    out[3 * i + 1] = a.getY(i);
    out[3 * i + 2] = a.getZ(i);
  }
  return out;
}

/** Direct reads of the position attribute (faceAttributes.ts: plain or interleaved, normalized or not). */
function positionView(geometry: BufferGeometry, i: number): AttributeReader {
  const reader = attributeReader(geometry.getAttribute('position'));
  if (!reader) throw new Error(`BvhSurfaceQuery: mesh ${i} has no position attribute.`);
  return reader;
}

interface Surface {
  geometry: BufferGeometry;
  bvh: MeshBVH;
  positions: AttributeReader;
  triangleCount: number;
  /** Added to vertex indices to make them unique across meshes (edge keys). */
  vertexOffset: number;
  /** Mesh-local → model, column-major 4×4. */
  toModel: Float64Array;
  /** Model → mesh-local, column-major 4×4. */
  toLocal: Float64Array;
  /** Normal matrix (inverse transpose of toModel's linear part), row-major 3×3. */
  normalMatrix: Float64Array;
  /** About one float32 rounding of the stored coordinates, in model units: the mesh's position noise. */
  noise: number;
  /** closestPoint's and raycast's allocation-free traversals of `bvh`. */
  packed: PackedBvh;
  /** closestPoint's view of the mesh: `packed`, the local box, toModel and toLocal (the same arrays). */
  closestMesh: ClosestMesh;
  sectionCallbacks: ShapecastCallbacks;
  /**
   * Per triangle edge (3t + e, edge e from corner e to corner e + 1): the edge across it as 3t′ + e′, or
   * {@link NO_NEIGHBOUR} / {@link MANY_NEIGHBOURS}. Built on the first walked section; null when the mesh
   * has no index (every triangle on its own: nothing to walk).
   */
  adjacency: Int32Array | null | undefined;
}

const NO_PARTNER = -1;
/** Adjacency entries: a border edge (or one of a triangle with a repeated vertex), an edge of 3+ triangles. */
const NO_NEIGHBOUR = -1;
const MANY_NEIGHBOURS = -2;
/** A walk result: the walk cannot decide (border, non-manifold edge, start or end off the plane). */
const WALK_UNDECIDED = -2;

/** A SurfaceQuery over one or more BVH-equipped meshes; see the module comment. */
export class BvhSurfaceQuery implements SurfaceQuery {
  private readonly surfaces: Surface[];
  /** Each surface's closestMesh, in order: what closestPoint searches. */
  private readonly closestMeshes: ClosestMesh[];
  private readonly sectionSlack: number;
  private readonly maxSectionSteps: number;
  private readonly sectionWalk: boolean;
  /** How sectionPath's neighbourhoods were decided: by walking, or by cutting and chaining (diagnostics). */
  readonly sectionCounts = { walked: 0, cut: 0 };

  // Query scratch.
  private readonly rayQuery = new RayQuery();
  private readonly closest = new ClosestOverMeshes();
  /** raycast's result in the current mesh (local frame). */
  private readonly localHit = new BvhHit();
  private readonly tri = new Float64Array(9);
  private readonly triIds = new Int32Array(3);
  private readonly normal = new Float64Array(3);

  // sectionPath: the current mesh's query (local frame), set before each shapecast.
  private readonly box = new Float64Array(6);
  private plane0 = 0;
  private plane1 = 0;
  private plane2 = 0;
  private planeC = 0;
  private planeEps = 0;
  private faceA = -1;
  private faceB = -1;
  private startSeg = -1;
  private endSeg = -1;

  // sectionPath: segments of the section (one per crossed triangle) and their endpoints (2 per segment,
  // endpoint e belongs to segment e >> 1; e ^ 1 is the segment's other end). Grown, never shrunk.
  private segCount = 0;
  private segVisit = new Int32Array(256);
  private segEnd = new Uint8Array(256);
  private epX = new Float64Array(512);
  private epY = new Float64Array(512);
  private epZ = new Float64Array(512);
  /** The crossed edge: its vertex on the plane's positive side and on its negative side (global ids). */
  private epPlus = new Int32Array(512);
  private epMinus = new Int32Array(512);
  private epPartner = new Int32Array(512);
  private unpaired = new Int32Array(512);
  private walkStamp = 0;
  private pathA = new Int32Array(256);
  private pathB = new Int32Array(256);
  private pathCount = 0;
  // Open-addressing hash of edge keys → endpoint, cleared by stamping.
  private hashPlus = new Int32Array(1024);
  private hashMinus = new Int32Array(1024);
  private hashValue = new Int32Array(1024);
  private hashStamp = new Int32Array(1024);
  private hashNow = 0;
  private readonly byX = (i: number, j: number): number => this.epX[i] - this.epX[j];
  // sectionPath by walking: the loaded triangle's signed plane distances, and each way's crossings.
  private readonly side = new Float64Array(3);
  private readonly walkPoints = [new Float64Array(384), new Float64Array(384)];
  private readonly walkCount = [0, 0];

  /** @param meshes mesh list; a SurfacePoint's `mesh` is an index into it. */
  constructor(meshes: readonly SurfaceMeshEntry[], options: BvhSurfaceQueryOptions = {}) {
    this.sectionSlack = options.sectionSlack ?? 0.5;
    this.maxSectionSteps = options.maxSectionSteps ?? 100_000;
    this.sectionWalk = options.sectionWalk ?? true;
    let vertexOffset = 0;
    this.surfaces = meshes.map((entry, i) => {
      const s = this.makeSurface(entry, i, vertexOffset);
      vertexOffset += entry.geometry.getAttribute('position').count;
      return s;
    });
    if (vertexOffset >= 2 ** 31) throw new Error('BvhSurfaceQuery: more than 2³¹ vertices in all.');
    this.closestMeshes = this.surfaces.map((s) => s.closestMesh);
  }

  /** Over a loaded model's meshes, in model (root) space; mesh i is `model.meshes[i]`. */
  static fromModel(model: Pick<LoadedModel, 'root' | 'meshes'>, options: BvhSurfaceQueryOptions = {}): BvhSurfaceQuery {
    return new BvhSurfaceQuery(surfaceEntriesOf(model), options);
  }

  /** Rebuilds the query from {@link serializeSurfaces}' payload (in a worker); uses its arrays without copying. */
  static fromSerialized(payload: SerializedSurfaces, options: BvhSurfaceQueryOptions = {}): BvhSurfaceQuery {
    const entries = payload.meshes.map((m, i): SurfaceMeshEntry => {
      if (m.matrix.length !== 16)
        throw new Error(`BvhSurfaceQuery: mesh ${i} has a matrix of ${m.matrix.length} numbers.`);
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(m.positions, 3));
      geometry.boundsTree = MeshBVH.deserialize(m.bvh, geometry, { setIndex: m.bvh.index !== null });
      return { geometry, matrix: new Matrix4().fromArray(m.matrix) };
    });
    return new BvhSurfaceQuery(entries, options);
  }

  /**
   * Builds the triangle adjacency that sectionPath walks now rather than on the first section (≈ 0.2–0.3 s
   * at 1M triangles): for a worker that is about to vectorize. Does nothing with `sectionWalk` off.
   */
  prepareSectionWalk(): void {
    if (!this.sectionWalk) return;
    for (const s of this.surfaces) if (s.adjacency === undefined) s.adjacency = buildAdjacency(s);
  }

  /**
   * Triangle `face` (BVH order, as SurfacePoints carry it) of mesh `mesh`: its vertex indices into `ids` and
   * its model-space corners into `corners` (xyz × 3). For mesh appearances (core/surface/meshAppearance.ts).
   */
  triangle(mesh: number, face: number, ids: Int32Array, corners: Float64Array): boolean {
    const s = this.surfaces[mesh];
    if (!s || !(face >= 0 && face < s.triangleCount)) return false;
    this.loadTriangle(s, face);
    ids.set(this.triIds);
    const m = s.toModel;
    const v = this.tri;
    for (let k = 0; k < 3; k++) {
      const x = v[3 * k];
      const y = v[3 * k + 1];
      const z = v[3 * k + 2];
      corners[3 * k] = m[0] * x + m[4] * y + m[8] * z + m[12];
      corners[3 * k + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
      corners[3 * k + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
    }
    return true;
  }

  /** Number of meshes; valid `SurfacePoint.mesh` values are 0 … meshCount − 1. */
  get meshCount(): number {
    return this.surfaces.length;
  }

  private makeSurface(entry: SurfaceMeshEntry, i: number, vertexOffset: number): Surface {
    const geometry = entry.geometry;
    const bvh = bvhOf(geometry, i);
    const toModel = Float64Array.from(entry.matrix.elements);
    const inverse = new Matrix4().copy(entry.matrix).invert();
    const toLocal = Float64Array.from(inverse.elements);
    if (!toLocal.every(Number.isFinite)) throw new Error(`BvhSurfaceQuery: mesh ${i} has a singular matrix.`);
    const f = toLocal;
    // (L⁻¹)ᵀ, row-major: N[i][j] = L⁻¹[j][i] = f[4i + j].
    const normalMatrix = Float64Array.of(f[0], f[1], f[2], f[4], f[5], f[6], f[8], f[9], f[10]);
    const e = toModel;
    const c0 = Math.hypot(e[0], e[1], e[2]);
    const c1 = Math.hypot(e[4], e[5], e[6]);
    const c2 = Math.hypot(e[8], e[9], e[10]);
    const d01 = e[0] * e[4] + e[1] * e[5] + e[2] * e[6];
    const d02 = e[0] * e[8] + e[1] * e[9] + e[2] * e[10];
    const d12 = e[4] * e[8] + e[5] * e[9] + e[6] * e[10];
    const tol = 1e-9 * c0 * c0;
    const uniform =
      Math.abs(c1 - c0) <= 1e-9 * c0 &&
      Math.abs(c2 - c0) <= 1e-9 * c0 &&
      Math.abs(d01) <= tol &&
      Math.abs(d02) <= tol &&
      Math.abs(d12) <= tol;
    // Uniform: exactly 1/s. Otherwise the Frobenius norm of L⁻¹, an upper bound of its spectral norm.
    const localPerModel = uniform
      ? (1 + 1e-9) / c0
      : Math.hypot(f[0], f[1], f[2], f[4], f[5], f[6], f[8], f[9], f[10]) * (1 + 1e-9);
    const box = bvh.getBoundingBox(new Box3());
    const maxLocal = Math.max(
      Math.abs(box.min.x),
      Math.abs(box.min.y),
      Math.abs(box.min.z),
      Math.abs(box.max.x),
      Math.abs(box.max.y),
      Math.abs(box.max.z),
    );
    const stretch = Math.max(c0, c1, c2);
    const noise =
      maxLocal * stretch * 2 ** -24 + Math.max(Math.abs(e[12]), Math.abs(e[13]), Math.abs(e[14])) * 2 ** -52;
    const index = geometry.index;
    const triangleCount = Math.floor((index ? index.count : geometry.getAttribute('position').count) / 3);
    const packed = new PackedBvh(bvh);
    const closestMesh = new ClosestMesh(packed, box);
    closestMesh.setTransform(toModel, toLocal, localPerModel);
    const surface: Surface = {
      geometry,
      bvh,
      positions: positionView(geometry, i),
      triangleCount,
      vertexOffset,
      toModel: closestMesh.fromLocal,
      toLocal: closestMesh.toLocal,
      normalMatrix,
      noise,
      adjacency: undefined,
      packed,
      closestMesh,
      sectionCallbacks: {
        intersectsBounds: (b: Box3) => this.sectionBoundsTest(b),
        intersectsRange: (offset: number, count: number) => {
          this.sectionRange(surface, offset, count);
          return false;
        },
      },
    };
    return surface;
  }

  /**
   * The surface point nearest to (x, y, z) over all meshes, within `maxDistance` (model units), with the
   * triangle's geometric normal. See the module comment for non-uniformly scaled meshes.
   */
  closestPoint(x: number, y: number, z: number, maxDistance: number, out: SurfacePoint): boolean {
    const closest = this.closest;
    closest.point.set(x, y, z);
    closest.maxDistance = maxDistance;
    if (!closest.search(this.closestMeshes)) return false;
    this.faceNormal(this.surfaces[closest.mesh], closest.face);
    out.x = closest.found.x;
    out.y = closest.found.y;
    out.z = closest.found.z;
    out.nx = this.normal[0];
    out.ny = this.normal[1];
    out.nz = this.normal[2];
    out.mesh = closest.mesh;
    out.face = closest.face;
    return true;
  }

  /**
   * The first hit, both faces counted, of the model-space ray from (ox, oy, oz) along (dx, dy, dz)
   * (normalized here) within `far` model units; the normal faces against the ray.
   */
  raycast(
    ox: number,
    oy: number,
    oz: number,
    dx: number,
    dy: number,
    dz: number,
    far: number,
    out: SurfacePoint,
  ): boolean {
    const length = Math.sqrt(dx * dx + dy * dy + dz * dz);
    if (!(length > 0 && length < Infinity) || !(far >= 0)) return false;
    if (!(Number.isFinite(ox) && Number.isFinite(oy) && Number.isFinite(oz))) return false;
    dx /= length;
    dy /= length;
    dz /= length;
    let best = far;
    let found = false;
    let bestMesh = -1;
    let bestFace = -1;
    let bestT = 0;
    const query = this.rayQuery;
    const ray = query.ray;
    for (let i = 0; i < this.surfaces.length; i++) {
      const s = this.surfaces[i];
      const f = s.toLocal;
      ray.origin.set(
        f[0] * ox + f[4] * oy + f[8] * oz + f[12],
        f[1] * ox + f[5] * oy + f[9] * oz + f[13],
        f[2] * ox + f[6] * oy + f[10] * oz + f[14],
      );
      const lx = f[0] * dx + f[4] * dy + f[8] * dz;
      const ly = f[1] * dx + f[5] * dy + f[9] * dz;
      const lz = f[2] * dx + f[6] * dy + f[10] * dz;
      // An affine map scales distances along one line uniformly: local t = model t · stretch, exactly.
      const stretch = Math.sqrt(lx * lx + ly * ly + lz * lz);
      ray.direction.set(lx / stretch, ly / stretch, lz / stretch);
      query.far = best * stretch;
      const hit = this.localHit;
      if (!s.packed.raycastFirst(query, hit)) continue;
      const t = hit.distance / stretch;
      if (t > best || (found && t === best)) continue;
      found = true;
      best = t;
      bestT = t;
      bestMesh = i;
      bestFace = hit.faceIndex;
    }
    if (!found) return false;
    this.faceNormal(this.surfaces[bestMesh], bestFace);
    let nx = this.normal[0];
    let ny = this.normal[1];
    let nz = this.normal[2];
    if (nx * dx + ny * dy + nz * dz > 0) {
      nx = -nx;
      ny = -ny;
      nz = -nz;
    }
    out.x = ox + dx * bestT;
    out.y = oy + dy * bestT;
    out.z = oz + dz * bestT;
    out.nx = nx;
    out.ny = ny;
    out.nz = nz;
    out.mesh = bestMesh;
    out.face = bestFace;
    return true;
  }

  /**
   * The paper's path projection: the section of the surface by the plane through a and b with normal
   * (nx, ny, nz), followed from a's triangle (a.mesh, a.face) to b's, within the box around a and b grown
   * by `sectionSlack`·|b − a|. The normal is first made exactly perpendicular to b − a. Appends the xyz of
   * the points where the section crosses triangle edges (a and b excluded, consecutive duplicates dropped)
   * to `out` and returns true; returns false with `out` untouched when b is not reached within the
   * neighbourhood, or within `maxSectionSteps`. On a closed section loop the shorter way round wins.
   *
   * Crossings are linked across triangles by the crossed edge's vertex pair, and by position (within
   * 1e-6·|b − a| plus the positions' float32 rounding) across duplicated seam vertices and between meshes.
   * A vertex within one float32 rounding of the plane counts as on it (then the crossing is that vertex,
   * in the plane to that rounding); otherwise the points are in the plane to double precision. Cost grows
   * with the triangles in the neighbourhood that the plane crosses, not with the mesh.
   */
  sectionPath(a: SurfacePoint, b: SurfacePoint, nx: number, ny: number, nz: number, out: number[]): boolean {
    // Most sections stay close to the chord: try a tight neighbourhood first (fewer triangles to cut), and
    // the configured one only when the section leaves it.
    const tight = Math.min(TIGHT_SECTION_SLACK, this.sectionSlack);
    if (this.sectionWithin(a, b, nx, ny, nz, out, tight)) return true;
    return this.sectionSlack > tight && this.sectionWithin(a, b, nx, ny, nz, out, this.sectionSlack);
  }

  private sectionWithin(
    a: SurfacePoint,
    b: SurfacePoint,
    nx: number,
    ny: number,
    nz: number,
    out: number[],
    slackFraction: number,
  ): boolean {
    const surfaces = this.surfaces;
    if (!this.validPoint(a) || !this.validPoint(b)) return false;
    if (a.mesh === b.mesh && a.face === b.face) return true;
    const ux = b.x - a.x;
    const uy = b.y - a.y;
    const uz = b.z - a.z;
    const len2 = ux * ux + uy * uy + uz * uz;
    if (len2 === 0) return true; // one point on a shared edge or vertex: nothing between
    const len = Math.sqrt(len2);
    // The plane must contain b − a; keep only the normal's part perpendicular to it.
    const along = (nx * ux + ny * uy + nz * uz) / len2;
    let px = nx - along * ux;
    let py = ny - along * uy;
    let pz = nz - along * uz;
    const plen = Math.sqrt(px * px + py * py + pz * pz);
    const nlen = Math.sqrt(nx * nx + ny * ny + nz * nz);
    if (!(plen > 1e-9 * nlen && plen < Infinity)) return false;
    px /= plen;
    py /= plen;
    pz /= plen;
    const d0 = px * a.x + py * a.y + pz * a.z;

    let noise = 0;
    for (const s of surfaces) if (s.noise > noise) noise = s.noise;
    // Crossing points closer than this are one point (seams, touching meshes, a and b themselves).
    const matchTol = 1e-6 * len + 8 * noise;
    const slack = slackFraction * len + matchTol;
    const minX = Math.min(a.x, b.x) - slack;
    const minY = Math.min(a.y, b.y) - slack;
    const minZ = Math.min(a.z, b.z) - slack;
    const maxX = Math.max(a.x, b.x) + slack;
    const maxY = Math.max(a.y, b.y) + slack;
    const maxZ = Math.max(a.z, b.z) + slack;

    if (this.sectionWalk && a.mesh === b.mesh) {
      const s = surfaces[a.mesh];
      this.setLocalBox(s, minX, minY, minZ, maxX, maxY, maxZ);
      this.setLocalPlane(s, px, py, pz, d0);
      const walked = this.walkSection(s, a, b, matchTol, out);
      if (walked !== WALK_UNDECIDED) {
        this.sectionCounts.walked++;
        return walked === 1;
      }
    }
    this.sectionCounts.cut++;

    this.segCount = 0;
    this.startSeg = -1;
    this.endSeg = -1;
    for (let m = 0; m < surfaces.length; m++) {
      const s = surfaces[m];
      this.setLocalBox(s, minX, minY, minZ, maxX, maxY, maxZ);
      this.setLocalPlane(s, px, py, pz, d0);
      this.faceA = a.mesh === m ? a.face : -1;
      this.faceB = b.mesh === m ? b.face : -1;
      s.bvh.shapecast(s.sectionCallbacks);
    }
    const n = this.segCount;
    if (n === 0) return false;

    const segEnd = this.segEnd;
    segEnd.fill(0, 0, n);
    if (this.endSeg >= 0) {
      segEnd[this.endSeg] = 1;
    } else {
      // b's triangle does not cross the plane (b at a vertex on it): end at any segment through b.
      for (let k = 0; k < n; k++) if (this.segmentDistance(k, b.x, b.y, b.z) <= matchTol) segEnd[k] = 1;
    }
    let start = this.startSeg;
    if (start < 0) {
      let nearest = matchTol;
      for (let k = 0; k < n; k++) {
        const d = this.segmentDistance(k, a.x, a.y, a.z);
        if (d <= nearest) {
          nearest = d;
          start = k;
        }
      }
      if (start < 0) return false;
    }
    if (segEnd[start]) return true;

    this.pairEndpoints(matchTol);

    const steps = Math.min(this.maxSectionSteps, n);
    const lengthA = this.walk(start, 0, steps, a, b, 0);
    const countA = this.pathCount;
    const lengthB = this.walk(start, 1, steps, a, b, 1);
    const countB = this.pathCount;
    if (lengthA < 0 && lengthB < 0) return false;
    const useA = lengthA >= 0 && (lengthB < 0 || lengthA <= lengthB);
    this.append(useA ? this.pathA : this.pathB, useA ? countA : countB, a, b, matchTol, out);
    return true;
  }

  /** The plane n·x = d0 (model space) as a signed distance over the mesh's local coordinates: n·(L p + t) − d0. */
  private setLocalPlane(s: Surface, px: number, py: number, pz: number, d0: number): void {
    const e = s.toModel;
    this.plane0 = e[0] * px + e[1] * py + e[2] * pz;
    this.plane1 = e[4] * px + e[5] * py + e[6] * pz;
    this.plane2 = e[8] * px + e[9] * py + e[10] * pz;
    this.planeC = e[12] * px + e[13] * py + e[14] * pz - d0;
    this.planeEps = s.noise;
  }

  /**
   * sectionPath by walking (plane and box already set for mesh s): from a's triangle both ways across the
   * crossed edges, to b's triangle, through the same crossings the cut-and-chain way computes. Returns 1
   * (path appended), 0 (neither way reaches b within the box: no section), or {@link WALK_UNDECIDED} when
   * the walk cannot tell (a border edge, which a seam or a touching mesh may continue; a non-manifold edge;
   * a or b on a triangle the plane does not cross).
   */
  private walkSection(s: Surface, a: SurfacePoint, b: SurfacePoint, matchTol: number, out: number[]): number {
    if (s.adjacency === undefined) s.adjacency = buildAdjacency(s);
    if (s.adjacency === null) return WALK_UNDECIDED;
    this.loadTriangle(s, b.face);
    if (this.crossedEdges() < 0) return WALK_UNDECIDED;
    const lengthA = this.walkOneWay(s, a, b, 0);
    if (lengthA === WALK_UNDECIDED) return WALK_UNDECIDED;
    const lengthB = this.walkOneWay(s, a, b, 1);
    if (lengthB === WALK_UNDECIDED) return WALK_UNDECIDED;
    if (lengthA < 0 && lengthB < 0) return 0;
    const way = lengthA >= 0 && (lengthB < 0 || lengthA <= lengthB) ? 0 : 1;
    this.appendPoints(this.walkPoints[way], this.walkCount[way], a, b, matchTol, out);
    return 1;
  }

  /**
   * The loaded triangle's crossed edges: 3 × (first crossed edge) + second, edges in corner order (edge e
   * from corner e to e + 1), or −1 when the plane does not cross it. Vertices within eps of the plane count
   * as positive, exactly as {@link sectionRange} classifies them; signed distances go to this.side.
   */
  private crossedEdges(): number {
    const v = this.tri;
    const eps = this.planeEps;
    const side = this.side;
    let mask = 0;
    for (let k = 0; k < 3; k++) {
      let d = this.plane0 * v[3 * k] + this.plane1 * v[3 * k + 1] + this.plane2 * v[3 * k + 2] + this.planeC;
      if (Math.abs(d) <= eps) d = 0;
      side[k] = d;
      if (d >= 0) mask |= 1 << k;
    }
    // Two corners on one side, one on the other: the lone corner's two edges are crossed.
    switch (mask) {
      case 1:
      case 6:
        return 3 * 0 + 2; // corner 0 alone: edges 0 (0–1) and 2 (2–0)
      case 2:
      case 5:
        return 3 * 0 + 1; // corner 1 alone: edges 0 and 1 (1–2)
      case 4:
      case 3:
        return 3 * 1 + 2; // corner 2 alone: edges 1 and 2
      default:
        return -1;
    }
  }

  /**
   * One way of {@link walkSection}: leaves a's triangle through its first (way 0) or second (way 1) crossed
   * edge and follows the section. Stores the crossings in walkPoints[way] and returns the path length from
   * a to b, −1 at a dead end (the box's border, back at a's triangle, `maxSectionSteps`), or
   * {@link WALK_UNDECIDED}. On a manifold the crossed triangles form chains (each crossed edge joins two), so
   * a walk that does not end returns to where it started.
   */
  private walkOneWay(s: Surface, a: SurfacePoint, b: SurfacePoint, way: 0 | 1): number {
    const adjacency = s.adjacency as Int32Array;
    const m = s.toModel;
    const v = this.tri;
    const side = this.side;
    const box = this.box;
    const endFace = b.face;
    let face = a.face;
    this.loadTriangle(s, face);
    const startEdges = this.crossedEdges();
    if (startEdges < 0) return WALK_UNDECIDED;
    let edge = way === 0 ? Math.floor(startEdges / 3) : startEdges % 3;
    let points = this.walkPoints[way];
    let count = 0;
    let length = 0;
    let x = a.x;
    let y = a.y;
    let z = a.z;
    for (let step = 0; step < this.maxSectionSteps; step++) {
      // The crossing on `edge`, from its positive corner towards its negative one (as setEndpoint does).
      const i = edge;
      const j = edge === 2 ? 0 : edge + 1;
      const iPositive = side[i] >= 0;
      const p = iPositive ? i : j;
      const q = iPositive ? j : i;
      const t = side[p] / (side[p] - side[q]);
      const lx = v[3 * p] + t * (v[3 * q] - v[3 * p]);
      const ly = v[3 * p + 1] + t * (v[3 * q + 1] - v[3 * p + 1]);
      const lz = v[3 * p + 2] + t * (v[3 * q + 2] - v[3 * p + 2]);
      const ex = m[0] * lx + m[4] * ly + m[8] * lz + m[12];
      const ey = m[1] * lx + m[5] * ly + m[9] * lz + m[13];
      const ez = m[2] * lx + m[6] * ly + m[10] * lz + m[14];
      if (3 * count + 3 > points.length) {
        const grown = new Float64Array(2 * points.length);
        grown.set(points);
        points = grown;
        this.walkPoints[way] = grown;
      }
      points[3 * count] = ex;
      points[3 * count + 1] = ey;
      points[3 * count + 2] = ez;
      count++;
      length += Math.sqrt((ex - x) * (ex - x) + (ey - y) * (ey - y) + (ez - z) * (ez - z));
      x = ex;
      y = ey;
      z = ez;
      const link = adjacency[3 * face + edge];
      if (link < 0) return WALK_UNDECIDED;
      const next = (link / 3) | 0;
      const entry = link - 3 * next;
      if (next === endFace) {
        this.walkCount[way] = count;
        return length + Math.sqrt((b.x - x) * (b.x - x) + (b.y - y) * (b.y - y) + (b.z - z) * (b.z - z));
      }
      if (next === a.face) return -1; // round a closed section without meeting b
      face = next;
      this.loadTriangle(s, face);
      if (
        Math.min(v[0], v[3], v[6]) > box[3] ||
        Math.max(v[0], v[3], v[6]) < box[0] ||
        Math.min(v[1], v[4], v[7]) > box[4] ||
        Math.max(v[1], v[4], v[7]) < box[1] ||
        Math.min(v[2], v[5], v[8]) > box[5] ||
        Math.max(v[2], v[5], v[8]) < box[2]
      )
        return -1; // out of the neighbourhood: the cut would not contain this triangle
      const crossed = this.crossedEdges();
      if (crossed < 0) return WALK_UNDECIDED; // cannot happen on a consistent mesh; let the cut decide
      // Leave through the crossed edge we did not come in by.
      const e1 = Math.floor(crossed / 3);
      const e2 = crossed % 3;
      if (entry === e1) edge = e2;
      else if (entry === e2) edge = e1;
      else return WALK_UNDECIDED;
    }
    return -1;
  }

  private validPoint(p: SurfacePoint): boolean {
    return (
      Number.isInteger(p.mesh) &&
      p.mesh >= 0 &&
      p.mesh < this.surfaces.length &&
      Number.isInteger(p.face) &&
      p.face >= 0 &&
      p.face < this.surfaces[p.mesh].triangleCount &&
      Number.isFinite(p.x) &&
      Number.isFinite(p.y) &&
      Number.isFinite(p.z)
    );
  }

  /** The model box's eight corners in the mesh's local frame, boxed (conservative under rotation). */
  private setLocalBox(s: Surface, x0: number, y0: number, z0: number, x1: number, y1: number, z1: number): void {
    const f = s.toLocal;
    const box = this.box;
    box.fill(Infinity, 0, 3);
    box.fill(-Infinity, 3, 6);
    for (let c = 0; c < 8; c++) {
      const x = c & 1 ? x1 : x0;
      const y = c & 2 ? y1 : y0;
      const z = c & 4 ? z1 : z0;
      for (let k = 0; k < 3; k++) {
        const v = f[k] * x + f[4 + k] * y + f[8 + k] * z + f[12 + k];
        if (v < box[k]) box[k] = v;
        if (v > box[3 + k]) box[3 + k] = v;
      }
    }
  }

  /** BVH node test: overlaps the local query box and straddles the plane. */
  private sectionBoundsTest(node: Box3): boolean {
    const box = this.box;
    const lo = node.min;
    const hi = node.max;
    if (lo.x > box[3] || lo.y > box[4] || lo.z > box[5] || hi.x < box[0] || hi.y < box[1] || hi.z < box[2])
      return false;
    const cx = (lo.x + hi.x) / 2;
    const cy = (lo.y + hi.y) / 2;
    const cz = (lo.z + hi.z) / 2;
    const reach =
      (Math.abs(this.plane0) * (hi.x - lo.x) +
        Math.abs(this.plane1) * (hi.y - lo.y) +
        Math.abs(this.plane2) * (hi.z - lo.z)) /
      2;
    return Math.abs(this.plane0 * cx + this.plane1 * cy + this.plane2 * cz + this.planeC) <= reach + this.planeEps;
  }

  /** Intersects the triangles of one BVH leaf range with the plane, adding a segment per crossed triangle. */
  private sectionRange(s: Surface, offset: number, count: number): void {
    const bvh = s.bvh;
    const indirect = bvh.indirect;
    const box = this.box;
    const v = this.tri;
    const eps = this.planeEps;
    for (let i = offset, end = offset + count; i < end; i++) {
      const face = indirect ? bvh.resolveTriangleIndex(i) : i;
      this.loadTriangle(s, face);
      if (
        Math.min(v[0], v[3], v[6]) > box[3] ||
        Math.max(v[0], v[3], v[6]) < box[0] ||
        Math.min(v[1], v[4], v[7]) > box[4] ||
        Math.max(v[1], v[4], v[7]) < box[1] ||
        Math.min(v[2], v[5], v[8]) > box[5] ||
        Math.max(v[2], v[5], v[8]) < box[2]
      )
        continue;
      // Vertices within eps of the plane are on it and count as positive (simulation of simplicity): the
      // classification is per vertex, so neighbouring triangles agree on which edges are crossed.
      let s0 = this.plane0 * v[0] + this.plane1 * v[1] + this.plane2 * v[2] + this.planeC;
      let s1 = this.plane0 * v[3] + this.plane1 * v[4] + this.plane2 * v[5] + this.planeC;
      let s2 = this.plane0 * v[6] + this.plane1 * v[7] + this.plane2 * v[8] + this.planeC;
      if (Math.abs(s0) <= eps) s0 = 0;
      if (Math.abs(s1) <= eps) s1 = 0;
      if (Math.abs(s2) <= eps) s2 = 0;
      const p0 = s0 >= 0;
      const p1 = s1 >= 0;
      const p2 = s2 >= 0;
      if (p0 === p1 && p1 === p2) continue;
      const seg = this.addSegment();
      let e = 2 * seg;
      if (p0 !== p1) this.setEndpoint(s, e++, 0, 1, s0, s1, p0);
      if (p1 !== p2) this.setEndpoint(s, e++, 1, 2, s1, s2, p1);
      if (p2 !== p0) this.setEndpoint(s, e, 2, 0, s2, s0, p2);
      if (face === this.faceA) this.startSeg = seg;
      if (face === this.faceB) this.endSeg = seg;
    }
  }

  private addSegment(): number {
    const seg = this.segCount++;
    if (seg >= this.segVisit.length) this.growSegments(2 * this.segVisit.length);
    return seg;
  }

  /**
   * Endpoint `e` where edge (i, j) of the loaded triangle crosses the plane. Interpolated from the positive
   * vertex towards the negative one, so that every triangle sharing the edge (or a seam copy of it)
   * computes the very same point.
   */
  private setEndpoint(s: Surface, e: number, i: number, j: number, si: number, sj: number, iPositive: boolean): void {
    const v = this.tri;
    const p = iPositive ? i : j;
    const q = iPositive ? j : i;
    const sp = iPositive ? si : sj;
    const sq = iPositive ? sj : si;
    const t = sp / (sp - sq);
    const lx = v[3 * p] + t * (v[3 * q] - v[3 * p]);
    const ly = v[3 * p + 1] + t * (v[3 * q + 1] - v[3 * p + 1]);
    const lz = v[3 * p + 2] + t * (v[3 * q + 2] - v[3 * p + 2]);
    const m = s.toModel;
    this.epX[e] = m[0] * lx + m[4] * ly + m[8] * lz + m[12];
    this.epY[e] = m[1] * lx + m[5] * ly + m[9] * lz + m[13];
    this.epZ[e] = m[2] * lx + m[6] * ly + m[10] * lz + m[14];
    this.epPlus[e] = s.vertexOffset + this.triIds[p];
    this.epMinus[e] = s.vertexOffset + this.triIds[q];
  }

  private growSegments(capacity: number): void {
    const grow = <T extends Int32Array | Float64Array | Uint8Array>(a: T, size: number): T => {
      const b = new (a.constructor as new (n: number) => T)(size);
      b.set(a);
      return b;
    };
    this.segVisit = new Int32Array(capacity);
    this.walkStamp = 0;
    this.segEnd = new Uint8Array(capacity);
    this.epX = grow(this.epX, 2 * capacity);
    this.epY = grow(this.epY, 2 * capacity);
    this.epZ = grow(this.epZ, 2 * capacity);
    this.epPlus = grow(this.epPlus, 2 * capacity);
    this.epMinus = grow(this.epMinus, 2 * capacity);
    this.epPartner = new Int32Array(2 * capacity);
    this.unpaired = new Int32Array(2 * capacity);
  }

  /**
   * Links every endpoint to the endpoint of the neighbouring triangle on the same crossed edge: by the
   * edge's vertex pair, then (seams with duplicated vertices, meshes that touch) by position within `tol`.
   */
  private pairEndpoints(tol: number): void {
    const count = 2 * this.segCount;
    const partner = this.epPartner;
    partner.fill(NO_PARTNER, 0, count);
    let size = this.hashStamp.length;
    if (size < 2 * count) {
      while (size < 2 * count) size *= 2;
      this.hashPlus = new Int32Array(size);
      this.hashMinus = new Int32Array(size);
      this.hashValue = new Int32Array(size);
      this.hashStamp = new Int32Array(size);
      this.hashNow = 0;
    }
    if (++this.hashNow >= 2 ** 30) {
      this.hashStamp.fill(0);
      this.hashNow = 1;
    }
    const stamp = this.hashNow;
    const mask = size - 1;
    const { hashPlus, hashMinus, hashValue, hashStamp, epPlus, epMinus } = this;
    for (let e = 0; e < count; e++) {
      const plus = epPlus[e];
      const minus = epMinus[e];
      let slot = (Math.imul(plus, 0x9e3779b1) ^ Math.imul(minus, 0x85ebca77)) & mask;
      while (hashStamp[slot] === stamp && (hashPlus[slot] !== plus || hashMinus[slot] !== minus))
        slot = (slot + 1) & mask;
      if (hashStamp[slot] !== stamp) {
        hashStamp[slot] = stamp;
        hashPlus[slot] = plus;
        hashMinus[slot] = minus;
        hashValue[slot] = e;
      } else if (hashValue[slot] !== NO_PARTNER && hashValue[slot] >> 1 !== e >> 1) {
        const other = hashValue[slot];
        partner[e] = other;
        partner[other] = e;
        hashValue[slot] = NO_PARTNER; // a third triangle on this edge (non-manifold) stays unpaired here
      }
    }

    let u = 0;
    const unpaired = this.unpaired;
    for (let e = 0; e < count; e++) if (partner[e] === NO_PARTNER) unpaired[u++] = e;
    if (u < 2) return;
    const sorted = unpaired.subarray(0, u).sort(this.byX);
    const { epX, epY, epZ } = this;
    const tol2 = tol * tol;
    for (let i = 0; i < u; i++) {
      const e = sorted[i];
      if (partner[e] !== NO_PARTNER) continue;
      let best = NO_PARTNER;
      let bestD2 = tol2;
      for (let j = i + 1; j < u && epX[sorted[j]] - epX[e] <= tol; j++) {
        const o = sorted[j];
        if (partner[o] !== NO_PARTNER || o >> 1 === e >> 1) continue;
        const d2 = (epX[o] - epX[e]) ** 2 + (epY[o] - epY[e]) ** 2 + (epZ[o] - epZ[e]) ** 2;
        if (d2 <= bestD2) {
          bestD2 = d2;
          best = o;
        }
      }
      if (best !== NO_PARTNER) {
        partner[e] = best;
        partner[best] = e;
      }
    }
  }

  /**
   * Follows the section from segment `start` out through its endpoint `side` until a segment marked as
   * b's. Writes the exit endpoints into pathA or pathB (`which`; this.pathCount of them) and returns the
   * path length from
   * a to b, or −1 at a dead end (hole, neighbourhood border), a loop, or after `steps` steps.
   */
  private walk(start: number, side: number, steps: number, a: SurfacePoint, b: SurfacePoint, which: 0 | 1): number {
    if (++this.walkStamp >= 2 ** 30) {
      this.segVisit.fill(0);
      this.walkStamp = 1;
    }
    const stamp = this.walkStamp;
    const visit = this.segVisit;
    visit[start] = stamp;
    let e = 2 * start + side;
    let count = 0;
    let length = 0;
    let x = a.x;
    let y = a.y;
    let z = a.z;
    let buffer = which === 0 ? this.pathA : this.pathB;
    for (let step = 0; step < steps; step++) {
      if (count >= buffer.length) {
        const grown = new Int32Array(2 * buffer.length);
        grown.set(buffer);
        buffer = grown;
        if (which === 0) this.pathA = grown;
        else this.pathB = grown;
      }
      buffer[count++] = e;
      length += Math.sqrt((this.epX[e] - x) ** 2 + (this.epY[e] - y) ** 2 + (this.epZ[e] - z) ** 2);
      x = this.epX[e];
      y = this.epY[e];
      z = this.epZ[e];
      const next = this.epPartner[e];
      if (next === NO_PARTNER) break;
      const seg = next >> 1;
      if (this.segEnd[seg]) {
        this.pathCount = count;
        return length + Math.sqrt((b.x - x) ** 2 + (b.y - y) ** 2 + (b.z - z) ** 2);
      }
      if (visit[seg] === stamp) break;
      visit[seg] = stamp;
      e = next ^ 1;
    }
    this.pathCount = 0;
    return -1;
  }

  /** Appends the path's points to `out`, dropping points within `tol` of the previous one (or of a, b). */
  private append(path: Int32Array, count: number, a: SurfacePoint, b: SurfacePoint, tol: number, out: number[]): void {
    const tol2 = tol * tol;
    let x = a.x;
    let y = a.y;
    let z = a.z;
    let last = count - 1;
    // Trailing points on b itself.
    while (last >= 0) {
      const e = path[last];
      if ((this.epX[e] - b.x) ** 2 + (this.epY[e] - b.y) ** 2 + (this.epZ[e] - b.z) ** 2 > tol2) break;
      last--;
    }
    for (let i = 0; i <= last; i++) {
      const e = path[i];
      const ex = this.epX[e];
      const ey = this.epY[e];
      const ez = this.epZ[e];
      if ((ex - x) ** 2 + (ey - y) ** 2 + (ez - z) ** 2 <= tol2) continue;
      out.push(ex, ey, ez);
      x = ex;
      y = ey;
      z = ez;
    }
  }

  /** {@link append} for a walked path: its crossings as xyz triples. */
  private appendPoints(
    path: Float64Array,
    count: number,
    a: SurfacePoint,
    b: SurfacePoint,
    tol: number,
    out: number[],
  ): void {
    const tol2 = tol * tol;
    let x = a.x;
    let y = a.y;
    let z = a.z;
    let last = count - 1;
    // Trailing points on b itself.
    while (last >= 0) {
      if ((path[3 * last] - b.x) ** 2 + (path[3 * last + 1] - b.y) ** 2 + (path[3 * last + 2] - b.z) ** 2 > tol2) break;
      last--;
    }
    for (let i = 0; i <= last; i++) {
      const ex = path[3 * i];
      const ey = path[3 * i + 1];
      const ez = path[3 * i + 2];
      if ((ex - x) ** 2 + (ey - y) ** 2 + (ez - z) ** 2 <= tol2) continue;
      out.push(ex, ey, ez);
      x = ex;
      y = ey;
      z = ez;
    }
  }

  /** Distance (model units) from (x, y, z) to segment k. */
  private segmentDistance(k: number, x: number, y: number, z: number): number {
    const e = 2 * k;
    const ax = this.epX[e];
    const ay = this.epY[e];
    const az = this.epZ[e];
    const dx = this.epX[e + 1] - ax;
    const dy = this.epY[e + 1] - ay;
    const dz = this.epZ[e + 1] - az;
    const d2 = dx * dx + dy * dy + dz * dz;
    let t = d2 > 0 ? ((x - ax) * dx + (y - ay) * dy + (z - az) * dz) / d2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    return Math.sqrt((ax + t * dx - x) ** 2 + (ay + t * dy - y) ** 2 + (az + t * dz - z) ** 2);
  }

  /** Loads triangle `face`'s local vertices into this.tri and its vertex indices into this.triIds. */
  private loadTriangle(s: Surface, face: number): void {
    const index = s.geometry.index;
    let i0 = 3 * face;
    let i1 = i0 + 1;
    let i2 = i0 + 2;
    if (index) {
      const array = index.array;
      i0 = array[i0];
      i1 = array[i1];
      i2 = array[i2];
    }
    const ids = this.triIds;
    ids[0] = i0;
    ids[1] = i1;
    ids[2] = i2;
    const r = s.positions;
    const array = r.source.array;
    const v = this.tri;
    for (let k = 0; k < 3; k++) {
      const base = ids[k] * r.stride + r.offset;
      for (let c = 0; c < 3; c++) {
        let x = array[base + c];
        if (r.scale !== 1) {
          x *= r.scale;
          if (r.signed && x < -1) x = -1;
        }
        v[3 * k + c] = x;
      }
    }
  }

  /** Unit model-space geometric normal of triangle `face` into this.normal; (0, 0, 1) if it has no area. */
  private faceNormal(s: Surface, face: number): void {
    this.loadTriangle(s, face);
    const v = this.tri;
    const e1x = v[3] - v[0];
    const e1y = v[4] - v[1];
    const e1z = v[5] - v[2];
    const e2x = v[6] - v[0];
    const e2y = v[7] - v[1];
    const e2z = v[8] - v[2];
    const cx = e1y * e2z - e1z * e2y;
    const cy = e1z * e2x - e1x * e2z;
    const cz = e1x * e2y - e1y * e2x;
    const m = s.normalMatrix;
    const nx = m[0] * cx + m[1] * cy + m[2] * cz;
    const ny = m[3] * cx + m[4] * cy + m[5] * cz;
    const nz = m[6] * cx + m[7] * cy + m[8] * cz;
    const length = Math.sqrt(nx * nx + ny * ny + nz * nz);
    const n = this.normal;
    if (length > 0 && length < Infinity) {
      n[0] = nx / length;
      n[1] = ny / length;
      n[2] = nz / length;
    } else {
      n[0] = 0;
      n[1] = 0;
      n[2] = 1;
    }
  }
}

/**
 * The edge across each edge of an indexed mesh ({@link Surface.adjacency}): by vertex index, through each
 * vertex's list of triangles, then, for the border edges left, by the positions of their two vertices
 * (seams, where vertices are duplicated for UVs: the cut-and-chain section joins these by position too).
 * Edges of triangles with a repeated vertex, and unmatched borders, get NO_NEIGHBOUR; edges shared by three
 * or more triangles (by index or by position) MANY_NEIGHBOURS. O(triangles × valence).
 */
function buildAdjacency(s: Surface): Int32Array | null {
  const index = s.geometry.index?.array;
  if (!index) return null;
  const triangles = s.triangleCount;
  const vertices = s.geometry.getAttribute('position').count;
  const degenerate = (t: number) =>
    index[3 * t] === index[3 * t + 1] || index[3 * t + 1] === index[3 * t + 2] || index[3 * t] === index[3 * t + 2];
  // Each vertex's triangles, as a compressed list: start[v] .. start[v + 1].
  const start = new Int32Array(vertices + 1);
  for (let t = 0; t < triangles; t++) {
    if (degenerate(t)) continue;
    for (let c = 0; c < 3; c++) start[index[3 * t + c] + 1]++;
  }
  for (let v = 0; v < vertices; v++) start[v + 1] += start[v];
  const fill = start.slice(0, vertices);
  const list = new Int32Array(start[vertices]);
  for (let t = 0; t < triangles; t++) {
    if (degenerate(t)) continue;
    for (let c = 0; c < 3; c++) list[fill[index[3 * t + c]]++] = t;
  }
  const adjacency = new Int32Array(3 * triangles).fill(NO_NEIGHBOUR);
  /** Edge f of triangle t′ joining vertices u and w, or −1. */
  const edgeOf = (other: number, u: number, w: number): number => {
    for (let f = 0; f < 3; f++) {
      const a = index[3 * other + f];
      const b = index[3 * other + (f === 2 ? 0 : f + 1)];
      if ((a === u && b === w) || (a === w && b === u)) return f;
    }
    return -1;
  };
  for (let t = 0; t < triangles; t++) {
    if (degenerate(t)) continue;
    for (let e = 0; e < 3; e++) {
      if (adjacency[3 * t + e] !== NO_NEIGHBOUR) continue;
      const u = index[3 * t + e];
      const w = index[3 * t + (e === 2 ? 0 : e + 1)];
      let found = NO_NEIGHBOUR;
      for (let k = start[u]; k < start[u + 1]; k++) {
        const other = list[k];
        if (other === t) continue;
        if (index[3 * other] !== w && index[3 * other + 1] !== w && index[3 * other + 2] !== w) continue;
        if (found !== NO_NEIGHBOUR) {
          found = MANY_NEIGHBOURS;
          break;
        }
        found = other;
      }
      if (found < 0) {
        adjacency[3 * t + e] = found;
        continue;
      }
      const f = edgeOf(found, u, w);
      adjacency[3 * t + e] = 3 * found + f;
      adjacency[3 * found + f] = 3 * t + e;
    }
  }
  linkSeams(s, index, adjacency, degenerate);
  return adjacency;
}

/** Joins border edges whose two vertices have the same positions (see {@link buildAdjacency}). */
function linkSeams(
  s: Surface,
  index: ArrayLike<number>,
  adjacency: Int32Array,
  degenerate: (t: number) => boolean,
): void {
  const r = s.positions;
  const array = r.source.array;
  const coordinate = (vertex: number, c: number): number => {
    let x = array[vertex * r.stride + r.offset + c];
    if (r.scale !== 1) {
      x *= r.scale;
      if (r.signed && x < -1) x = -1;
    }
    return x;
  };
  const key = (vertex: number) => `${coordinate(vertex, 0)},${coordinate(vertex, 1)},${coordinate(vertex, 2)}`;
  // Border edges by their unordered pair of vertex positions.
  const byPosition = new Map<string, number[]>();
  for (let h = 0; h < adjacency.length; h++) {
    if (adjacency[h] !== NO_NEIGHBOUR || degenerate((h / 3) | 0)) continue;
    const e = h % 3;
    const t = (h - e) / 3;
    const a = key(index[3 * t + e]);
    const b = key(index[3 * t + (e === 2 ? 0 : e + 1)]);
    const pair = a < b ? `${a};${b}` : `${b};${a}`;
    const edges = byPosition.get(pair);
    if (edges) edges.push(h);
    else byPosition.set(pair, [h]);
  }
  for (const edges of byPosition.values()) {
    if (edges.length < 2) continue;
    if (edges.length === 2 && edges[0] - (edges[0] % 3) !== edges[1] - (edges[1] % 3)) {
      adjacency[edges[0]] = edges[1];
      adjacency[edges[1]] = edges[0];
    } else {
      for (const h of edges) adjacency[h] = MANY_NEIGHBOURS;
    }
  }
}
