import { GradientNoise3 } from '../math/noise';

/**
 * The project's own default model: a standing rock slab the size of the paper's study model
 * (2 m wide, 1.16 m tall, 0.45 m deep, in metres, base on y = 0, front face towards +z), with
 * photogrammetry-like relief, a six-chart UV atlas at uniform texel density, and a colour texture
 * of sedimentary strata offset by a dipping fault whose dark trace is the line users practise on.
 *
 * Everything is a pure function of the options, so the model is identical on every machine.
 * Geometry and texture are evaluated from one analytic surface, so the texture matches the relief.
 */
export interface RockSlabOptions {
  /** @default 2 */
  widthM?: number;
  /** @default 1.16 */
  heightM?: number;
  /** @default 0.45 */
  depthM?: number;
  /** Target edge length of the surface grid; sets the triangle count. @default 0.0125 */
  cellSizeM?: number;
  /** Texture edge in texels (square RGBA8); 0 for no texture. @default 1024 */
  textureSize?: number;
  /** @default 7 */
  seed?: number;
}

export interface GeneratedTexture {
  width: number;
  height: number;
  /** RGBA8, row 0 at v = 0 (glTF convention, flipY = false). */
  data: Uint8Array;
}

export interface GeneratedMesh {
  name: string;
  positions: Float32Array;
  normals: Float32Array;
  uvs: Float32Array;
  index: Uint32Array;
  texture: GeneratedTexture | null;
}

/** Where the fault plane sits and how it cuts the slab (model space, metres). */
const FAULT_POINT = [0.15, 0.58, 0.2] as const;
/** Exported, like the other internals below, for rockSlabTruth.ts, which traces the texture's lines exactly. */
export const FAULT_NORMAL = normalize3(0.86, 0.5, 0.12);
const FAULT_THROW_M = 0.09;
export const FAULT_TRACE_HALF_WIDTH_M = 0.006;

export interface Face {
  /** Cube-lattice corner (0 or n per axis) and the two lattice axes spanned, with direction. */
  corner: [number, number, number];
  uAxis: number;
  uSign: 1 | -1;
  vAxis: number;
  vSign: 1 | -1;
  /** Atlas rectangle in metres of chart; rotated charts run u along the atlas' v. */
  atlas: { x: number; y: number; w: number; h: number; rotated: boolean };
}

/** The triangle count that {@link generateRockSlab} produces for the given options. */
export function rockSlabTriangleCount(options: RockSlabOptions = {}): number {
  const { nx, ny, nz } = latticeSize(resolveRockSlabOptions(options));
  return 4 * (nx * ny + nx * nz + ny * nz);
}

/** The cell size that yields about `triangles` triangles on the default-sized slab. */
export function rockSlabCellSizeFor(triangles: number, options: RockSlabOptions = {}): number {
  const o = resolveRockSlabOptions(options);
  const area = 2 * (o.widthM * o.heightM + o.widthM * o.depthM + o.heightM * o.depthM);
  return Math.sqrt((2 * area) / triangles);
}

export function generateRockSlab(options: RockSlabOptions = {}): GeneratedMesh {
  const o = resolveRockSlabOptions(options);
  const surface = new RockSurface(o);
  const { nx, ny, nz } = latticeSize(o);
  const n = [nx, ny, nz];
  const faces = buildFaces(o, nx, ny, nz);

  let vertexCount = 0;
  let triangleCount = 0;
  for (const f of faces) {
    const nu = n[f.uAxis];
    const nv = n[f.vAxis];
    vertexCount += (nu + 1) * (nv + 1);
    triangleCount += 2 * nu * nv;
  }
  const positions = new Float32Array(vertexCount * 3);
  const uvs = new Float32Array(vertexCount * 2);
  const index = new Uint32Array(triangleCount * 3);
  // Vertices duplicated along chart borders share a lattice id, so their normals can be merged.
  const latticeIds = new Float64Array(vertexCount);
  const atlasSize = atlasSizeM(o);

  const lattice = [0, 0, 0];
  const point = new Float64Array(3);
  let v = 0;
  let t = 0;
  for (const f of faces) {
    const nu = n[f.uAxis];
    const nv = n[f.vAxis];
    const base = v;
    for (let j = 0; j <= nv; j++) {
      for (let i = 0; i <= nu; i++) {
        lattice[0] = f.corner[0];
        lattice[1] = f.corner[1];
        lattice[2] = f.corner[2];
        lattice[f.uAxis] += f.uSign * i;
        lattice[f.vAxis] += f.vSign * j;
        surface.pointAtLattice(lattice[0] / nx, lattice[1] / ny, lattice[2] / nz, point);
        positions[3 * v] = point[0];
        positions[3 * v + 1] = point[1];
        positions[3 * v + 2] = point[2];
        const [au, av] = atlasUV(f, i / nu, j / nv, atlasSize);
        uvs[2 * v] = au;
        uvs[2 * v + 1] = av;
        latticeIds[v] = (lattice[0] * (ny + 1) + lattice[1]) * (nz + 1) + lattice[2];
        v++;
      }
    }
    for (let j = 0; j < nv; j++) {
      for (let i = 0; i < nu; i++) {
        const a = base + j * (nu + 1) + i;
        const b = a + 1;
        const c = a + nu + 1;
        const d = c + 1;
        // Alternate the diagonal so the relief has no directional grain.
        if ((i + j) % 2 === 0) {
          index.set([a, b, d, a, d, c], t);
        } else {
          index.set([a, b, c, b, d, c], t);
        }
        t += 6;
      }
    }
  }

  const normals = weldedVertexNormals(positions, index, latticeIds);
  const texture = o.textureSize > 0 ? paintTexture(o, faces, surface, n, atlasSize) : null;
  return { name: 'Rock slab (generated)', positions, normals, uvs, index, texture };
}

export type Resolved = Required<RockSlabOptions>;

export function resolveRockSlabOptions(options: RockSlabOptions): Resolved {
  return {
    widthM: options.widthM ?? 2,
    heightM: options.heightM ?? 1.16,
    depthM: options.depthM ?? 0.45,
    cellSizeM: options.cellSizeM ?? 0.0125,
    textureSize: options.textureSize ?? 1024,
    seed: options.seed ?? 7,
  };
}

export function latticeSize(o: Resolved): { nx: number; ny: number; nz: number } {
  const cells = (m: number) => Math.max(2, Math.round(m / o.cellSizeM));
  return { nx: cells(o.widthM), ny: cells(o.heightM), nz: cells(o.depthM) };
}

/** Atlas padding between charts, in metres of surface; it holds the dilated chart borders. */
const ATLAS_PAD_M = 0.03;

export function atlasSizeM(o: Resolved): number {
  const columnA = 5 * ATLAS_PAD_M + 2 * o.heightM + 2 * o.depthM;
  const width = 3 * ATLAS_PAD_M + o.widthM + o.heightM;
  return Math.max(columnA, width);
}

export function buildFaces(o: Resolved, nx: number, ny: number, nz: number): Face[] {
  const p = ATLAS_PAD_M;
  const { widthM: w, heightM: h, depthM: d } = o;
  const colB = 2 * p + w;
  // Column A: front, back, top, bottom (all w wide). Column B: left, right, turned on their side.
  return [
    { corner: [0, 0, nz], uAxis: 0, uSign: 1, vAxis: 1, vSign: 1, atlas: { x: p, y: p, w, h, rotated: false } },
    {
      corner: [nx, 0, 0],
      uAxis: 0,
      uSign: -1,
      vAxis: 1,
      vSign: 1,
      atlas: { x: p, y: 2 * p + h, w, h, rotated: false },
    },
    {
      corner: [0, ny, nz],
      uAxis: 0,
      uSign: 1,
      vAxis: 2,
      vSign: -1,
      atlas: { x: p, y: 3 * p + 2 * h, w, h: d, rotated: false },
    },
    {
      corner: [0, 0, 0],
      uAxis: 0,
      uSign: 1,
      vAxis: 2,
      vSign: 1,
      atlas: { x: p, y: 4 * p + 2 * h + d, w, h: d, rotated: false },
    },
    {
      corner: [nx, 0, nz],
      uAxis: 2,
      uSign: -1,
      vAxis: 1,
      vSign: 1,
      atlas: { x: colB, y: p, w: d, h, rotated: true },
    },
    {
      corner: [0, 0, 0],
      uAxis: 2,
      uSign: 1,
      vAxis: 1,
      vSign: 1,
      atlas: { x: colB, y: 2 * p + d, w: d, h, rotated: true },
    },
  ];
}

/** Chart parameters (s, t) in [0, 1]² → atlas UV. Rotated charts put s along v and t along u. */
function atlasUV(f: Face, s: number, t: number, atlasSize: number): [number, number] {
  const a = f.atlas;
  if (a.rotated) return [(a.x + t * a.h) / atlasSize, (a.y + s * a.w) / atlasSize];
  return [(a.x + s * a.w) / atlasSize, (a.y + t * a.h) / atlasSize];
}

/**
 * The analytic rock: a rounded box whose surface is pushed along its normal by fractal noise,
 * a groove and a small step along the fault trace.
 */
export class RockSurface {
  private readonly relief: GradientNoise3;
  private readonly grain: GradientNoise3;
  private readonly half: [number, number, number];
  private readonly radius: number;
  /** Displacement and fault distance of the last {@link pointAtLattice} call, reused by the texture. */
  private lastDisplacement = 0;
  private lastFaultDistance = 0;
  private readonly box = new Float64Array(6);

  constructor(o: Resolved) {
    this.relief = new GradientNoise3(o.seed);
    this.grain = new GradientNoise3(o.seed + 101);
    this.half = [o.widthM / 2, o.heightM / 2, o.depthM / 2];
    this.radius = Math.min(0.07, o.depthM * 0.2);
  }

  /** Lattice coordinates in [0, 1]³ on the box surface → displaced model-space point. */
  pointAtLattice(lx: number, ly: number, lz: number, out: Float64Array): void {
    const b = this.box;
    this.boxPointAtLattice(lx, ly, lz, b);
    const d = this.displacement(b[0], b[1], b[2], b[4]);
    out[0] = b[0] + b[3] * d;
    out[1] = b[1] + b[4] * d;
    out[2] = b[2] + b[5] * d;
    this.lastDisplacement = d;
  }

  /** The signed fault distance of the last {@link pointAtLattice} call (taken before displacement). */
  get faultDistanceOfLastPoint(): number {
    return this.lastFaultDistance;
  }

  /**
   * Lattice coordinates → the undisplaced rounded-box point and its outward normal, `out` = [x, y, z, nx, ny, nz]:
   * where relief and fault distance are evaluated. It is the projection of the cube point onto the rounded box,
   * so coordinates a little outside the cube still give a point of the surface.
   */
  boxPointAtLattice(lx: number, ly: number, lz: number, out: Float64Array): void {
    const h = this.half;
    const r = this.radius;
    const bx = (2 * lx - 1) * h[0];
    const by = (2 * ly - 1) * h[1];
    const bz = (2 * lz - 1) * h[2];
    const ix = clamp(bx, r - h[0], h[0] - r);
    const iy = clamp(by, r - h[1], h[1] - r);
    const iz = clamp(bz, r - h[2], h[2] - r);
    let nx = bx - ix;
    let ny = by - iy;
    let nz = bz - iz;
    const len = Math.hypot(nx, ny, nz) || 1;
    nx /= len;
    ny /= len;
    nz /= len;
    out[0] = ix + nx * r;
    out[1] = iy + ny * r + h[1];
    out[2] = iz + nz * r;
    out[3] = nx;
    out[4] = ny;
    out[5] = nz;
  }

  /** Relief along the box normal, metres. Flatter on the base so the slab stands. */
  displacement(x: number, y: number, z: number, normalY: number): number {
    const n = this.relief;
    const large = 0.022 * n.fbm(x * 1.3, y * 1.3, z * 1.3, 3);
    const medium = 0.009 * n.fbm(x * 6 + 5, y * 6, z * 6, 4);
    // Ridged noise reads as cracks and flakes in a photogrammetry scan.
    const ridged = -0.006 * Math.abs(n.sample(x * 14, y * 14 + 9, z * 14));
    const sd = this.faultDistance(x, y, z);
    this.lastFaultDistance = sd;
    const groove = -0.007 * Math.exp(-((sd / 0.012) ** 2));
    const step = 0.004 * smoothstep(-0.01, 0.01, sd);
    const base = normalY < -0.9 ? 0.2 : 1;
    return base * (large + medium + ridged + groove + step);
  }

  /** Signed distance to the (slightly wavy) fault plane, metres; > 0 on the hanging wall. */
  faultDistance(x: number, y: number, z: number): number {
    const wobble = 0.012 * this.grain.fbm(x * 2.5, y * 2.5, z * 2.5, 2);
    return (
      (x - FAULT_POINT[0]) * FAULT_NORMAL[0] +
      (y - FAULT_POINT[1]) * FAULT_NORMAL[1] +
      (z - FAULT_POINT[2]) * FAULT_NORMAL[2] +
      wobble
    );
  }

  /**
   * Colour of the rock at the point the last {@link pointAtLattice} call returned, 0..1 RGB,
   * written into `out` (it reuses that call's displacement and fault distance).
   */
  colourAt(x: number, y: number, z: number, out: Float64Array): void {
    const g = this.grain;
    const sd = this.lastFaultDistance;
    const band = this.strataBand(x, y, z, sd > 0);
    const k = Math.floor(band);
    const f = band - k;
    const c0 = STRATA_COLOURS[mod(k, STRATA_COLOURS.length)];
    const c1 = STRATA_COLOURS[mod(k + 1, STRATA_COLOURS.length)];
    const mix = smoothstep(STRATA_MIX_FROM, 1, f);
    const speckle = 0.18 * g.fbm(x * 60, y * 60, z * 60, 2) + 0.1 * g.sample(x * 220, y * 220, z * 220);
    // Weathering: broad stains, as on a real outcrop.
    const stain = 0.14 * g.fbm(x * 1.8 + 40, y * 1.8, z * 1.8, 3);
    // Baked shading, as photogrammetry textures have: darker in hollows.
    const hollow = 1 + 9 * this.lastDisplacement;
    const shade = clamp((1 + speckle + stain) * clamp(hollow, 0.65, 1.2), 0, 1.3);
    const trace = 1 - smoothstep(FAULT_TRACE_HALF_WIDTH_M * 0.6, FAULT_TRACE_HALF_WIDTH_M * 1.4, Math.abs(sd));
    for (let i = 0; i < 3; i++) {
      const rock = (c0[i] * (1 - mix) + c1[i] * mix) * shade;
      out[i] = clamp(rock * (1 - trace) + FAULT_TRACE_COLOUR[i] * trace, 0, 1);
    }
  }

  /**
   * The strata band coordinate at displaced point (x, y, z): stratum k = floor(band) has colour
   * STRATA_COLOURS[k mod 7], blending into the next one over the band's last (1 − STRATA_MIX_FROM).
   */
  strataBand(x: number, y: number, z: number, hangingWall: boolean): number {
    const g = this.grain;
    // Strata: bands in height, gently folded, shifted down on the hanging wall by the throw.
    const folded = y + 0.05 * Math.sin(x * 1.7 + 0.4) + 0.02 * g.fbm(x * 3, y * 3, z * 3, 3);
    const strata = folded + (hangingWall ? FAULT_THROW_M : 0);
    // Uneven bed thickness: warp the band coordinate with low-frequency noise.
    return strata * 8.5 + 0.6 * g.sample(strata * 3.1, 0.5, 0.25);
  }
}

/** Where in a band (its fractional part) the blend into the next stratum's colour starts. */
export const STRATA_MIX_FROM = 0.78;
export const STRATA_COLOURS: ReadonlyArray<readonly [number, number, number]> = [
  [0.72, 0.6, 0.45],
  [0.62, 0.45, 0.32],
  [0.78, 0.7, 0.56],
  [0.55, 0.52, 0.48],
  [0.68, 0.52, 0.38],
  [0.8, 0.74, 0.62],
  [0.5, 0.4, 0.32],
];
export const FAULT_TRACE_COLOUR = [0.08, 0.05, 0.04] as const;

function paintTexture(
  o: Resolved,
  faces: Face[],
  surface: RockSurface,
  n: number[],
  atlasSize: number,
): GeneratedTexture {
  const size = o.textureSize;
  const data = new Uint8Array(size * size * 4);
  // Neutral background for texels outside every chart.
  for (let i = 0; i < data.length; i += 4) {
    data[i] = 110;
    data[i + 1] = 100;
    data[i + 2] = 90;
    data[i + 3] = 255;
  }
  const point = new Float64Array(3);
  const colour = new Float64Array(3);
  const texelM = atlasSize / size;
  const lattice = [0, 0, 0];
  for (const f of faces) {
    const a = f.atlas;
    const spanU = a.rotated ? a.h : a.w;
    const spanV = a.rotated ? a.w : a.h;
    // Half the padding around each chart is filled by clamping: a built-in dilation for seams.
    const margin = ATLAS_PAD_M / 2;
    const x0 = Math.max(0, Math.floor((a.x - margin) / texelM));
    const x1 = Math.min(size - 1, Math.ceil((a.x + spanU + margin) / texelM));
    const y0 = Math.max(0, Math.floor((a.y - margin) / texelM));
    const y1 = Math.min(size - 1, Math.ceil((a.y + spanV + margin) / texelM));
    for (let ty = y0; ty <= y1; ty++) {
      for (let tx = x0; tx <= x1; tx++) {
        const cu = clamp(((tx + 0.5) * texelM - a.x) / spanU, 0, 1);
        const cv = clamp(((ty + 0.5) * texelM - a.y) / spanV, 0, 1);
        const s = a.rotated ? cv : cu;
        const t = a.rotated ? cu : cv;
        lattice[0] = f.corner[0] / n[0];
        lattice[1] = f.corner[1] / n[1];
        lattice[2] = f.corner[2] / n[2];
        lattice[f.uAxis] += f.uSign * s;
        lattice[f.vAxis] += f.vSign * t;
        surface.pointAtLattice(lattice[0], lattice[1], lattice[2], point);
        surface.colourAt(point[0], point[1], point[2], colour);
        const k = 4 * (ty * size + tx);
        data[k] = Math.round(colour[0] * 255);
        data[k + 1] = Math.round(colour[1] * 255);
        data[k + 2] = Math.round(colour[2] * 255);
      }
    }
  }
  return { width: size, height: size, data };
}

/** Area-weighted vertex normals, summed across vertices that share a lattice id (chart seams). */
function weldedVertexNormals(positions: Float32Array, index: Uint32Array, latticeIds: Float64Array): Float32Array {
  const vertexCount = positions.length / 3;
  const slotOf = new Map<number, number>();
  const slots = new Int32Array(vertexCount);
  for (let v = 0; v < vertexCount; v++) {
    let slot = slotOf.get(latticeIds[v]);
    if (slot === undefined) {
      slot = slotOf.size;
      slotOf.set(latticeIds[v], slot);
    }
    slots[v] = slot;
  }
  const sums = new Float64Array(slotOf.size * 3);
  for (let t = 0; t < index.length; t += 3) {
    const a = index[t];
    const b = index[t + 1];
    const c = index[t + 2];
    const e1x = positions[3 * b] - positions[3 * a];
    const e1y = positions[3 * b + 1] - positions[3 * a + 1];
    const e1z = positions[3 * b + 2] - positions[3 * a + 2];
    const e2x = positions[3 * c] - positions[3 * a];
    const e2y = positions[3 * c + 1] - positions[3 * a + 1];
    const e2z = positions[3 * c + 2] - positions[3 * a + 2];
    const nx = e1y * e2z - e1z * e2y;
    const ny = e1z * e2x - e1x * e2z;
    const nz = e1x * e2y - e1y * e2x;
    for (const v of [a, b, c]) {
      const s = 3 * slots[v];
      sums[s] += nx;
      sums[s + 1] += ny;
      sums[s + 2] += nz;
    }
  }
  const normals = new Float32Array(vertexCount * 3);
  for (let v = 0; v < vertexCount; v++) {
    const s = 3 * slots[v];
    const len = Math.hypot(sums[s], sums[s + 1], sums[s + 2]) || 1;
    normals[3 * v] = sums[s] / len;
    normals[3 * v + 1] = sums[s + 1] / len;
    normals[3 * v + 2] = sums[s + 2] / len;
  }
  return normals;
}

function clamp(x: number, lo: number, hi: number): number {
  return x < lo ? lo : x > hi ? hi : x;
}

function smoothstep(e0: number, e1: number, x: number): number {
  const t = clamp((x - e0) / (e1 - e0), 0, 1);
  return t * t * (3 - 2 * t);
}

function mod(a: number, n: number): number {
  return ((a % n) + n) % n;
}

function normalize3(x: number, y: number, z: number): readonly [number, number, number] {
  const l = Math.hypot(x, y, z);
  return [x / l, y / l, z / l];
}
