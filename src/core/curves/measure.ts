/**
 * Measurements of on-surface curves, in model units: the length along the surface of a curve, and the
 * area of the surface patch a closed curve encloses (a geologist outlining a layer wants its area).
 *
 * Area method. The loop's best-fit plane is taken from its vector area (Newell's method: the normal of the
 * plane onto which the loop encloses the most area; its centroid gives the plane's point). The loop is
 * projected onto that plane, a square grid (`resolution` cells across the loop's larger extent) is laid
 * over the projected polygon, and each cell's part inside the polygon is lifted onto the surface along the
 * plane normal (the nearest surface hit on either side of the plane) and its 3D area summed: whole cells as
 * two triangles, cells the loop crosses as the polygon clipped to the cell (exact in 2D), fanned from its
 * centre. Assumption: the patch is a height field over the plane (every line along the normal through the
 * loop's interior meets the patch once, and meets it nearer to the plane than any other sheet of the
 * surface); a loop whose projection crosses itself breaks that assumption and is refused with an error.
 * Accuracy: the planar part is exact; lifting replaces the surface by triangles of about a cell's size, so
 * the relative error on a smooth surface is of order (cell / radius of curvature)², below 0.1% at the
 * default resolution for a spherical cap of up to ~60°; on a scanned mesh, relief finer than a cell is
 * smoothed over (the area is then slightly low).
 */
import { copySurfacePoint, createSurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';

/** The length of a polyline xyz stride 3: for a dense on-surface polyline, its length along the surface. */
export function curveLength(points: Float64Array): number {
  let length = 0;
  for (let i = 3; i < points.length; i += 3)
    length += Math.hypot(points[i] - points[i - 3], points[i + 1] - points[i - 2], points[i + 2] - points[i - 1]);
  return length;
}

export interface EnclosedAreaOptions {
  /** Grid cells across the loop's larger extent on its plane. @default 48 */
  resolution?: number;
}

export interface EnclosedArea {
  /** Surface area of the enclosed patch (model units²); 0 with `error` when it cannot be measured. */
  area: number;
  /** How it was measured, for display or logs. */
  method: string;
  /** The loop's area projected onto its best-fit plane (model units²). */
  projectedArea: number;
  /** Why the area is 0: a degenerate loop, a loop crossing itself over its plane, no surface. */
  error?: string;
}

const DEFAULT_RESOLUTION = 48;

/**
 * The area of the surface patch the closed on-surface loop `points` (xyz stride 3; the last point may
 * repeat the first) encloses. See the module comment for the method and its assumptions. Never NaN.
 */
export function enclosedArea(
  points: Float64Array,
  surface: SurfaceQuery,
  options: EnclosedAreaOptions = {},
): EnclosedArea {
  const resolution = Math.max(4, Math.min(1024, Math.round(options.resolution ?? DEFAULT_RESOLUTION)));
  const fail = (error: string, projectedArea = 0): EnclosedArea => ({
    area: 0,
    method: 'none',
    projectedArea,
    error,
  });
  const loop = distinctLoop(points);
  if (loop === null) return fail('the loop has non-finite coordinates');
  const n = loop.length / 3;
  if (n < 3) return fail('the loop needs at least 3 distinct points');

  const plane = bestFitPlane(loop);
  const polygon = projectOntoPlane(loop, plane);
  const projectedArea = signedArea(polygon);
  const extent = polygonExtent(polygon);
  if (!(projectedArea > 1e-12 * extent * extent)) return fail('the loop encloses no area', 0);
  if (selfIntersects(polygon)) return fail('the loop crosses itself over its best-fit plane', projectedArea);

  const lifter = new Lifter(surface, plane, extent, nearReach(loop, plane, extent / resolution));
  const area = new GridIntegrator(polygon, loop, resolution, lifter).integrate();
  if (lifter.failed) return fail('the surface returned no point under the loop', projectedArea);
  if (!Number.isFinite(area)) return fail('the lifted patch has no finite area', projectedArea);
  const method = `grid ${resolution} cells across the loop's best-fit plane, lifted onto the surface along its normal`;
  return { area, method, projectedArea };
}

/** The loop without repeated consecutive points or a repeated closing point; null if any is not finite. */
function distinctLoop(points: Float64Array): Float64Array | null {
  const n = points.length / 3;
  const out = new Float64Array(points.length);
  let m = 0;
  let scale = 0;
  for (let i = 0; i < points.length; i++) {
    if (!Number.isFinite(points[i])) return null;
    scale = Math.max(scale, Math.abs(points[i]));
  }
  const eps = 1e-12 * (scale || 1);
  const same = (a: Float64Array, i: number, b: Float64Array, j: number) =>
    Math.abs(a[i * 3] - b[j * 3]) <= eps &&
    Math.abs(a[i * 3 + 1] - b[j * 3 + 1]) <= eps &&
    Math.abs(a[i * 3 + 2] - b[j * 3 + 2]) <= eps;
  for (let i = 0; i < n; i++) {
    if (m > 0 && same(points, i, out, m - 1)) continue;
    out[m * 3] = points[i * 3];
    out[m * 3 + 1] = points[i * 3 + 1];
    out[m * 3 + 2] = points[i * 3 + 2];
    m++;
  }
  while (m > 1 && same(out, m - 1, out, 0)) m--;
  return out.subarray(0, m * 3);
}

/** A plane: a point, a unit normal and unit in-plane axes (u, v, normal right-handed). */
interface Plane {
  origin: [number, number, number];
  normal: [number, number, number];
  u: [number, number, number];
  v: [number, number, number];
}

/** Newell's normal (the loop's vector area) through the centroid; the loop is counter-clockwise in (u, v). */
function bestFitPlane(loop: Float64Array): Plane {
  const n = loop.length / 3;
  let cx = 0;
  let cy = 0;
  let cz = 0;
  for (let i = 0; i < n; i++) {
    cx += loop[i * 3];
    cy += loop[i * 3 + 1];
    cz += loop[i * 3 + 2];
  }
  cx /= n;
  cy /= n;
  cz /= n;
  let nx = 0;
  let ny = 0;
  let nz = 0;
  for (let i = 0; i < n; i++) {
    const j = (i + 1) % n;
    const ax = loop[i * 3] - cx;
    const ay = loop[i * 3 + 1] - cy;
    const az = loop[i * 3 + 2] - cz;
    const bx = loop[j * 3] - cx;
    const by = loop[j * 3 + 1] - cy;
    const bz = loop[j * 3 + 2] - cz;
    nx += ay * bz - az * by;
    ny += az * bx - ax * bz;
    nz += ax * by - ay * bx;
  }
  let len = Math.hypot(nx, ny, nz);
  if (!(len > 0)) {
    // A loop enclosing nothing: any plane; the caller finds no area.
    nx = 0;
    ny = 0;
    nz = 1;
    len = 1;
  }
  const normal: [number, number, number] = [nx / len, ny / len, nz / len];
  const seed = Math.abs(normal[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
  const along = seed[0] * normal[0] + seed[1] * normal[1] + seed[2] * normal[2];
  const ux = seed[0] - along * normal[0];
  const uy = seed[1] - along * normal[1];
  const uz = seed[2] - along * normal[2];
  const ul = Math.hypot(ux, uy, uz);
  const u: [number, number, number] = [ux / ul, uy / ul, uz / ul];
  const v: [number, number, number] = [
    normal[1] * u[2] - normal[2] * u[1],
    normal[2] * u[0] - normal[0] * u[2],
    normal[0] * u[1] - normal[1] * u[0],
  ];
  return { origin: [cx, cy, cz], normal, u, v };
}

/** The loop in the plane's (u, v) coordinates, stride 2. */
function projectOntoPlane(loop: Float64Array, plane: Plane): Float64Array {
  const n = loop.length / 3;
  const out = new Float64Array(n * 2);
  const [ox, oy, oz] = plane.origin;
  for (let i = 0; i < n; i++) {
    const x = loop[i * 3] - ox;
    const y = loop[i * 3 + 1] - oy;
    const z = loop[i * 3 + 2] - oz;
    out[i * 2] = x * plane.u[0] + y * plane.u[1] + z * plane.u[2];
    out[i * 2 + 1] = x * plane.v[0] + y * plane.v[1] + z * plane.v[2];
  }
  return out;
}

/** Shoelace area of a polygon, stride 2; positive when counter-clockwise. */
function signedArea(polygon: ArrayLike<number>): number {
  const n = polygon.length / 2;
  let twice = 0;
  for (let i = 0, j = n - 1; i < n; j = i++)
    twice += polygon[j * 2] * polygon[i * 2 + 1] - polygon[i * 2] * polygon[j * 2 + 1];
  return twice / 2;
}

function polygonExtent(polygon: Float64Array): number {
  const b = bounds2(polygon);
  return Math.max(b[2] - b[0], b[3] - b[1]);
}

/** minU, minV, maxU, maxV. */
function bounds2(polygon: Float64Array): [number, number, number, number] {
  let minU = Number.POSITIVE_INFINITY;
  let minV = Number.POSITIVE_INFINITY;
  let maxU = Number.NEGATIVE_INFINITY;
  let maxV = Number.NEGATIVE_INFINITY;
  for (let i = 0; i < polygon.length; i += 2) {
    minU = Math.min(minU, polygon[i]);
    maxU = Math.max(maxU, polygon[i]);
    minV = Math.min(minV, polygon[i + 1]);
    maxV = Math.max(maxV, polygon[i + 1]);
  }
  return [minU, minV, maxU, maxV];
}

/**
 * Whether two non-adjacent edges of the polygon cross (touching does not count). A sweep over u: edges are
 * taken by their smallest u and only tested against edges still overlapping them in u.
 */
export function selfIntersects(polygon: Float64Array): boolean {
  const n = polygon.length / 2;
  if (n < 4) return false;
  const lo = new Float64Array(n);
  const hi = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    const a = polygon[i * 2];
    const b = polygon[((i + 1) % n) * 2];
    lo[i] = Math.min(a, b);
    hi[i] = Math.max(a, b);
  }
  const order = Array.from({ length: n }, (_, i) => i).sort((p, q) => lo[p] - lo[q]);
  const active: number[] = [];
  for (const i of order) {
    let w = 0;
    for (const j of active) if (hi[j] >= lo[i]) active[w++] = j;
    active.length = w;
    for (const j of active) {
      const adjacent = (i + 1) % n === j || (j + 1) % n === i;
      if (!adjacent && edgesCross(polygon, i, j, n)) return true;
    }
    active.push(i);
  }
  return false;
}

function edgesCross(p: Float64Array, i: number, j: number, n: number): boolean {
  const i2 = (i + 1) % n;
  const j2 = (j + 1) % n;
  const d1 = orient(p, j, j2, i);
  const d2 = orient(p, j, j2, i2);
  const d3 = orient(p, i, i2, j);
  const d4 = orient(p, i, i2, j2);
  return d1 * d2 < 0 && d3 * d4 < 0;
}

function orient(p: Float64Array, a: number, b: number, c: number): number {
  return (p[b * 2] - p[a * 2]) * (p[c * 2 + 1] - p[a * 2 + 1]) - (p[b * 2 + 1] - p[a * 2 + 1]) * (p[c * 2] - p[a * 2]);
}

/** Lifts plane points (u, v) onto the surface along the plane normal: the nearest hit on either side. */
class Lifter {
  failed = false;
  private readonly hit = createSurfacePoint();
  private readonly other = createSurfacePoint();

  constructor(
    private readonly surface: SurfaceQuery,
    private readonly plane: Plane,
    /** How far from the plane to look: the loop's extent (a height field is not taller than it is wide). */
    private readonly reach: number,
    /** Looked at first: most of the patch is about as far from the plane as the loop (cheaper rays). */
    private readonly near: number,
  ) {}

  /** Writes the lifted point of (u, v) into out[o..o+2]. */
  lift(u: number, v: number, out: Float64Array, o: number): void {
    const { surface, plane, hit } = this;
    const px = plane.origin[0] + u * plane.u[0] + v * plane.v[0];
    const py = plane.origin[1] + u * plane.u[1] + v * plane.v[1];
    const pz = plane.origin[2] + u * plane.u[2] + v * plane.v[2];
    if (this.nearestAlongNormal(px, py, pz, this.near) || this.nearestAlongNormal(px, py, pz, this.reach)) {
      copyXyz(hit, out, o);
    } else if (surface.closestPoint(px, py, pz, Infinity, hit)) {
      // No hit along the normal (a hole, or the patch edge just off the mesh): the closest point.
      copyXyz(hit, out, o);
    } else {
      this.failed = true;
      out[o] = px;
      out[o + 1] = py;
      out[o + 2] = pz;
    }
  }

  /** Which side of the plane the last lift found the surface on (+1 along the normal, −1 against it). */
  private side = 1;

  /**
   * The surface hit nearest to p along the normal, either side, within `far`, into `hit`. The side of the
   * last hit is tried first (neighbouring lifts agree); the other side then only needs a ray as long as
   * that hit's distance, which is short and cheap when the patch is close to its plane.
   */
  private nearestAlongNormal(px: number, py: number, pz: number, far: number): boolean {
    const { surface, hit, other } = this;
    const [nx, ny, nz] = this.plane.normal;
    const a = this.side;
    if (surface.raycast(px, py, pz, a * nx, a * ny, a * nz, far, hit)) {
      const d = Math.abs((hit.x - px) * nx + (hit.y - py) * ny + (hit.z - pz) * nz);
      if (surface.raycast(px, py, pz, -a * nx, -a * ny, -a * nz, d, other)) {
        const dOther = Math.abs((other.x - px) * nx + (other.y - py) * ny + (other.z - pz) * nz);
        if (dOther < d) this.takeOther(-a);
      }
      return true;
    }
    if (surface.raycast(px, py, pz, -a * nx, -a * ny, -a * nz, far, other)) {
      this.takeOther(-a);
      return true;
    }
    return false;
  }

  private takeOther(side: number): void {
    copySurfacePoint(this.other, this.hit);
    this.side = side;
  }
}

/** Twice the loop's largest distance from its plane, plus a few cells, capped by the full reach. */
function nearReach(loop: Float64Array, plane: Plane, cell: number): number {
  let spread = 0;
  const [ox, oy, oz] = plane.origin;
  const [nx, ny, nz] = plane.normal;
  for (let i = 0; i < loop.length; i += 3)
    spread = Math.max(spread, Math.abs((loop[i] - ox) * nx + (loop[i + 1] - oy) * ny + (loop[i + 2] - oz) * nz));
  return 2 * spread + 4 * cell;
}

function copyXyz(p: { x: number; y: number; z: number }, out: Float64Array, o: number): void {
  out[o] = p.x;
  out[o + 1] = p.y;
  out[o + 2] = p.z;
}

/** Sums the lifted area of the polygon's interior, cell by cell of a square grid over it. */
class GridIntegrator {
  private readonly u0: number;
  private readonly v0: number;
  private readonly cell: number;
  private readonly cols: number;
  private readonly rows: number;
  /** Grid vertex inside the polygon (row-major, (cols + 1) × (rows + 1)). */
  private readonly inside: Uint8Array;
  /** Cell crossed by the polygon's boundary (row-major, cols × rows). */
  private readonly boundary: Uint8Array;
  /** Lifted grid vertices, xyz; NaN until lifted. */
  private readonly lifted: Float64Array;
  private readonly scratch = new Float64Array(9);

  /** The polygon as (u, v, loop index) triples, for clipping. */
  private readonly tagged: Float64Array;

  constructor(
    private readonly polygon: Float64Array,
    private readonly loop: Float64Array,
    resolution: number,
    private readonly lifter: Lifter,
  ) {
    this.tagged = new Float64Array((polygon.length / 2) * 3);
    for (let i = 0; i < polygon.length / 2; i++) {
      this.tagged[i * 3] = polygon[i * 2];
      this.tagged[i * 3 + 1] = polygon[i * 2 + 1];
      this.tagged[i * 3 + 2] = i;
    }
    const [minU, minV, maxU, maxV] = bounds2(polygon);
    this.cell = Math.max(maxU - minU, maxV - minV) / resolution;
    this.u0 = minU;
    this.v0 = minV;
    this.cols = Math.max(1, Math.ceil((maxU - minU) / this.cell - 1e-9));
    this.rows = Math.max(1, Math.ceil((maxV - minV) / this.cell - 1e-9));
    this.inside = new Uint8Array((this.cols + 1) * (this.rows + 1));
    this.boundary = new Uint8Array(this.cols * this.rows);
    this.lifted = new Float64Array((this.cols + 1) * (this.rows + 1) * 3).fill(Number.NaN);
    this.classifyVertices();
    this.markBoundaryCells();
  }

  integrate(): number {
    let area = 0;
    const { cols, rows } = this;
    for (let i = 0; i < cols; i++) {
      let strip: number[] | null = null;
      for (let j = 0; j < rows; j++) {
        if (this.boundary[j * cols + i]) {
          // Clip to the column once, then to each crossed cell of it.
          strip ??= clipToStrip(this.tagged, 0, this.u0 + i * this.cell, this.u0 + (i + 1) * this.cell);
          const piece = clipToStrip(strip, 1, this.v0 + j * this.cell, this.v0 + (j + 1) * this.cell);
          if (piece.length >= 9) area += this.pieceArea(piece);
        } else if (this.inside[j * (cols + 1) + i]) {
          // Not crossed by the loop: the whole cell is inside (or outside) with its corners.
          area += this.cellArea(i, j);
        }
      }
    }
    return area;
  }

  /** Grid vertices inside the polygon, row by row from the crossings of the row's line (even-odd rule). */
  private classifyVertices(): void {
    const { polygon, cols, rows } = this;
    const n = polygon.length / 2;
    const crossings: number[] = [];
    for (let j = 0; j <= rows; j++) {
      const v = this.v0 + j * this.cell;
      crossings.length = 0;
      for (let a = 0, b = n - 1; a < n; b = a++) {
        const va = polygon[a * 2 + 1];
        const vb = polygon[b * 2 + 1];
        // Half-open, so a vertex on the line counts once.
        if (va <= v !== vb <= v) {
          const t = (v - va) / (vb - va);
          crossings.push(polygon[a * 2] + t * (polygon[b * 2] - polygon[a * 2]));
        }
      }
      crossings.sort((p, q) => p - q);
      let c = 0;
      for (let i = 0; i <= cols; i++) {
        const u = this.u0 + i * this.cell;
        while (c < crossings.length && crossings[c] <= u) c++;
        this.inside[j * (cols + 1) + i] = c & 1;
      }
    }
  }

  /** Cells the boundary passes through: each edge walked in steps shorter than a cell. */
  private markBoundaryCells(): void {
    const { polygon, cell, cols, rows } = this;
    const n = polygon.length / 2;
    for (let a = 0; a < n; a++) {
      const b = (a + 1) % n;
      const ua = polygon[a * 2];
      const va = polygon[a * 2 + 1];
      const du = polygon[b * 2] - ua;
      const dv = polygon[b * 2 + 1] - va;
      const steps = Math.max(1, Math.ceil(Math.hypot(du, dv) / (cell / 2)));
      for (let s = 0; s < steps; s++) {
        const uLo = ua + (du * s) / steps;
        const uHi = ua + (du * (s + 1)) / steps;
        const vLo = va + (dv * s) / steps;
        const vHi = va + (dv * (s + 1)) / steps;
        // The cells the piece's bounds touch, widened a hair so edges on grid lines mark both sides.
        const pad = 1e-9 * cell;
        const i0 = clampIndex(Math.floor((Math.min(uLo, uHi) - pad - this.u0) / cell), cols);
        const i1 = clampIndex(Math.floor((Math.max(uLo, uHi) + pad - this.u0) / cell), cols);
        const j0 = clampIndex(Math.floor((Math.min(vLo, vHi) - pad - this.v0) / cell), rows);
        const j1 = clampIndex(Math.floor((Math.max(vLo, vHi) + pad - this.v0) / cell), rows);
        for (let j = j0; j <= j1; j++) for (let i = i0; i <= i1; i++) this.boundary[j * cols + i] = 1;
      }
    }
  }

  /** A whole cell lifted: two triangles of its lifted corners. */
  private cellArea(i: number, j: number): number {
    const a = this.corner(i, j);
    const b = this.corner(i + 1, j);
    const c = this.corner(i + 1, j + 1);
    const d = this.corner(i, j + 1);
    const p = this.lifted;
    return triangleArea(p, a, b, c) + triangleArea(p, a, c, d);
  }

  /** The lifted grid vertex (i, j), lifting it on first use; returns its offset in `lifted`. */
  private corner(i: number, j: number): number {
    const o = (j * (this.cols + 1) + i) * 3;
    if (Number.isNaN(this.lifted[o]))
      this.lifter.lift(this.u0 + i * this.cell, this.v0 + j * this.cell, this.lifted, o);
    return o;
  }

  /**
   * A clipped piece (u, v pairs) lifted: a fan from its centre, each triangle's 3D area signed by its
   * orientation in the plane (clipping can leave zero-width bridges along the cell's sides; they cancel).
   */
  private pieceArea(piece: number[]): number {
    const n = piece.length / 3;
    let cu = 0;
    let cv = 0;
    for (let k = 0; k < n; k++) {
      cu += piece[k * 3];
      cv += piece[k * 3 + 1];
    }
    cu /= n;
    cv /= n;
    const s = this.scratch;
    this.lifter.lift(cu, cv, s, 0);
    this.place(piece, n - 1, s, 3);
    let area = 0;
    for (let k = 0; k < n; k++) {
      this.place(piece, k, s, 6);
      const p = ((k + n - 1) % n) * 3;
      const uk = piece[k * 3];
      const vk = piece[k * 3 + 1];
      const orientation = (piece[p] - cu) * (vk - cv) - (piece[p + 1] - cv) * (uk - cu);
      if (orientation !== 0) area += Math.sign(orientation) * triangleArea(s, 0, 3, 6);
      s[3] = s[6];
      s[4] = s[7];
      s[5] = s[8];
    }
    return area;
  }

  /** The 3D point of piece vertex k: the loop's own point (on the surface already), or lifted. */
  private place(piece: number[], k: number, out: Float64Array, o: number): void {
    const id = piece[k * 3 + 2];
    if (id >= 0) {
      out[o] = this.loop[id * 3];
      out[o + 1] = this.loop[id * 3 + 1];
      out[o + 2] = this.loop[id * 3 + 2];
    } else this.lifter.lift(piece[k * 3], piece[k * 3 + 1], out, o);
  }
}

function clampIndex(i: number, count: number): number {
  return i < 0 ? 0 : i >= count ? count - 1 : i;
}

/**
 * Sutherland–Hodgman against the strip lo ≤ coordinate `axis` ≤ hi (0: u, 1: v) of a polygon of
 * (u, v, loop index) triples; points made by the clipping get index −1. A concave polygon can come out as
 * several parts joined by zero-width bridges along the strip's sides; their areas are still right.
 */
function clipToStrip(polygon: ArrayLike<number>, axis: 0 | 1, lo: number, hi: number): number[] {
  return clipHalf(clipHalf(polygon, axis, lo, 1), axis, hi, -1);
}

/** Keeps the part with side · (coordinate − value) ≥ 0. */
function clipHalf(polygon: ArrayLike<number>, axis: 0 | 1, value: number, side: 1 | -1): number[] {
  const out: number[] = [];
  const n = polygon.length / 3;
  for (let k = 0; k < n; k++) {
    const p = ((k + n - 1) % n) * 3;
    const q = k * 3;
    const dp = side * (polygon[p + axis] - value);
    const dq = side * (polygon[q + axis] - value);
    if (dp >= 0 !== dq >= 0) {
      const t = dp / (dp - dq);
      const u = polygon[p] + t * (polygon[q] - polygon[p]);
      const v = polygon[p + 1] + t * (polygon[q + 1] - polygon[p + 1]);
      // Exactly on the line, so neighbouring cells share the point.
      if (axis === 0) out.push(value, v, -1);
      else out.push(u, value, -1);
    }
    if (dq >= 0) out.push(polygon[q], polygon[q + 1], polygon[q + 2]);
  }
  return out;
}

/** Area of the 3D triangle with vertices at offsets a, b, c of p. */
function triangleArea(p: Float64Array, a: number, b: number, c: number): number {
  const ex = p[b] - p[a];
  const ey = p[b + 1] - p[a + 1];
  const ez = p[b + 2] - p[a + 2];
  const fx = p[c] - p[a];
  const fy = p[c + 1] - p[a + 1];
  const fz = p[c + 2] - p[a + 2];
  return 0.5 * Math.hypot(ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx);
}
