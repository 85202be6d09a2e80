/**
 * Closed-form surfaces implementing {@link SurfaceQuery}: a plane (optionally bounded to a rectangle) and a
 * sphere. Tests, the metrics and the stroke corpus use them where a scanned mesh would hide the exact
 * answer. Lengths are in model units. Points they return have `mesh` 0 and `face` −1.
 */
import type { Bounds3 } from '../model/inspectMesh';
import type { SurfacePoint, SurfaceQuery } from './SurfaceQuery';

/** A 3-vector as a plain tuple (model units or a direction). */
export type Vec3 = readonly [number, number, number];

/** A rectangle of the plane, centred on the plane's point. */
export interface PlaneRectangle {
  /** Direction of the rectangle's first side; its component along the normal is dropped. */
  uAxis: Vec3;
  /** Half the side length along `uAxis` (model units). */
  halfU: number;
  /** Half the side length along normal × uAxis (model units). */
  halfV: number;
}

export interface PlaneSurfaceOptions {
  /** A point of the plane (model units); the rectangle's centre when bounded. */
  point: Vec3;
  /** The plane's normal (any length > 0); every returned point carries it, normalized. */
  normal: Vec3;
  /** Restricts the surface to a rectangle; unbounded when omitted. */
  rectangle?: PlaneRectangle;
}

/** The plane n·(x − p) = 0, or a rectangle of it. One-sided normal, both faces hit by rays. */
export class PlaneSurface implements SurfaceQuery {
  private readonly px: number;
  private readonly py: number;
  private readonly pz: number;
  private readonly nx: number;
  private readonly ny: number;
  private readonly nz: number;
  /** In-plane unit axes (u, v = n × u) and half extents; halfU = halfV = Infinity when unbounded. */
  private readonly u: [number, number, number];
  private readonly v: [number, number, number];
  private readonly halfU: number;
  private readonly halfV: number;

  constructor(options: PlaneSurfaceOptions) {
    const [px, py, pz] = options.point;
    const n = normalize(options.normal);
    this.px = px;
    this.py = py;
    this.pz = pz;
    this.nx = n[0];
    this.ny = n[1];
    this.nz = n[2];
    const rect = options.rectangle;
    // Without a rectangle any in-plane axis will do; it is only used for bounds().
    const seed: Vec3 = rect?.uAxis ?? (Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0]);
    const along = seed[0] * n[0] + seed[1] * n[1] + seed[2] * n[2];
    this.u = normalize([seed[0] - along * n[0], seed[1] - along * n[1], seed[2] - along * n[2]]);
    this.v = cross(n, this.u);
    this.halfU = rect ? rect.halfU : Number.POSITIVE_INFINITY;
    this.halfV = rect ? rect.halfV : Number.POSITIVE_INFINITY;
  }

  /** Axis-aligned bounds of the rectangle (model units); null when the plane is unbounded. */
  bounds(): Bounds3 | null {
    if (!Number.isFinite(this.halfU) || !Number.isFinite(this.halfV)) return null;
    const min: [number, number, number] = [this.px, this.py, this.pz];
    const max: [number, number, number] = [this.px, this.py, this.pz];
    for (let k = 0; k < 3; k++) {
      const e = Math.abs(this.u[k]) * this.halfU + Math.abs(this.v[k]) * this.halfV;
      min[k] -= e;
      max[k] += e;
    }
    return { min, max };
  }

  closestPoint(x: number, y: number, z: number, maxDistance: number, out: SurfacePoint): boolean {
    const dx = x - this.px;
    const dy = y - this.py;
    const dz = z - this.pz;
    // Clamping the in-plane coordinates gives the exact closest point of a rectangle.
    const su = clamp(dx * this.u[0] + dy * this.u[1] + dz * this.u[2], this.halfU);
    const sv = clamp(dx * this.v[0] + dy * this.v[1] + dz * this.v[2], this.halfV);
    const qx = this.px + su * this.u[0] + sv * this.v[0];
    const qy = this.py + su * this.u[1] + sv * this.v[1];
    const qz = this.pz + su * this.u[2] + sv * this.v[2];
    if (Math.hypot(x - qx, y - qy, z - qz) > maxDistance) return false;
    this.write(qx, qy, qz, out);
    return true;
  }

  raycast(
    ox: number,
    oy: number,
    oz: number,
    dx: number,
    dy: number,
    dz: number,
    far: number,
    out: SurfacePoint,
  ): boolean {
    const denom = dx * this.nx + dy * this.ny + dz * this.nz;
    if (denom === 0) return false;
    const t = ((this.px - ox) * this.nx + (this.py - oy) * this.ny + (this.pz - oz) * this.nz) / denom;
    if (!(t >= 0 && t <= far)) return false;
    const qx = ox + t * dx;
    const qy = oy + t * dy;
    const qz = oz + t * dz;
    const rx = qx - this.px;
    const ry = qy - this.py;
    const rz = qz - this.pz;
    if (Math.abs(rx * this.u[0] + ry * this.u[1] + rz * this.u[2]) > this.halfU) return false;
    if (Math.abs(rx * this.v[0] + ry * this.v[1] + rz * this.v[2]) > this.halfV) return false;
    this.write(qx, qy, qz, out);
    return true;
  }

  /** The section of a plane is the straight span itself (a rectangle is convex): nothing to insert. */
  sectionPath(_a: SurfacePoint, _b: SurfacePoint, _nx: number, _ny: number, _nz: number, _out: number[]): boolean {
    return true;
  }

  private write(x: number, y: number, z: number, out: SurfacePoint): void {
    out.x = x;
    out.y = y;
    out.z = z;
    out.nx = this.nx;
    out.ny = this.ny;
    out.nz = this.nz;
    out.mesh = 0;
    out.face = -1;
  }
}

/** Largest angle between consecutive points of a sphere's section arc, in degrees. */
export const SPHERE_SECTION_MAX_STEP_DEG = 2;

export interface SphereSurfaceOptions {
  /** Centre (model units). */
  center: Vec3;
  /** Radius (model units, > 0). */
  radius: number;
  /** Largest angular step of {@link SphereSurface.sectionPath}'s arc, degrees. @default 2 */
  sectionStepDeg?: number;
}

/** The sphere |x − c| = r with outward normals; rays from inside hit it too. */
export class SphereSurface implements SurfaceQuery {
  readonly cx: number;
  readonly cy: number;
  readonly cz: number;
  readonly radius: number;
  private readonly maxStepRad: number;

  constructor(options: SphereSurfaceOptions) {
    [this.cx, this.cy, this.cz] = options.center;
    this.radius = options.radius;
    this.maxStepRad = ((options.sectionStepDeg ?? SPHERE_SECTION_MAX_STEP_DEG) * Math.PI) / 180;
  }

  /** Axis-aligned bounds (model units). */
  bounds(): Bounds3 {
    const r = this.radius;
    return { min: [this.cx - r, this.cy - r, this.cz - r], max: [this.cx + r, this.cy + r, this.cz + r] };
  }

  closestPoint(x: number, y: number, z: number, maxDistance: number, out: SurfacePoint): boolean {
    const dx = x - this.cx;
    const dy = y - this.cy;
    let dz = z - this.cz;
    let len = Math.hypot(dx, dy, dz);
    if (Math.abs(len - this.radius) > maxDistance) return false;
    // Every surface point is closest to the centre; pick the north pole.
    if (len === 0) {
      dz = 1;
      len = 1;
    }
    this.writeDirection(dx / len, dy / len, dz / len, out);
    return true;
  }

  raycast(
    ox: number,
    oy: number,
    oz: number,
    dx: number,
    dy: number,
    dz: number,
    far: number,
    out: SurfacePoint,
  ): boolean {
    // |o + t d − c|² = r² with |d| = 1: t² + 2 b t + c = 0.
    const mx = ox - this.cx;
    const my = oy - this.cy;
    const mz = oz - this.cz;
    const b = mx * dx + my * dy + mz * dz;
    const c = mx * mx + my * my + mz * mz - this.radius * this.radius;
    const disc = b * b - c;
    if (disc < 0) return false;
    const root = Math.sqrt(disc);
    // The near root when the origin is outside (c > 0) and ahead of it; the far root from inside.
    let t = -b - root;
    if (t < 0) t = -b + root;
    if (!(t >= 0 && t <= far)) return false;
    const hx = mx + t * dx;
    const hy = my + t * dy;
    const hz = mz + t * dz;
    const len = Math.hypot(hx, hy, hz);
    this.writeDirection(hx / len, hy / len, hz / len, out);
    return true;
  }

  /**
   * The circle where the plane through a with normal n cuts the sphere, along its shorter arc from a to b,
   * sampled at most {@link SphereSurfaceOptions.sectionStepDeg} apart (a and b excluded). a and b are taken
   * by their angle around the circle's centre, so points slightly off the sphere or plane still work.
   * Returns false when the plane only touches the sphere (no circle) or a or b sits on the circle's axis.
   */
  sectionPath(a: SurfacePoint, b: SurfacePoint, nx: number, ny: number, nz: number, out: number[]): boolean {
    const nLen = Math.hypot(nx, ny, nz);
    if (!(nLen > 0)) return false;
    nx /= nLen;
    ny /= nLen;
    nz /= nLen;
    // Circle centre q = c + (n·(a − c)) n, radius ρ = √(r² − d²).
    const d = (a.x - this.cx) * nx + (a.y - this.cy) * ny + (a.z - this.cz) * nz;
    const rho2 = this.radius * this.radius - d * d;
    const eps = 1e-9 * this.radius;
    if (rho2 <= eps * eps) return Math.hypot(b.x - a.x, b.y - a.y, b.z - a.z) <= eps;
    const rho = Math.sqrt(rho2);
    const qx = this.cx + d * nx;
    const qy = this.cy + d * ny;
    const qz = this.cz + d * nz;
    // In-plane frame: e1 towards a, e2 = n × e1.
    let e1x = a.x - qx;
    let e1y = a.y - qy;
    let e1z = a.z - qz;
    const a1 = e1x * nx + e1y * ny + e1z * nz;
    e1x -= a1 * nx;
    e1y -= a1 * ny;
    e1z -= a1 * nz;
    const e1Len = Math.hypot(e1x, e1y, e1z);
    if (!(e1Len > eps)) return false;
    e1x /= e1Len;
    e1y /= e1Len;
    e1z /= e1Len;
    const e2x = ny * e1z - nz * e1y;
    const e2y = nz * e1x - nx * e1z;
    const e2z = nx * e1y - ny * e1x;
    const bx = b.x - qx;
    const by = b.y - qy;
    const bz = b.z - qz;
    const bu = bx * e1x + by * e1y + bz * e1z;
    const bv = bx * e2x + by * e2y + bz * e2z;
    if (!(Math.hypot(bu, bv) > eps)) return false;
    // atan2 gives the signed angle in (−π, π]: the shorter arc.
    const phi = Math.atan2(bv, bu);
    const steps = Math.ceil(Math.abs(phi) / this.maxStepRad - 1e-9);
    for (let i = 1; i < steps; i++) {
      const t = (phi * i) / steps;
      const cu = rho * Math.cos(t);
      const cv = rho * Math.sin(t);
      out.push(qx + cu * e1x + cv * e2x, qy + cu * e1y + cv * e2y, qz + cu * e1z + cv * e2z);
    }
    return true;
  }

  private writeDirection(ux: number, uy: number, uz: number, out: SurfacePoint): void {
    const r = this.radius;
    out.x = this.cx + r * ux;
    out.y = this.cy + r * uy;
    out.z = this.cz + r * uz;
    out.nx = ux;
    out.ny = uy;
    out.nz = uz;
    out.mesh = 0;
    out.face = -1;
  }
}

function clamp(value: number, half: number): number {
  return value < -half ? -half : value > half ? half : value;
}

function normalize(v: Vec3): [number, number, number] {
  const len = Math.hypot(v[0], v[1], v[2]);
  if (!(len > 0)) throw new Error('analyticSurfaces: zero-length vector');
  return [v[0] / len, v[1] / len, v[2] / len];
}

function cross(a: Vec3, b: Vec3): [number, number, number] {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}
