/**
 * Structural orientation of a trace: the best-fit plane of its points (the eigenvectors of their covariance) as
 * dip and dip direction, with the quality figures that say whether the trace defines a plane at all — the
 * method of CloudCompare's Compass plugin (Thiele et al. 2017) and of Fernández (2005).
 *
 * Eigenvalues λ1 ≥ λ2 ≥ λ3 of the covariance: the normal is λ3's eigenvector. A straight trace has λ2 ≈ λ3 (any
 * plane through the line fits it), a trace lying in a flat surface defines that surface's plane, not the
 * structure's; both are refused with a reason instead of numbers.
 *
 * Pure: no three.js, no DOM.
 */

export type Vec3 = readonly [number, number, number];

/** Which way is up and north in the model's axes (unit or not: they are normalized and made orthogonal). */
export interface OrientationAxes {
  up: Vec3;
  north: Vec3;
}

/** glTF and the generated rock: up +Y, north −Z (so east is +X). */
export const Y_UP_AXES: OrientationAxes = { up: [0, 1, 0], north: [0, 0, -1] };
/** East-north-up files (most georeferenced OBJ/PLY scans): up +Z, north +Y. */
export const Z_UP_AXES: OrientationAxes = { up: [0, 0, 1], north: [0, 1, 0] };

export interface PlaneFit {
  centroid: [number, number, number];
  /** Unit normal of the best-fit plane, pointing up (n · up ≥ 0). */
  normal: [number, number, number];
  /** Covariance eigenvalues, largest first (model units²). */
  eigenvalues: [number, number, number];
  /** Dip, degrees 0–90: the angle between the plane and the horizontal. */
  dip: number;
  /** Dip direction, degrees 0–360 clockwise from north: the azimuth the plane descends towards. */
  dipDirection: number;
  /** (λ1 − λ2) / λ1: near 1 for a straight line. */
  linearity: number;
  /** (λ2 − λ3) / λ1: near 1 for points spread over a plane, near 0 for a line or a blob. */
  planarity: number;
  /** ln(λ2 / λ3): how much better the plane fits than any other through the trace's main direction. */
  strength: number;
  /** Why the plane is not the structure's, or null when it is defined. */
  undefinedReason: string | null;
}

export interface PlaneFitOptions {
  /**
   * Below this strength ln(λ2 / λ3) the trace does not pick out one plane (a straight or nearly straight trace).
   * @default 1.5 (λ2 at least 4.5 × λ3)
   */
  minStrength?: number;
  /**
   * The mean surface normal along the trace: a plane within this angle of the surface (degrees) is the surface's
   * own plane (a trace drawn on a flat face), not the structure's.
   */
  surfaceNormal?: Vec3;
  /** @default 10 */
  minAngleToSurfaceDeg?: number;
}

/**
 * The best-fit plane of `points` (xyz stride 3, at least 3 points) and its orientation in `axes`. Throws on fewer
 * than 3 points or non-finite coordinates; returns `undefinedReason` for traces that define no plane.
 */
export function fitPlane(
  points: Float64Array | readonly number[],
  axes: OrientationAxes,
  options: PlaneFitOptions = {},
): PlaneFit {
  const n = Math.floor(points.length / 3);
  if (n < 3) throw new RangeError(`fitPlane: a plane needs at least 3 points (got ${n})`);
  let cx = 0;
  let cy = 0;
  let cz = 0;
  for (let i = 0; i < 3 * n; i += 3) {
    if (!Number.isFinite(points[i]) || !Number.isFinite(points[i + 1]) || !Number.isFinite(points[i + 2]))
      throw new RangeError(`fitPlane: point ${i / 3} is not finite`);
    cx += points[i];
    cy += points[i + 1];
    cz += points[i + 2];
  }
  cx /= n;
  cy /= n;
  cz /= n;
  // Covariance about the centroid (subtracting first keeps UTM-sized coordinates exact).
  let xx = 0;
  let xy = 0;
  let xz = 0;
  let yy = 0;
  let yz = 0;
  let zz = 0;
  for (let i = 0; i < 3 * n; i += 3) {
    const x = points[i] - cx;
    const y = points[i + 1] - cy;
    const z = points[i + 2] - cz;
    xx += x * x;
    xy += x * y;
    xz += x * z;
    yy += y * y;
    yz += y * z;
    zz += z * z;
  }
  const { values, vectors } = symmetricEigen3([xx / n, xy / n, xz / n, yy / n, yz / n, zz / n]);
  const [l1, l2, l3] = values;
  const up = normalize(axes.up);
  let normal = vectors[2];
  if (dot(normal, up) < 0) normal = [-normal[0], -normal[1], -normal[2]];
  const { dip, dipDirection } = orientationOfNormal(normal, axes);
  const minStrength = options.minStrength ?? 1.5;
  const tiny = Number.EPSILON * Math.max(l1, Number.MIN_VALUE) * 16;
  const strength = Math.log(Math.max(l2, tiny) / Math.max(l3, tiny));
  let undefinedReason: string | null = null;
  if (l1 <= tiny) undefinedReason = 'the trace is a single point';
  else if (strength < minStrength)
    undefinedReason = `the trace is nearly straight: it does not pick out one plane (strength ${strength.toFixed(2)} < ${minStrength})`;
  else if (options.surfaceNormal) {
    const s = normalize(options.surfaceNormal);
    const angle = (Math.acos(Math.min(1, Math.abs(dot(normal, s)))) * 180) / Math.PI;
    const limit = options.minAngleToSurfaceDeg ?? 10;
    if (angle < limit)
      undefinedReason = `the trace lies in the surface's own plane (${angle.toFixed(1)}° from it): that is the face's orientation, not the structure's`;
  }
  return {
    centroid: [cx, cy, cz],
    normal,
    eigenvalues: [l1, l2, l3],
    dip,
    dipDirection,
    linearity: l1 > 0 ? (l1 - l2) / l1 : 0,
    planarity: l1 > 0 ? (l2 - l3) / l1 : 0,
    strength,
    undefinedReason,
  };
}

/** Dip and dip direction (degrees) of a plane with this normal (either sense) in `axes`. */
export function orientationOfNormal(normal: Vec3, axes: OrientationAxes): { dip: number; dipDirection: number } {
  const up = normalize(axes.up);
  // North made horizontal (orthogonal to up), east = north × up (right-handed east-north-up).
  const along = dot(axes.north, up);
  const north = normalize([
    axes.north[0] - along * up[0],
    axes.north[1] - along * up[1],
    axes.north[2] - along * up[2],
  ]);
  const east = cross(north, up);
  let n = normalize(normal);
  if (dot(n, up) < 0) n = [-n[0], -n[1], -n[2]];
  const dip = (Math.acos(Math.min(1, Math.max(-1, dot(n, up)))) * 180) / Math.PI;
  // The upward normal leans towards where the plane goes down: its horizontal part points down-dip.
  const e = dot(n, east);
  const nn = dot(n, north);
  let dipDirection = (Math.atan2(e, nn) * 180) / Math.PI;
  if (dipDirection < 0) dipDirection += 360;
  if (Math.hypot(e, nn) < 1e-12) dipDirection = 0; // horizontal plane: no dip direction
  // 359.99999999999994 is north too.
  return { dip, dipDirection: dipDirection >= 360 - 1e-9 ? 0 : dipDirection };
}

/**
 * Eigenvalues (descending) and unit eigenvectors of the symmetric 3×3 matrix [xx xy xz; xy yy yz; xz yz zz], by
 * cyclic Jacobi rotations (exact to rounding for 3×3, no special cases for repeated eigenvalues).
 */
export function symmetricEigen3(m: readonly [number, number, number, number, number, number]): {
  values: [number, number, number];
  vectors: [[number, number, number], [number, number, number], [number, number, number]];
} {
  const a = [
    [m[0], m[1], m[2]],
    [m[1], m[3], m[4]],
    [m[2], m[4], m[5]],
  ];
  const v = [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
  ];
  for (let sweep = 0; sweep < 50; sweep++) {
    const off = a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2;
    if (off <= 1e-30 * (a[0][0] ** 2 + a[1][1] ** 2 + a[2][2] ** 2 + 1e-300)) break;
    for (const [p, q] of [
      [0, 1],
      [0, 2],
      [1, 2],
    ] as const) {
      if (a[p][q] === 0) continue;
      const theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
      const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
      const c = 1 / Math.sqrt(t * t + 1);
      const s = t * c;
      for (let k = 0; k < 3; k++) {
        const akp = a[k][p];
        const akq = a[k][q];
        a[k][p] = c * akp - s * akq;
        a[k][q] = s * akp + c * akq;
      }
      for (let k = 0; k < 3; k++) {
        const apk = a[p][k];
        const aqk = a[q][k];
        a[p][k] = c * apk - s * aqk;
        a[q][k] = s * apk + c * aqk;
      }
      for (let k = 0; k < 3; k++) {
        const vkp = v[k][p];
        const vkq = v[k][q];
        v[k][p] = c * vkp - s * vkq;
        v[k][q] = s * vkp + c * vkq;
      }
    }
  }
  const order = [0, 1, 2].sort((i, j) => a[j][j] - a[i][i]);
  const values = order.map((i) => a[i][i]) as [number, number, number];
  const vectors = order.map((i) => normalize([v[0][i], v[1][i], v[2][i]])) as [
    [number, number, number],
    [number, number, number],
    [number, number, number],
  ];
  return { values, vectors };
}

function dot(a: Vec3, b: Vec3): number {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

function cross(a: Vec3, b: Vec3): [number, number, number] {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

function normalize(v: Vec3): [number, number, number] {
  const l = Math.hypot(v[0], v[1], v[2]);
  if (!(l > 0)) throw new RangeError('orientation: a direction must not be zero');
  return [v[0] / l, v[1] / l, v[2] / l];
}
