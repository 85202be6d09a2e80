/**
 * The orientation that turns a target ray at rest (−Z) towards the unit direction (dx, dy, dz): a yaw about +Y,
 * then a pitch about the turned +X, so the ray keeps no roll (a hand or controller aiming naturally). Writes into
 * `out` and returns it (nothing allocated: the XR frame bench calls it every frame).
 */
export function aimQuaternion<T extends { x: number; y: number; z: number; w: number }>(
  dx: number,
  dy: number,
  dz: number,
  out: T,
): T {
  const yaw = Math.atan2(-dx, -dz);
  const pitch = Math.asin(Math.max(-1, Math.min(1, dy)));
  const cy = Math.cos(yaw / 2);
  const sy = Math.sin(yaw / 2);
  const cp = Math.cos(pitch / 2);
  const sp = Math.sin(pitch / 2);
  // q = q_yaw · q_pitch
  out.x = cy * sp;
  out.y = sy * cp;
  out.z = -sy * sp;
  out.w = cy * cp;
  return out;
}
