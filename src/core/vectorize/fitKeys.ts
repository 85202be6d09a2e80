/**
 * Stage (c), second half: place the key points so that the Catmull-Rom curve through them fits the stroke.
 *
 * Picking keys among the recorded samples (as RDP does) puts each key wherever the hand trembled at that
 * instant. Instead, with the keys' places along the stroke fixed, the curve is linear in the key positions,
 * so we solve for the keys that minimise the squared distance between the curve and all the samples (a
 * banded least-squares system, solved directly by Cholesky in its band): each key lands on the local
 * average of the stroke, which removes tremor without shifting the path. An open stroke's end keys stay
 * pinned to its ends. Then every span whose curve strays farther than the tolerance from the stroke (or
 * leaves a stroke point farther than that from the curve) is split and the fit repeats, so the result is
 * error-bounded; finally keys the curve does not need are merged away (local refits).
 *
 * Speed: a span's four key weights are cubics in its parameter u, so its share of the normal equations is
 * a function of the moments Σ uᵏ and Σ uᵈ·p of its stroke points alone, cached per span. Each merge trial
 * then costs the merged span's points plus a few 4 × 4 products, and its check stops at the first span out
 * of tolerance, starting with the merged one. Units: model units.
 */
import { pointSegmentDistanceSq } from '../metrics/polylineDistance';
import { catmullRomAlpha, knotStep, spanCount } from './catmullRom';
import type { JoinedStroke } from './joinSamples';
import type { CatmullRomKind } from './options';

export interface FittedKeys {
  /** Key positions, xyz stride 3 (not yet on the surface). */
  positions: Float64Array;
  /** For each key, the polyline index of the stroke point it stands for. */
  strokeIndex: Int32Array;
  /** Fit-and-split rounds used. */
  rounds: number;
}

export interface FitOptions {
  kind: CatmullRomKind;
  /** Largest distance between curve and stroke, model units. */
  tolerance: number;
  /** Rounds of fit + split. @default 16 */
  maxRounds?: number;
  /** Passes of the merge step at most. @default 3 */
  mergePasses?: number;
}

/** Points per span at which the curve is checked against the stroke. */
const CHECK_STEPS = 8;
/** The checked points 0..CHECK_STEPS from the middle out. */
const MIDDLE_OUT = [4, 3, 5, 2, 6, 1, 7, 0, 8];
/**
 * Stroke points may lie this many tolerances from the curve. The curve runs through the middle of the hand's
 * tremor, so the tremor's peaks stand off it by their amplitude: holding them to the tolerance itself would
 * spend keys on following the tremor. The curve itself is held to the tolerance (its distance to the stroke
 * is the deviation the paper measures); open ends are pinned, so nothing is truncated.
 */
const REVERSE_FACTOR = 2;
/** Closed loops with fewer keys are refitted globally by the merge pass (windows would wrap onto themselves). */
const LOCAL_MIN_KEYS = 9;
/** Band width of the normal equations: a sample's four keys are at most 3 apart (offsets −3..3). */
export const BAND = 7;

export function fitKeys(stroke: JoinedStroke, initialKeys: Int32Array, options: FitOptions): FittedKeys {
  const { points, closed } = stroke;
  const n = points.length / 3;
  let keyIdx = Array.from(initialKeys);
  if (!closed && keyIdx.length < 2) keyIdx = n >= 2 ? [0, n - 1] : [0];
  if (closed && keyIdx.length < 3) keyIdx = [0, Math.floor(n / 3), Math.floor((2 * n) / 3)];
  if (n < 3 || keyIdx.length < 2)
    return { positions: pick(points, keyIdx), strokeIndex: Int32Array.from(keyIdx), rounds: 0 };

  const fitter = new Fitter(stroke, catmullRomAlpha(options.kind), options.tolerance);
  let positions = pick(points, keyIdx);
  const maxRounds = options.maxRounds ?? 16;
  let round = 0;
  let converged = false;
  while (round < maxRounds) {
    round++;
    positions = fitter.solve(keyIdx, positions);
    const splits = fitter.spansToSplit(keyIdx, positions);
    converged = splits.length === 0;
    if (converged || round === maxRounds) break;
    // Insert the new keys (at their stroke points) in stroke order, keeping each key's fitted position.
    const next: number[] = [];
    const nextPositions: number[] = [];
    let si = 0;
    for (let k = 0; k < keyIdx.length; k++) {
      next.push(keyIdx[k]);
      nextPositions.push(positions[k * 3], positions[k * 3 + 1], positions[k * 3 + 2]);
      while (si < splits.length && splits[si].span === k) {
        const at = splits[si].at;
        next.push(at);
        nextPositions.push(points[at * 3], points[at * 3 + 1], points[at * 3 + 2]);
        si++;
      }
    }
    // A split in a closed loop's last span lands before keyIdx[0] once wrapped: re-sort (cyclic order holds).
    const order = next.map((_, i) => i).sort((a, b) => next[a] - next[b]);
    keyIdx = order.map((i) => next[i]);
    positions = new Float64Array(order.length * 3);
    order.forEach((from, to) => {
      for (let c = 0; c < 3; c++) positions[to * 3 + c] = nextPositions[from * 3 + c];
    });
  }
  if (converged) positions = mergeKeys(fitter, keyIdx, positions, closed, options.mergePasses ?? 3);
  return { positions, strokeIndex: Int32Array.from(keyIdx), rounds: round };
}

/**
 * Splitting overshoots: some keys only helped a neighbour's span. Drops each key whose removal keeps the
 * refitted curve within tolerance (in stroke order, until a pass removes none; open ends stay). Keys worth
 * trying: every key in the first pass; later, only keys near one that was removed. Edits `keyIdx` in place
 * and returns the positions of the keys that remain.
 */
function mergeKeys(
  fitter: Fitter,
  keyIdx: number[],
  fitted: Float64Array,
  closed: boolean,
  passes: number,
): Float64Array {
  const minKeys = closed ? 3 : 2;
  let worthTrying = keyIdx.map(() => true);
  // Trials are built in a scratch buffer, swapped with `positions` when the key goes.
  let positions = new Float64Array(fitted);
  let trial = new Float64Array(fitted.length);
  for (let pass = 0; pass < passes; pass++) {
    const next = keyIdx.map(() => false);
    let removed = 0;
    for (let k = closed ? 0 : 1; k < keyIdx.length - (closed ? 0 : 1) && keyIdx.length > minKeys; ) {
      if (!worthTrying[k]) {
        k++;
        continue;
      }
      const strokeIndex = keyIdx[k];
      const count = keyIdx.length - 1;
      keyIdx.splice(k, 1);
      trial.set(positions.subarray(0, k * 3));
      trial.set(positions.subarray((k + 1) * 3, (count + 1) * 3), k * 3);
      const fewer = trial.subarray(0, count * 3);
      // Only the removed key's two neighbours move: refit them alone and check the spans they shape (moving
      // more keys costs more and, measured on the corpus, removes fewer keys).
      let ok: boolean;
      if (!closed || count >= LOCAL_MIN_KEYS) {
        fitter.solveWindow(keyIdx, fewer, k - 1, k);
        ok = fitter.windowFits(keyIdx, fewer, k - 3, k + 1, k - 1);
      } else {
        fewer.set(fitter.solve(keyIdx, fewer));
        ok = fitter.spansToSplit(keyIdx, fewer).length === 0;
      }
      if (ok) {
        const kept = trial;
        trial = positions;
        positions = kept;
        worthTrying.splice(k, 1);
        next.splice(k, 1);
        for (let j = Math.max(0, k - 3); j < Math.min(keyIdx.length, k + 3); j++) next[j] = true;
        removed++;
      } else {
        keyIdx.splice(k, 0, strokeIndex);
        k++;
      }
    }
    if (removed === 0) break;
    worthTrying = next;
  }
  return positions.slice(0, keyIdx.length * 3);
}

function pick(points: Float64Array, idx: number[]): Float64Array {
  const out = new Float64Array(idx.length * 3);
  idx.forEach((i, k) => {
    for (let c = 0; c < 3; c++) out[k * 3 + c] = points[i * 3 + c];
  });
  return out;
}

/**
 * One stroke's fitting state: scratch arrays reused across rounds and merge trials.
 *
 * Knots: `steps[s]` is span s's knot step |K_{s+1} − K_s|^α, and `knot` holds, per span, what the
 * Barry–Goldman weights need (the three steps around it, phantoms resolved, and their reciprocals), so the
 * per-point weights take no division. Both are refreshed only for the spans an operation reads.
 */
class Fitter {
  private readonly n: number;
  private readonly tol2: number;
  private readonly reverseTol2: number;
  private readonly closed: boolean;
  /** Per stroke point: its span and local parameter in the current round. */
  private readonly span: Int32Array;
  private readonly param: Float64Array;
  private steps = new Float64Array(0);
  private knot = new Float64Array(0);
  private localOf = new Int32Array(0);
  private readonly keys4 = new Int32Array(4);
  private readonly dense = new Float64Array((CHECK_STEPS + 1) * 3);
  /** Per span start (stroke index): the moments of {@link spanMoments}, and the span end they are for. */
  private readonly moments: Float64Array;
  private readonly momentEnd: Int32Array;
  /** spanGram's scratch and results: weight polynomials, their moments, Σ w_a w_b, Σ w_a p. */
  private readonly poly = new Float64Array(16);
  private readonly polyMoments = new Float64Array(16);
  private readonly gram = new Float64Array(16);
  private readonly proj = new Float64Array(12);
  /** evaluateChecked's span cubic: xyz coefficients of u⁰..u³. */
  private readonly cubic = new Float64Array(12);
  /** spanWindow's result: first span and span count. */
  private winStart = 0;
  private winCount = 0;

  constructor(
    private readonly stroke: JoinedStroke,
    private readonly alpha: number,
    tolerance: number,
  ) {
    this.n = stroke.points.length / 3;
    this.closed = stroke.closed;
    this.tol2 = tolerance * tolerance;
    this.reverseTol2 = (REVERSE_FACTOR * tolerance) ** 2;
    this.span = new Int32Array(this.n + 1);
    this.param = new Float64Array(this.n + 1);
    this.moments = new Float64Array(this.n * MOMENTS);
    this.momentEnd = new Int32Array(this.n).fill(-1);
  }

  /** Arc length at polyline index i, where i ≥ n wraps around a closed loop. */
  private arcAt(i: number): number {
    return i < this.n ? this.stroke.arcLength[i] : this.stroke.arcLength[i - this.n] + this.stroke.length;
  }

  /** The first stroke point of span s (polyline index). */
  private first(keyIdx: number[], s: number): number {
    return keyIdx[s];
  }

  /** One past span s's last stroke point; may exceed n in a closed loop's last span. */
  private end(keyIdx: number[], s: number): number {
    return s + 1 < keyIdx.length ? keyIdx[s + 1] : keyIdx[0] + this.n;
  }

  /**
   * Spans from..to (inclusive) into winStart/winCount: wrapped around a closed loop (each once), clamped for
   * an open stroke; all spans from 0 when the window covers them. Span q of the window is
   * (winStart + q) mod spans.
   */
  private spanWindow(from: number, to: number, spans: number): void {
    if (to - from + 1 >= spans || !Number.isFinite(to)) {
      this.winStart = 0;
      this.winCount = spans;
    } else if (this.closed) {
      this.winStart = ((from % spans) + spans) % spans;
      this.winCount = to - from + 1;
    } else {
      const lo = Math.max(0, from);
      this.winStart = lo;
      this.winCount = Math.max(0, Math.min(spans - 1, to) - lo + 1);
    }
  }

  /** Grows the per-span arrays for `spans` spans. */
  private reserve(spans: number): void {
    if (this.steps.length < spans) {
      this.steps = new Float64Array(spans * 2);
      this.knot = new Float64Array(spans * 2 * KNOT);
    }
  }

  /**
   * Knot data of spans from..to (a window as in {@link spanWindow}) for the keys `positions`: the steps of
   * those spans and of their neighbours, then each span's weight constants.
   */
  private prepareKnots(positions: Float64Array, count: number, from: number, to: number): void {
    const closed = this.closed;
    const spans = spanCount(count, closed);
    this.reserve(spans);
    const steps = this.steps;
    const alpha = this.alpha;
    this.spanWindow(from - 1, to + 1, spans);
    for (let q = 0, start = this.winStart, m = this.winCount; q < m; q++) {
      const s = start + q < spans ? start + q : start + q - spans;
      steps[s] = knotStep(positions, 3, s, s + 1 < count ? s + 1 : 0, alpha);
    }
    const knot = this.knot;
    this.spanWindow(from, to, spans);
    for (let q = 0, start = this.winStart, m = this.winCount; q < m; q++) {
      const s = start + q < spans ? start + q : start + q - spans;
      // Phantom keys have no position yet: give their knot step the step of the span next to them.
      const h1 = steps[s];
      const h0 = !closed && s === 0 ? h1 : steps[s > 0 ? s - 1 : spans - 1];
      const h2 = !closed && s === spans - 1 ? h1 : steps[s + 1 < spans ? s + 1 : 0];
      const b = s * KNOT;
      knot[b] = h0;
      knot[b + 1] = h1;
      knot[b + 2] = h2;
      knot[b + 3] = 1 / h0;
      knot[b + 4] = 1 / h1;
      knot[b + 5] = 1 / h2;
      knot[b + 6] = 1 / (h0 + h1);
      knot[b + 7] = 1 / (h1 + h2);
    }
  }

  /**
   * Assigns the stroke points of spans from..to (all by default; cyclic for closed strokes) to their span,
   * at their arc-length fraction within it.
   */
  private assign(keyIdx: number[], from = 0, to = Infinity): void {
    const count = keyIdx.length;
    const spans = spanCount(count, this.closed);
    this.spanWindow(from, to, spans);
    for (let q = 0, start = this.winStart, m = this.winCount; q < m; q++)
      this.assignSpan(keyIdx, start + q < spans ? start + q : start + q - spans);
    if (!this.closed) {
      this.span[this.n - 1] = spans - 1;
      this.param[this.n - 1] = 1;
    }
  }

  /** {@link assign} for span s alone (an open stroke's last point included with its last span). */
  private assignSpan(keyIdx: number[], s: number): void {
    const first = this.first(keyIdx, s);
    const end = this.end(keyIdx, s);
    const a0 = this.arcAt(first);
    const length = this.arcAt(end) - a0;
    for (let i = first; i < end; i++) {
      const j = i < this.n ? i : i - this.n;
      this.span[j] = s;
      this.param[j] = length > 0 ? (this.arcAt(i) - a0) / length : 0;
    }
    if (!this.closed && end === this.n - 1) {
      this.span[end] = s;
      this.param[end] = 1;
    }
  }

  /**
   * Least-squares positions of keys lo..hi alone (indices may run past the ends of a closed loop; clamped
   * for open strokes), the other keys held where they are; writes them into `current`. For the merge pass:
   * the normal equations come from each span's moments ({@link spanMoments}, cached) and its weight
   * polynomials, so a trial costs O(the merged span's stroke points), not O(the window's).
   */
  solveWindow(keyIdx: number[], current: Float64Array, lo: number, hi: number): void {
    const { points, closed } = this.stroke;
    const { keys4, n, gram, proj } = this;
    const count = keyIdx.length;
    const spans = spanCount(count, closed);
    if (!closed) {
      lo = Math.max(0, lo);
      hi = Math.min(count - 1, hi);
    }
    const m = hi - lo + 1;
    // Key index → its unknown's index in the window, or −1 for a held key.
    if (this.localOf.length < count) this.localOf = new Int32Array(count * 2);
    const localOf = this.localOf;
    localOf.fill(-1, 0, count);
    for (let a = 0; a < m; a++) localOf[(((lo + a) % count) + count) % count] = a;
    // Spans whose four keys include an unknown one: s − 1 ≤ key ≤ s + 2.
    this.prepareKnots(current, count, lo - 2, hi + 1);
    const matrix = new Float64Array(m * m);
    const rhs = new Float64Array(m * 3);
    this.spanWindow(lo - 2, hi + 1, spans);
    for (let q = 0, start = this.winStart, windowSpans = this.winCount; q < windowSpans; q++) {
      const s = start + q < spans ? start + q : start + q - spans;
      this.spanGram(this.spanMoments(keyIdx, s), count, s, localOf);
      for (let a = 0; a < 4; a++) {
        const la = localOf[keys4[a]];
        if (la < 0) continue;
        // Σ w_a (p − the held keys' share of the curve), and Σ w_a w_b for the unknown keys b.
        let rx = proj[a * 3];
        let ry = proj[a * 3 + 1];
        let rz = proj[a * 3 + 2];
        for (let b = 0; b < 4; b++) {
          const kb = keys4[b];
          const g = gram[a * 4 + b];
          const lb = localOf[kb];
          if (lb >= 0) {
            matrix[la * m + lb] += g;
          } else {
            rx -= g * current[kb * 3];
            ry -= g * current[kb * 3 + 1];
            rz -= g * current[kb * 3 + 2];
          }
        }
        rhs[la * 3] += rx;
        rhs[la * 3 + 1] += ry;
        rhs[la * 3 + 2] += rz;
      }
    }
    const lambda = 1e-6 * (n / count);
    for (let a = 0; a < m; a++) {
      matrix[a * m + a] += lambda;
      for (let c = 0; c < 3; c++) rhs[a * 3 + c] += lambda * current[((((lo + a) % count) + count) % count) * 3 + c];
    }
    if (!closed) {
      const pin = 1e6 * n;
      if (lo === 0) {
        matrix[0] += pin;
        for (let c = 0; c < 3; c++) rhs[c] += pin * points[c];
      }
      if (hi === count - 1) {
        matrix[(m - 1) * m + m - 1] += pin;
        for (let c = 0; c < 3; c++) rhs[(m - 1) * 3 + c] += pin * points[(n - 1) * 3 + c];
      }
    }
    if (!solveDense(matrix, rhs, m)) return;
    for (let a = 0; a < m; a++) {
      const k = (((lo + a) % count) + count) % count;
      for (let c = 0; c < 3; c++) current[k * 3 + c] = rhs[a * 3 + c];
    }
  }

  /**
   * The moments of span s's stroke points at their arc-length parameters u: Σ uᵏ (k = 0..6) and Σ uᵈ·p
   * (d = 0..3, xyz), at the returned offset of this.moments. They depend only on the span's two stroke
   * indices, so they are cached by its first one. An open stroke's last span includes its last point.
   */
  private spanMoments(keyIdx: number[], s: number): number {
    const first = this.first(keyIdx, s);
    const end = this.end(keyIdx, s);
    const base = first * MOMENTS;
    if (this.momentEnd[first] === end) return base;
    const { n } = this;
    const p = this.stroke.points;
    const mo = this.moments;
    mo.fill(0, base, base + MOMENTS);
    const a0 = this.arcAt(first);
    const length = this.arcAt(end) - a0;
    const last = !this.closed && end === n - 1 ? end : end - 1;
    for (let i = first; i <= last; i++) {
      const j = i < n ? i : i - n;
      const u = length > 0 ? (this.arcAt(i) - a0) / length : 0;
      let power = 1;
      for (let k = 0; k <= 6; k++) {
        mo[base + k] += power;
        if (k <= 3) {
          mo[base + 7 + k * 3] += power * p[j * 3];
          mo[base + 8 + k * 3] += power * p[j * 3 + 1];
          mo[base + 9 + k * 3] += power * p[j * 3 + 2];
        }
        power *= u;
      }
    }
    this.momentEnd[first] = end;
    return base;
  }

  /**
   * Span s's Gram matrix Σ w_a w_b (4 × 4 into this.gram) and Σ w_a p (4 × xyz into this.proj) over its
   * stroke points, from its moments at `base` and its {@link weightPolynomials}; its four keys into keys4.
   */
  private spanGram(base: number, count: number, s: number, rows: Int32Array | null = null): void {
    this.weightPolynomials(count, s);
    const { keys4, poly: c } = this;
    const mo = this.moments;
    const t = this.polyMoments;
    // t[a][e] = Σ_d c[a][d]·M[d + e], then gram[a][b] = Σ_e c[b][e]·t[a][e]: only the rows of the keys
    // `rows` marks (≥ 0), when given.
    for (let a = 0; a < 4; a++) {
      if (rows !== null && rows[keys4[a]] < 0) continue;
      for (let e = 0; e < 4; e++) {
        let sum = 0;
        for (let d = 0; d < 4; d++) sum += c[a * 4 + d] * mo[base + d + e];
        t[a * 4 + e] = sum;
      }
    }
    const gram = this.gram;
    const proj = this.proj;
    for (let a = 0; a < 4; a++) {
      if (rows !== null && rows[keys4[a]] < 0) continue;
      for (let b = 0; b < 4; b++) {
        let sum = 0;
        for (let e = 0; e < 4; e++) sum += c[b * 4 + e] * t[a * 4 + e];
        gram[a * 4 + b] = sum;
      }
      let x = 0;
      let y = 0;
      let z = 0;
      for (let d = 0; d < 4; d++) {
        x += c[a * 4 + d] * mo[base + 7 + d * 3];
        y += c[a * 4 + d] * mo[base + 8 + d * 3];
        z += c[a * 4 + d] * mo[base + 9 + d * 3];
      }
      proj[a * 3] = x;
      proj[a * 3 + 1] = y;
      proj[a * 3 + 2] = z;
    }
  }

  /**
   * Span s's four key weights as cubics in u (this.poly: key a's coefficients of u⁰..u³ at 4a..4a + 3) and
   * its keys into keys4, phantom keys folded onto the keys they are reflected from (K₋₁ = 2K₀ − K₁,
   * K_n = 2K_{n−1} − K_{n−2}). Every blend of the Barry–Goldman pyramid is linear in u; with knot steps h0, h1, h2: A = h1/h0, B = h1/h2, C0 = h1/(h0 + h1),
   * C1 = h0/(h0 + h1), E = h1/(h1 + h2). Needs {@link prepareKnots} for span s.
   */
  private weightPolynomials(count: number, s: number): void {
    const k = this.knot;
    const kb = s * KNOT;
    const A = k[kb + 1] * k[kb + 3];
    const B = k[kb + 1] * k[kb + 5];
    const C0 = k[kb + 1] * k[kb + 6];
    const C1 = k[kb] * k[kb + 6];
    const E = k[kb + 1] * k[kb + 7];
    const c = this.poly;
    // w0 = −A·C0·u(1 − u)²
    c[0] = 0;
    c[1] = -A * C0;
    c[2] = 2 * A * C0;
    c[3] = -A * C0;
    // w1 = (1 − u)²((C0 + C1) + C0(A + 1)u) + u(1 − u)(1 − E·u)
    const alpha = C0 + C1;
    const beta = C0 * (A + 1);
    c[4] = alpha;
    c[5] = beta - 2 * alpha + 1;
    c[6] = alpha - 2 * beta - 1 - E;
    c[7] = beta + E;
    // w2 = u(1 − u)(C1 + C0·u) + u²(1 − E·u) + E·u²(1 + B − B·u)
    c[8] = 0;
    c[9] = C1;
    c[10] = C0 - C1 + 1 + E * (1 + B);
    c[11] = -C0 - E - E * B;
    // w3 = −B·E·u²(1 − u)
    c[12] = 0;
    c[13] = 0;
    c[14] = -B * E;
    c[15] = B * E;
    const keys4 = this.keys4;
    keys4[1] = s;
    keys4[2] = s + 1 < count ? s + 1 : 0;
    keys4[0] = s > 0 ? s - 1 : count - 1;
    keys4[3] = keys4[2] + 1 < count ? keys4[2] + 1 : 0;
    if (!this.closed) {
      // Fold the phantom keys as in weights().
      if (s === 0) {
        keys4[0] = keys4[1];
        for (let d = 0; d < 4; d++) {
          c[4 + d] += 2 * c[d];
          c[8 + d] -= c[d];
          c[d] = 0;
        }
      }
      if (s + 2 >= count) {
        keys4[3] = keys4[2];
        for (let d = 0; d < 4; d++) {
          c[8 + d] += 2 * c[12 + d];
          c[4 + d] -= c[12 + d];
          c[12 + d] = 0;
        }
      }
    }
  }

  /** Least-squares key positions for the knots of `current`, with the stroke points assigned to spans by arc length. */
  solve(keyIdx: number[], current: Float64Array): Float64Array {
    const { points, closed } = this.stroke;
    const { n, keys4 } = this;
    const count = keyIdx.length;
    this.assign(keyIdx);
    this.prepareKnots(current, count, 0, Infinity);
    const matrix = new Float64Array(count * BAND);
    const rhs = new Float64Array(count * 3);
    // At arc-length parameters, from the spans' (cached) moments.
    for (let s = 0, spans = spanCount(count, closed); s < spans; s++) {
      this.spanGram(this.spanMoments(keyIdx, s), count, s);
      const { gram, proj } = this;
      for (let a = 0; a < 4; a++) {
        const ka = keys4[a];
        rhs[ka * 3] += proj[a * 3];
        rhs[ka * 3 + 1] += proj[a * 3 + 1];
        rhs[ka * 3 + 2] += proj[a * 3 + 2];
        for (let b = 0; b < 4; b++) matrix[ka * BAND + bandSlot(ka, keys4[b], count)] += gram[a * 4 + b];
      }
    }
    // A whisper of regularisation towards the current keys keeps the system positive definite.
    const lambda = 1e-6 * (n / count);
    for (let k = 0; k < count; k++) {
      matrix[k * BAND + 3] += lambda;
      for (let c = 0; c < 3; c++) rhs[k * 3 + c] += lambda * current[k * 3 + c];
    }
    // An open stroke's ends are where the pen went down and up: pin the end keys there (no truncation, no
    // overshoot), with a weight that dwarfs the samples'.
    if (!closed) {
      const pin = 1e6 * n;
      for (const [k, i] of [
        [0, 0],
        [count - 1, n - 1],
      ]) {
        matrix[k * BAND + 3] += pin;
        for (let c = 0; c < 3; c++) rhs[k * 3 + c] += pin * points[i * 3 + c];
      }
    }
    const out = current.slice();
    // Direct: the system is banded (cyclic for a closed loop), so its Cholesky factor stays in the band's
    // envelope. Conjugate gradients only if rounding makes the factorisation break down.
    if (solveEnvelope(matrix, count, rhs, out)) return out;
    const scratch = new Float64Array(count * 6);
    for (let c = 0; c < 3; c++) conjugateGradient(matrix, count, rhs, c, out, scratch);
    return out;
  }

  /**
   * Spans (ascending) whose curve strays beyond the tolerance, each with the stroke index to put a new key
   * at. Uses the points' current assignment.
   */
  spansToSplit(keyIdx: number[], positions: Float64Array): { span: number; at: number }[] {
    const count = keyIdx.length;
    const spans = spanCount(count, this.closed);
    this.prepareKnots(positions, count, 0, Infinity);
    const out: { span: number; at: number }[] = [];
    for (let s = 0; s < spans; s++) {
      const at = this.splitPoint(keyIdx, positions, s);
      if (at >= 0) out.push({ span: s, at });
    }
    return out;
  }

  /**
   * Whether every span of the window from..to stays within tolerance after {@link solveWindow}, checking
   * span `likely` (where the trial most likely fails) first and stopping at the first that does not.
   */
  windowFits(keyIdx: number[], positions: Float64Array, from: number, to: number, likely: number): boolean {
    const count = keyIdx.length;
    const spans = spanCount(count, this.closed);
    this.prepareKnots(positions, count, from, to);
    this.spanWindow(from, to, spans);
    const start = this.winStart;
    const m = this.winCount;
    const first = this.closed ? ((likely % spans) + spans) % spans : likely;
    let inWindow = false;
    for (let q = 0; q < m; q++) if ((start + q) % spans === first) inWindow = true;
    if (inWindow) {
      this.assignSpan(keyIdx, first);
      if (this.splitPoint(keyIdx, positions, first, true) >= 0) return false;
    }
    for (let q = 0; q < m; q++) {
      const s = start + q < spans ? start + q : start + q - spans;
      if (s === first) continue;
      this.assignSpan(keyIdx, s);
      if (this.splitPoint(keyIdx, positions, s, true) >= 0) return false;
    }
    return true;
  }

  /**
   * Where span s needs a new key (a stroke index), or −1 when its curve stays within tolerance of the
   * stroke both ways. Needs {@link prepareKnots} for span s.
   */
  private splitPoint(keyIdx: number[], positions: Float64Array, s: number, testOnly = false): number {
    const { points, closed } = this.stroke;
    const { n, tol2 } = this;
    const count = keyIdx.length;
    const spans = spanCount(count, closed);
    const first = this.first(keyIdx, s);
    const end = this.end(keyIdx, s);
    if (end - first < 2) return -1; // no stroke point between the keys to put a new key at
    this.evaluateChecked(positions, count, s);
    // Curve → stroke: every checked curve point near the stroke (overshoot between keys, the paper's deviation).
    // (`testOnly`: whether any point is out, not which, so the middle first, where a merged span strays.)
    let worst = -1;
    for (let q = 0; q <= CHECK_STEPS; q++) {
      const j = testOnly ? MIDDLE_OUT[q] : q;
      if (this.denseToStroke2(j, first, end) > tol2) {
        worst = first + Math.round(((end - first) * j) / CHECK_STEPS);
        break;
      }
    }
    // Stroke → curve: every stroke point of the span near the curve (cut corners), within the looser bound.
    if (worst < 0) {
      let worstD = this.reverseTol2;
      const last = !closed && s === spans - 1 ? end : end - 1; // an open stroke's last point closes the last span
      for (let i = first + 1; i <= last; i++) {
        const j = i < n ? i : i - n;
        const d = this.pointToDense2(points[j * 3], points[j * 3 + 1], points[j * 3 + 2], this.param[j]);
        if (d > worstD) {
          worstD = d;
          worst = i;
          if (testOnly) break;
        }
      }
    }
    if (worst < 0) return -1;
    // Split at the worst point when it lies mid-span; near a key, the fitted key itself is off (the span is
    // too long for its shape), and a new key next to it would only make a cluster: halve the span instead.
    const quarter = (end - first) / 4;
    const at = worst > first + quarter && worst < end - quarter ? worst : Math.round((first + end) / 2);
    return Math.min(Math.max(at, first + 1), end - 1) % n;
  }

  /** The span's checked curve points (u = j / CHECK_STEPS) into this.dense: its cubic, by Horner. */
  private evaluateChecked(keys: Float64Array, count: number, s: number): void {
    this.weightPolynomials(count, s);
    const { keys4, poly: c, dense } = this;
    const cubic = this.cubic;
    for (let d = 0; d < 4; d++) {
      let x = 0;
      let y = 0;
      let z = 0;
      for (let a = 0; a < 4; a++) {
        const w = c[a * 4 + d];
        const b = keys4[a] * 3;
        x += w * keys[b];
        y += w * keys[b + 1];
        z += w * keys[b + 2];
      }
      cubic[d * 3] = x;
      cubic[d * 3 + 1] = y;
      cubic[d * 3 + 2] = z;
    }
    for (let j = 0; j <= CHECK_STEPS; j++) {
      const u = j / CHECK_STEPS;
      for (let k = 0; k < 3; k++)
        dense[j * 3 + k] = ((cubic[9 + k] * u + cubic[6 + k]) * u + cubic[3 + k]) * u + cubic[k];
    }
  }

  /**
   * Squared distance from a stroke point to the span's checked curve polyline, or any value ≤ the reverse
   * tolerance² when it is within it (all the caller asks): the segment at its own parameter first, then
   * its two neighbours (almost always enough), the whole span only when those are beyond.
   */
  private pointToDense2(x: number, y: number, z: number, u: number): number {
    const d = this.dense;
    const bound = this.reverseTol2;
    const around = Math.min(CHECK_STEPS - 1, Math.floor(u * CHECK_STEPS));
    let best = segmentDistance2(x, y, z, d, around * 3, d, around * 3 + 3);
    if (best <= bound) return best;
    if (around > 0) best = Math.min(best, segmentDistance2(x, y, z, d, around * 3 - 3, d, around * 3));
    if (best <= bound) return best;
    if (around < CHECK_STEPS - 1)
      best = Math.min(best, segmentDistance2(x, y, z, d, around * 3 + 3, d, around * 3 + 6));
    if (best <= bound) return best;
    for (let j = 0; j < CHECK_STEPS; j++) best = Math.min(best, segmentDistance2(x, y, z, d, j * 3, d, j * 3 + 3));
    return best;
  }

  /**
   * Squared distance from checked curve point j to the span's stroke polyline, or any value ≤ tolerance²
   * when it is within it (all the caller asks): the stroke near its place first, the whole span only when
   * that is beyond.
   */
  private denseToStroke2(j: number, first: number, end: number): number {
    const p = this.stroke.points;
    const { n, tol2 } = this;
    const x = this.dense[j * 3];
    const y = this.dense[j * 3 + 1];
    const z = this.dense[j * 3 + 2];
    const reach = Math.max(2, Math.ceil((end - first) / CHECK_STEPS));
    const at = first + Math.round(((end - first) * j) / CHECK_STEPS);
    const lastSegment = this.closed ? end : Math.min(end, n - 1);
    const near = strokeSegments2(x, y, z, p, n, Math.max(first, at - reach), Math.min(lastSegment, at + reach), tol2);
    return near <= tol2 ? near : strokeSegments2(x, y, z, p, n, first, lastSegment, tol2);
  }
}

/** Numbers per span start in Fitter.moments: Σ uᵏ for k = 0..6, then Σ uᵈ·p for d = 0..3 (xyz). */
const MOMENTS = 19;

/** Numbers per span in Fitter.knot: h0, h1, h2, 1/h0, 1/h1, 1/h2, 1/(h0 + h1), 1/(h1 + h2). */
const KNOT = 8;

/** Solves the m × m system in place by Gaussian elimination with partial pivoting, 3 right-hand sides (stride 3). */
function solveDense(a: Float64Array, b: Float64Array, m: number): boolean {
  for (let col = 0; col < m; col++) {
    let pivot = col;
    for (let r = col + 1; r < m; r++) if (Math.abs(a[r * m + col]) > Math.abs(a[pivot * m + col])) pivot = r;
    if (Math.abs(a[pivot * m + col]) < 1e-300) return false;
    if (pivot !== col) {
      for (let c = 0; c < m; c++) [a[col * m + c], a[pivot * m + c]] = [a[pivot * m + c], a[col * m + c]];
      for (let c = 0; c < 3; c++) [b[col * 3 + c], b[pivot * 3 + c]] = [b[pivot * 3 + c], b[col * 3 + c]];
    }
    for (let r = col + 1; r < m; r++) {
      const f = a[r * m + col] / a[col * m + col];
      if (f === 0) continue;
      for (let c = col; c < m; c++) a[r * m + c] -= f * a[col * m + c];
      for (let c = 0; c < 3; c++) b[r * 3 + c] -= f * b[col * 3 + c];
    }
  }
  for (let r = m - 1; r >= 0; r--) {
    for (let c = 0; c < 3; c++) {
      let v = b[r * 3 + c];
      for (let k = r + 1; k < m; k++) v -= a[r * m + k] * b[k * 3 + c];
      b[r * 3 + c] = v / a[r * m + r];
    }
  }
  return true;
}

/**
 * The smallest squared distance from (x, y, z) to stroke segments from..to−1 (indices wrap), or the first
 * one found ≤ `enough`: the caller only asks whether it exceeds that.
 */
function strokeSegments2(
  x: number,
  y: number,
  z: number,
  p: Float64Array,
  n: number,
  from: number,
  to: number,
  enough: number,
): number {
  let best = Infinity;
  let a = (from % n) * 3;
  for (let i = from; i < to; i++) {
    const b = a + 3 < 3 * n ? a + 3 : 0; // indices wrap around a closed loop
    const d = pointSegmentDistanceSq(x, y, z, p[a], p[a + 1], p[a + 2], p[b], p[b + 1], p[b + 2]);
    if (d < best) {
      best = d;
      if (best <= enough) break;
    }
    a = b;
  }
  return best;
}

/** Squared distance from (x, y, z) to the segment a–b, a and b read at offsets of their arrays. */
function segmentDistance2(
  x: number,
  y: number,
  z: number,
  pa: Float64Array,
  a: number,
  pb: Float64Array,
  b: number,
): number {
  return pointSegmentDistanceSq(x, y, z, pa[a], pa[a + 1], pa[a + 2], pb[b], pb[b + 1], pb[b + 2]);
}

/** Where the entry (row a, column b) lives in row a's band: offset b − a in −3..3 (cyclic for closed curves). */
export function bandSlot(a: number, b: number, count: number): number {
  let d = b - a;
  if (d > 3) d -= count;
  else if (d < -3) d += count;
  return d + 3;
}

function bandMultiply(
  matrix: Float64Array,
  count: number,
  x: Float64Array,
  xo: number,
  out: Float64Array,
  oo: number,
): void {
  for (let a = 0; a < count; a++) {
    let sum = 0;
    for (let d = -3; d <= 3; d++) {
      const m = matrix[a * BAND + d + 3];
      if (m !== 0) sum += m * x[xo + ((((a + d) % count) + count) % count)];
    }
    out[oo + a] = sum;
  }
}

/**
 * Solves M x = rhs (3 right-hand sides, stride 3) into `solution` for the symmetric positive definite band
 * matrix M of {@link bandSlot} (cyclic when the rows wrap), by Cholesky in the envelope of M's lower
 * triangle: row i is stored from its first non-zero column, and the factor fills in nothing outside that.
 * Banded rows hold 4 numbers; a closed loop's last 3 rows reach back to column 0. O(count). Returns false
 * (solution untouched) when a pivot is not positive.
 */
export function solveEnvelope(matrix: Float64Array, count: number, rhs: Float64Array, solution: Float64Array): boolean {
  const first = new Int32Array(count);
  const rowStart = new Int32Array(count + 1);
  for (let i = 0; i < count; i++) {
    let lo = i;
    for (let d = -3; d <= 3; d++) {
      const j = (((i + d) % count) + count) % count;
      if (j < lo && matrix[i * BAND + d + 3] !== 0) lo = j;
    }
    first[i] = lo;
    rowStart[i + 1] = rowStart[i] + i - lo + 1;
  }
  // The lower triangle, row by row; offsets that alias one column (tiny loops) add up.
  const l = new Float64Array(rowStart[count]);
  for (let i = 0; i < count; i++) {
    for (let d = -3; d <= 3; d++) {
      const j = (((i + d) % count) + count) % count;
      if (j <= i) l[rowStart[i] + j - first[i]] += matrix[i * BAND + d + 3];
    }
  }
  for (let i = 0; i < count; i++) {
    const ri = rowStart[i] - first[i];
    for (let j = first[i]; j <= i; j++) {
      const rj = rowStart[j] - first[j];
      let sum = l[ri + j];
      for (let k = Math.max(first[i], first[j]); k < j; k++) sum -= l[ri + k] * l[rj + k];
      if (j < i) {
        l[ri + j] = sum / l[rj + j];
      } else {
        if (!(sum > 0)) return false;
        l[ri + i] = Math.sqrt(sum);
      }
    }
  }
  // L y = rhs, then Lᵀ x = y (columns of Lᵀ are L's rows), three right-hand sides at once.
  const y = rhs.slice(0, count * 3);
  for (let i = 0; i < count; i++) {
    const ri = rowStart[i] - first[i];
    let y0 = y[i * 3];
    let y1 = y[i * 3 + 1];
    let y2 = y[i * 3 + 2];
    for (let k = first[i]; k < i; k++) {
      y0 -= l[ri + k] * y[k * 3];
      y1 -= l[ri + k] * y[k * 3 + 1];
      y2 -= l[ri + k] * y[k * 3 + 2];
    }
    y[i * 3] = y0 / l[ri + i];
    y[i * 3 + 1] = y1 / l[ri + i];
    y[i * 3 + 2] = y2 / l[ri + i];
  }
  for (let i = count - 1; i >= 0; i--) {
    const ri = rowStart[i] - first[i];
    const x0 = y[i * 3] / l[ri + i];
    const x1 = y[i * 3 + 1] / l[ri + i];
    const x2 = y[i * 3 + 2] / l[ri + i];
    y[i * 3] = x0;
    y[i * 3 + 1] = x1;
    y[i * 3 + 2] = x2;
    for (let k = first[i]; k < i; k++) {
      y[k * 3] -= l[ri + k] * x0;
      y[k * 3 + 1] -= l[ri + k] * x1;
      y[k * 3 + 2] -= l[ri + k] * x2;
    }
  }
  solution.set(y);
  return true;
}

/**
 * Solves M x = rhs[:, c] into column c of `solution` (stride 3), warm-started from it: Jacobi-preconditioned
 * conjugate gradients. `scratch` holds 6 × count numbers.
 */
function conjugateGradient(
  matrix: Float64Array,
  count: number,
  rhs: Float64Array,
  c: number,
  solution: Float64Array,
  scratch: Float64Array,
): void {
  const X = 0;
  const R = count;
  const Z = 2 * count;
  const P = 3 * count;
  const Q = 4 * count;
  const s = scratch;
  for (let k = 0; k < count; k++) s[X + k] = solution[k * 3 + c];
  bandMultiply(matrix, count, s, X, s, Q);
  let bNorm = 0;
  let rz = 0;
  let rr = 0;
  for (let k = 0; k < count; k++) {
    const b = rhs[k * 3 + c];
    s[R + k] = b - s[Q + k];
    s[Z + k] = s[R + k] / matrix[k * BAND + 3];
    s[P + k] = s[Z + k];
    bNorm += b * b;
    rz += s[R + k] * s[Z + k];
    rr += s[R + k] * s[R + k];
  }
  // Converged when the residual is a rounding error of the right-hand side.
  const stop = 1e-26 * bNorm;
  for (let iter = 0; iter < 2 * count + 20 && rr > stop; iter++) {
    bandMultiply(matrix, count, s, P, s, Q);
    let pq = 0;
    for (let k = 0; k < count; k++) pq += s[P + k] * s[Q + k];
    const step = rz / pq;
    let rzNext = 0;
    rr = 0;
    for (let k = 0; k < count; k++) {
      s[X + k] += step * s[P + k];
      s[R + k] -= step * s[Q + k];
      s[Z + k] = s[R + k] / matrix[k * BAND + 3];
      rzNext += s[R + k] * s[Z + k];
      rr += s[R + k] * s[R + k];
    }
    const beta = rzNext / rz;
    rz = rzNext;
    for (let k = 0; k < count; k++) s[P + k] = s[Z + k] + beta * s[P + k];
  }
  for (let k = 0; k < count; k++) solution[k * 3 + c] = s[X + k];
}
