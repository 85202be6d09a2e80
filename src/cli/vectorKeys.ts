import type { CsvVector } from '../core/csv/strokesCsvFormat';
import { type ModelFrame, modelToFile } from '../core/georef/modelFrame';
import { K, KEY_STRIDE, type VectorCurve } from '../core/vectorize/types';

/**
 * Keys between the vectorizer's records (stride {@link KEY_STRIDE}: position, normal, mesh, face) and the
 * CSV's columns (x, y, z and nx, ny, nz). Positions are copied as they are (the vectorizer's space).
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

/** True when the frame's offset is zero: file space is model space, and nothing needs converting. */
function noOffset(frame: ModelFrame): boolean {
  return frame.offset[0] === 0 && frame.offset[1] === 0 && frame.offset[2] === 0;
}

/**
 * File-space points (xyz stride 3, float64, as CSV x, y, z are) in model space: minus the frame's offset.
 * The same array when the offset is zero, so that a near model's numbers are untouched.
 */
export function pointsToModel(points: Float64Array, frame: ModelFrame): Float64Array {
  if (noOffset(frame)) return points;
  const out = new Float64Array(points.length);
  for (let i = 0; i < points.length; i++) out[i] = points[i] - frame.offset[i % 3];
  return out;
}

/** Model-space points (xyz stride 3) in file space ({@link modelToFile}); the same array at offset zero. */
export function pointsToFile(points: Float64Array, frame: ModelFrame): Float64Array {
  if (noOffset(frame)) return points;
  const out = new Float64Array(points.length);
  const p = [0, 0, 0];
  for (let i = 0; i + 2 < points.length; i += 3) {
    modelToFile(frame, points[i], points[i + 1], points[i + 2], p);
    out.set(p, i);
  }
  return out;
}

/** A model-space vector (keys and curve) in file space; normals need no change. Itself at offset zero. */
export function vectorToFile(vector: CsvVector, frame: ModelFrame): CsvVector {
  if (noOffset(frame)) return vector;
  return { ...vector, keys: pointsToFile(vector.keys, frame), curve: pointsToFile(vector.curve, frame) };
}
