import { type Box3, Matrix3, Matrix4, type Mesh, type Object3D, type Ray, Vector2, Vector3 } from 'three';
import type { MeshBVH } from 'three-mesh-bvh';
import { type FaceReaders, faceReadersOf, normalizeInPlace, sampleFace } from '../surface/faceAttributes';
import { BvhHit, PackedBvh, RayQuery } from '../surface/packedBvh';

/** The first surface point along a ray. Vectors are owned by the hit and reused between picks. */
export class SurfaceHit {
  /** Index into the picker's mesh list. */
  meshIndex = -1;
  /** Triangle index in the BVH-ordered index buffer of that mesh. */
  faceIndex = -1;
  /** Distance from the ray origin, in world units. */
  distance = Infinity;
  readonly pointWorld = new Vector3();
  /** The same point in model space: the file's own coordinates and units. */
  readonly pointModel = new Vector3();
  /** Unit geometric normal, turned to face the ray. */
  readonly normalWorld = new Vector3();
  readonly normalModel = new Vector3();
  readonly uv = new Vector2();
  hasUV = false;

  copy(other: SurfaceHit): this {
    this.meshIndex = other.meshIndex;
    this.faceIndex = other.faceIndex;
    this.distance = other.distance;
    this.pointWorld.copy(other.pointWorld);
    this.pointModel.copy(other.pointModel);
    this.normalWorld.copy(other.normalWorld);
    this.normalModel.copy(other.normalModel);
    this.uv.copy(other.uv);
    this.hasUV = other.hasUV;
    return this;
  }
}

interface PickTarget {
  mesh: Mesh;
  bvh: PackedBvh;
  localBox: Box3;
  faces: FaceReaders;
  worldToLocal: Matrix4;
  localToModel: Matrix4;
  normalToWorld: Matrix3;
  normalToModel: Matrix3;
}

const _query = new RayQuery(); // near 0, far ∞
const _localRay = _query.ray;
const _v = new Vector3();
const _n = new Vector3();
const _hit = new BvhHit();

/**
 * First-hit surface picking over every mesh of a model, on their three-mesh-bvh BVHs. Back faces
 * count, because scans are open shells seen from both sides. Call {@link updateTransforms} after
 * the model moves; picking itself allocates nothing ({@link PackedBvh}'s traversal, scratch
 * objects reused, vertex data read from the typed arrays).
 */
export class SurfacePicker {
  private readonly targets: PickTarget[];

  constructor(
    meshes: readonly Mesh[],
    private readonly modelRoot: Object3D,
  ) {
    this.targets = meshes.map((mesh) => {
      const bvh = mesh.geometry.boundsTree as MeshBVH | undefined;
      if (!bvh) throw new Error(`SurfacePicker: mesh "${mesh.name}" has no boundsTree.`);
      if (!mesh.geometry.boundingBox) mesh.geometry.computeBoundingBox();
      return {
        mesh,
        bvh: new PackedBvh(bvh),
        localBox: mesh.geometry.boundingBox!.clone(),
        faces: faceReadersOf(mesh.geometry),
        worldToLocal: new Matrix4(),
        localToModel: new Matrix4(),
        normalToWorld: new Matrix3(),
        normalToModel: new Matrix3(),
      };
    });
    this.updateTransforms();
  }

  get meshCount(): number {
    return this.targets.length;
  }

  /**
   * Re-reads the model's and meshes' world matrices. The model's ancestors are updated first: a placement set
   * on its pivot (a display scale, an XR grab) that nothing has rendered yet is already seen.
   */
  updateTransforms(): void {
    this.modelRoot.updateWorldMatrix(true, true);
    const modelInverse = new Matrix4().copy(this.modelRoot.matrixWorld).invert();
    for (const t of this.targets) {
      t.worldToLocal.copy(t.mesh.matrixWorld).invert();
      t.localToModel.multiplyMatrices(modelInverse, t.mesh.matrixWorld);
      t.normalToWorld.getNormalMatrix(t.mesh.matrixWorld);
      t.normalToModel.getNormalMatrix(t.localToModel);
    }
  }

  /** Fills `out` with the nearest hit of the world-space ray and returns true, or returns false. */
  pick(rayWorld: Ray, out: SurfaceHit): boolean {
    let best = Infinity;
    for (let i = 0; i < this.targets.length; i++) {
      const t = this.targets[i];
      _localRay.copy(rayWorld).applyMatrix4(t.worldToLocal);
      if (!_localRay.intersectsBox(t.localBox)) continue;
      if (!t.bvh.raycastFirst(_query, _hit)) continue;
      _v.copy(_hit.point).applyMatrix4(t.mesh.matrixWorld);
      const o = rayWorld.origin;
      const distance = Math.sqrt((_v.x - o.x) ** 2 + (_v.y - o.y) ** 2 + (_v.z - o.z) ** 2);
      if (distance >= best) continue;
      best = distance;
      out.meshIndex = i;
      out.faceIndex = _hit.faceIndex;
      out.distance = distance;
      out.pointWorld.copy(_v);
      out.pointModel.copy(_hit.point).applyMatrix4(t.localToModel);
      out.hasUV = sampleFace(t.faces, _hit.faceIndex, _hit.point, _n, out.uv);
      out.normalWorld.copy(_n).applyMatrix3(t.normalToWorld);
      normalizeInPlace(out.normalWorld);
      out.normalModel.copy(_n).applyMatrix3(t.normalToModel);
      normalizeInPlace(out.normalModel);
      if (out.normalWorld.dot(rayWorld.direction) > 0) {
        out.normalWorld.negate();
        out.normalModel.negate();
      }
    }
    return best < Infinity;
  }
}
