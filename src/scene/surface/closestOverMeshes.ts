import { type Box3, Vector3 } from 'three';
import { BvhHit, ClosestPointQuery, type PackedBvh } from './packedBvh';

/**
 * One mesh as {@link ClosestOverMeshes} searches it: its BVH, its local bounds, and the affine maps between
 * its local frame and the frame the queries come in (model space for BvhSurfaceQuery, world space for
 * SurfaceProjector). The maps are copied in by {@link setTransform}; identity until then.
 */
export class ClosestMesh {
  /** Query frame → mesh-local, column-major 4×4 (three's Matrix4.elements order), affine. */
  readonly toLocal = new Float64Array(16);
  /** Mesh-local → query frame, column-major 4×4, affine. */
  readonly fromLocal = new Float64Array(16);
  /** Upper bound of how much toLocal lengthens a vector: a query-frame distance → a local distance bound. */
  localPerUnit = 1;
  /** The local box: min xyz, max xyz. */
  readonly box = new Float64Array(6);

  /** @param localBox contains every triangle of `bvh`, local frame (a mesh farther than the limit is skipped by it). */
  constructor(
    readonly bvh: PackedBvh,
    localBox: Box3,
  ) {
    localBox.min.toArray(this.box, 0);
    localBox.max.toArray(this.box, 3);
    this.toLocal.set([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
    this.fromLocal.set(this.toLocal);
  }

  /** Copies the maps (16 column-major numbers each) and toLocal's stretch bound; allocates nothing. */
  setTransform(fromLocal: ArrayLike<number>, toLocal: ArrayLike<number>, localPerUnit: number): void {
    this.fromLocal.set(fromLocal);
    this.toLocal.set(toLocal);
    this.localPerUnit = localPerUnit;
  }
}

/**
 * The surface point closest to a query point over several meshes, each searched in its own local frame
 * ({@link PackedBvh.closestPoint}) and compared by its distance in the query frame; the one implementation
 * behind BvhSurfaceQuery.closestPoint (model space) and SurfaceProjector.closestPoint (world space).
 *
 * Set {@link point} and {@link maxDistance}, call {@link search}; on true the result is in {@link mesh},
 * {@link face}, {@link distance}, {@link local} and {@link found}. Allocation-free: the query and the result
 * are fields, not arguments or return values (V8 boxes a fractional number passed to, or returned from, a call
 * it does not inline). Not re-entrant.
 *
 * A mesh more than the best distance so far from its box is skipped without entering its BVH; ties go to the
 * earlier mesh. With a non-uniform scale in a mesh's map the local closest point is only an approximation of
 * the query frame's one (its distance is exact).
 */
export class ClosestOverMeshes {
  /** The query point, query frame. */
  readonly point = new Vector3();
  /** Only points at most this far count (query-frame units). */
  maxDistance = Infinity;

  /** The result: index of the mesh in the searched list, its triangle (BVH order), the distance (query frame). */
  mesh = -1;
  face = -1;
  distance = Infinity;
  /** The point found, in its mesh's local frame and in the query frame. */
  readonly local = new Vector3();
  readonly found = new Vector3();

  private readonly query = new ClosestPointQuery();
  private readonly hit = new BvhHit();

  /** Searches `meshes`; false when no surface point is within {@link maxDistance} or the query is not finite. */
  search(meshes: readonly ClosestMesh[]): boolean {
    const x = this.point.x;
    const y = this.point.y;
    const z = this.point.z;
    this.mesh = -1;
    if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z)) || !(this.maxDistance >= 0)) return false;
    const query = this.query;
    const hit = this.hit;
    let best = this.maxDistance;
    let bestMesh = -1;
    for (let i = 0; i < meshes.length; i++) {
      const m = meshes[i];
      const f = m.toLocal;
      const lx = f[0] * x + f[4] * y + f[8] * z + f[12];
      const ly = f[1] * x + f[5] * y + f[9] * z + f[13];
      const lz = f[2] * x + f[6] * y + f[10] * z + f[14];
      // 0 · ∞ (a degenerate map's bound) would be NaN: a zero limit stays zero.
      const localMax = best > 0 ? best * m.localPerUnit : 0;
      // Farther from the mesh's box than the bound: skip it without entering the BVH.
      const b = m.box;
      const bx = Math.max(b[0] - lx, 0, lx - b[3]);
      const by = Math.max(b[1] - ly, 0, ly - b[4]);
      const bz = Math.max(b[2] - lz, 0, lz - b[5]);
      if (bx * bx + by * by + bz * bz > localMax * localMax) continue;
      query.point.set(lx, ly, lz);
      query.maxDistance = localMax;
      if (!m.bvh.closestPoint(query, hit)) continue;
      const e = m.fromLocal;
      const hx = hit.point.x;
      const hy = hit.point.y;
      const hz = hit.point.z;
      const px = e[0] * hx + e[4] * hy + e[8] * hz + e[12];
      const py = e[1] * hx + e[5] * hy + e[9] * hz + e[13];
      const pz = e[2] * hx + e[6] * hy + e[10] * hz + e[14];
      const dx = px - x;
      const dy = py - y;
      const dz = pz - z;
      const distance = Math.sqrt(dx * dx + dy * dy + dz * dz);
      if (bestMesh >= 0 ? distance >= best : distance > best) continue;
      best = distance;
      bestMesh = i;
      this.face = hit.faceIndex;
      this.local.copy(hit.point);
      this.found.set(px, py, pz);
    }
    if (bestMesh < 0) return false;
    this.mesh = bestMesh;
    this.distance = best;
    return true;
  }
}
