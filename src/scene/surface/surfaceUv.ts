import { Matrix4, Vector2, Vector3 } from 'three';
import type { SurfacePoint } from '../../core/surface/SurfaceQuery';
import type { LoadedModel } from '../loading/loadModel';
import { type FaceReaders, faceReadersOf, sampleFace } from './faceAttributes';

/**
 * The texture coordinate at a model-space surface point (its mesh and BVH-ordered face known): the face's
 * barycentric UV, as the picker computes it for live strokes. [NaN, NaN] when the mesh has no UVs. For
 * re-projected and imported points, so that they paint where live ones would.
 */
export function surfaceUvReader(
  model: Pick<LoadedModel, 'root' | 'meshes'>,
): (p: SurfacePoint, out: [number, number]) => void {
  model.root.updateMatrixWorld(true);
  const modelToRoot = model.root.matrixWorld;
  const readers: FaceReaders[] = [];
  const modelToLocal: Matrix4[] = [];
  for (const mesh of model.meshes) {
    readers.push(faceReadersOf(mesh.geometry));
    // local = mesh.matrixWorld⁻¹ · root.matrixWorld · model
    modelToLocal.push(new Matrix4().copy(mesh.matrixWorld).invert().multiply(modelToRoot));
  }
  const local = new Vector3();
  const normal = new Vector3();
  const uv = new Vector2();
  return (p, out) => {
    const r = readers[p.mesh];
    if (!r || p.face < 0) {
      out[0] = out[1] = Number.NaN;
      return;
    }
    local.set(p.x, p.y, p.z).applyMatrix4(modelToLocal[p.mesh]);
    const hasUv = sampleFace(r, p.face, local, normal, uv);
    out[0] = hasUv ? uv.x : Number.NaN;
    out[1] = hasUv ? uv.y : Number.NaN;
  };
}
