import { type Box3, DoubleSide, Matrix3, Matrix4, type Mesh, type Object3D, Ray, Vector2, Vector3 } from 'three';
import type { MeshBVH } from 'three-mesh-bvh';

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
  bvh: MeshBVH;
  localBox: Box3;
  worldToLocal: Matrix4;
  localToModel: Matrix4;
  normalToWorld: Matrix3;
  normalToModel: Matrix3;
}

const _localRay = new Ray();
const _v = new Vector3();

/**
 * First-hit surface picking over every mesh of a model with three-mesh-bvh. Back faces count,
 * because scans are open shells seen from both sides. Call {@link updateTransforms} after the
 * model moves; picking itself reuses its scratch objects (three-mesh-bvh still allocates one
 * small result per mesh that is hit).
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
        bvh,
        localBox: mesh.geometry.boundingBox!.clone(),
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

  updateTransforms(): void {
    this.modelRoot.updateMatrixWorld(true);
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
      const hit = t.bvh.raycastFirst(_localRay, DoubleSide, 0, Infinity);
      if (!hit) continue;
      _v.copy(hit.point).applyMatrix4(t.mesh.matrixWorld);
      const distance = _v.distanceTo(rayWorld.origin);
      if (distance >= best) continue;
      best = distance;
      out.meshIndex = i;
      out.faceIndex = hit.faceIndex ?? -1;
      out.distance = distance;
      out.pointWorld.copy(_v);
      out.pointModel.copy(hit.point).applyMatrix4(t.localToModel);
      const faceNormal = hit.face!.normal;
      out.normalWorld.copy(faceNormal).applyMatrix3(t.normalToWorld).normalize();
      out.normalModel.copy(faceNormal).applyMatrix3(t.normalToModel).normalize();
      if (out.normalWorld.dot(rayWorld.direction) > 0) {
        out.normalWorld.negate();
        out.normalModel.negate();
      }
      out.hasUV = Boolean(hit.uv);
      if (hit.uv) out.uv.copy(hit.uv);
    }
    return best < Infinity;
  }
}
