/**
 * The final check of the laid curve against the recorded samples. The fit bounds the spline, off the
 * surface, against the joined (binned) stroke at a few points per span; laying it onto the surface and the
 * samples' own tremor add to that, and where the stroke crosses a crease or a thin feature the laid curve
 * may cross it somewhere else than the stroke did, farther from the stroke's chords there. Each span's laid
 * vertices are measured against the samples of the four keys that shape it; a span with a vertex beyond
 * the bound gets a new key on the stroke's nearest chord as laid onto the surface, so the curve goes where
 * the stroke went. Units: model units.
 */
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import { projectPath } from './projectPath';
import type { StrokeInput } from './types';

/** Stroke segments beyond the samples of the keys around a span that its vertices may be nearest to. */
const MARGIN = 2;

/** What {@link strayedSpans} found for one span. */
export interface Stray {
  /** The span (from key `span` to key `span + 1`, cyclically for a closed curve). */
  span: number;
  /** The stroke segment nearest to the span's worst vertex: from sample `segment` to the next. */
  segment: number;
  /** Where a key for the span goes in stroke order: `segment` kept within the span's samples. */
  sample: number;
  /** The span's worst vertex, and its distance from the stroke (model units). */
  x: number;
  y: number;
  z: number;
  distance: number;
}

/**
 * The spans whose laid vertices stray beyond `bound` from the stroke's samples, ascending.
 * @param curve the laid curve, xyz stride 3.
 * @param keyVertex for each key, its vertex in `curve`; a closed curve's span count − 1 closes at the
 *   curve's last vertex.
 * @param keySample for each key, the index of the sample it stands for (ascending; cyclically for a closed
 *   curve).
 * @param samples the recorded stroke, xyz stride 3 (closed: its last sample joins its first).
 */
export function strayedSpans(
  curve: Float64Array,
  keyVertex: Int32Array,
  keySample: Int32Array,
  samples: Float64Array,
  closed: boolean,
  bound: number,
): Stray[] {
  const n = samples.length / 3;
  const segments = closed ? n : n - 1;
  const keys = keyVertex.length;
  const spans = closed ? keys : keys - 1;
  const out: Stray[] = [];
  if (segments < 1 || spans < 1) return out;
  const scan = new SpanScan(samples, n, bound);
  for (let s = 0; s < spans; s++) {
    const last = s + 1 < keys ? keyVertex[s + 1] : curve.length / 3 - 1;
    // The span's samples, and those of the keys before and after it that shape it too: a fitted key may sit
    // a little along the stroke from the sample it stands for.
    const from = keySample[s];
    let to = keySample[(s + 1) % keys];
    let before = keySample[closed ? (s - 1 + keys) % keys : Math.max(0, s - 1)];
    let after = keySample[closed ? (s + 2) % keys : Math.min(keys - 1, s + 2)];
    if (to < from) to += n; // a closed loop's span across the first sample
    if (before > from) before -= n;
    if (after < to) after += n;
    const lo = closed ? Math.max(before - MARGIN, -n) : Math.max(0, before - MARGIN);
    const hi = closed ? Math.min(after + MARGIN, lo + n - 1) : Math.min(segments - 1, after + MARGIN);
    const worst = scan.span(curve, keyVertex[s], last, from, lo, hi);
    if (worst >= 0) out.push(scan.stray(s, curve, worst, from, to));
  }
  return out;
}

/** Each key's vertex in the laid curve, from the smoothed points' (`perKey` smoothed points per span). */
export function keyVertices(vertexOf: Int32Array, perKey: number, keyCount: number): Int32Array {
  const out = new Int32Array(keyCount);
  for (let k = 0; k < keyCount; k++) out[k] = vertexOf[k * perKey];
  return out;
}

/** The largest distance among `strays` (0 for none). */
export function worstStray(strays: readonly Stray[]): number {
  let worst = 0;
  for (const stray of strays) if (stray.distance > worst) worst = stray.distance;
  return worst;
}

/**
 * Where a key for a strayed span goes, into out[0..2]: on the stroke's segment nearest to the worst vertex
 * as the app shows the stroke, laid onto the surface like the curve (at its vertex nearest to the stray).
 * Across a crease the chord between two samples passes through the model or over a hollow; its laid path
 * is where the stroke crossed, and the curve then crosses there too.
 */
export function strayTarget(
  stray: Stray,
  input: StrokeInput,
  surface: SurfaceQuery,
  tolerance: number,
  out: Float64Array,
): void {
  const { points, rayDirections: rays } = input;
  const a = stray.segment;
  const b = (a + 1) % (points.length / 3);
  const chord = new Float64Array(6);
  chord.set(points.subarray(a * 3, a * 3 + 3));
  chord.set(points.subarray(b * 3, b * 3 + 3), 3);
  const directionAt = (i: number, d: Float64Array): boolean => {
    if (rays === null) return false;
    d.set(rays.subarray((i === 0 ? a : b) * 3, (i === 0 ? a : b) * 3 + 3));
    return true;
  };
  const laid = projectPath(chord, surface, directionAt, tolerance).points;
  let best = Infinity;
  for (let i = 0; i < laid.length; i += 3) {
    const dx = laid[i] - stray.x;
    const dy = laid[i + 1] - stray.y;
    const dz = laid[i + 2] - stray.z;
    const d = dx * dx + dy * dy + dz * dz;
    if (d < best) {
      best = d;
      out.set(laid.subarray(i, i + 3));
    }
  }
}

/** One span's vertices against its stroke segments (indices unwrapped: segment j starts at sample j mod n). */
class SpanScan {
  private worstSegment = 0;
  private worst2 = 0;

  constructor(
    private readonly samples: Float64Array,
    private readonly n: number,
    private readonly bound: number,
  ) {}

  /**
   * The vertex of first..last farthest beyond the bound from segments lo..hi, or −1 when none is; the
   * search for the first vertex's segment starts at `start`.
   */
  span(curve: Float64Array, first: number, last: number, start: number, lo: number, hi: number): number {
    const bound2 = this.bound * this.bound;
    let worst = bound2;
    let worstVertex = -1;
    let guess = start;
    // The distance to the stroke changes no faster than the vertex moves: a vertex within `slack` of the
    // last one measured (`ax..az`) is within the bound too, and is not measured.
    let slack = 0;
    let ax = 0;
    let ay = 0;
    let az = 0;
    for (let v = first; v <= last; v++) {
      const x = curve[v * 3];
      const y = curve[v * 3 + 1];
      const z = curve[v * 3 + 2];
      if ((x - ax) * (x - ax) + (y - ay) * (y - ay) + (z - az) * (z - az) < slack * slack) continue;
      guess = this.nearest(x, y, z, guess, lo, hi);
      const best = this.distance2(guess, x, y, z);
      if (best <= bound2) {
        slack = this.bound - Math.sqrt(best);
        ax = x;
        ay = y;
        az = z;
      } else if (best > worst) {
        worst = best;
        worstVertex = v;
        this.worstSegment = guess;
        this.worst2 = best;
      }
    }
    return worstVertex;
  }

  /**
   * A segment of lo..hi near (x, y, z): consecutive vertices are near consecutive segments, so the search
   * looks outward from `guess` until a segment is within the bound (all of lo..hi when none is), then
   * follows the stroke forward while it comes nearer (a local minimum, which suffices for the bound).
   */
  private nearest(x: number, y: number, z: number, guess: number, lo: number, hi: number): number {
    const bound2 = this.bound * this.bound;
    let best = Infinity;
    let at = guess;
    for (let d = 0; guess - d >= lo || guess + d <= hi; d++) {
      const below = guess - d >= lo ? this.distance2(guess - d, x, y, z) : Infinity;
      const above = d > 0 && guess + d <= hi ? this.distance2(guess + d, x, y, z) : Infinity;
      if (below < best) {
        best = below;
        at = guess - d;
      }
      if (above < best) {
        best = above;
        at = guess + d;
      }
      if (best <= bound2) break;
    }
    // Forward in growing steps while nearer, then in shrinking ones: dense strokes advance many samples per vertex.
    let step = 1;
    while (at + step <= hi) {
      const d = this.distance2(at + step, x, y, z);
      if (d >= best) break;
      best = d;
      at += step;
      step *= 2;
    }
    for (step >>= 1; step >= 1; step >>= 1) {
      if (at + step > hi) continue;
      const d = this.distance2(at + step, x, y, z);
      if (d < best) {
        best = d;
        at += step;
      }
    }
    return at;
  }

  /** Span `span`'s stray at vertex v, the worst of the last {@link span}; its key kept within samples from..to. */
  stray(span: number, curve: Float64Array, v: number, from: number, to: number): Stray {
    return {
      span,
      segment: ((this.worstSegment % this.n) + this.n) % this.n,
      sample: Math.min(Math.max(this.worstSegment, from), to) % this.n,
      x: curve[v * 3],
      y: curve[v * 3 + 1],
      z: curve[v * 3 + 2],
      distance: Math.sqrt(this.worst2),
    };
  }

  private distance2(segment: number, x: number, y: number, z: number): number {
    const p = this.samples;
    const n = this.n;
    // Unwrapped indices lie in −n..2n − 1.
    const i = segment < 0 ? segment + n : segment >= n ? segment - n : segment;
    const a = i * 3;
    const b = i + 1 === n ? 0 : a + 3;
    // pointSegmentDistanceSq, inlined: this is the check's inner loop.
    const ax = p[a];
    const ay = p[a + 1];
    const az = p[a + 2];
    const ux = p[b] - ax;
    const uy = p[b + 1] - ay;
    const uz = p[b + 2] - az;
    const wx = x - ax;
    const wy = y - ay;
    const wz = z - az;
    const len2 = ux * ux + uy * uy + uz * uz;
    let t = len2 > 0 ? (wx * ux + wy * uy + wz * uz) / len2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const dx = wx - t * ux;
    const dy = wy - t * uy;
    const dz = wz - t * uz;
    return dx * dx + dy * dy + dz * dz;
  }
}
