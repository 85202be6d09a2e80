import { Vector3 } from 'three';
import { SurfaceHit } from '../picking/SurfacePicker';
import type { SurfaceProjector } from './SurfaceProjector';

/** Most points one {@link fillGap} call emits, so that a pathological input cannot hang a frame. */
export const MAX_GAP_POINTS = 2048;

const _q = new Vector3();
const _e = new Vector3();
const _r = new Vector3();
const _n0 = new Vector3();
const _n1 = new Vector3();
const _prevNormal = new Vector3();
const _facing = new Vector3();
const _hit = new SurfaceHit();

/**
 * Fills the gap between two consecutive stroke samples with points ON the surface, so painting
 * stays continuous when the pointer moves faster than the brush: the chain `from`, emitted points…,
 * `to` has every link at most `step` long (pass brush radius / 2). Endpoints are not emitted.
 *
 * Method: a sub-stepped surface walk. From q = `from` towards e = `to`, repeat
 * r = q + (e − q) / ⌈|e − q| / step⌉, q ← the surface point closest to r, until q is within one
 * step of e. Chosen over the paper's section by the plane through both points and the view ray
 * because it uses the same closest-point query as mimicry and so works unchanged across UV seams
 * (it walks in 3D; UVs are read per point), across mesh boundaries (the query spans all meshes),
 * and in XR, where there is no view ray; a plane section would need polyline tracing over several
 * meshes and a choice among its components.
 *
 * Why it stays on the right layer and within `step`: q is a surface point |r − q| = s ≤ step from
 * r, so the closest point q′ is within s of r (the search is bounded by 2s, which also keeps it
 * cheap) and |q′ − q| ≤ 2s. If that link is longer than `step` the sub-step is halved (then
 * 2s ≤ step holds for certain), so the walk can never jump to a surface farther than one step away,
 * such as the back of a thin slab. Each accepted point is strictly closer to e (|e − q′| ≤ |e − r| +
 * s ≤ |e − q|; equality means a stall and ends the walk).
 *
 * Normals face the side of the endpoints' normals blended along the walk (so a crease between, say,
 * a front and a top face keeps the orientation); `distance` is from the walk's query point r.
 *
 * Allocation-free: `emit` receives one reused {@link SurfaceHit}; copy what you keep.
 *
 * @returns true when the chain reached `to` (every link ≤ `step`); false when the walk stopped
 *   early (after `maxPoints`, at a stall, or on non-finite input). Points emitted so far stay emitted.
 */
export function fillGap(
  projector: SurfaceProjector,
  from: SurfaceHit,
  to: SurfaceHit,
  step: number,
  emit: (hit: SurfaceHit) => void,
  maxPoints = MAX_GAP_POINTS,
): boolean {
  if (!(step > 0) || !Number.isFinite(step)) return false;
  _q.copy(from.pointWorld);
  _e.copy(to.pointWorld);
  _n0.copy(from.normalWorld);
  _n1.copy(to.normalWorld);
  _prevNormal.copy(_n0);
  const total = distanceBetween(_q, _e);
  if (!Number.isFinite(total)) return false;
  const tolerance = step * 1e-9;
  let emitted = 0;
  for (;;) {
    const dist = distanceBetween(_q, _e);
    // Within one step, give or take rounding: a gap of a whole number of steps must not end in a point at `to`.
    if (dist <= step + tolerance) return true;
    if (emitted >= maxPoints) return false;
    let stride = dist / Math.ceil(dist / step - 1e-9);
    let accepted = false;
    for (let attempt = 0; attempt < 3 && !accepted; attempt++, stride *= 0.5) {
      _r.subVectors(_e, _q)
        .multiplyScalar(stride / dist)
        .add(_q);
      if (!projector.closestPoint(_r, _hit, 2 * stride)) continue;
      if (distanceBetween(_hit.pointWorld, _q) > step + tolerance) continue;
      accepted = distanceBetween(_hit.pointWorld, _e) < dist - tolerance;
    }
    if (!accepted) return false;
    // Orientation: the endpoint normals blended by progress; the previous normal if they cancel.
    const s = total > 0 ? Math.min(1, Math.max(0, 1 - distanceBetween(_hit.pointWorld, _e) / total)) : 0;
    _facing
      .copy(_n0)
      .multiplyScalar(1 - s)
      .addScaledVector(_n1, s);
    if (_facing.lengthSq() < 1e-12) _facing.copy(_prevNormal);
    projector.faceAlong(_hit, _facing);
    _prevNormal.copy(_hit.normalWorld);
    _q.copy(_hit.pointWorld);
    emitted++;
    emit(_hit);
  }
}

/**
 * |a − b|, one flat function: three's Vector3.distanceTo calls distanceToSquared, two levels V8 did not
 * inline here, and a fractional number returned from a call that is not inlined is boxed (16 bytes per
 * filled point).
 */
function distanceBetween(a: Vector3, b: Vector3): number {
  const dx = a.x - b.x;
  const dy = a.y - b.y;
  const dz = a.z - b.z;
  return Math.sqrt(dx * dx + dy * dy + dz * dz);
}
