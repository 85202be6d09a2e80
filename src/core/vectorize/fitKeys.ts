/**
 * Stage (c), second half: place the key points so that the Catmull-Rom curve through them fits the stroke.
 *
 * Picking keys among the recorded samples (as RDP does) puts each key wherever the hand trembled at that
 * instant. Instead, with the keys' places along the stroke fixed, the curve is linear in the key positions,
 * so we solve for the keys that minimise the squared distance between the curve and all the samples (a
 * banded least-squares system, solved by conjugate gradients): each key lands on the local average of the
 * stroke, which removes tremor without shifting the path. An open stroke's end keys stay pinned to its ends.
 * Then every span whose curve strays farther than the tolerance from the stroke (or leaves a stroke point
 * farther than that from the curve) is split and the fit repeats, so the result is error-bounded.
 * Units: model units.
 */
import { pointSegmentDistanceSq } from '../metrics/polylineDistance';
import { catmullRomAlpha, knotSteps, spanCount, spanWeightsFromSteps } from './catmullRom';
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
  /**
   * Parameter correction (Hoschek 1988): after each fit, give each stroke point the parameter of its nearest
   * curve point instead of its arc-length fraction and fit again. Twice the solves; on the corpus it changes
   * the mean deviation by ~2% and the key count not at all, so it is off by default. @default false
   */
  correctParameters?: boolean;
  /** Passes of the merge step at most. @default 3 */
  mergePasses?: number;
}

/** Points per span at which the curve is checked against the stroke. */
const CHECK_STEPS = 8;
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
const BAND = 7;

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
    if (options.correctParameters ?? false) {
      fitter.correctParameters(keyIdx, positions);
      positions = fitter.solve(keyIdx, positions, false);
    }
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
  // Splitting overshoots: some keys only helped a neighbour's span. Drop each key whose removal keeps the
  // refitted curve within tolerance (in stroke order, until a pass removes none; open ends stay).
  // Keys worth trying: every key in the first pass; later, only keys near one that was removed.
  let worthTrying = keyIdx.map(() => true);
  for (let pass = 0; converged && pass < (options.mergePasses ?? 3); pass++) {
    const minKeys = closed ? 3 : 2;
    const next = keyIdx.map(() => false);
    let removed = 0;
    for (let k = closed ? 0 : 1; k < keyIdx.length - (closed ? 0 : 1) && keyIdx.length > minKeys; ) {
      if (!worthTrying[k]) {
        k++;
        continue;
      }
      const strokeIndex = keyIdx[k];
      keyIdx.splice(k, 1);
      const fewerPositions = new Float64Array(keyIdx.length * 3);
      fewerPositions.set(positions.subarray(0, k * 3));
      fewerPositions.set(positions.subarray((k + 1) * 3), k * 3);
      // Only the removed key's two neighbours move: refit them alone and check the spans they shape (moving
      // more keys costs more and, measured on the corpus, removes fewer keys).
      const local = !closed || keyIdx.length >= LOCAL_MIN_KEYS;
      const refitted = local
        ? fitter.solveWindow(keyIdx, fewerPositions, k - 1, k)
        : fitter.solve(keyIdx, fewerPositions);
      const ok = local
        ? fitter.spansToSplit(keyIdx, refitted, k - 3, k + 1).length === 0
        : fitter.spansToSplit(keyIdx, refitted).length === 0;
      if (ok) {
        positions = refitted;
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
  return { positions, strokeIndex: Int32Array.from(keyIdx), rounds: round };
}

function pick(points: Float64Array, idx: number[]): Float64Array {
  const out = new Float64Array(idx.length * 3);
  idx.forEach((i, k) => {
    for (let c = 0; c < 3; c++) out[k * 3 + c] = points[i * 3 + c];
  });
  return out;
}

/** One stroke's fitting state: scratch arrays reused across rounds. */
class Fitter {
  private readonly n: number;
  private readonly tol2: number;
  private readonly reverseTol2: number;
  /** Per stroke point: its span and local parameter in the current round. */
  private readonly span: Int32Array;
  private readonly param: Float64Array;
  private steps = new Float64Array(0);
  private localOf = new Int32Array(0);
  private readonly keys4 = new Int32Array(4);
  private readonly w4 = new Float64Array(4);
  private readonly dense = new Float64Array((CHECK_STEPS + 1) * 3);

  constructor(
    private readonly stroke: JoinedStroke,
    private readonly alpha: number,
    tolerance: number,
  ) {
    this.n = stroke.points.length / 3;
    this.tol2 = tolerance * tolerance;
    this.reverseTol2 = (REVERSE_FACTOR * tolerance) ** 2;
    this.span = new Int32Array(this.n + 1);
    this.param = new Float64Array(this.n + 1);
  }

  /** Arc length at polyline index i, where i ≥ n wraps around a closed loop. */
  private arcAt(i: number): number {
    return i < this.n ? this.stroke.arcLength[i] : this.stroke.arcLength[i - this.n] + this.stroke.length;
  }

  /** The stroke points of span s: polyline indices [first, end); end may exceed n in a closed loop's last span. */
  private range(keyIdx: number[], s: number): [number, number] {
    return [keyIdx[s], s + 1 < keyIdx.length ? keyIdx[s + 1] : keyIdx[0] + this.n];
  }

  /**
   * Assigns the stroke points of spans sFrom..sTo (all by default; cyclic for closed strokes) to their span,
   * at their arc-length fraction within it, and computes every span's knot step.
   */
  private assign(keyIdx: number[], positions: Float64Array, sFrom = 0, sTo = Infinity): void {
    const { closed } = this.stroke;
    const count = keyIdx.length;
    const spans = spanCount(count, closed);
    if (this.steps.length < spans) this.steps = new Float64Array(spans * 2);
    knotSteps(positions, 3, count, closed, this.alpha, this.steps);
    for (const s of spanRange(sFrom, sTo, spans, closed)) {
      const [first, end] = this.range(keyIdx, s);
      const a0 = this.arcAt(first);
      const length = this.arcAt(end) - a0;
      for (let i = first; i < end; i++) {
        const j = i % this.n;
        this.span[j] = s;
        this.param[j] = length > 0 ? (this.arcAt(i) - a0) / length : 0;
      }
    }
    if (!closed) {
      this.span[this.n - 1] = spans - 1;
      this.param[this.n - 1] = 1;
    }
  }

  /**
   * Least-squares positions of keys lo..hi alone (indices may run past the ends of a closed loop; clamped
   * for open strokes), the other keys held where they are. O(the window's stroke points), for the merge pass.
   */
  solveWindow(keyIdx: number[], current: Float64Array, lo: number, hi: number): Float64Array {
    const { points, closed } = this.stroke;
    const { keys4, w4 } = this;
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
    this.assign(keyIdx, current, lo - 2, hi + 1);
    const matrix = new Float64Array(m * m);
    const rhs = new Float64Array(m * 3);
    const addPoint = (j: number) => {
      spanWeightsFromSteps(this.steps, count, closed, this.span[j], this.param[j], keys4, w4);
      // The target minus the held keys' share of the curve.
      let tx = points[j * 3];
      let ty = points[j * 3 + 1];
      let tz = points[j * 3 + 2];
      for (let a = 0; a < 4; a++) {
        const w = w4[a];
        const k = keys4[a];
        if (w === 0 || localOf[k] >= 0) continue;
        tx -= w * current[k * 3];
        ty -= w * current[k * 3 + 1];
        tz -= w * current[k * 3 + 2];
      }
      for (let a = 0; a < 4; a++) {
        const la = localOf[keys4[a]];
        const wa = w4[a];
        if (wa === 0 || la < 0) continue;
        rhs[la * 3] += wa * tx;
        rhs[la * 3 + 1] += wa * ty;
        rhs[la * 3 + 2] += wa * tz;
        for (let b = 0; b < 4; b++) {
          const lb = localOf[keys4[b]];
          if (w4[b] !== 0 && lb >= 0) matrix[la * m + lb] += wa * w4[b];
        }
      }
    };
    for (const s of spanRange(lo - 2, hi + 1, spans, closed)) {
      const [first, end] = this.range(keyIdx, s);
      for (let i = first; i < end; i++) addPoint(i % this.n);
    }
    if (!closed && hi === count - 1) addPoint(this.n - 1);
    const lambda = 1e-6 * (this.n / count);
    for (let a = 0; a < m; a++) {
      matrix[a * m + a] += lambda;
      for (let c = 0; c < 3; c++) rhs[a * 3 + c] += lambda * current[((((lo + a) % count) + count) % count) * 3 + c];
    }
    if (!closed) {
      const pin = 1e6 * this.n;
      if (lo === 0) {
        matrix[0] += pin;
        for (let c = 0; c < 3; c++) rhs[c] += pin * points[c];
      }
      if (hi === count - 1) {
        matrix[(m - 1) * m + m - 1] += pin;
        for (let c = 0; c < 3; c++) rhs[(m - 1) * 3 + c] += pin * points[(this.n - 1) * 3 + c];
      }
    }
    const out = current.slice();
    if (!solveDense(matrix, rhs, m)) return out;
    for (let a = 0; a < m; a++) {
      const k = (((lo + a) % count) + count) % count;
      for (let c = 0; c < 3; c++) out[k * 3 + c] = rhs[a * 3 + c];
    }
    return out;
  }

  /**
   * Least-squares key positions for the knots of `current`, with the stroke points assigned to spans by
   * arc length, or (`reassign` false) keeping the parameters of {@link correctParameters}.
   */
  solve(keyIdx: number[], current: Float64Array, reassign = true): Float64Array {
    const { points, closed } = this.stroke;
    const { n, keys4, w4 } = this;
    const count = keyIdx.length;
    if (reassign) this.assign(keyIdx, current);
    else knotSteps(current, 3, count, closed, this.alpha, this.steps);
    const matrix = new Float64Array(count * BAND);
    const rhs = new Float64Array(count * 3);
    for (let j = 0; j < n; j++) {
      spanWeightsFromSteps(this.steps, count, closed, this.span[j], this.param[j], keys4, w4);
      const px = points[j * 3];
      const py = points[j * 3 + 1];
      const pz = points[j * 3 + 2];
      for (let a = 0; a < 4; a++) {
        const wa = w4[a];
        if (wa === 0) continue;
        const ka = keys4[a];
        rhs[ka * 3] += wa * px;
        rhs[ka * 3 + 1] += wa * py;
        rhs[ka * 3 + 2] += wa * pz;
        for (let b = 0; b < 4; b++) if (w4[b] !== 0) matrix[ka * BAND + bandSlot(ka, keys4[b], count)] += wa * w4[b];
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
    const scratch = new Float64Array(count * 6);
    for (let c = 0; c < 3; c++) conjugateGradient(matrix, count, rhs, c, out, scratch);
    return out;
  }

  /** Moves every stroke point's parameter to that of its nearest point on its span's curve. */
  correctParameters(keyIdx: number[], positions: Float64Array): void {
    const { points, closed } = this.stroke;
    const { n, dense } = this;
    const count = keyIdx.length;
    const spans = spanCount(count, closed);
    knotSteps(positions, 3, count, closed, this.alpha, this.steps);
    for (let s = 0; s < spans; s++) {
      const [first, end] = this.range(keyIdx, s);
      for (let j = 0; j <= CHECK_STEPS; j++) this.evaluate(positions, count, s, j / CHECK_STEPS, j);
      // Keys keep their parameters (0 at the span's first point); the rest move along the curve.
      for (let i = first + 1; i < end; i++) {
        const p = (i % n) * 3;
        let best = Infinity;
        let bestU = this.param[i % n];
        for (let j = 0; j < CHECK_STEPS; j++) {
          const t = segmentParameter(points[p], points[p + 1], points[p + 2], dense, j * 3);
          const d = segmentDistance2(points[p], points[p + 1], points[p + 2], dense, j * 3, dense, j * 3 + 3);
          if (d < best) {
            best = d;
            bestU = (j + t) / CHECK_STEPS;
          }
        }
        this.param[i % n] = bestU;
      }
    }
  }

  /** Spans (ascending) whose curve strays beyond the tolerance, each with the stroke index to put a new key at. */
  spansToSplit(keyIdx: number[], positions: Float64Array, sFrom = 0, sTo = Infinity): { span: number; at: number }[] {
    const { points, closed } = this.stroke;
    const { n, tol2 } = this;
    const count = keyIdx.length;
    const spans = spanCount(count, closed);
    knotSteps(positions, 3, count, closed, this.alpha, this.steps);
    if (sFrom !== 0 || sTo !== Infinity) this.assign(keyIdx, positions, sFrom, sTo);
    const out: { span: number; at: number }[] = [];
    for (const s of spanRange(sFrom, sTo, spans, closed)) {
      const [first, end] = this.range(keyIdx, s);
      if (end - first < 2) continue; // no stroke point between the keys to put a new key at
      for (let j = 0; j <= CHECK_STEPS; j++) this.evaluate(positions, count, s, j / CHECK_STEPS, j);
      // Curve → stroke: every checked curve point near the stroke (overshoot between keys, the paper's deviation).
      let worst = -1;
      for (let j = 0; j <= CHECK_STEPS; j++) {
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
          const j = i % n;
          const d = this.pointToDense2(points[j * 3], points[j * 3 + 1], points[j * 3 + 2], this.param[j]);
          if (d > worstD) {
            worstD = d;
            worst = i;
          }
        }
      }
      if (worst < 0) continue;
      // Split at the worst point when it lies mid-span; near a key, the fitted key itself is off (the span is
      // too long for its shape), and a new key next to it would only make a cluster: halve the span instead.
      const quarter = (end - first) / 4;
      const at = worst > first + quarter && worst < end - quarter ? worst : Math.round((first + end) / 2);
      out.push({ span: s, at: Math.min(Math.max(at, first + 1), end - 1) % n });
    }
    return out;
  }

  private evaluate(keys: Float64Array, count: number, s: number, u: number, slot: number): void {
    const { keys4, w4 } = this;
    spanWeightsFromSteps(this.steps, count, this.stroke.closed, s, u, keys4, w4);
    let x = 0;
    let y = 0;
    let z = 0;
    for (let m = 0; m < 4; m++) {
      const b = keys4[m] * 3;
      x += w4[m] * keys[b];
      y += w4[m] * keys[b + 1];
      z += w4[m] * keys[b + 2];
    }
    this.dense[slot * 3] = x;
    this.dense[slot * 3 + 1] = y;
    this.dense[slot * 3 + 2] = z;
  }

  /**
   * Squared distance from a stroke point to the span's checked curve polyline: first the segments around its
   * own parameter (almost always enough), the whole span only when those are beyond tolerance.
   */
  private pointToDense2(x: number, y: number, z: number, u: number): number {
    const d = this.dense;
    const around = Math.min(CHECK_STEPS - 1, Math.floor(u * CHECK_STEPS));
    let best = Infinity;
    for (let j = Math.max(0, around - 1); j <= Math.min(CHECK_STEPS - 1, around + 1); j++)
      best = Math.min(best, segmentDistance2(x, y, z, d, j * 3, d, j * 3 + 3));
    if (best <= this.reverseTol2) return best;
    for (let j = 0; j < CHECK_STEPS; j++) best = Math.min(best, segmentDistance2(x, y, z, d, j * 3, d, j * 3 + 3));
    return best;
  }

  /** Squared distance from checked curve point j to the span's stroke polyline (near its place first). */
  private denseToStroke2(j: number, first: number, end: number): number {
    const p = this.stroke.points;
    const n = this.n;
    const x = this.dense[j * 3];
    const y = this.dense[j * 3 + 1];
    const z = this.dense[j * 3 + 2];
    const segments = (from: number, to: number, best: number) => strokeSegments2(x, y, z, p, n, from, to, best);
    const reach = Math.max(2, Math.ceil((end - first) / CHECK_STEPS));
    const at = first + Math.round(((end - first) * j) / CHECK_STEPS);
    const lastSegment = this.stroke.closed ? end : Math.min(end, n - 1);
    const best = segments(Math.max(first, at - reach), Math.min(lastSegment, at + reach), Infinity);
    return best <= this.tol2 ? best : segments(first, lastSegment, best);
  }
}

/** Spans from..to (inclusive): wrapped around a closed loop (each once), clamped for an open stroke. */
function spanRange(from: number, to: number, spans: number, closed: boolean): number[] {
  if (to - from + 1 >= spans || !Number.isFinite(to)) return Array.from({ length: spans }, (_, s) => s);
  const out: number[] = [];
  for (let s = from; s <= to; s++) {
    if (closed) out.push(((s % spans) + spans) % spans);
    else if (s >= 0 && s < spans) out.push(s);
  }
  return out;
}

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

/** The smallest squared distance (below `best`) from (x, y, z) to stroke segments from..to−1 (indices wrap). */
function strokeSegments2(
  x: number,
  y: number,
  z: number,
  p: Float64Array,
  n: number,
  from: number,
  to: number,
  best: number,
): number {
  for (let i = from; i < to; i++) {
    const d = segmentDistance2(x, y, z, p, (i % n) * 3, p, ((i + 1) % n) * 3);
    if (d < best) best = d;
  }
  return best;
}

/** The parameter t ∈ [0, 1] of the point of segment d[a..a+2]–d[a+3..a+5] nearest to (x, y, z). */
function segmentParameter(x: number, y: number, z: number, d: Float64Array, a: number): number {
  const ex = d[a + 3] - d[a];
  const ey = d[a + 4] - d[a + 1];
  const ez = d[a + 5] - d[a + 2];
  const len2 = ex * ex + ey * ey + ez * ez;
  const t = len2 > 0 ? ((x - d[a]) * ex + (y - d[a + 1]) * ey + (z - d[a + 2]) * ez) / len2 : 0;
  return t < 0 ? 0 : t > 1 ? 1 : t;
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
function bandSlot(a: number, b: number, count: number): number {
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
