import { srgbToLinear } from '../paint/strokeStamps';
import {
  buildFaces,
  FAULT_NORMAL,
  FAULT_TRACE_COLOUR,
  FAULT_TRACE_HALF_WIDTH_M,
  type Face,
  latticeSize,
  type RockSlabOptions,
  RockSurface,
  resolveRockSlabOptions,
  STRATA_COLOURS,
  STRATA_MIX_FROM,
} from './rockSlab';

/**
 * Ground truth for the generated rock slab: the exact on-surface lines its texture shows, for tests and
 * benchmarks — the centre of the dark fault trace and the contacts between strata.
 *
 * The texture paints each texel from lattice coordinates on the cube (see rockSlab.ts): the fault distance is
 * taken at the undisplaced rounded-box point, the strata band at the displaced one. So a trace is the level set
 * of a scalar field over the lattice, mapped onto the surface by `pointAtLattice` — traced here with the same
 * RockSurface methods the texture painter calls, not re-derived.
 *
 * Method, per field and level: marching squares on a coarse grid (1 cm) over each of the six cube faces (the
 * faces' grids share their border nodes, so a crossing on a cube edge is one crossing for both faces and the
 * pieces chain into closed loops over the whole slab); crossings refined by root finding along the grid edge;
 * then each cell's piece walked from crossing to crossing by predictor–corrector steps, so that consecutive
 * surface points are at most `spacingM` apart. Points lie on the level set to about 1e-13 in the field (well
 * under a micrometre). Each point costs about ten field evaluations; nothing is sampled densely over faces.
 *
 * Contacts are traced on the four side charts only (see LevelTracer.sideFace), cut at the fault trace. Where
 * the surface itself steps (the relief is flattened under the base, from box normal y < −0.9), the fault trace
 * bridges the step with a straight segment, as the mesh does with a row of triangles.
 *
 * Pure: no three.js, no DOM.
 */

/** The fault plane's nominal unit normal (model axes, up +Y, north −Z): dip 60.1°, dip direction 97.9°. */
export const ROCK_FAULT_NORMAL: readonly [number, number, number] = FAULT_NORMAL;

/**
 * Where in a band a contact lies: the midpoint of the colour blend smoothstep(0.78, 1, f), which is also where
 * the blend changes fastest (smoothstep's slope 6u(1 − u) peaks at u = ½). 0.89.
 */
export const ROCK_CONTACT_BAND_FRACTION = (STRATA_MIX_FROM + 1) / 2;

/** Contacts end where they enter the dark fault trace: |fault distance| below this (metres; 1.4 × half width). */
export const ROCK_CONTACT_CUT_M = 1.4 * FAULT_TRACE_HALF_WIDTH_M;

/**
 * Default minimum contact contrast, CIE76 ΔE. The seven strata pairs have ΔE 14.9, 24.7, 23.0, 21.4, 22.7,
 * 32.6 and 21.9; 20 keeps the six strong ones and drops the pale-brown/brown contact (0 → 1, ΔE 14.9).
 */
export const ROCK_DEFAULT_MIN_CONTRAST = 20;

export interface TruthTrace {
  kind: 'fault' | 'contact';
  /**
   * Contact: the band index k (may be negative): the contact between STRATA_COLOURS[k mod 7] below and
   * STRATA_COLOURS[(k + 1) mod 7] above, at band coordinate k + 0.89.
   */
  band?: number;
  /** Contact: the side of the fault it lies on (the hanging wall is shifted down by the throw). */
  wall?: 'footwall' | 'hangingWall';
  /**
   * CIE76 ΔE (sRGB values as stored in the texture, D65) between the two colours across the trace: the two
   * strata for a contact; for the fault, between the trace colour and the strata colour nearest to it.
   * Shading and speckle, common to both sides, are left out.
   */
  contrast: number;
  /** A closed loop; its last point then repeats its first. */
  closed: boolean;
  /** On-surface polyline, xyz stride 3, model space metres, consecutive points at most `spacingM` apart. */
  points: Float64Array;
}

export interface RockSlabTruthOptions {
  /** Largest distance between consecutive points, metres. @default 0.0005 */
  spacingM?: number;
  /** Contacts with a lower CIE76 ΔE are left out. @default ROCK_DEFAULT_MIN_CONTRAST (20) */
  minContrast?: number;
  /**
   * Marching-squares cell, metres of lattice: loops smaller than about this (tiny closed contacts) can be
   * missed. @default 0.01
   */
  gridM?: number;
  /** Contact pieces shorter than this (stubs at chart borders and beside the fault trace) are left out, metres. @default 0.05 */
  minLengthM?: number;
}

/**
 * The fault trace (one closed loop around the slab for the default rock) and the strata contacts of the rock
 * that {@link generateRockSlab} makes with `options` (only its shape and seed matter, not cell or texture size).
 */
export function rockSlabTruthTraces(options: RockSlabOptions = {}, opts: RockSlabTruthOptions = {}): TruthTrace[] {
  const spacing = opts.spacingM ?? 0.0005;
  const minContrast = opts.minContrast ?? ROCK_DEFAULT_MIN_CONTRAST;
  const gridM = opts.gridM ?? 0.01;
  const minLength = opts.minLengthM ?? 0.05;
  if (!(spacing > 0) || !(gridM > 0)) throw new RangeError('rockSlabTruthTraces: spacingM and gridM must be > 0');
  const tracer = new LevelTracer(options, gridM, spacing);
  const traces: TruthTrace[] = [];

  tracer.useFault(1, 0);
  tracer.fillGrids();
  const faultContrast = Math.min(...STRATA_COLOURS.map((c) => deltaE76(c, FAULT_TRACE_COLOUR)));
  for (const loop of tracer.loops()) {
    const run = tracer.densify(loop, 0, loop.length);
    traces.push({ kind: 'fault', contrast: faultContrast, closed: true, points: run.xyz(spacing) });
  }

  for (const hanging of [false, true]) {
    tracer.useBand(hanging, 0);
    const { min, max } = tracer.fillGrids();
    const f = ROCK_CONTACT_BAND_FRACTION;
    for (let k = Math.ceil(min - f); k <= Math.floor(max - f); k++) {
      const contrast = strataContrast(k);
      if (contrast < minContrast) continue;
      tracer.useBand(hanging, k + f);
      for (const loop of tracer.loops()) {
        for (const points of tracer.contactPieces(loop, hanging, minLength)) {
          traces.push({
            kind: 'contact',
            band: k,
            wall: hanging ? 'hangingWall' : 'footwall',
            contrast,
            closed: points.closed,
            points: points.xyz,
          });
        }
      }
    }
  }
  return traces;
}

/** CIE76 ΔE between strata k and k + 1. */
function strataContrast(k: number): number {
  const n = STRATA_COLOURS.length;
  return deltaE76(STRATA_COLOURS[((k % n) + n) % n], STRATA_COLOURS[(((k + 1) % n) + n) % n]);
}

/** One piece of a level set inside grid cell (i, j) of a face: from one crossing to another. */
interface LoopLink {
  face: number;
  i: number;
  j: number;
  from: number;
  to: number;
}

interface Piece {
  xyz: Float64Array;
  closed: boolean;
}

/** PointRun fields: lattice coordinates, surface point, fault distance, the face of the step to the point. */
const LX = 0;
const X = 3;
const SD = 6;
const FACE = 7;
const STRIDE = 8;

/** Points along a level set, growing. */
class PointRun {
  data = new Float64Array(STRIDE * 256);
  count = 0;

  push(lx: number, ly: number, lz: number, x: number, y: number, z: number, sd: number, face: number): void {
    if ((this.count + 1) * STRIDE > this.data.length) {
      const grown = new Float64Array(this.data.length * 2);
      grown.set(this.data);
      this.data = grown;
    }
    const d = this.data;
    const o = this.count * STRIDE;
    d[o] = lx;
    d[o + 1] = ly;
    d[o + 2] = lz;
    d[o + 3] = x;
    d[o + 4] = y;
    d[o + 5] = z;
    d[o + 6] = sd;
    d[o + 7] = face;
    this.count++;
  }

  get(i: number, field: number): number {
    return this.data[i * STRIDE + field];
  }

  copyFrom(run: PointRun, i: number): void {
    const d = run.data;
    const o = i * STRIDE;
    this.push(d[o], d[o + 1], d[o + 2], d[o + 3], d[o + 4], d[o + 5], d[o + 6], d[o + 7]);
  }

  distance(i: number, x: number, y: number, z: number): number {
    const o = i * STRIDE + X;
    return Math.hypot(this.data[o] - x, this.data[o + 1] - y, this.data[o + 2] - z);
  }

  length(): number {
    let length = 0;
    for (let i = 1; i < this.count; i++)
      length += this.distance(i, this.get(i - 1, X), this.get(i - 1, X + 1), this.get(i - 1, X + 2));
    return length;
  }

  /**
   * The surface points, less those within a twentieth of `spacing` of the last one kept while the next is
   * still within `spacing` of it: shortening the step towards a step in the relief leaves such clusters.
   */
  xyz(spacing: number): Float64Array {
    const d = this.data;
    const out = new Float64Array(3 * this.count);
    let kept = 0;
    for (let i = 0; i < this.count; i++) {
      if (kept > 0 && i < this.count - 1) {
        const k = 3 * (kept - 1);
        if (
          this.distance(i, out[k], out[k + 1], out[k + 2]) < 0.05 * spacing &&
          this.distance(i + 1, out[k], out[k + 1], out[k + 2]) <= spacing
        )
          continue;
      }
      out[3 * kept] = d[i * STRIDE + X];
      out[3 * kept + 1] = d[i * STRIDE + X + 1];
      out[3 * kept + 2] = d[i * STRIDE + X + 2];
      kept++;
    }
    return out.slice(0, 3 * kept);
  }
}

/** Root finding stops when the bracket is this narrow (segment parameter) or the field this close to the level. */
const ROOT_STEP_TOLERANCE = 1e-13;
const ROOT_VALUE_TOLERANCE = 1e-13;
/** A walk step shorter than this (face metres) whose surface points are still far apart crosses a relief step. */
const RELIEF_STEP_LENGTH = 1e-9;
/** Finite-difference step of the field's gradient, face metres. */
const GRADIENT_STEP = 1e-7;
/** A walk step whose corrector moves the point more than this fraction of the step is retried shorter. */
const MAX_CORRECTION = 0.25;
const MAX_WALK_STEPS = 1_000_000;
/** Steps shorter than this fraction of the spacing that still fail mean a corner: the circle search takes over. */
const CORNER_STEP = 1e-3;
/** The circle search's angular step, radians (22.5°). */
const CIRCLE_STEP = Math.PI / 8;

class LevelTracer {
  private readonly surface: RockSurface;
  private readonly faces: Face[];
  /** Per face: its size along u and v (metres of the box; the charts' parameters scaled to be near-isotropic). */
  private readonly faceSize: [number, number][];
  /**
   * Per face: whether it is a side chart (front, back, left, right: box normal within 45° of horizontal,
   * including half of each rounded edge). Contacts are traced there only: on the top and the base the beds run
   * nearly parallel to the surface, so the colour blend (2.6 cm wide on the sides) spreads over decimetres — a
   * shading, not a line — and its level set, shaped by the relief's creases, is too ragged to follow.
   */
  private readonly sideFace: boolean[];
  /** Per face: the lattice coordinates (0 or 1) of its corner. */
  private readonly cornerFrac: [number, number, number][];
  /** Grid cells per lattice axis, shared by the faces so that their border nodes coincide. */
  private readonly cells: [number, number, number];
  /** Per face: grid values, (cellsU + 1) × (cellsV + 1), row-major in v. */
  private readonly grids: Float64Array[];
  private readonly spacing: number;
  private readonly gridM: number;

  /** The field: the fault distance (sign · sd − offset), or the strata band minus a level. */
  private faultMode = true;
  private sign = 1;
  private offset = 0;
  private hanging = false;
  private level = 0;

  // Crossings of the current level: lattice coordinates, and per crossing its two links.
  private crossLattice = new Float64Array(3 * 1024);
  private crossLinks = new Int32Array(2 * 1024);
  private crossCount = 0;
  private readonly crossOfEdge = new Map<number, number>();
  private links: LoopLink[] = [];

  // Scratch.
  private readonly box = new Float64Array(6);
  private readonly point = new Float64Array(3);
  private readonly lattice = new Float64Array(3);
  private readonly probe = new Float64Array(3);
  private readonly corrected = new Float64Array(3);
  private readonly nodeA = new Int32Array(3);
  private readonly nodeB = new Int32Array(3);

  constructor(options: RockSlabOptions, gridM: number, spacing: number) {
    const o = resolveRockSlabOptions(options);
    this.surface = new RockSurface(o);
    const { nx, ny, nz } = latticeSize(o);
    this.faces = buildFaces(o, nx, ny, nz);
    const size = [o.widthM, o.heightM, o.depthM];
    const n = [nx, ny, nz];
    this.faceSize = this.faces.map((f) => [size[f.uAxis], size[f.vAxis]]);
    this.sideFace = this.faces.map((f) => f.uAxis === 1 || f.vAxis === 1);
    this.cornerFrac = this.faces.map((f) => [f.corner[0] / n[0], f.corner[1] / n[1], f.corner[2] / n[2]]);
    const cells = (m: number) => Math.max(2, Math.ceil(m / gridM));
    this.cells = [cells(o.widthM), cells(o.heightM), cells(o.depthM)];
    this.grids = this.faces.map((f) => new Float64Array((this.cells[f.uAxis] + 1) * (this.cells[f.vAxis] + 1)));
    this.spacing = spacing;
    this.gridM = gridM;
  }

  useFault(sign: number, offset: number): void {
    this.faultMode = true;
    this.sign = sign;
    this.offset = offset;
  }

  useBand(hanging: boolean, level: number): void {
    this.faultMode = false;
    this.hanging = hanging;
    this.level = level;
  }

  /** The current field at lattice coordinates, before subtracting a band level. */
  private value(lx: number, ly: number, lz: number): number {
    const s = this.surface;
    if (this.faultMode) {
      const b = this.box;
      s.boxPointAtLattice(lx, ly, lz, b);
      return this.sign * s.faultDistance(b[0], b[1], b[2]) - this.offset;
    }
    const p = this.point;
    s.pointAtLattice(lx, ly, lz, p);
    return s.strataBand(p[0], p[1], p[2], this.hanging);
  }

  /** The current field relative to its level: the level set is where this is 0. */
  private levelValue(lx: number, ly: number, lz: number): number {
    return this.faultMode ? this.value(lx, ly, lz) : this.value(lx, ly, lz) - this.level;
  }

  private levelValueAt(fi: number, a: number, b: number): number {
    const l = this.probe;
    this.faceLattice(fi, a, b, l);
    return this.levelValue(l[0], l[1], l[2]);
  }

  /** Fills each face's grid with the current field (the band itself, for band fields); returns its range. */
  fillGrids(): { min: number; max: number } {
    let min = Infinity;
    let max = -Infinity;
    const node = this.nodeA;
    const c = this.cells;
    for (let fi = 0; fi < this.faces.length; fi++) {
      const f = this.faces[fi];
      const grid = this.grids[fi];
      const cu = c[f.uAxis];
      const cv = c[f.vAxis];
      for (let j = 0; j <= cv; j++) {
        for (let i = 0; i <= cu; i++) {
          this.nodeLattice(f, i, j, node);
          const v = this.value(node[0] / c[0], node[1] / c[1], node[2] / c[2]);
          grid[j * (cu + 1) + i] = v;
          if (v < min) min = v;
          if (v > max) max = v;
        }
      }
    }
    return { min, max };
  }

  /** Integer grid coordinates (0 … cells, per axis) of face f's node (i, j). */
  private nodeLattice(f: Face, i: number, j: number, out: Int32Array): void {
    for (let a = 0; a < 3; a++) out[a] = f.corner[a] === 0 ? 0 : this.cells[a];
    out[f.uAxis] += f.uSign * i;
    out[f.vAxis] += f.vSign * j;
  }

  private nodeKey(node: Int32Array): number {
    return (node[0] * (this.cells[1] + 1) + node[1]) * (this.cells[2] + 1) + node[2];
  }

  /**
   * The closed loops of the current level set over the whole slab, as chains of links. Marching squares per
   * face; a cell with four crossings is resolved by the field at its centre.
   */
  loops(): LoopLink[][] {
    this.crossCount = 0;
    this.crossOfEdge.clear();
    this.links = [];
    const level = this.faultMode ? 0 : this.level;
    for (let fi = 0; fi < this.faces.length; fi++) {
      const f = this.faces[fi];
      const grid = this.grids[fi];
      const cu = this.cells[f.uAxis];
      const cv = this.cells[f.vAxis];
      const [lu, lv] = this.faceSize[fi];
      for (let j = 0; j < cv; j++) {
        for (let i = 0; i < cu; i++) {
          const v00 = grid[j * (cu + 1) + i] - level;
          const v10 = grid[j * (cu + 1) + i + 1] - level;
          const v11 = grid[(j + 1) * (cu + 1) + i + 1] - level;
          const v01 = grid[(j + 1) * (cu + 1) + i] - level;
          const b0 = v00 >= 0;
          const b1 = v10 >= 0;
          const b2 = v11 >= 0;
          const b3 = v01 >= 0;
          if (b0 === b1 && b1 === b2 && b2 === b3) continue;
          // Edges: bottom (00–10), right (10–11), top (01–11), left (00–01).
          const e0 = b0 !== b1 ? this.crossing(f, i, j, i + 1, j, v00, v10) : -1;
          const e1 = b1 !== b2 ? this.crossing(f, i + 1, j, i + 1, j + 1, v10, v11) : -1;
          const e2 = b3 !== b2 ? this.crossing(f, i, j + 1, i + 1, j + 1, v01, v11) : -1;
          const e3 = b0 !== b3 ? this.crossing(f, i, j, i, j + 1, v00, v01) : -1;
          if (e0 >= 0 && e1 >= 0 && e2 >= 0 && e3 >= 0) {
            const centre = this.levelValueAt(fi, ((i + 0.5) * lu) / cu, ((j + 0.5) * lv) / cv) >= 0;
            if (centre === b0) {
              // Corners 00 and 11 connect through the centre: the level set cuts off corners 10 and 01.
              this.link(fi, i, j, e0, e1);
              this.link(fi, i, j, e2, e3);
            } else {
              this.link(fi, i, j, e0, e3);
              this.link(fi, i, j, e1, e2);
            }
          } else if (e0 >= 0) {
            this.link(fi, i, j, e0, e1 >= 0 ? e1 : e2 >= 0 ? e2 : e3);
          } else if (e1 >= 0) {
            this.link(fi, i, j, e1, e2 >= 0 ? e2 : e3);
          } else {
            this.link(fi, i, j, e2, e3);
          }
        }
      }
    }
    const visited = new Uint8Array(this.links.length);
    const loops: LoopLink[][] = [];
    for (let l0 = 0; l0 < this.links.length; l0++) {
      if (visited[l0]) continue;
      const loop: LoopLink[] = [];
      let l = l0;
      let from = this.links[l0].from;
      for (;;) {
        visited[l] = 1;
        const link = this.links[l];
        const to = link.from === from ? link.to : link.from;
        loop.push({ face: link.face, i: link.i, j: link.j, from, to });
        const a = this.crossLinks[2 * to];
        const b = this.crossLinks[2 * to + 1];
        if (a < 0 || b < 0) throw new Error('rockSlabTruth: a level-set crossing with one link (grids do not match)');
        const next = a === l ? b : a;
        if (next === l0) break;
        l = next;
        from = to;
      }
      loops.push(loop);
    }
    return loops;
  }

  private link(face: number, i: number, j: number, a: number, b: number): void {
    const id = this.links.length;
    this.links.push({ face, i, j, from: a, to: b });
    for (const c of [a, b]) {
      const slot = this.crossLinks[2 * c] < 0 ? 2 * c : 2 * c + 1;
      if (this.crossLinks[slot] >= 0) throw new Error('rockSlabTruth: a level-set crossing with three links');
      this.crossLinks[slot] = id;
    }
  }

  /**
   * The crossing on the grid edge between face f's nodes (i0, j0) and (i1, j1): one id per edge of the whole
   * slab, refined from the end with the smaller node key, so both faces of a cube edge get the same point.
   */
  private crossing(f: Face, i0: number, j0: number, i1: number, j1: number, v0: number, v1: number): number {
    const a = this.nodeA;
    const b = this.nodeB;
    this.nodeLattice(f, i0, j0, a);
    this.nodeLattice(f, i1, j1, b);
    let ka = this.nodeKey(a);
    let kb = this.nodeKey(b);
    let va = v0;
    let vb = v1;
    if (ka > kb) {
      [ka, kb, va, vb] = [kb, ka, v1, v0];
      for (let i = 0; i < 3; i++) [a[i], b[i]] = [b[i], a[i]];
    }
    const c = this.cells;
    const key = ka * (c[0] + 1) * (c[1] + 1) * (c[2] + 1) + kb;
    const known = this.crossOfEdge.get(key);
    if (known !== undefined) return known;
    const ax = a[0] / c[0];
    const ay = a[1] / c[1];
    const az = a[2] / c[2];
    this.root(ax, ay, az, b[0] / c[0] - ax, b[1] / c[1] - ay, b[2] / c[2] - az, va, vb, this.lattice);
    const id = this.crossCount++;
    if (3 * this.crossCount > this.crossLattice.length) {
      const lattice = new Float64Array(this.crossLattice.length * 2);
      lattice.set(this.crossLattice);
      this.crossLattice = lattice;
      const links = new Int32Array(this.crossLinks.length * 2);
      links.set(this.crossLinks);
      this.crossLinks = links;
    }
    this.crossLattice.set(this.lattice, 3 * id);
    this.crossLinks[2 * id] = -1;
    this.crossLinks[2 * id + 1] = -1;
    this.crossOfEdge.set(key, id);
    return id;
  }

  /**
   * The level set's point on the lattice segment a + τ·d, τ in [0, 1], whose ends have level values fa and fb
   * on opposite sides (≥ 0 counts as above): the Illinois variant of regula falsi. Writes lattice coordinates.
   */
  private root(
    ax: number,
    ay: number,
    az: number,
    dx: number,
    dy: number,
    dz: number,
    fa: number,
    fb: number,
    out: Float64Array,
  ): void {
    let t0 = 0;
    let t1 = 1;
    let f0 = fa;
    let f1 = fb;
    let t = f0 === 0 ? 0 : 1;
    let kept = 0;
    for (let iter = 0; iter < 100 && f0 !== 0 && t1 - t0 > ROOT_STEP_TOLERANCE; iter++) {
      t = (t0 * f1 - t1 * f0) / (f1 - f0);
      if (!(t > t0 && t < t1)) t = 0.5 * (t0 + t1);
      const f = this.levelValue(ax + t * dx, ay + t * dy, az + t * dz);
      if (Math.abs(f) <= ROOT_VALUE_TOLERANCE) break;
      if (f >= 0 === f0 >= 0) {
        t0 = t;
        f0 = f;
        // The same end kept twice: halve its value so that it moves too (Illinois).
        if (kept === 1) f1 *= 0.5;
        kept = 1;
      } else {
        t1 = t;
        f1 = f;
        if (kept === -1) f0 *= 0.5;
        kept = -1;
      }
      t = 0.5 * (t0 + t1);
    }
    out[0] = ax + t * dx;
    out[1] = ay + t * dy;
    out[2] = az + t * dz;
  }

  /** Face fi's point (a, b), in metres along its u and v axes, → lattice coordinates. */
  private faceLattice(fi: number, a: number, b: number, out: Float64Array): void {
    const f = this.faces[fi];
    const c = this.cornerFrac[fi];
    const [lu, lv] = this.faceSize[fi];
    out[0] = c[0];
    out[1] = c[1];
    out[2] = c[2];
    out[f.uAxis] += (f.uSign * a) / lu;
    out[f.vAxis] += (f.vSign * b) / lv;
  }

  private faceA(fi: number, lattice: ArrayLike<number>, offset: number): number {
    const f = this.faces[fi];
    return (lattice[offset + f.uAxis] - this.cornerFrac[fi][f.uAxis]) * f.uSign * this.faceSize[fi][0];
  }

  private faceB(fi: number, lattice: ArrayLike<number>, offset: number): number {
    const f = this.faces[fi];
    return (lattice[offset + f.vAxis] - this.cornerFrac[fi][f.vAxis]) * f.vSign * this.faceSize[fi][1];
  }

  /**
   * The level set's point near face fi's point (a, b), searched along ±(na, nb) from `firstStep`, doubling, out
   * to `reach` (face metres): the first bracket found, nearest first. Writes lattice coordinates; false when
   * the level set is not there.
   */
  private project(
    fi: number,
    a: number,
    b: number,
    na: number,
    nb: number,
    firstStep: number,
    reach: number,
    out: Float64Array,
  ): boolean {
    const l = this.probe;
    this.faceLattice(fi, a, b, l);
    const mx = l[0];
    const my = l[1];
    const mz = l[2];
    const f0 = this.levelValue(mx, my, mz);
    if (f0 === 0) {
      out.set(l);
      return true;
    }
    for (let step = firstStep; step <= reach; step *= 2) {
      for (let side = 1; side >= -1; side -= 2) {
        this.faceLattice(fi, a + side * step * na, b + side * step * nb, l);
        const f = this.levelValue(l[0], l[1], l[2]);
        if (f >= 0 !== f0 >= 0) {
          this.root(mx, my, mz, l[0] - mx, l[1] - my, l[2] - mz, f0, f, out);
          return true;
        }
      }
    }
    return false;
  }

  /** Appends the surface point at lattice coordinates l to the run; `face` is the face of the step to it. */
  private emit(run: PointRun, lx: number, ly: number, lz: number, face: number): void {
    const p = this.point;
    this.surface.pointAtLattice(lx, ly, lz, p);
    run.push(lx, ly, lz, p[0], p[1], p[2], this.surface.faultDistanceOfLastPoint, face);
  }

  /**
   * The points of `count` links of a loop from link `from` on (wrapping around): the first link's start
   * crossing, then each link walked to its end crossing.
   */
  densify(loop: LoopLink[], from: number, count: number): PointRun {
    const run = new PointRun();
    const first = loop[from % loop.length];
    const cl = this.crossLattice;
    this.emit(run, cl[3 * first.from], cl[3 * first.from + 1], cl[3 * first.from + 2], first.face);
    for (let k = 0; k < count; k++) this.walk(run, loop[(from + k) % loop.length]);
    return run;
  }

  /**
   * Follows the level set from the run's last point (the link's start crossing) to its end crossing, by
   * predictor–corrector steps in face metres: along the tangent, then back onto the level set along the
   * gradient. Steps shrink until consecutive surface points are at most `spacing` apart and the corrector
   * moves a point by at most a quarter step (so the walk cannot jump to a nearby branch at a near-saddle).
   * Where the surface steps (the relief is flattened under the base, from box normal y < −0.9: a jump of up to
   * a few millimetres on the bottom edges), the walk bridges it straight, as the mesh does with a row of
   * triangles.
   */
  private walk(run: PointRun, link: LoopLink): void {
    const fi = link.face;
    const f = this.faces[fi];
    const [lu, lv] = this.faceSize[fi];
    const cu = this.cells[f.uAxis];
    const cv = this.cells[f.vAxis];
    const cl = this.crossLattice;
    const to = 3 * link.to;
    const endA = this.faceA(fi, cl, to);
    const endB = this.faceB(fi, cl, to);
    const p = this.point;
    this.surface.pointAtLattice(cl[to], cl[to + 1], cl[to + 2], p);
    const endX = p[0];
    const endY = p[1];
    const endZ = p[2];
    const spacing = this.spacing;
    const target = 0.9 * spacing;
    let last = run.count - 1;
    let a = this.faceA(fi, run.data, last * STRIDE + LX);
    let b = this.faceB(fi, run.data, last * STRIDE + LX);
    // The cell, grown by half a cell: the walk must stay near it.
    const a0 = (link.i - 0.5) * (lu / cu);
    const a1 = (link.i + 1.5) * (lu / cu);
    const b0 = (link.j - 0.5) * (lv / cv);
    const b1 = (link.j + 1.5) * (lv / cv);
    // Heading: into the cell, across the edge the start crossing lies on.
    const edge = 1e-9 * (lu + lv);
    let ha = endA - a;
    let hb = endB - b;
    if (Math.abs(a - (link.i * lu) / cu) < edge) [ha, hb] = [1, 0];
    else if (Math.abs(a - ((link.i + 1) * lu) / cu) < edge) [ha, hb] = [-1, 0];
    else if (Math.abs(b - (link.j * lv) / cv) < edge) [ha, hb] = [0, 1];
    else if (Math.abs(b - ((link.j + 1) * lv) / cv) < edge) [ha, hb] = [0, -1];
    let h = target;
    const q = this.corrected;
    // Which hand the field's positive side is on: set by the first step, kept through corners.
    let hand = 0;
    for (let steps = 0; ; steps++) {
      if (steps > MAX_WALK_STEPS) throw new Error('rockSlabTruth: a walk along the level set did not end');
      last = run.count - 1;
      const px = run.get(last, X);
      const py = run.get(last, X + 1);
      const pz = run.get(last, X + 2);
      const remaining = Math.hypot(endA - a, endB - b);
      if (remaining <= 1.5 * h) {
        const gap = Math.hypot(endX - px, endY - py, endZ - pz);
        if (gap <= spacing || remaining < RELIEF_STEP_LENGTH) {
          if (gap > spacing) this.bridge(run, cl[to], cl[to + 1], cl[to + 2], endX, endY, endZ, fi);
          this.emit(run, cl[to], cl[to + 1], cl[to + 2], fi);
          return;
        }
        h = remaining / Math.ceil(gap / target);
      }
      const f0 = this.levelValueAt(fi, a, b);
      const ga = (this.levelValueAt(fi, a + GRADIENT_STEP, b) - f0) / GRADIENT_STEP;
      const gb = (this.levelValueAt(fi, a, b + GRADIENT_STEP) - f0) / GRADIENT_STEP;
      const g = Math.hypot(ga, gb);
      if (!(g > 0)) throw new Error('rockSlabTruth: the level set runs through a critical point of its field');
      const na = ga / g;
      const nb = gb / g;
      if (hand === 0) hand = -nb * ha + na * hb < 0 ? -1 : 1;
      const ta = -hand * nb;
      const tb = hand * na;
      let d3 = 0;
      let bridged = false;
      for (;;) {
        const qa = a + h * ta;
        const qb = b + h * tb;
        const found = this.project(fi, qa, qb, na, nb, 0.05 * h, MAX_CORRECTION * h, q);
        if (found) {
          const ca = this.faceA(fi, q, 0);
          const cb = this.faceB(fi, q, 0);
          this.surface.pointAtLattice(q[0], q[1], q[2], p);
          d3 = Math.hypot(p[0] - px, p[1] - py, p[2] - pz);
          if (Math.hypot(ca - qa, cb - qb) <= MAX_CORRECTION * h) {
            if (d3 <= spacing) break;
            if (h < RELIEF_STEP_LENGTH) {
              bridged = true;
              break;
            }
          }
        } else if (h < CORNER_STEP * spacing) {
          // The tangent is no guide at a corner of the level set (a crease of the ridged relief): look for it on
          // a circle ahead instead.
          if (this.circleStep(fi, a, b, ha, hb, 0.5 * target, q)) {
            this.surface.pointAtLattice(q[0], q[1], q[2], p);
            d3 = Math.hypot(p[0] - px, p[1] - py, p[2] - pz);
            if (d3 <= spacing) break;
          }
          throw new Error('rockSlabTruth: lost the level set');
        } else {
          d3 = 0;
        }
        h *= d3 > spacing ? Math.max(0.1, Math.min(0.5, target / d3)) : 0.5;
      }
      if (bridged) this.bridge(run, q[0], q[1], q[2], p[0], p[1], p[2], fi);
      this.emit(run, q[0], q[1], q[2], fi);
      const na2 = this.faceA(fi, q, 0);
      const nb2 = this.faceB(fi, q, 0);
      ha = na2 - a;
      hb = nb2 - b;
      a = na2;
      b = nb2;
      if (a < a0 || a > a1 || b < b0 || b > b1) throw new Error('rockSlabTruth: a walk left its grid cell');
      if (!bridged) h = Math.min(4 * h, 8 * spacing, d3 > 0 ? (h * target) / d3 : 4 * h);
    }
  }

  /**
   * The level set's point at distance r (face metres) from face fi's point (a, b), searched on the circle from
   * the heading (ha, hb) outwards to ±157.5° (not back where the walk came from), nearest the heading first.
   */
  private circleStep(fi: number, a: number, b: number, ha: number, hb: number, r: number, out: Float64Array): boolean {
    const heading = Math.atan2(hb, ha);
    const at = (angle: number) => this.levelValueAt(fi, a + r * Math.cos(angle), b + r * Math.sin(angle));
    const f0 = at(heading);
    for (let k = 1; k <= 7; k++) {
      for (let side = 1; side >= -1; side -= 2) {
        const inner = heading + side * (k - 1) * CIRCLE_STEP;
        const outer = heading + side * k * CIRCLE_STEP;
        const fi0 = k === 1 ? f0 : at(inner);
        const fo = at(outer);
        if (fi0 >= 0 === fo >= 0) continue;
        let lo = inner;
        let hi = outer;
        const loAbove = fi0 >= 0;
        for (let iter = 0; iter < 60; iter++) {
          const mid = 0.5 * (lo + hi);
          if (at(mid) >= 0 === loAbove) lo = mid;
          else hi = mid;
        }
        this.faceLattice(fi, a + r * Math.cos(lo), b + r * Math.sin(lo), out);
        return true;
      }
    }
    return false;
  }

  /** Straight points from the run's last point towards surface point (x, y, z) at lattice (lx, ly, lz), not emitted. */
  private bridge(run: PointRun, lx: number, ly: number, lz: number, x: number, y: number, z: number, fi: number): void {
    const last = run.count - 1;
    const ax = run.get(last, X);
    const ay = run.get(last, X + 1);
    const az = run.get(last, X + 2);
    const sd = run.get(last, SD);
    const steps = Math.ceil(Math.hypot(x - ax, y - ay, z - az) / (0.9 * this.spacing));
    for (let k = 1; k < steps; k++) {
      const u = k / steps;
      run.push(lx, ly, lz, ax + u * (x - ax), ay + u * (y - ay), az + u * (z - az), sd, fi);
    }
  }

  /**
   * The pieces of a contact loop (the current band level) that the texture shows as lines: on the side charts
   * (ending on their borders with the top and bottom charts), on the given side of the fault and outside its
   * dark trace, cut where they reach |fault distance| = ROCK_CONTACT_CUT_M.
   */
  contactPieces(loop: LoopLink[], hanging: boolean, minLength: number): Piece[] {
    const wallSign = hanging ? 1 : -1;
    const cl = this.crossLattice;
    // Links on the top and bottom charts, and links wholly on the wrong side of the fault (with a margin of
    // three cells, for the charts' stretch), are not walked: that half of every loop costs nothing.
    const margin = 3 * this.gridM;
    const keep = loop.map(
      (link) =>
        this.sideFace[link.face] &&
        (this.wallDistance(cl, 3 * link.from, wallSign) > ROCK_CONTACT_CUT_M - margin ||
          this.wallDistance(cl, 3 * link.to, wallSign) > ROCK_CONTACT_CUT_M - margin),
    );
    const pieces: Piece[] = [];
    const skipped = keep.indexOf(false);
    if (skipped < 0) {
      this.splitRun(this.densify(loop, 0, loop.length), wallSign, true, minLength, pieces);
      return pieces;
    }
    // Walk from a skipped link (offsets 0 and n), so that no kept stretch is split by the loop's start.
    const n = loop.length;
    let k = 1;
    while (k < n) {
      if (!keep[(skipped + k) % n]) {
        k++;
        continue;
      }
      let count = 0;
      while (k + count < n && keep[(skipped + k + count) % n]) count++;
      this.splitRun(this.densify(loop, (skipped + k) % n, count), wallSign, false, minLength, pieces);
      k += count;
    }
    return pieces;
  }

  private wallDistance(lattice: Float64Array, offset: number, wallSign: number): number {
    const b = this.box;
    this.surface.boxPointAtLattice(lattice[offset], lattice[offset + 1], lattice[offset + 2], b);
    return wallSign * this.surface.faultDistance(b[0], b[1], b[2]);
  }

  /**
   * Splits a walked run into its stretches outside the fault trace (wallSign · sd ≥ cut), each end inside the
   * run cut exactly at the limit; the run's own ends are chart borders. A closed run's last point repeats its
   * first.
   */
  private splitRun(run: PointRun, wallSign: number, closedLoop: boolean, minLength: number, pieces: Piece[]): void {
    const n = closedLoop ? run.count - 1 : run.count;
    const valid = (i: number) => wallSign * run.get(i, SD) >= ROCK_CONTACT_CUT_M;
    // A closed run is split from an invalid point, so that no valid stretch wraps around its end.
    let start = 0;
    if (closedLoop) {
      while (start < n && valid(start)) start++;
      if (start === n) {
        pieces.push({ xyz: run.xyz(this.spacing), closed: true });
        return;
      }
    }
    const at = (i: number) => (start + i) % n;
    // The step from point j to the next lies on the face recorded with the next point (j + 1 ≤ count − 1).
    const stepFace = (j: number) => run.get(j + 1, FACE);
    let i = 0;
    while (i < n) {
      if (!valid(at(i))) {
        i++;
        continue;
      }
      let len = 0;
      while (i + len < n && valid(at(i + len))) len++;
      const piece = new PointRun();
      if (closedLoop || i > 0) {
        const before = (at(i) + n - 1) % n;
        this.cutPoint(run, before, at(i), stepFace(before), wallSign, piece);
      }
      for (let k = 0; k < len; k++) piece.copyFrom(run, at(i + k));
      if (closedLoop || i + len < n) {
        const last = at(i + len - 1);
        this.cutPoint(run, at(i + len), last, stepFace(last), wallSign, piece);
      }
      if (piece.count >= 2 && piece.length() >= minLength) pieces.push({ xyz: piece.xyz(this.spacing), closed: false });
      i += len;
    }
  }

  /**
   * Appends the contact's point where it reaches the cut, between the run's points `outside` and `inside`
   * (a step on face fi): the root of wallSign · sd − cut on their lattice segment, put back on the level set.
   */
  private cutPoint(run: PointRun, outside: number, inside: number, fi: number, wallSign: number, to: PointRun): void {
    const d = run.data;
    const oi = inside * STRIDE;
    const oo = outside * STRIDE;
    const ix = d[oi];
    const iy = d[oi + 1];
    const iz = d[oi + 2];
    const level = this.level;
    const hanging = this.hanging;
    this.useFault(wallSign, ROCK_CONTACT_CUT_M);
    const fIn = this.levelValue(ix, iy, iz);
    const fOut = this.levelValue(d[oo], d[oo + 1], d[oo + 2]);
    const c = this.lattice;
    this.root(ix, iy, iz, d[oo] - ix, d[oo + 1] - iy, d[oo + 2] - iz, fIn, fOut, c);
    this.useBand(hanging, level);
    const da = this.faceA(fi, d, oo) - this.faceA(fi, d, oi);
    const db = this.faceB(fi, d, oo) - this.faceB(fi, d, oi);
    const len = Math.hypot(da, db);
    const q = this.corrected;
    if (
      len > 0 &&
      this.project(fi, this.faceA(fi, c, 0), this.faceB(fi, c, 0), -db / len, da / len, 0.05 * len, 2 * len, q)
    )
      this.emit(to, q[0], q[1], q[2], fi);
  }
}

/** CIE76 ΔE between two sRGB colours (channels 0..1), through CIE L*a*b* with the D65 white. */
function deltaE76(a: readonly [number, number, number], b: readonly [number, number, number]): number {
  const la = lab(a);
  const lb = lab(b);
  return Math.hypot(la[0] - lb[0], la[1] - lb[1], la[2] - lb[2]);
}

function lab(rgb: readonly [number, number, number]): [number, number, number] {
  const r = srgbToLinear(rgb[0]);
  const g = srgbToLinear(rgb[1]);
  const b = srgbToLinear(rgb[2]);
  const x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / 0.95047;
  const y = 0.2126729 * r + 0.7151522 * g + 0.072175 * b;
  const z = (0.0193339 * r + 0.119192 * g + 0.9503041 * b) / 1.08883;
  const f = (t: number) => (t > (6 / 29) ** 3 ? Math.cbrt(t) : t / (3 * (6 / 29) ** 2) + 4 / 29);
  return [116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))];
}
