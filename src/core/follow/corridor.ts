/**
 * The graph feature following searches: a curvilinear grid laid on the surface around a guide polyline.
 * Stations sit along the guide at the grid spacing; at each, lanes march sideways across the surface, one
 * spacing per step, each step re-projected onto the surface and turned into the local tangent plane, so a
 * lane bends over a rounded edge instead of leaving the surface. The spacing is the colour detail (a texel),
 * so the graph has texel resolution whatever the mesh's triangle size, and texture seams and the tiles of a
 * multi-mesh file are crossed in world space: each node carries its own mesh, face and colour.
 * Units: model units.
 */
import { createSurfacePoint, type SurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';

export interface Corridor {
  stations: number;
  /** Lanes per station, odd: lane `centre` is on the guide. */
  lanes: number;
  centre: number;
  /** Grid spacing across (between lanes), model units: the colour detail. */
  spacing: number;
  /** Spacing along (between stations), model units: a feature's course changes slowly along it. */
  stationSpacing: number;
  /** Node n = station · lanes + lane: xyz and unit normal, stride 3. */
  positions: Float64Array;
  normals: Float64Array;
  mesh: Int32Array;
  face: Int32Array;
  /** 1 where the node lies on the surface (a lane stops at a hole or the model's border). */
  valid: Uint8Array;
}

/** A lane step that lands nearer than this fraction of a spacing to where it started has hit a border. */
const STALL = 0.3;

/**
 * @param guide the polyline to search around, xyz stride 3, on or near the surface, ≥ 1 point.
 * @param halfWidth how far the lanes reach on each side, model units.
 * @param spacing grid spacing across, model units. The first and last station's centre node is the surface
 *   point nearest to the guide's ends: a span between two keys starts and ends on them.
 * @param stationSpacing spacing along the guide, model units (default: `spacing`).
 */
export function buildCorridor(
  guide: Float64Array,
  halfWidth: number,
  spacing: number,
  surface: SurfaceQuery,
  stationSpacing = spacing,
): Corridor {
  const stations = resampleStations(guide, stationSpacing);
  const m = stations.length / 3;
  const side = Math.max(1, Math.ceil(halfWidth / spacing));
  const lanes = 2 * side + 1;
  const n = m * lanes;
  const corridor: Corridor = {
    stations: m,
    lanes,
    centre: side,
    spacing,
    stationSpacing,
    positions: new Float64Array(n * 3),
    normals: new Float64Array(n * 3),
    mesh: new Int32Array(n),
    face: new Int32Array(n),
    valid: new Uint8Array(n),
  };
  const tangents = stationTangents(stations, Math.max(1, Math.round(side / 2)));
  const at = createSurfacePoint();
  const next = createSurfacePoint();
  for (let i = 0; i < m; i++) {
    const b = i * 3;
    if (
      !surface.closestPoint(stations[b], stations[b + 1], stations[b + 2], 4 * spacing + halfWidth, at) &&
      !surface.closestPoint(stations[b], stations[b + 1], stations[b + 2], Infinity, at)
    )
      continue;
    const c = i * lanes + side;
    store(corridor, c, at);
    // The lateral direction: the guide's tangent turned a right angle about the surface normal.
    let lx = at.ny * tangents[b + 2] - at.nz * tangents[b + 1];
    let ly = at.nz * tangents[b] - at.nx * tangents[b + 2];
    let lz = at.nx * tangents[b + 1] - at.ny * tangents[b];
    const length = Math.hypot(lx, ly, lz);
    if (!(length > 1e-9)) continue; // the guide runs along the normal here: no sideways direction
    lx /= length;
    ly /= length;
    lz /= length;
    for (const dir of [1, -1]) march(corridor, surface, i, dir, lx * dir, ly * dir, lz * dir, at, next);
  }
  return corridor;
}

/** Walks lanes centre ± 1, ± 2, … from the centre node, one spacing at a time. */
function march(
  c: Corridor,
  surface: SurfaceQuery,
  station: number,
  dir: number,
  lx: number,
  ly: number,
  lz: number,
  start: SurfacePoint,
  next: SurfacePoint,
): void {
  const h = c.spacing;
  let px = start.x;
  let py = start.y;
  let pz = start.z;
  let nx = start.nx;
  let ny = start.ny;
  let nz = start.nz;
  for (let k = 1; k <= c.centre; k++) {
    // Keep the step in the tangent plane of the node it leaves.
    const along = lx * nx + ly * ny + lz * nz;
    let sx = lx - along * nx;
    let sy = ly - along * ny;
    let sz = lz - along * nz;
    const length = Math.hypot(sx, sy, sz);
    if (!(length > 1e-9)) return;
    sx /= length;
    sy /= length;
    sz /= length;
    if (!surface.closestPoint(px + sx * h, py + sy * h, pz + sz * h, 2 * h, next)) return;
    const moved = Math.hypot(next.x - px, next.y - py, next.z - pz);
    if (moved < STALL * h) return;
    store(c, station * c.lanes + c.centre + dir * k, next);
    px = next.x;
    py = next.y;
    pz = next.z;
    nx = next.nx;
    ny = next.ny;
    nz = next.nz;
    lx = sx;
    ly = sy;
    lz = sz;
  }
}

function store(c: Corridor, node: number, p: SurfacePoint): void {
  const b = node * 3;
  c.positions[b] = p.x;
  c.positions[b + 1] = p.y;
  c.positions[b + 2] = p.z;
  c.normals[b] = p.nx;
  c.normals[b + 1] = p.ny;
  c.normals[b + 2] = p.nz;
  c.mesh[node] = p.mesh;
  c.face[node] = p.face;
  c.valid[node] = 1;
}

/** The guide resampled at `spacing` along its arc length (first and last point kept exactly). */
export function resampleStations(guide: Float64Array, spacing: number): Float64Array {
  const n = guide.length / 3;
  let total = 0;
  for (let i = 1; i < n; i++) total += segment(guide, i);
  const count = Math.max(2, Math.round(total / spacing) + 1);
  if (n < 2 || !(total > 0)) {
    const out = new Float64Array(6);
    out.set(guide.subarray(0, 3));
    out.set(guide.subarray(0, 3), 3);
    return out;
  }
  const step = total / (count - 1);
  const out = new Float64Array(count * 3);
  let seg = 1;
  let before = 0;
  let length = segment(guide, 1);
  for (let k = 0; k < count; k++) {
    const target = k === count - 1 ? total : k * step;
    while (seg < n - 1 && before + length < target) {
      before += length;
      seg++;
      length = segment(guide, seg);
    }
    const t = length > 0 ? Math.min(1, Math.max(0, (target - before) / length)) : 0;
    const a = (seg - 1) * 3;
    for (let c = 0; c < 3; c++) out[k * 3 + c] = guide[a + c] + t * (guide[a + 3 + c] - guide[a + c]);
  }
  return out;
}

function segment(p: Float64Array, i: number): number {
  const a = (i - 1) * 3;
  return Math.hypot(p[a + 3] - p[a], p[a + 4] - p[a + 1], p[a + 5] - p[a + 2]);
}

/**
 * Unit tangents from a window of ± `window` stations: a smoothed direction, so that lanes of neighbouring
 * stations do not cross where the guide wiggles.
 */
function stationTangents(stations: Float64Array, window: number): Float64Array {
  const m = stations.length / 3;
  const out = new Float64Array(m * 3);
  for (let i = 0; i < m; i++) {
    const a = Math.max(0, i - window) * 3;
    const b = Math.min(m - 1, i + window) * 3;
    let tx = stations[b] - stations[a];
    let ty = stations[b + 1] - stations[a + 1];
    let tz = stations[b + 2] - stations[a + 2];
    const length = Math.hypot(tx, ty, tz) || 1;
    tx /= length;
    ty /= length;
    tz /= length;
    out[i * 3] = tx;
    out[i * 3 + 1] = ty;
    out[i * 3 + 2] = tz;
  }
  return out;
}
