/**
 * The cost of every corridor node: the weighted mix of the chosen measures (followSettings.ts), each read at
 * the node and normalized over the corridor to 0..1 by its robust range (5th to 95th percentile), so one
 * bright speck does not flatten the rest. Low cost is where the feature is.
 */
import type { SurfaceAppearance } from '../surface/SurfaceAppearance';
import { createSurfacePoint } from '../surface/SurfaceQuery';
import type { Corridor } from './corridor';
import { COLOUR_MEASURES, FOLLOW_MEASURES, type FollowMeasure, type FollowMeasures } from './followSettings';

export interface CorridorCost {
  /** Per node, 0..1 (+ the length floor); Infinity at invalid nodes. */
  cost: Float64Array;
  /** Measures that could be read (colour measures need colour under the corridor). */
  used: FollowMeasure[];
  /** Measures asked for but not readable here, with why. */
  skipped: { measure: FollowMeasure; reason: string }[];
  /** Per used measure, the raw 5–95 % range: ~0 means the measure is flat over the corridor. */
  spread: number[];
}

/**
 * The colour gradient's half-stencil: at least this many nodes, and at least this fraction of D, so that
 * texel speckle does not outweigh a layer's colour change at any texture resolution.
 */
const GRADIENT_STENCIL_NODES = 2;
const GRADIENT_STENCIL_FRACTION = 0.003;
/** The lateral stencil of the curvature measures, in lanes on each side. */
const CURVATURE_STENCIL = 3;
/** A measure whose 5–95 % range is below this (in its own units: colour 0..1, curvature 1/model unit × D) is flat. */
const FLAT_SPREAD = 1e-3;

/**
 * @param reference the colour the similarity measure compares with (sRGB 0..1), or null when not wanted.
 * @param modelDiagonal scales curvature to a unit-free number.
 */
export function corridorCost(
  c: Corridor,
  measures: FollowMeasures,
  appearance: SurfaceAppearance | null,
  reference: Float64Array | null,
  modelDiagonal: number,
): CorridorCost {
  const n = c.stations * c.lanes;
  const colours = appearance ? readColours(c, appearance) : null;
  const total = new Float64Array(n);
  const used: FollowMeasure[] = [];
  const skipped: CorridorCost['skipped'] = [];
  const spread: number[] = [];
  let weightSum = 0;
  const raw = new Float64Array(n);
  for (const measure of FOLLOW_MEASURES) {
    const weight = measures[measure];
    if (weight === undefined) continue;
    const readable = rawMeasure(measure, c, colours, reference, modelDiagonal, raw);
    if (readable !== true) {
      skipped.push({ measure, reason: readable });
      continue;
    }
    // A node without colour is no place for a colour feature (cost 1); a curvature stencil cut by the
    // corridor's side knows nothing either way (0.5).
    const range = normalize(raw, c.valid, COLOUR_MEASURES.includes(measure) ? 1 : 0.5);
    used.push(measure);
    spread.push(range);
    for (let k = 0; k < n; k++) total[k] += weight * raw[k];
    weightSum += weight;
  }
  for (let k = 0; k < n; k++) total[k] = c.valid[k] ? (weightSum > 0 ? total[k] / weightSum : 0) : Infinity;
  return { cost: total, used, skipped, spread };
}

/** Whether a measure varies over the corridor at all. */
export function isFlat(spread: number): boolean {
  return !(spread > FLAT_SPREAD);
}

/** sRGB per node (NaN where no colour), stride 3; null when no node has colour. */
function readColours(c: Corridor, appearance: SurfaceAppearance): Float64Array | null {
  const n = c.stations * c.lanes;
  const out = new Float64Array(n * 3).fill(Number.NaN);
  const p = createSurfacePoint();
  const rgb = new Float64Array(3);
  let any = false;
  for (let k = 0; k < n; k++) {
    if (!c.valid[k]) continue;
    const b = k * 3;
    p.x = c.positions[b];
    p.y = c.positions[b + 1];
    p.z = c.positions[b + 2];
    p.nx = c.normals[b];
    p.ny = c.normals[b + 1];
    p.nz = c.normals[b + 2];
    p.mesh = c.mesh[k];
    p.face = c.face[k];
    if (!appearance.colourAt(p, rgb)) continue;
    out[b] = rgb[0];
    out[b + 1] = rgb[1];
    out[b + 2] = rgb[2];
    any = true;
  }
  return any ? out : null;
}

/** Fills `out` with the measure's raw value per node (low = feature); or says why it cannot be read. */
function rawMeasure(
  measure: FollowMeasure,
  c: Corridor,
  colours: Float64Array | null,
  reference: Float64Array | null,
  modelDiagonal: number,
  out: Float64Array,
): true | string {
  const n = c.stations * c.lanes;
  if (measure === 'valley' || measure === 'ridge') {
    lateralCurvature(c, out);
    // Low cost = the feature: a valley has κ < 0, a ridge κ > 0.
    const sign = measure === 'valley' ? modelDiagonal : -modelDiagonal;
    for (let k = 0; k < n; k++) out[k] *= sign;
    return true;
  }
  if (!colours) return 'the model has no colour here (no texture or vertex colours)';
  if (measure === 'gradient') {
    const stencil = Math.max(
      GRADIENT_STENCIL_NODES,
      Math.round((GRADIENT_STENCIL_FRACTION * modelDiagonal) / c.spacing),
    );
    colourGradient(c, colours, stencil, out);
    for (let k = 0; k < n; k++) out[k] = -out[k];
    return true;
  }
  if (measure === 'similarity' && !reference) return 'no reference colour under the guide';
  for (let k = 0; k < n; k++) {
    const b = k * 3;
    const r = colours[b];
    const g = colours[b + 1];
    const bl = colours[b + 2];
    if (measure === 'similarity' && reference) {
      out[k] = Math.hypot(r - reference[0], g - reference[1], bl - reference[2]);
    } else {
      const luma = 0.2126 * r + 0.7152 * g + 0.0722 * bl;
      out[k] = measure === 'darkness' ? luma : -luma;
    }
  }
  return true;
}

/**
 * Curvature across the corridor, 1/model units, > 0 where convex (a ridge): how far the node stands above
 * the chord of its lateral neighbours ± {@link CURVATURE_STENCIL} lanes, along its normal, over the
 * half-chord². NaN near the corridor's sides and at invalid nodes.
 */
function lateralCurvature(c: Corridor, out: Float64Array): void {
  const { lanes, positions: p, normals: nr, valid } = c;
  const s = Math.min(CURVATURE_STENCIL, c.centre);
  const half2 = (s * c.spacing) ** 2;
  out.fill(Number.NaN);
  for (let i = 0; i < c.stations; i++) {
    for (let j = s; j < lanes - s; j++) {
      const k = i * lanes + j;
      const a = k - s;
      const b = k + s;
      if (!valid[k] || !valid[a] || !valid[b]) continue;
      const dx = p[k * 3] - 0.5 * (p[a * 3] + p[b * 3]);
      const dy = p[k * 3 + 1] - 0.5 * (p[a * 3 + 1] + p[b * 3 + 1]);
      const dz = p[k * 3 + 2] - 0.5 * (p[a * 3 + 2] + p[b * 3 + 2]);
      out[k] = (2 * (dx * nr[k * 3] + dy * nr[k * 3 + 1] + dz * nr[k * 3 + 2])) / half2;
    }
  }
}

/**
 * |∇colour| per node (sRGB per model unit): central differences over ± `s` nodes across and along the
 * corridor (one-sided at its sides).
 */
function colourGradient(c: Corridor, colours: Float64Array, s: number, out: Float64Array): void {
  const { lanes, stations } = c;
  // The same reach along as across: stations may be further apart than lanes.
  const sAlong = Math.max(1, Math.round((s * c.spacing) / c.stationSpacing));
  for (let i = 0; i < stations; i++) {
    const back = Math.max(0, i - sAlong);
    const ahead = Math.min(stations - 1, i + sAlong);
    for (let j = 0; j < lanes; j++) {
      const k = i * lanes + j;
      const left = Math.max(0, j - s);
      const right = Math.min(lanes - 1, j + s);
      const across = 1 / ((right - left) * c.spacing);
      const along = ahead > back ? 1 / ((ahead - back) * c.stationSpacing) : 0;
      const l = i * lanes + left;
      const r = i * lanes + right;
      const b = back * lanes + j;
      const a = ahead * lanes + j;
      let sum = 0;
      for (let ch = 0; ch < 3; ch++) {
        const dx = (colours[r * 3 + ch] - colours[l * 3 + ch]) * across;
        const dy = (colours[a * 3 + ch] - colours[b * 3 + ch]) * along;
        sum += dx * dx + dy * dy;
      }
      out[k] = Math.sqrt(sum);
    }
  }
}

/**
 * Maps values in place to 0..1 over their 5–95 % range among valid, finite nodes (outside: clamped; NaN:
 * `missing`). Returns the raw range.
 */
function normalize(values: Float64Array, valid: Uint8Array, missing: number): number {
  const sample: number[] = [];
  const stride = Math.max(1, Math.floor(values.length / 8192));
  for (let k = 0; k < values.length; k += stride) {
    const v = values[k];
    if (valid[k] && !Number.isNaN(v)) sample.push(v);
  }
  if (sample.length === 0) {
    values.fill(missing);
    return 0;
  }
  sample.sort((a, b) => a - b);
  const lo = sample[Math.floor(0.05 * (sample.length - 1))];
  const hi = sample[Math.ceil(0.95 * (sample.length - 1))];
  const range = hi - lo;
  const scale = range > 0 ? 1 / range : 0;
  for (let k = 0; k < values.length; k++) {
    const v = values[k];
    values[k] = !Number.isNaN(v) ? Math.min(1, Math.max(0, (v - lo) * scale)) : missing;
  }
  return range;
}
