/**
 * The vector eraser: removes every part of a curve within `radius` of the eraser stroke and returns what
 * is left as open pieces. The eraser stroke is its on-surface polyline swept by a ball of that radius (a
 * chain of capsules, so a fast stroke with far-apart samples still erases everything between them). Each
 * dense segment of the curve meets each capsule in one interval of its parameter (both are convex), so the
 * erased set is a union of intervals, computed in closed form; the kept runs between them become pieces.
 * Pieces keep the curve's original dense points exactly, plus a new on-surface end point (and end key) at
 * each cut. Units: model units.
 */
import { createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import { KEY_STRIDE } from '../vectorize/types';
import { writeKey } from './editKeys';
import { curveLength } from './measure';

export interface ErasableCurve {
  /** Keys, stride {@link KEY_STRIDE}. */
  keys: Float64Array;
  /** Dense on-surface polyline xyz (closed: the last point repeats the first). */
  points: Float64Array;
  /** Each key's point index in `points`, increasing (as from `buildCurve`). */
  keyIndex: Int32Array;
  closed: boolean;
}

export interface CurvePiece {
  keys: Float64Array;
  points: Float64Array;
  keyIndex: Int32Array;
  closed: false;
}

/**
 * Pieces shorter than this fraction of the eraser radius are dropped: slivers the eraser's edge left,
 * too small to see or pick.
 */
export const MIN_PIECE_FRACTION = 0.01;

/**
 * @param eraser the eraser stroke's surface points xyz, stride 3, in order (one point erases a ball).
 * @param radius the eraser's radius (model units, ≥ 0).
 * @returns null when the eraser does not touch the curve; otherwise the pieces left (none when all of it
 *   was erased). A closed curve cut once becomes one open piece, starting just after the cut.
 */
export function eraseFromCurve(
  curve: ErasableCurve,
  eraser: Float64Array,
  radius: number,
  surface: SurfaceQuery,
): { pieces: CurvePiece[] } | null {
  if (!(radius >= 0) || !Number.isFinite(radius))
    throw new RangeError(`eraseFromCurve: radius must be a finite number ≥ 0 (got ${radius})`);
  const { points } = curve;
  const n = points.length / 3;
  if (n === 0 || eraser.length < 3) return null;
  if (n === 1) return distanceToPolyline(eraser, points[0], points[1], points[2]) <= radius ? { pieces: [] } : null;

  const erased = erasedIntervals(points, eraser, radius);
  if (erased.length === 0) return null;
  const nSeg = n - 1;
  const runs = keptRuns(erased, nSeg, curve.closed);
  const builder = new PieceBuilder(curve, surface, radius);
  const pieces: CurvePiece[] = [];
  for (const run of runs) {
    const piece = builder.build(run);
    if (piece) pieces.push(piece);
  }
  return { pieces };
}

/** A kept stretch of the curve in its global parameter u = segment + t (closed: u may pass the end). */
export interface Run {
  u0: number;
  u1: number;
  cutStart: boolean;
  cutEnd: boolean;
}

/**
 * The erased parts of the polyline as sorted, merged intervals [lo, hi] of u, each of positive length.
 * Flat array: lo0, hi0, lo1, hi1, …
 */
function erasedIntervals(points: Float64Array, eraser: Float64Array, radius: number): number[] {
  return mergeIntervals(rawErasedIntervals(points, eraser, radius, 0));
}

/**
 * The (unmerged) intervals of u that the eraser's capsules from `firstCapsule` on erase, as lo, hi pairs:
 * capsule j joins eraser points j and j + 1 (a one-point eraser is one ball). A live
 * preview passes only the capsules added since its last call (erasePreview.ts).
 */
export function rawErasedIntervals(
  points: Float64Array,
  eraser: Float64Array,
  radius: number,
  firstCapsule: number,
): number[] {
  const raw: number[] = [];
  const n = points.length / 3;
  const m = eraser.length / 3;
  if (m === 0) return raw;
  const from = Math.max(0, firstCapsule);
  // The new capsules' bounds, grown by the radius, reject most of the curve at once.
  const box = bounds(eraser.subarray(from * 3), radius);
  const interval = new Float64Array(2);
  const capsules = m === 1 ? 1 : m - 1;
  for (let i = 0; i + 1 < n; i++) {
    const a = i * 3;
    if (!segmentMeetsBox(points, a, box)) continue;
    for (let j = from; j < capsules; j++) {
      // Capsule j: from eraser point j to j + 1 (a one-point eraser is a ball).
      const e = j * 3;
      const f = m === 1 ? e : e + 3;
      if (!segmentNearSegment(points, a, eraser, e, f, radius)) continue;
      if (segmentInCapsule(points, a, eraser, e, f, radius, interval)) raw.push(i + interval[0], i + interval[1]);
    }
  }
  return raw;
}

/** Sorts and merges raw intervals (flat lo, hi pairs) into disjoint ones of positive length. */
export function mergeIntervals(raw: number[]): number[] {
  const count = raw.length / 2;
  const order = Array.from({ length: count }, (_, k) => k).sort((p, q) => raw[2 * p] - raw[2 * q]);
  const merged: number[] = [];
  for (const k of order) {
    const lo = raw[2 * k];
    const hi = raw[2 * k + 1];
    const last = merged.length - 1;
    if (merged.length > 0 && lo <= merged[last]) {
      if (hi > merged[last]) merged[last] = hi;
    } else merged.push(lo, hi);
  }
  // A capsule that only grazes the curve erases nothing.
  const out: number[] = [];
  for (let k = 0; k < merged.length; k += 2) if (merged[k + 1] > merged[k]) out.push(merged[k], merged[k + 1]);
  return out;
}

/** The stretches between erased intervals. Open curves keep their uncut ends; closed ones wrap around. */
export function keptRuns(erased: number[], nSeg: number, closed: boolean): Run[] {
  const runs: Run[] = [];
  const count = erased.length / 2;
  if (closed) {
    for (let k = 0; k < count; k++) {
      const u0 = erased[2 * k + 1];
      const u1 = k + 1 < count ? erased[2 * k + 2] : erased[0] + nSeg;
      if (u1 > u0) runs.push({ u0, u1, cutStart: true, cutEnd: true });
    }
    return runs;
  }
  let start = 0;
  for (let k = 0; k < count; k++) {
    const lo = erased[2 * k];
    if (lo > start) runs.push({ u0: start, u1: lo, cutStart: k > 0, cutEnd: true });
    start = erased[2 * k + 1];
  }
  if (start < nSeg) runs.push({ u0: start, u1: nSeg, cutStart: count > 0, cutEnd: false });
  return runs;
}

/** Turns kept runs into pieces: original points and keys inside, a new point and key at each cut. */
class PieceBuilder {
  private readonly hit: SurfacePoint = createSurfacePoint();
  private readonly startHit: SurfacePoint = createSurfacePoint();
  private readonly nSeg: number;
  private readonly minLength: number;
  /** Original keys this close to a cut are dropped, so that the cut's new key does not double them. */
  private readonly mergeDistance: number;

  constructor(
    private readonly curve: ErasableCurve,
    private readonly surface: SurfaceQuery,
    radius: number,
  ) {
    this.nSeg = curve.points.length / 3 - 1;
    this.minLength = MIN_PIECE_FRACTION * radius;
    this.mergeDistance = 1e-6 * radius;
  }

  build(run: Run): CurvePiece | null {
    const { points, keys, keyIndex, closed } = this.curve;
    const nSeg = this.nSeg;
    const first = run.cutStart ? Math.floor(run.u0) + 1 : run.u0;
    const last = run.cutEnd ? Math.ceil(run.u1) - 1 : run.u1;
    const originals = Math.max(0, last - first + 1);
    const count = originals + (run.cutStart ? 1 : 0) + (run.cutEnd ? 1 : 0);
    if (count < 2) return null;
    const out = new Float64Array(count * 3);
    let o = 0;
    if (run.cutStart) {
      this.cutPoint(run.u0, this.startHit);
      out[o++] = this.startHit.x;
      out[o++] = this.startHit.y;
      out[o++] = this.startHit.z;
    }
    for (let j = first; j <= last; j++) {
      const p = (j > nSeg ? j - nSeg : j) * 3;
      out[o++] = points[p];
      out[o++] = points[p + 1];
      out[o++] = points[p + 2];
    }
    if (run.cutEnd) {
      this.cutPoint(run.u1, this.hit);
      out[o++] = this.hit.x;
      out[o++] = this.hit.y;
      out[o++] = this.hit.z;
    }
    if (curveLength(out) < this.minLength) return null;

    // Keys: the cut keys and the original keys whose points are inside the run.
    const inside: number[] = [];
    const at: number[] = [];
    const offset = run.cutStart ? 1 : 0;
    const wraps = closed ? 2 : 1;
    for (let w = 0; w < wraps; w++)
      for (let k = 0; k < keyIndex.length; k++) {
        const pos = keyIndex[k] + w * nSeg;
        if (pos < first || pos > last) continue;
        const index = offset + pos - first;
        if (run.cutStart && index === 1 && this.nearPoint(out, 1, out, 0)) continue;
        if (run.cutEnd && index === count - 2 && this.nearPoint(out, index, out, count - 1)) continue;
        inside.push(k);
        at.push(index);
      }
    const keyTotal = inside.length + offset + (run.cutEnd ? 1 : 0);
    const pieceKeys = new Float64Array(keyTotal * KEY_STRIDE);
    const pieceIndex = new Int32Array(keyTotal);
    let q = 0;
    if (run.cutStart) {
      writeKey(pieceKeys, q, this.startHit);
      pieceIndex[q++] = 0;
    }
    for (let r = 0; r < inside.length; r++) {
      pieceKeys.set(keys.subarray(inside[r] * KEY_STRIDE, (inside[r] + 1) * KEY_STRIDE), q * KEY_STRIDE);
      pieceIndex[q++] = at[r];
    }
    if (run.cutEnd) {
      writeKey(pieceKeys, q, this.hit);
      pieceIndex[q++] = count - 1;
    }
    return { keys: pieceKeys, points: out, keyIndex: pieceIndex, closed: false };
  }

  /** The curve's point at parameter u, put onto the surface (its closest point). */
  private cutPoint(u: number, out: SurfacePoint): void {
    const { points } = this.curve;
    const nSeg = this.nSeg;
    let wrapped = u > nSeg ? u - nSeg : u;
    if (wrapped > nSeg) wrapped = nSeg;
    let i = Math.floor(wrapped);
    if (i >= nSeg) i = nSeg - 1;
    const t = wrapped - i;
    const a = i * 3;
    const x = points[a] + t * (points[a + 3] - points[a]);
    const y = points[a + 1] + t * (points[a + 4] - points[a + 1]);
    const z = points[a + 2] + t * (points[a + 5] - points[a + 2]);
    // The chord is within a segment's length of the surface; search there first, then everywhere.
    const near = Math.hypot(points[a + 3] - points[a], points[a + 4] - points[a + 1], points[a + 5] - points[a + 2]);
    if (this.surface.closestPoint(x, y, z, near, out) || this.surface.closestPoint(x, y, z, Infinity, out)) return;
    // No surface at all: keep the chord point (the caller's curve is off the surface anyway).
    out.x = x;
    out.y = y;
    out.z = z;
  }

  private nearPoint(a: Float64Array, i: number, b: Float64Array, j: number): boolean {
    return (
      Math.hypot(a[i * 3] - b[j * 3], a[i * 3 + 1] - b[j * 3 + 1], a[i * 3 + 2] - b[j * 3 + 2]) <= this.mergeDistance
    );
  }
}

/**
 * The interval [lo, hi] ⊂ [0, 1] of t where points[a] + t·(points[a+3] − points[a]) lies within r of the
 * segment from eraser[e] to eraser[f]: the union of its intervals in the two end balls and the cylinder
 * between them (one interval, since the capsule is convex). Writes into out and returns true if non-empty.
 */
function segmentInCapsule(
  points: Float64Array,
  a: number,
  eraser: Float64Array,
  e: number,
  f: number,
  r: number,
  out: Float64Array,
): boolean {
  const px = points[a];
  const py = points[a + 1];
  const pz = points[a + 2];
  const dx = points[a + 3] - px;
  const dy = points[a + 4] - py;
  const dz = points[a + 5] - pz;
  let lo = Number.POSITIVE_INFINITY;
  let hi = Number.NEGATIVE_INFINITY;
  const r2 = r * r;
  const dd = dx * dx + dy * dy + dz * dz;
  // The two end balls: |w + t d|² ≤ r² with w = p − centre.
  for (let end = 0; end < (e === f ? 1 : 2); end++) {
    const c = end === 0 ? e : f;
    const wx = px - eraser[c];
    const wy = py - eraser[c + 1];
    const wz = pz - eraser[c + 2];
    if (solveAtMost(dd, wx * dx + wy * dy + wz * dz, wx * wx + wy * wy + wz * wz - r2, out)) {
      if (out[0] < lo) lo = out[0];
      if (out[1] > hi) hi = out[1];
    }
  }
  if (e !== f) {
    // The cylinder: the perpendicular distance from the axis ≤ r, and the axial parameter in [0, 1].
    const ex = eraser[f] - eraser[e];
    const ey = eraser[f + 1] - eraser[e + 1];
    const ez = eraser[f + 2] - eraser[e + 2];
    const ee = ex * ex + ey * ey + ez * ez;
    const wx = px - eraser[e];
    const wy = py - eraser[e + 1];
    const wz = pz - eraser[e + 2];
    const we = (wx * ex + wy * ey + wz * ez) / ee;
    const de = (dx * ex + dy * ey + dz * ez) / ee;
    // Perpendicular parts of w and d.
    const ux = wx - we * ex;
    const uy = wy - we * ey;
    const uz = wz - we * ez;
    const vx = dx - de * ex;
    const vy = dy - de * ey;
    const vz = dz - de * ez;
    if (solveAtMost(vx * vx + vy * vy + vz * vz, ux * vx + uy * vy + uz * vz, ux * ux + uy * uy + uz * uz - r2, out)) {
      // Axial parameter s(t) = we + t·de within [0, 1].
      let slo = out[0];
      let shi = out[1];
      if (de === 0) {
        if (we < 0 || we > 1) shi = slo - 1;
      } else {
        const t0 = -we / de;
        const t1 = (1 - we) / de;
        slo = Math.max(slo, Math.min(t0, t1));
        shi = Math.min(shi, Math.max(t0, t1));
      }
      if (slo <= shi) {
        if (slo < lo) lo = slo;
        if (shi > hi) hi = shi;
      }
    }
  }
  lo = lo < 0 ? 0 : lo;
  hi = hi > 1 ? 1 : hi;
  if (!(lo <= hi)) return false;
  out[0] = lo;
  out[1] = hi;
  return true;
}

/** The interval of t with q t² + 2 b t + c ≤ 0 (q ≥ 0) into out; false when empty. */
function solveAtMost(q: number, b: number, c: number, out: Float64Array): boolean {
  if (q <= 0) {
    // q = 0 only for a zero direction, where b = 0 too: the constant c decides.
    if (c > 0) return false;
    out[0] = Number.NEGATIVE_INFINITY;
    out[1] = Number.POSITIVE_INFINITY;
    return true;
  }
  const disc = b * b - q * c;
  if (disc < 0) return false;
  const root = Math.sqrt(disc);
  out[0] = (-b - root) / q;
  out[1] = (-b + root) / q;
  return true;
}

/** Axis-aligned bounds of a polyline grown by `margin`: minX, minY, minZ, maxX, maxY, maxZ. */
function bounds(points: Float64Array, margin: number): Float64Array {
  const box = new Float64Array([Infinity, Infinity, Infinity, -Infinity, -Infinity, -Infinity]);
  for (let i = 0; i < points.length; i += 3)
    for (let c = 0; c < 3; c++) {
      if (points[i + c] < box[c]) box[c] = points[i + c];
      if (points[i + c] > box[c + 3]) box[c + 3] = points[i + c];
    }
  for (let c = 0; c < 3; c++) {
    box[c] -= margin;
    box[c + 3] += margin;
  }
  return box;
}

function segmentMeetsBox(points: Float64Array, a: number, box: Float64Array): boolean {
  for (let c = 0; c < 3; c++) {
    const p = points[a + c];
    const q = points[a + 3 + c];
    if ((p < q ? q : p) < box[c] || (p < q ? p : q) > box[c + 3]) return false;
  }
  return true;
}

/** Whether the bounds of the curve segment and of the capsule (eraser e → f grown by r) overlap. */
function segmentNearSegment(
  points: Float64Array,
  a: number,
  eraser: Float64Array,
  e: number,
  f: number,
  r: number,
): boolean {
  for (let c = 0; c < 3; c++) {
    const p = points[a + c];
    const q = points[a + 3 + c];
    const g = eraser[e + c];
    const h = eraser[f + c];
    if ((p < q ? q : p) < (g < h ? g : h) - r || (p < q ? p : q) > (g < h ? h : g) + r) return false;
  }
  return true;
}

/** The distance from (x, y, z) to a polyline (a single point counts). */
function distanceToPolyline(line: Float64Array, x: number, y: number, z: number): number {
  const m = line.length / 3;
  let best = Number.POSITIVE_INFINITY;
  for (let j = 0; j < m; j++) {
    const e = j * 3;
    const f = j + 1 < m ? e + 3 : e;
    const ex = line[f] - line[e];
    const ey = line[f + 1] - line[e + 1];
    const ez = line[f + 2] - line[e + 2];
    const len2 = ex * ex + ey * ey + ez * ez;
    let t = len2 > 0 ? ((x - line[e]) * ex + (y - line[e + 1]) * ey + (z - line[e + 2]) * ez) / len2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const d = Math.hypot(line[e] + t * ex - x, line[e + 1] + t * ey - y, line[e + 2] + t * ez - z);
    if (d < best) best = d;
  }
  return best;
}
