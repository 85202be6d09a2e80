import { type LoadedModel, loadModel } from '../../../src/scene/loading/loadModel';
import { bytesOf } from '../../helpers/fixtures';
import { buildGlb } from '../../helpers/glb';
import { nodeServices } from '../../helpers/nodeServices';

/** A unit square in the XY plane, UV = (x, y), normal +Z, as two triangles. */
export const QUAD = {
  positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]),
  normals: new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1]),
  uvs: new Float32Array([0, 0, 1, 0, 1, 1, 0, 1]),
  index: new Uint32Array([0, 1, 2, 0, 2, 3]),
};

/** Quads as a GLB (no material: GLTFLoader's default, white), one node per translation. */
export function loadQuadGlb(parts: { name: string; translation?: [number, number, number] }[]): Promise<LoadedModel> {
  const glb = buildGlb(parts.map((p) => ({ ...QUAD, name: p.name, translation: p.translation })));
  return loadModel({ kind: 'bytes', name: 'quads.glb', bytes: glb }, nodeServices());
}

/** The same quad as OBJ, with its own texture coordinates (OBJ's v runs up). */
export function loadQuadObj(name: string): Promise<LoadedModel> {
  const text = [
    `o ${name}`,
    'v 0 0 0',
    'v 1 0 0',
    'v 1 1 0',
    'v 0 1 0',
    'vt 0 0',
    'vt 1 0',
    'vt 1 1',
    'vt 0 1',
    'f 1/1 2/2 3/3',
    'f 1/1 3/3 4/4',
    '',
  ].join('\n');
  return loadModel({ kind: 'bytes', name: 'quad.obj', bytes: bytesOf(text) }, nodeServices());
}
