/**
 * Ground-truth curves on a surface: what a simulated user means to draw. Open "fault lines" are walked on
 * the surface with a slowly turning heading; closed outlines are perturbed ellipses laid in a tangent plane
 * and projected. Both are rejected (null) when the surface does not carry them cleanly: the walk leaves the
 * surface or jumps to another sheet, or the outline folds. Lengths are model units; D is the model's
 * bounding-box diagonal.
 */
import type { Random } from '../math/random';
import type { Bounds3 } from '../model/inspectMesh';
import { boundsDiagonal } from '../model/inspectMesh';
import { copySurfacePoint, createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import { uniform } from './handModel';

/** Spacing of the truth polylines' vertices, as a fraction of D. */
export const TRUTH_STEP_FRACTION = 0.0025;

/** Sinusoids summed into a fault line's curvature along its arc length. */
export const MEANDER_COMPONENTS = 3;
/** Wavelength range of the curvature's sinusoids, as a fraction of D: a bend every few tens of % of D. */
export const MEANDER_WAVELENGTH_MIN_FRACTION = 0.1;
export const MEANDER_WAVELENGTH_MAX_FRACTION = 0.4;
/** Smallest radius of curvature of a fault line, as a fraction of D (the curvature amplitudes sum to 1/it). */
export const MEANDER_MIN_RADIUS_FRACTION = 0.08;

/** Outlines: the ellipse's minor/major axis ratio is drawn from [this, 1]. */
export const OUTLINE_ASPECT_MIN = 0.45;
/** Outlines: radial wobble harmonics 2…(1 + this), each of relative amplitude up to OUTLINE_WOBBLE_MAX. */
export const OUTLINE_WOBBLE_HARMONICS = 3;
export const OUTLINE_WOBBLE_MAX = 0.06;

/**
 * A projected step (walk) or chord (outline) whose length leaves [MIN, MAX] × the intended length is a jump
 * to another sheet, a fold, or a slide along the surface's border: the curve is rejected.
 */
export const STEP_RATIO_MIN = 0.5;
export const STEP_RATIO_MAX = 1.5;

/** Raycasts tried to find a start point on the surface before giving up. */
export const START_ATTEMPTS = 64;

/**
 * A random surface point seen from outside the model: a ray from outside `bounds` through a uniform point of
 * the box, along a uniform direction, first hit. Writes it to `out` and returns true, or false when
 * {@link START_ATTEMPTS} rays all miss.
 */
export function findSurfaceStart(random: Random, surface: SurfaceQuery, bounds: Bounds3, out: SurfacePoint): boolean {
  // Any point of the box lies within one box diagonal of the target, so this origin is outside the box.
  const reach = 1.01 * Math.max(boundsDiagonal(bounds), Number.MIN_VALUE);
  for (let attempt = 0; attempt < START_ATTEMPTS; attempt++) {
    const tx = uniform(random, bounds.min[0], bounds.max[0]);
    const ty = uniform(random, bounds.min[1], bounds.max[1]);
    const tz = uniform(random, bounds.min[2], bounds.max[2]);
    const [dx, dy, dz] = randomUnitVector(random);
    if (surface.raycast(tx - reach * dx, ty - reach * dy, tz - reach * dz, dx, dy, dz, 2 * reach, out)) return true;
  }
  return false;
}

/**
 * Walks an open fault line of arc length `length` (model units) on the surface from `start`, with vertices
 * about `step` apart. The heading turns about the surface normal by a curvature that varies smoothly with
 * arc length; every step is re-projected by closestPoint. Returns the xyz polyline (stride 3), or null when
 * the walk leaves the surface or jumps.
 */
export function walkFaultLine(
  random: Random,
  surface: SurfaceQuery,
  start: SurfacePoint,
  length: number,
  step: number,
  modelDiagonal: number,
): Float64Array | null {
  const amp: number[] = [];
  const wave: number[] = [];
  const phase: number[] = [];
  const maxCurvature = 1 / (MEANDER_MIN_RADIUS_FRACTION * modelDiagonal);
  let weightSum = 0;
  for (let k = 0; k < MEANDER_COMPONENTS; k++) {
    amp.push(random());
    weightSum += amp[k];
    wave.push(
      (2 * Math.PI) /
        (modelDiagonal * uniform(random, MEANDER_WAVELENGTH_MIN_FRACTION, MEANDER_WAVELENGTH_MAX_FRACTION)),
    );
    phase.push(2 * Math.PI * random());
  }
  for (let k = 0; k < MEANDER_COMPONENTS; k++) amp[k] *= maxCurvature / weightSum;

  const p = copySurfacePoint(start, createSurfacePoint());
  const q = createSurfacePoint();
  let [tx, ty, tz] = tangentOf(randomUnitVector(random), p) ?? [0, 0, 0];
  if (tx === 0 && ty === 0 && tz === 0) return null;
  const out: number[] = [p.x, p.y, p.z];
  let walked = 0;
  while (walked < length - 1e-12 * length) {
    let curvature = 0;
    for (let k = 0; k < MEANDER_COMPONENTS; k++) curvature += amp[k] * Math.sin(wave[k] * walked + phase[k]);
    // Turn the heading about the normal: t ← t cos θ + (n × t) sin θ.
    const angle = curvature * step;
    const c = Math.cos(angle);
    const s = Math.sin(angle);
    const bx = p.ny * tz - p.nz * ty;
    const by = p.nz * tx - p.nx * tz;
    const bz = p.nx * ty - p.ny * tx;
    tx = tx * c + bx * s;
    ty = ty * c + by * s;
    tz = tz * c + bz * s;
    // The last step is shortened to land on the requested length.
    const h = Math.min(step, length - walked);
    if (!projectStep(surface, p.x + h * tx, p.y + h * ty, p.z + h * tz, p, h, q)) return null;
    const moved = Math.hypot(q.x - p.x, q.y - p.y, q.z - p.z);
    walked += moved;
    // The new heading follows the surface: the step's own direction in q's tangent plane.
    const next = tangentOf([q.x - p.x, q.y - p.y, q.z - p.z], q);
    if (!next) return null;
    [tx, ty, tz] = next;
    copySurfacePoint(q, p);
    out.push(p.x, p.y, p.z);
  }
  return new Float64Array(out);
}

/**
 * A closed outline of perimeter about `perimeter` (model units) around `centre`: an ellipse with a random
 * aspect, orientation and low-frequency radial wobble, laid in the tangent plane at `centre`, each vertex
 * (about `step` apart) projected by closestPoint. Returns the xyz loop (stride 3, first point not repeated),
 * or null when the projection folds, jumps or slides off the surface's border.
 */
export function closedOutline(
  random: Random,
  surface: SurfaceQuery,
  centre: SurfacePoint,
  perimeter: number,
  step: number,
): Float64Array | null {
  const e1 = tangentOf(randomUnitVector(random), centre);
  if (!e1) return null;
  const e2 = [
    centre.ny * e1[2] - centre.nz * e1[1],
    centre.nz * e1[0] - centre.nx * e1[2],
    centre.nx * e1[1] - centre.ny * e1[0],
  ];
  const aspect = uniform(random, OUTLINE_ASPECT_MIN, 1);
  const wobble: Array<[amplitude: number, phase: number]> = [];
  for (let k = 0; k < OUTLINE_WOBBLE_HARMONICS; k++)
    wobble.push([OUTLINE_WOBBLE_MAX * random(), 2 * Math.PI * random()]);
  const shape = (theta: number): [number, number] => {
    let r = 1;
    for (let k = 0; k < OUTLINE_WOBBLE_HARMONICS; k++) r += wobble[k][0] * Math.cos((k + 2) * theta + wobble[k][1]);
    return [r * Math.cos(theta), r * aspect * Math.sin(theta)];
  };
  // Perimeter of the unit shape, numerically, to scale it to the requested one.
  const fine = 720;
  let unitPerimeter = 0;
  let prev = shape(0);
  for (let i = 1; i <= fine; i++) {
    const cur = shape((2 * Math.PI * i) / fine);
    unitPerimeter += Math.hypot(cur[0] - prev[0], cur[1] - prev[1]);
    prev = cur;
  }
  const scale = perimeter / unitPerimeter;
  const count = Math.max(32, Math.ceil(perimeter / step));

  const out = new Float64Array(3 * count);
  const planar = new Float64Array(3 * count);
  const q = createSurfacePoint();
  for (let j = 0; j < count; j++) {
    const [u, v] = shape((2 * Math.PI * j) / count);
    for (let k = 0; k < 3; k++) {
      const ck = k === 0 ? centre.x : k === 1 ? centre.y : centre.z;
      planar[3 * j + k] = ck + scale * (u * e1[k] + v * e2[k]);
    }
    const [x, y, z] = [planar[3 * j], planar[3 * j + 1], planar[3 * j + 2]];
    if (!surface.closestPoint(x, y, z, perimeter / 4, q) || !offsetAlongNormal(x, y, z, q, step)) return null;
    out.set([q.x, q.y, q.z], 3 * j);
  }
  // Folds and jumps: a projected chord much longer or shorter than the planar one.
  for (let j = 0; j < count; j++) {
    const a = 3 * j;
    const b = 3 * ((j + 1) % count);
    const flat = Math.hypot(planar[b] - planar[a], planar[b + 1] - planar[a + 1], planar[b + 2] - planar[a + 2]);
    const laid = Math.hypot(out[b] - out[a], out[b + 1] - out[a + 1], out[b + 2] - out[a + 2]);
    if (laid > STEP_RATIO_MAX * flat || laid < STEP_RATIO_MIN * flat) return null;
  }
  return out;
}

/**
 * Projects the walk's candidate (x, y, z), one step of length h from p, and accepts it when it is a clean
 * step along the surface: found within 2h, moved between {@link STEP_RATIO_MIN} and {@link STEP_RATIO_MAX}
 * × h from p, and displaced mostly along the normal (not slid along a border).
 */
function projectStep(
  surface: SurfaceQuery,
  x: number,
  y: number,
  z: number,
  p: SurfacePoint,
  h: number,
  q: SurfacePoint,
): boolean {
  if (!surface.closestPoint(x, y, z, 2 * h, q)) return false;
  const moved = Math.hypot(q.x - p.x, q.y - p.y, q.z - p.z);
  if (moved > STEP_RATIO_MAX * h || moved < STEP_RATIO_MIN * h) return false;
  return offsetAlongNormal(x, y, z, q, h);
}

/**
 * Whether the offset from a query point to its closest point q is (mostly) along q's normal, as it is on a
 * smooth surface; at a border the closest point slides sideways. Allows h/4 plus half the offset sideways
 * for the normals of a faceted mesh.
 */
function offsetAlongNormal(x: number, y: number, z: number, q: SurfacePoint, h: number): boolean {
  const ox = x - q.x;
  const oy = y - q.y;
  const oz = z - q.z;
  const along = ox * q.nx + oy * q.ny + oz * q.nz;
  const side = Math.hypot(ox - along * q.nx, oy - along * q.ny, oz - along * q.nz);
  return side <= 0.25 * h + 0.5 * Math.hypot(ox, oy, oz);
}

/** The unit component of v in p's tangent plane, or null when v is (nearly) along the normal. */
function tangentOf(v: readonly number[], p: SurfacePoint): [number, number, number] | null {
  const along = v[0] * p.nx + v[1] * p.ny + v[2] * p.nz;
  const x = v[0] - along * p.nx;
  const y = v[1] - along * p.ny;
  const z = v[2] - along * p.nz;
  const len = Math.hypot(x, y, z);
  return len > 1e-9 * Math.hypot(v[0], v[1], v[2]) ? [x / len, y / len, z / len] : null;
}

/** A direction uniform on the unit sphere. */
export function randomUnitVector(random: Random): [number, number, number] {
  const z = 2 * random() - 1;
  const phi = 2 * Math.PI * random();
  const r = Math.sqrt(Math.max(0, 1 - z * z));
  return [r * Math.cos(phi), r * Math.sin(phi), z];
}
