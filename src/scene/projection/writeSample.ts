import type { Vector3 } from 'three';
import { S, type SampleBuffer } from '../../core/document/samples';
import type { SurfaceHit } from '../picking/SurfacePicker';

/**
 * Appends one sample to `buffer`: the hit's model-space point, normal, UV (NaN when the mesh has
 * none), mesh and face, plus the pointer ray in model space (see SurfaceProjector.rayToModel; the
 * direction is stored unit length), `tMs` since the stroke started, `pressure` (clamped to 0..1,
 * 0.5 when not finite: the device reports none) and whether gap filling inserted it.
 * Allocation-free except when the buffer grows. Returns the sample's base offset into `buffer.raw`.
 */
export function writeSample(
  buffer: SampleBuffer,
  hit: SurfaceHit,
  rayModelOrigin: Vector3,
  rayModelDir: Vector3,
  tMs: number,
  pressure: number,
  filled: boolean,
): number {
  const base = buffer.appendSlot();
  const d = buffer.raw; // read after appendSlot: growing replaces the array
  d[base + S.px] = hit.pointModel.x;
  d[base + S.py] = hit.pointModel.y;
  d[base + S.pz] = hit.pointModel.z;
  d[base + S.nx] = hit.normalModel.x;
  d[base + S.ny] = hit.normalModel.y;
  d[base + S.nz] = hit.normalModel.z;
  d[base + S.u] = hit.hasUV ? hit.uv.x : Number.NaN;
  d[base + S.v] = hit.hasUV ? hit.uv.y : Number.NaN;
  d[base + S.ox] = rayModelOrigin.x;
  d[base + S.oy] = rayModelOrigin.y;
  d[base + S.oz] = rayModelOrigin.z;
  const length = Math.sqrt(rayModelDir.x ** 2 + rayModelDir.y ** 2 + rayModelDir.z ** 2);
  const scale = length > 0 && Number.isFinite(length) ? 1 / length : 1;
  d[base + S.dx] = rayModelDir.x * scale;
  d[base + S.dy] = rayModelDir.y * scale;
  d[base + S.dz] = rayModelDir.z * scale;
  d[base + S.t] = tMs;
  d[base + S.pressure] = Number.isFinite(pressure) ? Math.min(1, Math.max(0, pressure)) : 0.5;
  d[base + S.mesh] = hit.meshIndex;
  d[base + S.face] = hit.faceIndex;
  d[base + S.filled] = filled ? 1 : 0;
  return base;
}
