import type { CsvVector } from '../core/csv/strokesCsvFormat';
import { K, KEY_STRIDE, type VectorCurve } from '../core/vectorize/types';

/**
 * Keys between the vectorizer's records (stride {@link KEY_STRIDE}: position, normal, mesh, face) and the
 * CSV's columns (x, y, z and nx, ny, nz).
 */
export function toCsvVector(curve: VectorCurve): CsvVector {
  const n = curve.keys.length / KEY_STRIDE;
  const keys = new Float64Array(3 * n);
  const keyNormals = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const k = i * KEY_STRIDE;
    keys.set([curve.keys[k + K.x], curve.keys[k + K.y], curve.keys[k + K.z]], 3 * i);
    keyNormals.set([curve.keys[k + K.nx], curve.keys[k + K.ny], curve.keys[k + K.nz]], 3 * i);
  }
  return { keys, keyNormals, curve: curve.curve, closed: curve.closed };
}

/** Key records from CSV keys; the normal is (0, 0, 0) where the file has none, mesh 0, face −1 (unknown). */
export function keyRecordsOf(vector: CsvVector): Float64Array {
  const n = vector.keys.length / 3;
  const out = new Float64Array(KEY_STRIDE * n);
  for (let i = 0; i < n; i++) {
    const k = i * KEY_STRIDE;
    out.set(vector.keys.subarray(3 * i, 3 * i + 3), k + K.x);
    if (vector.keyNormals) out.set(vector.keyNormals.subarray(3 * i, 3 * i + 3), k + K.nx);
    out[k + K.mesh] = 0;
    out[k + K.face] = -1;
  }
  return out;
}
