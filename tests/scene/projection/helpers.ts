import { type BufferGeometry, DoubleSide, Group, Mesh, MeshBasicMaterial, Vector3 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import type { SurfaceHit } from '../../../src/scene/picking/SurfacePicker';

/** A mesh with a default-options BVH (which reorders the index, as loadModel's does). */
export function bvhMesh(geometry: BufferGeometry): Mesh {
  geometry.boundsTree = new MeshBVH(geometry);
  geometry.computeBoundingBox();
  return new Mesh(geometry, new MeshBasicMaterial({ side: DoubleSide }));
}

export function rootOf(...meshes: Mesh[]): Group {
  const root = new Group();
  root.add(...meshes);
  root.updateMatrixWorld(true);
  return root;
}

export function expectFiniteHit(hit: SurfaceHit): void {
  const values = [
    hit.distance,
    ...hit.pointWorld.toArray(),
    ...hit.pointModel.toArray(),
    ...hit.normalWorld.toArray(),
    ...hit.normalModel.toArray(),
    ...hit.uv.toArray(),
  ];
  for (const v of values) if (!Number.isFinite(v)) throw new Error(`non-finite value in hit: ${values}`);
}

/** Distance from p to the segment [a, b]. */
export function distanceToSegment(p: Vector3, a: Vector3, b: Vector3): number {
  const ab = new Vector3().subVectors(b, a);
  const t = Math.min(1, Math.max(0, new Vector3().subVectors(p, a).dot(ab) / ab.lengthSq()));
  return a.clone().addScaledVector(ab, t).distanceTo(p);
}
