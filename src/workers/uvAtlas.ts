import type { XatlasModule } from 'xatlas-web';
import { createXatlasInstance } from './xatlasRuntime';

/**
 * A UV atlas for a mesh that has no texture coordinates, so it can be painted in UV space.
 *
 * xatlas (npm `xatlas-web`, WebAssembly) cuts the surface into charts and flattens each one. That
 * build reads 16-bit indices, takes no options, and its run time grows much faster than the
 * triangle count and with the model's scale (whole bunny, 69 k triangles: 76 s; Lucy, 1,600 units
 * tall: 10× slower than at unit size). So the mesh is cut into compact patches of ~250 triangles
 * (grown over shared edges, see growPatches), each patch goes through its own xatlas run, centred
 * and scaled to a fixed edge length, and the charts of all patches are packed here into one
 * square atlas at one texel density, with `padding` texels at `resolution` between charts (the
 * paint engine dilates 2 texels across seams, so 4 keeps charts apart). About 0.1 ms/triangle.
 *
 * Triangle order and count are kept: triangle t of the result is triangle t of the input.
 * Vertices are split where a chart seam passes (a vertex gets one copy per chart that uses it);
 * `vertexMap` gives, for each new vertex, the input vertex whose attributes it takes. Input
 * vertices at the same position are charted as one (OBJ arrives as a triangle soup), yet every
 * corner keeps its own input vertex. Zero-area triangles get zero-area UVs (their corners
 * collapse onto one point of a chart); a triangle xatlas cannot chart gets a flat chart of its own.
 */
export interface UVAtlasOptions {
  /** The texture size (texels per side) the padding is meant for. Default 2048. */
  resolution?: number;
  /** Gap between charts, in texels at `resolution`. Default 4. */
  padding?: number;
  /** Triangles per xatlas run (at most 21,845: 16-bit indices). Default 250, the fastest. */
  patchTriangles?: number;
  /** Fraction done, after each patch. */
  onProgress?: (fraction: number) => void;
}

export interface UVAtlasResult {
  /** New vertex → input vertex. */
  vertexMap: Uint32Array;
  /** Three new vertices per triangle, in the input's triangle order. */
  index: Uint32Array;
  /** u, v per new vertex, in [0, 1]. */
  uvs: Float32Array;
  chartCount: number;
  /** The texture size the packing and its padding were made for. */
  atlasWidth: number;
  atlasHeight: number;
  /** Triangles xatlas did not chart, laid out flat one by one instead (normally 0). */
  fallbackTriangleCount: number;
  /** Zero-area triangles (their UVs have zero area too). */
  degenerateTriangleCount: number;
}

const DEFAULT_RESOLUTION = 2048;
const DEFAULT_PADDING = 4;
const DEFAULT_PATCH_TRIANGLES = 250;
const MAX_PATCH_TRIANGLES = 21845;
/** The build leaks its buffers into the instance's heap: start a new instance after this many runs. */
const RUNS_PER_INSTANCE = 64;
/** Mean edge length of a patch as given to xatlas (see normalizedForXatlas). */
const XATLAS_EDGE_LENGTH = 0.01;

export function generateUVAtlas(
  positions: Float32Array,
  index: Uint32Array | Uint16Array | null,
  options: UVAtlasOptions = {},
): UVAtlasResult {
  const resolution = options.resolution ?? DEFAULT_RESOLUTION;
  const padding = options.padding ?? DEFAULT_PADDING;
  const patchSize = Math.max(
    1,
    Math.min(MAX_PATCH_TRIANGLES, Math.floor(options.patchTriangles ?? DEFAULT_PATCH_TRIANGLES)),
  );
  const onProgress = options.onProgress ?? (() => {});

  const vertexCount = Math.floor(positions.length / 3);
  const cornerCount = index ? index.length - (index.length % 3) : vertexCount - (vertexCount % 3);
  const triangleCount = cornerCount / 3;
  const corner = index ? (c: number) => index[c] : (c: number) => c;
  for (let c = 0; c < cornerCount; c++) {
    if (corner(c) >= vertexCount) throw new RangeError(`generateUVAtlas: index ${corner(c)} is out of range`);
  }

  // Vertices at the same position are one vertex for charting (OBJ arrives as a triangle soup).
  const welded = weldPositions(positions, vertexCount);
  const degenerate = new Uint8Array(triangleCount);
  let degenerateCount = 0;
  for (let t = 0; t < triangleCount; t++) {
    if (isDegenerate(positions, welded, corner(3 * t), corner(3 * t + 1), corner(3 * t + 2))) {
      degenerate[t] = 1;
      degenerateCount++;
    }
  }

  // Chart vertices: the charted copies of welded vertices, with a 2D position in model units.
  const charts = new ChartVertices(Math.max(16, Math.ceil(cornerCount * 0.5)));
  /** Per corner: its chart vertex, or -1 until assigned. */
  const cornerChartVertex = new Int32Array(cornerCount).fill(-1);
  let fallbackCount = 0;

  const order = mortonOrder(positions, corner, triangleCount, degenerate);
  const runner = new XatlasRunner();
  const localOf = new Int32Array(vertexCount);
  const stampOf = new Int32Array(vertexCount).fill(-1);
  let done = 0;
  try {
    const patches = growPatches(order, corner, welded, vertexCount, patchSize);
    for (let patch = 0; patch < patches.length; patch++) {
      const triangles = patches[patch];
      const ok = chartPatch(
        runner,
        triangles,
        patch,
        positions,
        welded,
        corner,
        localOf,
        stampOf,
        charts,
        cornerChartVertex,
      );
      if (!ok) {
        for (const t of triangles) layOutFlat(t, positions, corner, charts, cornerChartVertex);
        fallbackCount += triangles.length;
      }
      done += triangles.length;
      onProgress((0.95 * done) / Math.max(1, order.length));
    }
  } finally {
    runner.dispose();
  }
  fallbackCount += rescueCollapsedTriangles(order, positions, corner, charts, cornerChartVertex);

  const chartOf = new Int32Array(charts.count);
  const chartCount = groupCharts(order, cornerChartVertex, charts.count, chartOf);
  packCharts(charts, chartOf, chartCount, resolution, padding);

  const result = assemble(triangleCount, corner, welded, degenerate, cornerChartVertex, charts);
  onProgress(1);
  return {
    ...result,
    chartCount,
    atlasWidth: resolution,
    atlasHeight: resolution,
    fallbackTriangleCount: fallbackCount,
    degenerateTriangleCount: degenerateCount,
  };
}

/** Growable store of chart vertices: 2D coordinates in model units, later UVs. */
class ChartVertices {
  count = 0;
  xy: Float64Array;
  constructor(capacity: number) {
    this.xy = new Float64Array(2 * capacity);
  }
  add(x: number, y: number): number {
    if (2 * this.count === this.xy.length) {
      const xy2 = new Float64Array(this.xy.length * 2);
      xy2.set(this.xy);
      this.xy = xy2;
    }
    const id = this.count++;
    this.xy[2 * id] = x;
    this.xy[2 * id + 1] = y;
    return id;
  }
}

/** One xatlas instance reused for a number of runs, then replaced (see RUNS_PER_INSTANCE). */
class XatlasRunner {
  private module: XatlasModule | null = null;
  private runs = 0;

  /** Charts one patch; null when xatlas refuses or breaks (the instance is then dropped). */
  run(
    localPositions: Float32Array,
    localIndex: Uint16Array,
  ): { index: Uint32Array; xref: Uint32Array; uv: Float32Array } | null {
    if (!this.module || this.runs >= RUNS_PER_INSTANCE) {
      this.module = createXatlasInstance();
      this.runs = 0;
    }
    const m = this.module;
    this.runs++;
    try {
      m.createAtlas();
      const input = m.createMesh(localPositions.length / 3, localIndex.length, false, false);
      m.HEAPF32.set(localPositions, input.positionOffset >>> 2);
      m.HEAPU16.set(localIndex, input.indexOffset >>> 1);
      if (m.addMesh() !== 0) {
        m.destroyAtlas();
        return null;
      }
      m.generateAtlas();
      const out = m.getMeshData(input.meshId);
      // The heap may have grown during the run: take the views after it.
      const result =
        out.newIndexCount === localIndex.length
          ? {
              index: m.HEAPU32.slice(out.indexOffset >>> 2, (out.indexOffset >>> 2) + out.newIndexCount),
              xref: m.HEAPU32.slice(
                out.originalIndexOffset >>> 2,
                (out.originalIndexOffset >>> 2) + out.newVertexCount,
              ),
              uv: m.HEAPF32.slice(out.uvOffset >>> 2, (out.uvOffset >>> 2) + 2 * out.newVertexCount),
            }
          : null;
      m.destroyAtlas();
      return result;
    } catch {
      // An abort (assertion, out of memory) leaves the instance unusable.
      this.module = null;
      return null;
    }
  }

  dispose(): void {
    this.module = null;
  }
}

/**
 * Charts one patch with xatlas and records its chart vertices, scaled back to model units.
 * False when xatlas failed for the whole patch.
 */
function chartPatch(
  runner: XatlasRunner,
  triangles: Uint32Array,
  patch: number,
  positions: Float32Array,
  welded: Uint32Array,
  corner: (c: number) => number,
  localOf: Int32Array,
  stampOf: Int32Array,
  charts: ChartVertices,
  cornerChartVertex: Int32Array,
): boolean {
  const locals: number[] = [];
  const localIndex = new Uint16Array(3 * triangles.length);
  for (let i = 0; i < triangles.length; i++) {
    for (let k = 0; k < 3; k++) {
      const w = welded[corner(3 * triangles[i] + k)];
      if (stampOf[w] !== patch) {
        stampOf[w] = patch;
        localOf[w] = locals.length;
        locals.push(w);
      }
      localIndex[3 * i + k] = localOf[w];
    }
  }
  const localPositions = new Float32Array(3 * locals.length);
  for (let l = 0; l < locals.length; l++) {
    localPositions[3 * l] = positions[3 * locals[l]];
    localPositions[3 * l + 1] = positions[3 * locals[l] + 1];
    localPositions[3 * l + 2] = positions[3 * locals[l] + 2];
  }
  const out = runner.run(normalizedForXatlas(localPositions, localIndex), localIndex);
  if (!out) return false;
  const outVertexCount = out.xref.length;
  for (let o = 0; o < outVertexCount; o++) {
    if (out.xref[o] >= locals.length || !Number.isFinite(out.uv[2 * o]) || !Number.isFinite(out.uv[2 * o + 1]))
      return false;
  }
  // Triangles whose output does not match their input corners are laid out flat later.
  const valid = new Uint8Array(triangles.length);
  for (let i = 0; i < triangles.length; i++) {
    let ok = true;
    for (let k = 0; k < 3; k++) {
      const o = out.index[3 * i + k];
      ok &&= o < outVertexCount && out.xref[o] === localIndex[3 * i + k];
    }
    valid[i] = ok ? 1 : 0;
  }
  const { sx, sy } = patchScale(out, valid, localPositions);
  const base = charts.count;
  for (let o = 0; o < outVertexCount; o++) charts.add(out.uv[2 * o] * sx, out.uv[2 * o + 1] * sy);
  for (let i = 0; i < triangles.length; i++) {
    if (!valid[i]) continue;
    for (let k = 0; k < 3; k++) cornerChartVertex[3 * triangles[i] + k] = base + out.index[3 * i + k];
  }
  return true;
}

/**
 * The patch centred and scaled to a mean edge length of XATLAS_EDGE_LENGTH. xatlas works with
 * absolute tolerances: far from the origin float32 loses the detail, and at a large scale its
 * solver runs many times longer (Lucy, 1,600 units tall: 10×) for the same charts.
 */
function normalizedForXatlas(localPositions: Float32Array, localIndex: Uint16Array): Float32Array {
  const n = localPositions.length / 3;
  let cx = 0;
  let cy = 0;
  let cz = 0;
  for (let v = 0; v < n; v++) {
    cx += localPositions[3 * v];
    cy += localPositions[3 * v + 1];
    cz += localPositions[3 * v + 2];
  }
  cx /= n;
  cy /= n;
  cz /= n;
  let edges = 0;
  let length = 0;
  for (let c = 0; c < localIndex.length; c++) {
    const a = 3 * localIndex[c];
    const b = 3 * localIndex[c % 3 === 2 ? c - 2 : c + 1];
    const l = Math.hypot(
      localPositions[b] - localPositions[a],
      localPositions[b + 1] - localPositions[a + 1],
      localPositions[b + 2] - localPositions[a + 2],
    );
    if (l > 0) {
      length += l;
      edges++;
    }
  }
  const k = edges > 0 && length > 0 ? XATLAS_EDGE_LENGTH / (length / edges) : 1;
  const out = new Float32Array(localPositions.length);
  for (let v = 0; v < n; v++) {
    out[3 * v] = (localPositions[3 * v] - cx) * k;
    out[3 * v + 1] = (localPositions[3 * v + 1] - cy) * k;
    out[3 * v + 2] = (localPositions[3 * v + 2] - cz) * k;
  }
  return out;
}

/**
 * xatlas charts are (nearly) isotropic in texels, but this build divides u by the atlas width
 * and v by its height. Least squares over the edges, |e|² ≈ X·du² + Y·dv² (relative error),
 * recovers both scales: model units per unit of u and of v.
 */
function patchScale(
  out: { index: Uint32Array; xref: Uint32Array; uv: Float32Array },
  valid: Uint8Array,
  localPositions: Float32Array,
): { sx: number; sy: number } {
  let a11 = 0;
  let a12 = 0;
  let a22 = 0;
  let b1 = 0;
  let b2 = 0;
  let sumL = 0;
  let sumUV = 0;
  const xref = out.xref;
  for (let i = 0; i < valid.length; i++) {
    if (!valid[i]) continue;
    for (let k = 0; k < 3; k++) {
      const o0 = out.index[3 * i + k];
      const o1 = out.index[3 * i + ((k + 1) % 3)];
      const p0 = 3 * xref[o0];
      const p1 = 3 * xref[o1];
      const dx = localPositions[p1] - localPositions[p0];
      const dy = localPositions[p1 + 1] - localPositions[p0 + 1];
      const dz = localPositions[p1 + 2] - localPositions[p0 + 2];
      const l2 = dx * dx + dy * dy + dz * dz;
      const du = out.uv[2 * o1] - out.uv[2 * o0];
      const dv = out.uv[2 * o1 + 1] - out.uv[2 * o0 + 1];
      const du2 = du * du;
      const dv2 = dv * dv;
      if (l2 <= 0 || du2 + dv2 <= 0) continue;
      const w = 1 / (l2 * l2);
      a11 += w * du2 * du2;
      a12 += w * du2 * dv2;
      a22 += w * dv2 * dv2;
      b1 += w * du2 * l2;
      b2 += w * dv2 * l2;
      sumL += l2;
      sumUV += du2 + dv2;
    }
  }
  const det = a11 * a22 - a12 * a12;
  if (det > 1e-9 * a11 * a22) {
    const x = (b1 * a22 - b2 * a12) / det;
    const y = (a11 * b2 - a12 * b1) / det;
    if (x > 0 && y > 0 && Number.isFinite(x) && Number.isFinite(y)) return { sx: Math.sqrt(x), sy: Math.sqrt(y) };
  }
  const s = sumUV > 0 ? Math.sqrt(sumL / sumUV) : 1;
  return { sx: s, sy: s };
}

/** A chart of its own for one triangle, laid flat at its true size. */
function layOutFlat(
  t: number,
  positions: Float32Array,
  corner: (c: number) => number,
  charts: ChartVertices,
  cornerChartVertex: Int32Array,
): void {
  const a = corner(3 * t);
  const b = corner(3 * t + 1);
  const c = corner(3 * t + 2);
  const abx = positions[3 * b] - positions[3 * a];
  const aby = positions[3 * b + 1] - positions[3 * a + 1];
  const abz = positions[3 * b + 2] - positions[3 * a + 2];
  const acx = positions[3 * c] - positions[3 * a];
  const acy = positions[3 * c + 1] - positions[3 * a + 1];
  const acz = positions[3 * c + 2] - positions[3 * a + 2];
  const lab = Math.hypot(abx, aby, abz) || 1;
  const along = (abx * acx + aby * acy + abz * acz) / lab;
  const across = Math.hypot(aby * acz - abz * acy, abz * acx - abx * acz, abx * acy - aby * acx) / lab;
  cornerChartVertex[3 * t] = charts.add(0, 0);
  cornerChartVertex[3 * t + 1] = charts.add(lab, 0);
  cornerChartVertex[3 * t + 2] = charts.add(along, across);
}

/**
 * Non-degenerate triangles that xatlas left without a place (output not matching the input, or
 * flattened to a point or a line) get a flat chart of their own. Returns how many.
 */
function rescueCollapsedTriangles(
  order: Uint32Array,
  positions: Float32Array,
  corner: (c: number) => number,
  charts: ChartVertices,
  cornerChartVertex: Int32Array,
): number {
  let rescued = 0;
  for (const t of order) {
    const v0 = cornerChartVertex[3 * t];
    const v1 = cornerChartVertex[3 * t + 1];
    const v2 = cornerChartVertex[3 * t + 2];
    let collapsed = v0 < 0 || v1 < 0 || v2 < 0;
    if (!collapsed) {
      const xy = charts.xy;
      const ux = xy[2 * v1] - xy[2 * v0];
      const uy = xy[2 * v1 + 1] - xy[2 * v0 + 1];
      const wx = xy[2 * v2] - xy[2 * v0];
      const wy = xy[2 * v2 + 1] - xy[2 * v0 + 1];
      const uvArea = Math.abs(ux * wy - uy * wx);
      const area = triangleArea2(positions, corner(3 * t), corner(3 * t + 1), corner(3 * t + 2));
      collapsed = !(uvArea > 1e-6 * area);
    }
    if (collapsed) {
      layOutFlat(t, positions, corner, charts, cornerChartVertex);
      rescued++;
    }
  }
  return rescued;
}

/** Twice the triangle's area. */
function triangleArea2(p: Float32Array, a: number, b: number, c: number): number {
  const e1x = p[3 * b] - p[3 * a];
  const e1y = p[3 * b + 1] - p[3 * a + 1];
  const e1z = p[3 * b + 2] - p[3 * a + 2];
  const e2x = p[3 * c] - p[3 * a];
  const e2y = p[3 * c + 1] - p[3 * a + 1];
  const e2z = p[3 * c + 2] - p[3 * a + 2];
  return Math.hypot(e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x);
}

/** Charts = connected groups of chart vertices through the charted triangles. Returns the count. */
function groupCharts(
  order: Uint32Array,
  cornerChartVertex: Int32Array,
  vertexCount: number,
  chartOf: Int32Array,
): number {
  const parent = new Int32Array(vertexCount);
  for (let i = 0; i < vertexCount; i++) parent[i] = i;
  const find = (x: number): number => {
    while (parent[x] !== x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  const union = (x: number, y: number) => {
    const rx = find(x);
    const ry = find(y);
    if (rx !== ry) parent[ry] = rx;
  };
  for (const t of order) {
    union(cornerChartVertex[3 * t], cornerChartVertex[3 * t + 1]);
    union(cornerChartVertex[3 * t], cornerChartVertex[3 * t + 2]);
  }
  // Only vertices used by a charted triangle belong to a chart (xatlas may return unused ones).
  const used = new Uint8Array(vertexCount);
  for (const t of order) for (let k = 0; k < 3; k++) used[cornerChartVertex[3 * t + k]] = 1;
  const idOfRoot = new Int32Array(vertexCount).fill(-1);
  let count = 0;
  for (let v = 0; v < vertexCount; v++) {
    if (!used[v]) {
      chartOf[v] = -1;
      continue;
    }
    const r = find(v);
    if (idOfRoot[r] < 0) idOfRoot[r] = count++;
    chartOf[v] = idOfRoot[r];
  }
  return count;
}

/**
 * Shelf packing of the charts' bounding boxes (lying flat, tallest first) into a square, at one
 * scale for all, with `padding` texels of `resolution` between charts and half that at the border.
 * Rewrites the chart vertices' coordinates as UVs in [0, 1].
 */
function packCharts(
  charts: ChartVertices,
  chartOf: Int32Array,
  chartCount: number,
  resolution: number,
  padding: number,
): void {
  const xy = charts.xy;
  const box = new Float64Array(4 * chartCount).fill(Infinity);
  for (let c = 0; c < chartCount; c++) {
    box[4 * c + 2] = -Infinity;
    box[4 * c + 3] = -Infinity;
  }
  for (let v = 0; v < charts.count; v++) {
    const c = chartOf[v];
    if (c < 0) continue;
    const x = xy[2 * v];
    const y = xy[2 * v + 1];
    if (x < box[4 * c]) box[4 * c] = x;
    if (y < box[4 * c + 1]) box[4 * c + 1] = y;
    if (x > box[4 * c + 2]) box[4 * c + 2] = x;
    if (y > box[4 * c + 3]) box[4 * c + 3] = y;
  }
  const w = new Float64Array(chartCount);
  const h = new Float64Array(chartCount);
  const rotated = new Uint8Array(chartCount);
  let area = 0;
  for (let c = 0; c < chartCount; c++) {
    let cw = box[4 * c + 2] - box[4 * c];
    let ch = box[4 * c + 3] - box[4 * c + 1];
    if (ch > cw) {
      rotated[c] = 1;
      [cw, ch] = [ch, cw];
    }
    w[c] = cw;
    h[c] = ch;
    area += cw * ch;
  }
  const byHeight = Uint32Array.from({ length: chartCount }, (_, i) => i).sort(
    (a, b) => h[b] - h[a] || w[b] - w[a] || a - b,
  );
  const ox = new Float64Array(chartCount);
  const oy = new Float64Array(chartCount);

  // Pads are in texels of the final side, which depends on the pads: grow the side until it holds.
  let side = Math.sqrt(Math.max(area, 1e-30) / 0.8);
  let pad = 0;
  for (let attempt = 0; attempt < 20; attempt++) {
    pad = (padding * side) / resolution;
    let best = Infinity;
    for (const widthFactor of [0.9, 1, 1.1, 1.25]) {
      const packed = shelfPack(byHeight, w, h, pad, widthFactor * side, null, null);
      best = Math.min(best, packed);
    }
    if (best <= side) break;
    side = best * 1.01;
  }
  // Pack once more at the width that fits, recording offsets.
  let chosen = side;
  for (const widthFactor of [0.9, 1, 1.1, 1.25]) {
    if (shelfPack(byHeight, w, h, pad, widthFactor * side, null, null) <= side) {
      chosen = widthFactor * side;
      break;
    }
  }
  shelfPack(byHeight, w, h, pad, chosen, ox, oy);

  const inv = 1 / side;
  for (let v = 0; v < charts.count; v++) {
    const c = chartOf[v];
    if (c < 0) continue;
    const lx = xy[2 * v] - box[4 * c];
    const ly = xy[2 * v + 1] - box[4 * c + 1];
    const px = rotated[c] ? ly : lx;
    const py = rotated[c] ? box[4 * c + 2] - box[4 * c] - lx : ly;
    xy[2 * v] = clamp01((ox[c] + px) * inv);
    xy[2 * v + 1] = clamp01((oy[c] + py) * inv);
  }
}

/**
 * Places the boxes in rows of the given width; returns the side of the square that holds them.
 * Each box takes its size plus one pad; the rows start half a pad in from the border.
 */
function shelfPack(
  order: Uint32Array,
  w: Float64Array,
  h: Float64Array,
  pad: number,
  rowWidth: number,
  ox: Float64Array | null,
  oy: Float64Array | null,
): number {
  let x = 0;
  let y = 0;
  let rowHeight = 0;
  let width = 0;
  for (const c of order) {
    const cw = w[c] + pad;
    const ch = h[c] + pad;
    if (x > 0 && x + cw > rowWidth) {
      y += rowHeight;
      x = 0;
      rowHeight = 0;
    }
    if (ox && oy) {
      ox[c] = x + pad / 2;
      oy[c] = y + pad / 2;
    }
    x += cw;
    if (x > width) width = x;
    if (ch > rowHeight) rowHeight = ch;
  }
  return Math.max(width, y + rowHeight);
}

function clamp01(x: number): number {
  return x < 0 ? 0 : x > 1 ? 1 : x;
}

/**
 * The output vertices: one per (input vertex, chart vertex) pair met at a corner, so every
 * corner keeps its own input vertex (normals, colours) and takes the UV of its chart.
 */
function assemble(
  triangleCount: number,
  corner: (c: number) => number,
  welded: Uint32Array,
  degenerate: Uint8Array,
  cornerChartVertex: Int32Array,
  charts: ChartVertices,
): { vertexMap: Uint32Array; index: Uint32Array; uvs: Float32Array } {
  // A zero-area triangle collapses onto one chart vertex of one of its corners (or a spare point).
  const chartVertexOfWelded = new Int32Array(welded.length).fill(-1);
  for (let t = 0; t < triangleCount; t++) {
    if (degenerate[t]) continue;
    for (let k = 0; k < 3; k++) {
      const w = welded[corner(3 * t + k)];
      if (chartVertexOfWelded[w] < 0) chartVertexOfWelded[w] = cornerChartVertex[3 * t + k];
    }
  }
  let spare = -1;
  for (let t = 0; t < triangleCount; t++) {
    if (!degenerate[t]) continue;
    let anchor = -1;
    for (let k = 0; k < 3 && anchor < 0; k++) anchor = chartVertexOfWelded[welded[corner(3 * t + k)]];
    if (anchor < 0) {
      if (spare < 0) spare = charts.add(0, 0);
      anchor = spare;
    }
    for (let k = 0; k < 3; k++) cornerChartVertex[3 * t + k] = anchor;
  }

  const cornerCount = 3 * triangleCount;
  const index = new Uint32Array(cornerCount);
  // Per input vertex, a chain of the output vertices made from it (usually one or two).
  const head = new Int32Array(welded.length).fill(-1);
  const next: number[] = [];
  const chartVertexOfOut: number[] = [];
  const inputOfOut: number[] = [];
  for (let c = 0; c < cornerCount; c++) {
    const v = corner(c);
    const cv = cornerChartVertex[c];
    let o = head[v];
    while (o >= 0 && chartVertexOfOut[o] !== cv) o = next[o];
    if (o < 0) {
      o = inputOfOut.length;
      inputOfOut.push(v);
      chartVertexOfOut.push(cv);
      next.push(head[v]);
      head[v] = o;
    }
    index[c] = o;
  }
  const vertexMap = Uint32Array.from(inputOfOut);
  const uvs = new Float32Array(2 * vertexMap.length);
  for (let o = 0; o < vertexMap.length; o++) {
    uvs[2 * o] = charts.xy[2 * chartVertexOfOut[o]];
    uvs[2 * o + 1] = charts.xy[2 * chartVertexOfOut[o] + 1];
  }
  return { vertexMap, index, uvs };
}

/**
 * Input vertex → the first input vertex at the same position (exact float equality, so -0 = 0).
 * Open addressing on the coordinates' bits.
 */
function weldPositions(positions: Float32Array, vertexCount: number): Uint32Array {
  const welded = new Uint32Array(vertexCount);
  let size = 16;
  while (size < 2 * vertexCount) size *= 2;
  const table = new Int32Array(size).fill(-1);
  const mask = size - 1;
  const f = new Float32Array(1);
  const bits = new Uint32Array(f.buffer);
  const bitsOf = (x: number) => {
    f[0] = x === 0 ? 0 : x;
    return bits[0];
  };
  for (let v = 0; v < vertexCount; v++) {
    const x = positions[3 * v];
    const y = positions[3 * v + 1];
    const z = positions[3 * v + 2];
    let h = Math.imul(bitsOf(x), 0x9e3779b1) ^ Math.imul(bitsOf(y), 0x85ebca77) ^ Math.imul(bitsOf(z), 0xc2b2ae3d);
    h = (h ^ (h >>> 15)) & mask;
    for (;;) {
      const u = table[h];
      if (u < 0) {
        table[h] = v;
        welded[v] = v;
        break;
      }
      if (positions[3 * u] === x && positions[3 * u + 1] === y && positions[3 * u + 2] === z) {
        welded[v] = u;
        break;
      }
      h = (h + 1) & mask;
    }
  }
  return welded;
}

/** Zero area relative to the edge lengths (as the mesh inspection counts them), or repeated corners. */
function isDegenerate(p: Float32Array, welded: Uint32Array, a: number, b: number, c: number): boolean {
  if (welded[a] === welded[b] || welded[b] === welded[c] || welded[a] === welded[c]) return true;
  const e1x = p[3 * b] - p[3 * a];
  const e1y = p[3 * b + 1] - p[3 * a + 1];
  const e1z = p[3 * b + 2] - p[3 * a + 2];
  const e2x = p[3 * c] - p[3 * a];
  const e2y = p[3 * c + 1] - p[3 * a + 1];
  const e2z = p[3 * c + 2] - p[3 * a + 2];
  const cx = e1y * e2z - e1z * e2y;
  const cy = e1z * e2x - e1x * e2z;
  const cz = e1x * e2y - e1y * e2x;
  const cross2 = cx * cx + cy * cy + cz * cz;
  const scale = (e1x * e1x + e1y * e1y + e1z * e1z) * (e2x * e2x + e2y * e2y + e2z * e2z);
  return cross2 <= 1e-14 * scale;
}

/**
 * Cuts the triangles into connected, compact patches of up to `size` triangles: breadth-first
 * growth over shared edges from seeds taken in Morton order (so each patch starts next to the
 * last). Small leftover pieces are gathered into shared patches, xatlas charts them apart.
 */
function growPatches(
  order: Uint32Array,
  corner: (c: number) => number,
  welded: Uint32Array,
  vertexCount: number,
  size: number,
): Uint32Array[] {
  // Welded vertex → its triangles (compressed rows).
  const start = new Uint32Array(vertexCount + 1);
  for (const t of order) for (let k = 0; k < 3; k++) start[welded[corner(3 * t + k)] + 1]++;
  for (let v = 0; v < vertexCount; v++) start[v + 1] += start[v];
  const fill = start.slice(0, vertexCount);
  const incident = new Uint32Array(3 * order.length);
  for (const t of order) for (let k = 0; k < 3; k++) incident[fill[welded[corner(3 * t + k)]]++] = t;

  let maxT = 0;
  for (const t of order) if (t + 1 > maxT) maxT = t + 1;
  const taken = new Uint8Array(maxT);
  const queuedIn = new Int32Array(maxT).fill(-1);
  const patches: Uint32Array[] = [];
  let bin: number[] = [];
  const queue = new Uint32Array(order.length);
  let grown = 0;
  for (const seed of order) {
    if (taken[seed]) continue;
    const patch: number[] = [];
    let head = 0;
    let tail = 0;
    queue[tail++] = seed;
    queuedIn[seed] = grown;
    while (head < tail && patch.length < size) {
      const t = queue[head++];
      taken[t] = 1;
      patch.push(t);
      for (let k = 0; k < 3; k++) {
        const a = welded[corner(3 * t + k)];
        const b = welded[corner(3 * t + ((k + 1) % 3))];
        for (let i = start[a]; i < start[a + 1]; i++) {
          const u = incident[i];
          if (taken[u] || queuedIn[u] === grown) continue;
          const u0 = welded[corner(3 * u)];
          const u1 = welded[corner(3 * u + 1)];
          const u2 = welded[corner(3 * u + 2)];
          if (u0 !== b && u1 !== b && u2 !== b) continue;
          queuedIn[u] = grown;
          queue[tail++] = u;
        }
      }
    }
    grown++;
    if (patch.length >= size / 4) {
      patches.push(Uint32Array.from(patch));
    } else {
      bin.push(...patch);
      if (bin.length >= size) {
        patches.push(Uint32Array.from(bin));
        bin = [];
      }
    }
  }
  if (bin.length > 0) patches.push(Uint32Array.from(bin));
  return patches;
}

/** The non-degenerate triangles sorted along a Morton curve through their centroids. */
function mortonOrder(
  p: Float32Array,
  corner: (c: number) => number,
  triangleCount: number,
  degenerate: Uint8Array,
): Uint32Array {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  const centroid = new Float64Array(3 * triangleCount);
  for (let t = 0; t < triangleCount; t++) {
    if (degenerate[t]) continue;
    for (let axis = 0; axis < 3; axis++) {
      const c = (p[3 * corner(3 * t) + axis] + p[3 * corner(3 * t + 1) + axis] + p[3 * corner(3 * t + 2) + axis]) / 3;
      centroid[3 * t + axis] = c;
      if (c < min[axis]) min[axis] = c;
      if (c > max[axis]) max[axis] = c;
    }
  }
  const extent = Math.max(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
  const scale = extent > 0 && Number.isFinite(extent) ? 1024 / extent : 0;
  const code = new Uint32Array(triangleCount);
  const kept: number[] = [];
  for (let t = 0; t < triangleCount; t++) {
    if (degenerate[t]) continue;
    const q = (axis: number) => Math.min(1023, Math.floor((centroid[3 * t + axis] - min[axis]) * scale));
    code[t] = (spread10(q(0)) | (spread10(q(1)) << 1) | (spread10(q(2)) << 2)) >>> 0;
    kept.push(t);
  }
  return Uint32Array.from(kept).sort((a, b) => code[a] - code[b] || a - b);
}

/** Spreads 10 bits apart by two zero bits (for 30-bit Morton codes). */
function spread10(x: number): number {
  x &= 0x3ff;
  x = (x | (x << 16)) & 0x030000ff;
  x = (x | (x << 8)) & 0x0300f00f;
  x = (x | (x << 4)) & 0x030c30c3;
  x = (x | (x << 2)) & 0x09249249;
  return x;
}
