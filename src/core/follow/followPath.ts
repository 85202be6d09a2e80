/**
 * Feature following: the path along a visible feature (a fault trace, a contact between layers, a crease)
 * near a guide polyline, instead of the hand's drift. As CloudCompare's Compass plugin does between two
 * clicks (a least-cost path with the same measures), but from a freehand stroke or between two keys, on a
 * textured mesh at texel resolution, and reduced to the feature's centre line:
 *   1. corridor.ts      — a grid on the surface around the guide, at the colour detail's spacing
 *   2. featureCost.ts   — per node, the weighted mix of the measures, normalized over the corridor
 *   3. leastCostPath.ts — the cheapest station-by-station path through the grid (a DAG: exact and linear)
 *   4. here             — the centre of the cost valley at each station, at sub-node precision: a dark trace
 *      has a flat core several texels wide, and the cheapest path may run anywhere inside it
 * Where the corridor holds no feature (flat cost, or a path no cheaper than the corridor at large), the
 * result says so and the caller keeps the ordinary curve. Pure: the surface and its look come in through
 * {@link SurfaceQuery} and {@link SurfaceAppearance}. Units: model units.
 */
import { curveLength } from '../curves/measure';
import type { SurfaceAppearance } from '../surface/SurfaceAppearance';
import { createSurfacePoint, type SurfaceQuery } from '../surface/SurfaceQuery';
import { buildCorridor, type Corridor } from './corridor';
import { corridorCost, isFlat } from './featureCost';
import { type FollowMeasure, type FollowSettings, needsColour } from './followSettings';
import { leastCostPath } from './leastCostPath';

export interface FollowRequest {
  /** The polyline to follow near, xyz stride 3, on or near the surface, in order. */
  guide: Float64Array;
  /** Start and end exactly at the guide's ends (a span between two keys); else the ends are free. */
  pinned: boolean;
  settings: FollowSettings;
  /** The corridor's half-width, model units (followSettings.ts `corridorHalfWidth`). */
  halfWidth: number;
  modelDiagonal: number;
  /** Grid spacing, model units; by default the colour detail under the guide (a texel), or D / 1500. */
  spacing?: number;
}

export interface FollowedPath {
  /** The feature's centre line, xyz stride 3, on the surface, one point per station (≥ 2). */
  points: Float64Array;
  /** Whether the corridor held a feature; when false `points` is the guide laid on the surface. */
  found: boolean;
  /** Why no feature was followed, for the panel; null when found. */
  reason: string | null;
  /** 1 − (mean cost along the path) / (mean cost over the corridor): 0 nothing to follow … 1 a crisp feature. */
  contrast: number;
  measures: FollowMeasure[];
  /** Asked-for measures that could not be read here (no colour), and why. */
  skipped: { measure: FollowMeasure; reason: string }[];
  spacing: number;
  stations: number;
  lanes: number;
}

/** Added to every node's cost so that path length counts where the cost is flat (no wandering). */
const COST_FLOOR = 0.05;
/** Below this contrast the path is no better than the corridor at large: no feature. */
export const MIN_CONTRAST = 0.75;
/** The corridor grid is coarsened beyond this many nodes (memory and time stay bounded on long strokes). */
const MAX_NODES = 600_000;
/**
 * Smoothing of the centre line's lateral offsets along the stations (a Gaussian): at least this many
 * stations, and at least this fraction of D, so the line keeps the feature's shape, not the texels' noise.
 */
const OFFSET_SIGMA_STATIONS = 1.5;
const OFFSET_SIGMA_FRACTION = 0.002;
/**
 * Stations are this many lane spacings apart (the path moves at most one lane per station: up to 27° off
 * the guide): a feature's course changes slowly along it; its position across is what needs the texel.
 */
const STATION_STRIDE = 2;
/** The spacing without colour detail (shape measures), a fraction of D. */
const SHAPE_SPACING = 1 / 1500;

export function followPath(
  request: FollowRequest,
  surface: SurfaceQuery,
  appearance: SurfaceAppearance | null,
): FollowedPath {
  const { guide, pinned, settings, halfWidth, modelDiagonal } = request;
  const length = curveLength(guide);
  let spacing = request.spacing ?? defaultSpacing(guide, surface, appearance, settings, modelDiagonal);
  // Bound the node count: (length / (stride · h)) · (2 · halfWidth / h) ≤ MAX_NODES.
  spacing = Math.max(
    spacing,
    Math.sqrt((Math.max(length, spacing) * 2 * halfWidth) / (STATION_STRIDE * MAX_NODES)),
    2e-5 * modelDiagonal,
  );
  const corridor = buildCorridor(guide, halfWidth, spacing, surface, STATION_STRIDE * spacing);
  const reference = needsColour(settings.measures) && appearance ? endColour(corridor, appearance) : null;
  const costs = corridorCost(corridor, settings.measures, appearance, reference, modelDiagonal);
  const base = {
    measures: costs.used,
    skipped: costs.skipped,
    spacing,
    stations: corridor.stations,
    lanes: corridor.lanes,
  };
  const guideLaid = (reason: string, contrast = 0): FollowedPath => ({
    ...base,
    points: centreNodes(corridor, guide),
    found: false,
    reason,
    contrast,
  });
  if (costs.used.length === 0)
    return guideLaid(`nothing to follow: ${costs.skipped.map((s) => `${s.measure}: ${s.reason}`).join('; ')}`);
  if (costs.spread.every(isFlat)) return guideLaid('no feature in the corridor: the cost is flat');
  const cost = costs.cost;
  let corridorSum = 0;
  let corridorCount = 0;
  for (let k = 0; k < cost.length; k++) {
    if (cost[k] < Infinity) {
      corridorSum += cost[k];
      corridorCount++;
    }
    cost[k] += COST_FLOOR;
  }
  const path = leastCostPath(corridor, cost, pinned, 1);
  if (!path) return guideLaid('the corridor is cut by a hole or the model’s border');
  const corridorMean = corridorSum / Math.max(1, corridorCount);
  const contrast = corridorMean > 0 ? 1 - (path.meanCost - COST_FLOOR) / corridorMean : 0;
  if (!(contrast >= MIN_CONTRAST))
    return guideLaid(`no clear feature in the corridor (contrast ${contrast.toFixed(2)})`, contrast);
  const sigma = Math.max(OFFSET_SIGMA_STATIONS, (OFFSET_SIGMA_FRACTION * modelDiagonal) / corridor.stationSpacing);
  const offsets = valleyCentres(corridor, cost, path.lanes, pinned, sigma);
  return { ...base, points: placeOnSurface(corridor, offsets, surface), found: true, reason: null, contrast };
}

/** The spacing: the median colour detail at a few guide points when a colour measure is asked, else D/1500. */
function defaultSpacing(
  guide: Float64Array,
  surface: SurfaceQuery,
  appearance: SurfaceAppearance | null,
  settings: FollowSettings,
  modelDiagonal: number,
): number {
  const shape = SHAPE_SPACING * modelDiagonal;
  if (!appearance || !needsColour(settings.measures)) return shape;
  const n = guide.length / 3;
  const p = createSurfacePoint();
  const details: number[] = [];
  for (let s = 0; s < 7; s++) {
    const b = Math.round((s / 6) * (n - 1)) * 3;
    if (!surface.closestPoint(guide[b], guide[b + 1], guide[b + 2], Infinity, p)) continue;
    const d = appearance.detailAt(p);
    if (d > 0) details.push(d);
  }
  if (details.length === 0) return shape;
  details.sort((a, b) => a - b);
  return details[details.length >> 1];
}

/** Mean colour of the centre nodes of the first and last two stations: "the colour under the stroke's ends". */
function endColour(c: Corridor, appearance: SurfaceAppearance): Float64Array | null {
  const p = createSurfacePoint();
  const rgb = new Float64Array(3);
  const sum = new Float64Array(3);
  let count = 0;
  for (const i of [0, 1, c.stations - 2, c.stations - 1]) {
    if (i < 0 || i >= c.stations) continue;
    const k = i * c.lanes + c.centre;
    if (!c.valid[k]) continue;
    p.x = c.positions[k * 3];
    p.y = c.positions[k * 3 + 1];
    p.z = c.positions[k * 3 + 2];
    p.mesh = c.mesh[k];
    p.face = c.face[k];
    if (!appearance.colourAt(p, rgb)) continue;
    for (let ch = 0; ch < 3; ch++) sum[ch] += rgb[ch];
    count++;
  }
  if (count === 0) return null;
  for (let ch = 0; ch < 3; ch++) sum[ch] /= count;
  return sum;
}

/**
 * Per station, the centre of the cost valley the path runs in, as a fractional lane: the contiguous lanes
 * around the path below half-way between the valley floor and the station's median cost, weighted by how far
 * below that level they are. Then smoothed along the stations (texel steps are not the feature's shape).
 */
function valleyCentres(
  c: Corridor,
  cost: Float64Array,
  lanes: Int32Array,
  pinned: boolean,
  sigma: number,
): Float64Array {
  const { stations, lanes: width } = c;
  const raw = new Float64Array(stations);
  const profile = new Float64Array(width);
  for (let i = 0; i < stations; i++) {
    const row = i * width;
    let floorLane = lanes[i];
    for (let j = Math.max(0, lanes[i] - 2); j <= Math.min(width - 1, lanes[i] + 2); j++)
      if (cost[row + j] < cost[row + floorLane]) floorLane = j;
    let finite = 0;
    for (let j = 0; j < width; j++) if (cost[row + j] < Infinity) profile[finite++] = cost[row + j];
    const median = medianOf(profile, finite);
    const floor = cost[row + floorLane];
    const level = floor + 0.5 * (median - floor);
    let left = floorLane;
    let right = floorLane;
    while (left > 0 && cost[row + left - 1] < level) left--;
    while (right < width - 1 && cost[row + right + 1] < level) right++;
    let weight = 0;
    let sum = 0;
    for (let j = left; j <= right; j++) {
      const w = level - cost[row + j];
      if (w > 0) {
        weight += w;
        sum += w * j;
      }
    }
    // A valley running off the corridor's side has no centre we can see: keep the path's lane.
    const open = left === 0 || right === width - 1;
    raw[i] = weight > 0 && !open ? sum / weight : lanes[i];
  }
  const out = gaussianSmooth(raw, sigma);
  if (pinned) {
    out[0] = c.centre;
    out[stations - 1] = c.centre;
  }
  return out;
}

/** The median of the first `count` values; sorts them in place (the caller's scratch profile). */
function medianOf(values: Float64Array, count: number): number {
  if (count === 0) return 0;
  const sorted = values.subarray(0, count).sort();
  return sorted[count >> 1];
}

function gaussianSmooth(values: Float64Array, sigma: number): Float64Array {
  const n = values.length;
  const radius = Math.ceil(3 * sigma);
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    let sum = 0;
    let weight = 0;
    for (let d = -radius; d <= radius; d++) {
      const j = i + d;
      if (j < 0 || j >= n) continue;
      const w = Math.exp((-0.5 * d * d) / (sigma * sigma));
      sum += w * values[j];
      weight += w;
    }
    out[i] = sum / weight;
  }
  return out;
}

/** Each station's point at its fractional lane, interpolated between the two nodes and laid on the surface. */
function placeOnSurface(c: Corridor, offsets: Float64Array, surface: SurfaceQuery): Float64Array {
  const out = new Float64Array(c.stations * 3);
  const p = createSurfacePoint();
  const { positions, valid, lanes } = c;
  for (let i = 0; i < c.stations; i++) {
    const row = i * lanes;
    // The smoothed offset may fall beside a lane cut short by a hole or the border: take the nearest node there is.
    const o = nearestValidOffset(valid, row, lanes, Math.min(lanes - 1, Math.max(0, offsets[i])));
    let j0 = Math.floor(o);
    let j1 = Math.min(lanes - 1, j0 + 1);
    if (!valid[row + j0]) j0 = j1;
    if (!valid[row + j1]) j1 = j0;
    const t = j1 > j0 ? o - j0 : 0;
    const a = (row + j0) * 3;
    const b = (row + j1) * 3;
    const x = positions[a] + t * (positions[b] - positions[a]);
    const y = positions[a + 1] + t * (positions[b + 1] - positions[a + 1]);
    const z = positions[a + 2] + t * (positions[b + 2] - positions[a + 2]);
    if (t > 0 && surface.closestPoint(x, y, z, 2 * c.spacing, p)) {
      out[i * 3] = p.x;
      out[i * 3 + 1] = p.y;
      out[i * 3 + 2] = p.z;
    } else {
      out[i * 3] = x;
      out[i * 3 + 1] = y;
      out[i * 3 + 2] = z;
    }
  }
  return out;
}

/** `o` itself when a node next to it is valid, else the nearest valid lane of the station (row starts at `row`). */
function nearestValidOffset(valid: Uint8Array, row: number, lanes: number, o: number): number {
  const j = Math.floor(o);
  if (valid[row + j] || (j + 1 < lanes && valid[row + j + 1])) return o;
  for (let d = 1; d < lanes; d++) {
    if (j - d >= 0 && valid[row + j - d]) return j - d;
    if (j + 1 + d < lanes && valid[row + j + 1 + d]) return j + 1 + d;
  }
  return o;
}

/** The corridor's centre nodes (the guide laid on the surface), the guide's own points where a node is missing. */
function centreNodes(c: Corridor, guide: Float64Array): Float64Array {
  const out = new Float64Array(c.stations * 3);
  const last = guide.length / 3 - 1;
  for (let i = 0; i < c.stations; i++) {
    const k = i * c.lanes + c.centre;
    if (c.valid[k]) out.set(c.positions.subarray(k * 3, k * 3 + 3), i * 3);
    else {
      const g = Math.round((i / Math.max(1, c.stations - 1)) * last) * 3;
      out.set(guide.subarray(g, g + 3), i * 3);
    }
  }
  return out;
}
