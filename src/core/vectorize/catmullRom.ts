/**
 * Catmull-Rom splines through key points (Catmull & Rom 1974), in the Barry–Goldman pyramid form so that
 * non-uniform knots work: centripetal (α = ½, Yuksel et al. 2011: no cusps or self-intersections within a
 * span), uniform (α = 0) and chordal (α = 1). A point on a span is a fixed linear combination of the four
 * keys around it once the knots are fixed, which is what lets `fitKeys` fit key positions by least squares.
 *
 * Open curves get phantom end keys reflected through the ends (K₋₁ = 2K₀ − K₁), so the curve starts and
 * ends exactly at the first and last key; closed curves wrap around.
 */
import type { CatmullRomKind } from './options';

export function catmullRomAlpha(kind: CatmullRomKind): number {
  return kind === 'uniform' ? 0 : kind === 'chordal' ? 1 : 0.5;
}

/** Knot spacing |b − a|^α, kept above a tiny floor so coincident keys do not divide by zero. */
export function knotStep(points: Float64Array, stride: number, a: number, b: number, alpha: number): number {
  const dx = points[b * stride] - points[a * stride];
  const dy = points[b * stride + 1] - points[a * stride + 1];
  const dz = points[b * stride + 2] - points[a * stride + 2];
  const d2 = dx * dx + dy * dy + dz * dz;
  // |d|^α without pow for the three named kinds (pow is slow in the fitter's inner loops).
  const step =
    alpha === 0 ? 1 : alpha === 0.5 ? Math.sqrt(Math.sqrt(d2)) : alpha === 1 ? Math.sqrt(d2) : d2 ** (alpha / 2);
  return step > 1e-12 ? step : 1e-12;
}

/**
 * The keys around span `s` (from key s to key s+1) as four key indices, −1 for the phantom before the first
 * key and `count` for the phantom after the last (open curves only).
 */
export function spanKeys(s: number, count: number, closed: boolean, out: Int32Array): void {
  for (let m = 0; m < 4; m++) {
    const k = s - 1 + m;
    out[m] = closed ? ((k % count) + count) % count : k < 0 ? -1 : k >= count ? count : k;
  }
}

const _keys = new Int32Array(4);
const _w = new Float64Array(4);
const _steps = new Float64Array(3);

/**
 * The weights of the four keys around span `s` for the point at local parameter u ∈ [0, 1] (u = 0 at key s,
 * 1 at key s+1), folded onto real keys: phantom weights go to the keys they are reflected from.
 * `count` is the key count; open curves have count − 1 spans, closed curves count.
 * Writes key indices into `outKeys` (4, possibly repeated) and weights into `outWeights` (sum 1).
 */
export function spanWeights(
  keys: Float64Array,
  stride: number,
  count: number,
  closed: boolean,
  alpha: number,
  s: number,
  u: number,
  outKeys: Int32Array,
  outWeights: Float64Array,
): void {
  spanKeys(s, count, closed, _keys);
  _steps[1] = knotStep(keys, stride, _keys[1], _keys[2], alpha);
  _steps[0] = _keys[0] < 0 ? _steps[1] : knotStep(keys, stride, _keys[0], _keys[1], alpha);
  _steps[2] = _keys[3] >= count ? _steps[1] : knotStep(keys, stride, _keys[2], _keys[3], alpha);
  weightsFromSteps(count, _steps[0], _steps[1], _steps[2], u, outKeys, outWeights);
}

/** Barry–Goldman on weights, for the keys in `_keys` (set by the caller) and knot steps h0, h1, h2. */
function weightsFromSteps(
  count: number,
  h0: number,
  h1: number,
  h2: number,
  u: number,
  outKeys: Int32Array,
  outWeights: Float64Array,
): void {
  const k1 = _keys[1];
  const k2 = _keys[2];
  const t0 = -h0;
  const t1 = 0;
  const t2 = h1;
  const t3 = h1 + h2;
  const t = u * h1;
  // Three linear blends, then two, then one; done on weights instead of points.
  const a1p0 = (t1 - t) / (t1 - t0);
  const a1p1 = (t - t0) / (t1 - t0);
  const a2p1 = (t2 - t) / (t2 - t1);
  const a2p2 = (t - t1) / (t2 - t1);
  const a3p2 = (t3 - t) / (t3 - t2);
  const a3p3 = (t - t2) / (t3 - t2);
  const b1a1 = (t2 - t) / (t2 - t0);
  const b1a2 = (t - t0) / (t2 - t0);
  const b2a2 = (t3 - t) / (t3 - t1);
  const b2a3 = (t - t1) / (t3 - t1);
  const cb1 = (t2 - t) / (t2 - t1);
  const cb2 = (t - t1) / (t2 - t1);
  _w[0] = cb1 * b1a1 * a1p0;
  _w[1] = cb1 * (b1a1 * a1p1 + b1a2 * a2p1) + cb2 * b2a2 * a2p1;
  _w[2] = cb1 * b1a2 * a2p2 + cb2 * (b2a2 * a2p2 + b2a3 * a3p2);
  _w[3] = cb2 * b2a3 * a3p3;
  for (let m = 0; m < 4; m++) {
    outKeys[m] = _keys[m];
    outWeights[m] = _w[m];
  }
  // Fold the phantoms: K₋₁ = 2K₀ − K₁ and K_n = 2K_{n−1} − K_{n−2}.
  if (outKeys[0] < 0) {
    outKeys[0] = k1;
    outWeights[0] = 0;
    outWeights[1] += 2 * _w[0];
    outWeights[2] -= _w[0];
  }
  if (outKeys[3] >= count) {
    outKeys[3] = k2;
    outWeights[3] = 0;
    outWeights[2] += 2 * _w[3];
    outWeights[1] -= _w[3];
  }
}

const _evalKeys = new Int32Array(4);
const _evalW = new Float64Array(4);

/** Writes the point at (span s, u) of the curve through `keys` (xyz first in each stride) into out[o..o+2]. */
export function evaluateSpan(
  keys: Float64Array,
  stride: number,
  count: number,
  closed: boolean,
  alpha: number,
  s: number,
  u: number,
  out: Float64Array,
  o: number,
): void {
  spanWeights(keys, stride, count, closed, alpha, s, u, _evalKeys, _evalW);
  let x = 0;
  let y = 0;
  let z = 0;
  for (let m = 0; m < 4; m++) {
    const b = _evalKeys[m] * stride;
    const w = _evalW[m];
    x += w * keys[b];
    y += w * keys[b + 1];
    z += w * keys[b + 2];
  }
  out[o] = x;
  out[o + 1] = y;
  out[o + 2] = z;
}

/** The number of spans of a curve with `count` keys. */
export function spanCount(count: number, closed: boolean): number {
  return count < 2 ? 0 : closed ? count : count - 1;
}

/**
 * The smoothed polyline (xyz, stride 3): every key, with `perSpan` points inserted evenly (in the spline's
 * parameter) in each span. Open: ends at the last key; closed: back at the first key, repeated.
 */
export function sampleCatmullRom(
  keys: Float64Array,
  stride: number,
  closed: boolean,
  kind: CatmullRomKind,
  perSpan: number,
): Float64Array {
  const count = keys.length / stride;
  const spans = spanCount(count, closed);
  if (spans === 0) return copyPositions(keys, stride);
  const alpha = catmullRomAlpha(kind);
  const steps = perSpan + 1;
  const out = new Float64Array((spans * steps + 1) * 3);
  let o = 0;
  for (let s = 0; s < spans; s++) {
    const b = s * stride;
    out[o++] = keys[b];
    out[o++] = keys[b + 1];
    out[o++] = keys[b + 2];
    for (let j = 1; j < steps; j++) {
      evaluateSpan(keys, stride, count, closed, alpha, s, j / steps, out, o);
      o += 3;
    }
  }
  const last = closed ? 0 : (count - 1) * stride;
  out[o] = keys[last];
  out[o + 1] = keys[last + 1];
  out[o + 2] = keys[last + 2];
  return out;
}

/** The positions (first three fields) of stride-`stride` records, as xyz stride 3. */
export function copyPositions(points: Float64Array, stride: number): Float64Array {
  const n = points.length / stride;
  const out = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) {
    out[i * 3] = points[i * stride];
    out[i * 3 + 1] = points[i * stride + 1];
    out[i * 3 + 2] = points[i * stride + 2];
  }
  return out;
}

/**
 * The curve of {@link sampleCatmullRom} between its output points i and i+1 at fraction t: for laying it onto
 * the surface more finely where needed.
 */
export function catmullRomAt(
  keys: Float64Array,
  stride: number,
  closed: boolean,
  kind: CatmullRomKind,
  perSpan: number,
): (i: number, t: number, out: Float64Array) => void {
  const count = keys.length / stride;
  const alpha = catmullRomAlpha(kind);
  const steps = perSpan + 1;
  return (i, t, out) => {
    const s = Math.floor(i / steps);
    evaluateSpan(keys, stride, count, closed, alpha, s, ((i % steps) + t) / steps, out, 0);
  };
}
