import { Matrix3, Matrix4, type Mesh, type Object3D, type Ray, Vector3 } from 'three';
import type { MeshBVH } from 'three-mesh-bvh';
import { type SurfaceHit, SurfacePicker } from '../picking/SurfacePicker';
import { ClosestMesh, ClosestOverMeshes } from '../surface/closestOverMeshes';
import { type FaceReaders, faceReadersOf, normalizeInPlace, sampleFace } from '../surface/faceAttributes';
import { PackedBvh } from '../surface/packedBvh';

/**
 * How a stroke follows the pointer:
 * - `spraycan`: every sample is the pointer ray's first surface hit.
 * - `mimicry` (Arora & Singh 2021, "Mid-air drawing of curves on 3D surfaces in virtual reality"):
 *   the first sample is the ray hit; each next sample is the surface point closest to the previous
 *   sample moved by the pen tip's motion, so the stroke reproduces the pen's motion on the surface.
 */
export type ProjectionMethod = 'spraycan' | 'mimicry';

export interface SurfaceProjectorOptions {
  /**
   * Mimicry only: the largest allowed distance, in world units, between the predicted point
   * r_i = q_{i−1} + Δp_i and the surface. Beyond it {@link SurfaceProjector.continueStroke} returns
   * false (the caller pauses the stroke). It also bounds the sample-to-sample jump beyond the pen's
   * own motion: |q_i − q_{i−1}| ≤ |Δp_i| + maxJump. A length of the hand's motion, so it is not scaled with
   * the display scale (SurfaceProjector.worldPerModel). @default Infinity
   */
  maxJump?: number;
}

interface ProjectTarget {
  mesh: Mesh;
  faces: FaceReaders;
  localToModel: Matrix4;
  normalToWorld: Matrix3;
  normalToModel: Matrix3;
}

// Scratch, shared by every projector (single-threaded; no method re-enters another).
const _closest = new ClosestOverMeshes();
const _worldToLocal = new Matrix4();
const _n = new Vector3();

/**
 * Per-frame projection of a pointer onto the model surface, for freehand drawing. Holds one
 * stroke's state ({@link beginStroke} → {@link continueStroke}… → {@link endStroke}); use one
 * projector per simultaneous stroke (e.g. per hand in XR).
 *
 * Nothing here allocates per call: all scratch objects are preallocated, the per-mesh matrices
 * are computed in the constructor and in {@link updateTransforms} (call it after the model moves),
 * and vertex data is read from the typed arrays directly. The BVH queries are {@link PackedBvh}'s,
 * which walk three-mesh-bvh's node buffers without allocating (three-mesh-bvh's own allocate
 * 1–8 KB per query); a mesh with interleaved or normalized positions falls back to three-mesh-bvh.
 *
 * Closest-point queries run in each mesh's local frame and compare distances in world space; with
 * a non-uniform scale in a mesh's transform the local closest point is only an approximation of
 * the world one (scans are placed with rigid or uniformly scaled transforms).
 *
 * Results are {@link SurfaceHit}s: BVH-ordered face index, world and model points, the unit
 * geometric face normal turned towards the pointer, barycentric UV (`hasUV` false without a `uv`
 * attribute) and `distance`: from the ray origin for ray hits, from the query point for
 * closest-point results (for mimicry |r_i − q_i|).
 */
export class SurfaceProjector {
  /** The first-hit picker used by `spraycan` and the first point of every stroke. */
  readonly picker: SurfacePicker;
  /** See {@link SurfaceProjectorOptions.maxJump}; may be changed between frames. */
  maxJump: number;

  private readonly targets: ProjectTarget[];
  /** The meshes as the closest-point search sees them: local ↔ world maps (same order as targets). */
  private readonly closestMeshes: ClosestMesh[];
  private readonly modelInverse = new Matrix4();
  /** World units per model unit (the display scale): converts model-space lengths for world-space queries. */
  worldPerModel = 1;
  private searchLimit = Infinity;

  // Stroke state.
  private active = false;
  private strokeMethod: ProjectionMethod = 'spraycan';
  private usesPenTip = false;
  /** Mouse mimicry: distance of the stroke's first hit along its ray, the virtual pen tip's depth. */
  private depth = 0;
  private readonly prevPen = new Vector3();
  private readonly prevSurface = new Vector3();
  private readonly pen = new Vector3();
  private readonly predicted = new Vector3();

  constructor(
    meshes: readonly Mesh[],
    private readonly modelRoot: Object3D,
    options: SurfaceProjectorOptions = {},
  ) {
    this.maxJump = options.maxJump ?? Infinity;
    this.picker = new SurfacePicker(meshes, modelRoot);
    this.closestMeshes = meshes.map((mesh) => {
      const geometry = mesh.geometry;
      const bvh = geometry.boundsTree as MeshBVH | undefined;
      if (!bvh) throw new Error(`SurfaceProjector: mesh "${mesh.name}" has no boundsTree.`);
      if (!geometry.boundingBox) geometry.computeBoundingBox();
      return new ClosestMesh(new PackedBvh(bvh), geometry.boundingBox!);
    });
    this.targets = meshes.map((mesh) => ({
      mesh,
      faces: faceReadersOf(mesh.geometry),
      localToModel: new Matrix4(),
      normalToWorld: new Matrix3(),
      normalToModel: new Matrix3(),
    }));
    this.updateTransforms();
  }

  get meshCount(): number {
    return this.targets.length;
  }

  /** True between a successful {@link beginStroke} and {@link endStroke}. */
  get strokeActive(): boolean {
    return this.active;
  }

  get method(): ProjectionMethod {
    return this.strokeMethod;
  }

  /**
   * The pen tip of the last accepted mimicry sample, world space (for the mouse, the virtual pen
   * tip). Read-only; overwritten by the next call.
   */
  get penTipWorld(): Readonly<Vector3> {
    return this.prevPen;
  }

  /** Re-reads the model's and meshes' world matrices; call after the model (or the display pivot) moves. */
  updateTransforms(): void {
    this.picker.updateTransforms(); // also updates the world matrices of the model root and its ancestors
    this.modelInverse.copy(this.modelRoot.matrixWorld).invert();
    this.worldPerModel = this.modelRoot.matrixWorld.getMaxScaleOnAxis();
    for (let i = 0; i < this.targets.length; i++) {
      const t = this.targets[i];
      const localToWorld = t.mesh.matrixWorld;
      _worldToLocal.copy(localToWorld).invert();
      // The stretch bounds world distance → local distance for the BVH search.
      this.closestMeshes[i].setTransform(localToWorld.elements, _worldToLocal.elements, maxStretch(_worldToLocal));
      t.localToModel.multiplyMatrices(this.modelInverse, localToWorld);
      t.normalToWorld.getNormalMatrix(localToWorld);
      t.normalToModel.getNormalMatrix(t.localToModel);
    }
  }

  /** Converts a world ray to model space (origin, unit direction) for recording. */
  rayToModel(rayWorld: Ray, originOut: Vector3, directionOut: Vector3): void {
    originOut.copy(rayWorld.origin).applyMatrix4(this.modelInverse);
    directionOut.copy(rayWorld.direction).transformDirection(this.modelInverse);
  }

  /**
   * Spraycan: the ray's first surface hit, normal facing the ray ({@link SurfacePicker.pick}).
   * False when the ray misses or is not finite (NaN, Infinity, zero direction).
   */
  pick(rayWorld: Ray, out: SurfaceHit): boolean {
    if (!validRay(rayWorld)) return false;
    return this.picker.pick(rayWorld, out);
  }

  /**
   * The surface point closest to `pointWorld` over every mesh, within `maxDistance` (world units).
   * The normal is the face's geometric (winding) normal, not yet turned: see {@link faceToward}.
   * `distance` = world distance from `pointWorld`. False when nothing is that close or the input
   * is not finite.
   */
  closestPoint(pointWorld: Vector3, out: SurfaceHit, maxDistance = Infinity): boolean {
    this.searchLimit = maxDistance;
    return this.closestWithinLimit(pointWorld, out);
  }

  /**
   * {@link closestPoint} within `searchLimit`. The limit travels in a field, not an argument: V8
   * boxes a fractional number passed to a call it does not inline, an allocation per call.
   */
  private closestWithinLimit(pointWorld: Vector3, out: SurfaceHit): boolean {
    _closest.point.copy(pointWorld);
    _closest.maxDistance = this.searchLimit;
    if (!_closest.search(this.closestMeshes)) return false;
    const t = this.targets[_closest.mesh];
    out.meshIndex = _closest.mesh;
    out.faceIndex = _closest.face;
    out.distance = _closest.distance;
    out.pointWorld.copy(_closest.found);
    out.pointModel.copy(_closest.local).applyMatrix4(t.localToModel);
    this.fillFace(t, _closest.face, _closest.local, out);
    return true;
  }

  /** Turns the hit's normals (world and model together) so that the world normal faces `pointWorld`. */
  faceToward(hit: SurfaceHit, pointWorld: Vector3): void {
    const n = hit.normalWorld;
    const p = hit.pointWorld;
    if (n.x * (pointWorld.x - p.x) + n.y * (pointWorld.y - p.y) + n.z * (pointWorld.z - p.z) < 0) {
      hit.normalWorld.negate();
      hit.normalModel.negate();
    }
  }

  /** Turns the hit's normals so that the world normal has a non-negative component along `directionWorld`. */
  faceAlong(hit: SurfaceHit, directionWorld: Vector3): void {
    const n = hit.normalWorld;
    if (n.x * directionWorld.x + n.y * directionWorld.y + n.z * directionWorld.z < 0) {
      hit.normalWorld.negate();
      hit.normalModel.negate();
    }
  }

  /**
   * Starts a stroke and fills its first sample by ray (both methods). Returns false, leaving no
   * stroke active, when the ray misses or an input is not finite.
   *
   * - Mouse: pass the pointer ray and no pen tip. Mimicry then uses a *virtual pen tip*
   *   p_i = ray_i.origin + unit(ray_i.direction) · d0, where d0 is the distance of this first hit
   *   along the first ray: the point at the stroke's starting depth along the current mouse ray.
   * - XR: pass the pointing ray and the pen tip (fingertip or controller tip, world space); p_0 is
   *   that pen tip and every {@link continueStroke} must pass the current one. With a pen tip and
   *   no ray, mimicry starts at the surface point closest to the pen tip (within `maxJump`).
   */
  beginStroke(
    method: ProjectionMethod,
    rayWorld: Ray | null,
    out: SurfaceHit,
    penTipWorld: Vector3 | null = null,
  ): boolean {
    this.active = false;
    this.strokeMethod = method;
    if (penTipWorld && !finite3(penTipWorld)) return false;
    if (rayWorld) {
      if (!this.pick(rayWorld, out)) return false;
      this.depth = out.distance;
    } else if (method === 'mimicry' && penTipWorld) {
      if (!this.closestPoint(penTipWorld, out, this.maxJump)) return false;
      this.faceToward(out, penTipWorld);
      this.depth = 0;
    } else {
      return false;
    }
    this.usesPenTip = penTipWorld !== null;
    // For the mouse, the virtual pen tip at the first hit's depth is the hit itself.
    this.prevPen.copy(penTipWorld ?? out.pointWorld);
    this.prevSurface.copy(out.pointWorld);
    this.active = true;
    return true;
  }

  /**
   * The next sample of the active stroke; false when there is none this frame (the caller pauses
   * the stroke and may keep calling: the stroke stays active).
   *
   * - spraycan: the ray's first hit; false when it misses.
   * - mimicry: r_i = q_{i−1} + (p_i − p_{i−1}), q_i = the surface point closest to r_i; the normal
   *   faces the ray origin when a ray is given, else the pen tip. False when r_i is farther than
   *   `maxJump` from the surface; then the previous sample and pen tip are kept, so the pen's offset
   *   to the stroke is preserved and the stroke resumes when the pen comes back.
   *
   * Mouse strokes pass the current ray (the virtual pen tip is derived from it, see
   * {@link beginStroke}); XR strokes pass the pen tip and optionally a ray. Non-finite inputs → false.
   */
  continueStroke(rayWorld: Ray | null, out: SurfaceHit, penTipWorld: Vector3 | null = null): boolean {
    if (!this.active) return false;
    if (this.strokeMethod === 'spraycan') return rayWorld !== null && this.pick(rayWorld, out);
    if (rayWorld && !validRay(rayWorld)) return false;
    const pen = this.pen;
    if (this.usesPenTip) {
      if (!penTipWorld || !finite3(penTipWorld)) return false;
      pen.copy(penTipWorld);
    } else {
      if (!rayWorld) return false;
      const d = rayWorld.direction;
      const scale = this.depth / Math.sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      pen.x = rayWorld.origin.x + d.x * scale;
      pen.y = rayWorld.origin.y + d.y * scale;
      pen.z = rayWorld.origin.z + d.z * scale;
    }
    const r = this.predicted.subVectors(pen, this.prevPen).add(this.prevSurface);
    if (!finite3(r)) return false;
    // q_{i−1} is a surface point |Δp| from r, so the closest one is at most that far: a tight,
    // exact bound for the BVH search (with a margin for rounding; retried unbounded if it fails).
    const mx = pen.x - this.prevPen.x;
    const my = pen.y - this.prevPen.y;
    const mz = pen.z - this.prevPen.z;
    const moved = Math.sqrt(mx * mx + my * my + mz * mz);
    const bound = moved * (1 + 1e-6) + 1e-9 * (1 + Math.abs(r.x) + Math.abs(r.y) + Math.abs(r.z));
    let found = false;
    if (bound < this.maxJump) {
      this.searchLimit = bound;
      found = this.closestWithinLimit(r, out);
    }
    if (!found) {
      this.searchLimit = this.maxJump;
      found = this.closestWithinLimit(r, out);
    }
    if (!found) return false;
    this.faceToward(out, rayWorld ? rayWorld.origin : pen);
    this.prevPen.copy(pen);
    this.prevSurface.copy(out.pointWorld);
    return true;
  }

  /** Ends the stroke; {@link continueStroke} returns false until the next {@link beginStroke}. */
  endStroke(): void {
    this.active = false;
  }

  /** Normal (geometric, unit) and barycentric UV of face `face` at the local point `p`. */
  private fillFace(t: ProjectTarget, face: number, p: Vector3, out: SurfaceHit): void {
    out.hasUV = sampleFace(t.faces, face, p, _n, out.uv);
    out.normalWorld.copy(_n).applyMatrix3(t.normalToWorld);
    normalizeInPlace(out.normalWorld);
    out.normalModel.copy(_n).applyMatrix3(t.normalToModel);
    normalizeInPlace(out.normalModel);
  }
}

function finite3(v: Vector3): boolean {
  return Number.isFinite(v.x) && Number.isFinite(v.y) && Number.isFinite(v.z);
}

function validRay(ray: Ray): boolean {
  return finite3(ray.origin) && finite3(ray.direction) && ray.direction.lengthSq() > 0;
}

/**
 * The spectral norm (largest singular value) of the matrix's linear 3×3 part, with a small margin
 * so that it is an upper bound: the most a world distance can grow when mapped to local space.
 * Largest eigenvalue of the symmetric Gram matrix AᵀA, closed form (trigonometric solution).
 */
function maxStretch(m: Matrix4): number {
  const e = m.elements; // column-major: column j is e[4j..4j+2]
  const c0x = e[0];
  const c0y = e[1];
  const c0z = e[2];
  const c1x = e[4];
  const c1y = e[5];
  const c1z = e[6];
  const c2x = e[8];
  const c2y = e[9];
  const c2z = e[10];
  const g00 = c0x * c0x + c0y * c0y + c0z * c0z;
  const g11 = c1x * c1x + c1y * c1y + c1z * c1z;
  const g22 = c2x * c2x + c2y * c2y + c2z * c2z;
  const g01 = c0x * c1x + c0y * c1y + c0z * c1z;
  const g02 = c0x * c2x + c0y * c2y + c0z * c2z;
  const g12 = c1x * c2x + c1y * c2y + c1z * c2z;
  const offDiagonal = g01 * g01 + g02 * g02 + g12 * g12;
  let lambda: number;
  const q = (g00 + g11 + g22) / 3;
  if (offDiagonal <= 1e-30 * q * q) {
    lambda = Math.max(g00, g11, g22);
  } else {
    const p = Math.sqrt(((g00 - q) ** 2 + (g11 - q) ** 2 + (g22 - q) ** 2 + 2 * offDiagonal) / 6);
    const b00 = (g00 - q) / p;
    const b11 = (g11 - q) / p;
    const b22 = (g22 - q) / p;
    const b01 = g01 / p;
    const b02 = g02 / p;
    const b12 = g12 / p;
    const det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02);
    const phi = Math.acos(Math.min(1, Math.max(-1, det / 2))) / 3;
    lambda = q + 2 * p * Math.cos(phi);
  }
  const stretch = Math.sqrt(lambda) * (1 + 1e-6);
  // A degenerate (non-invertible) transform: no pruning rather than wrong pruning.
  return Number.isFinite(stretch) && stretch > 0 ? stretch : Infinity;
}
