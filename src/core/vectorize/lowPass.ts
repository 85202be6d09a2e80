/**
 * A low-pass of a polyline along its arc length, to choose key candidates on the hand's intended path
 * rather than on tremor peaks (8–12 Hz tremor leaves wiggles of a few mm to cm at drawing speeds). Only key
 * *selection* sees the filtered copy; key positions are fitted to the recorded samples.
 *
 * Two passes of a moving average over an arc-length window (a triangular kernel, close to a Gaussian of the
 * same width), each O(n) with prefix sums, so slow strokes with thousands of samples per window cost no
 * more than fast ones. Samples are weighted by the arc length they stand for, so pauses (many samples in
 * one place) do not pull the average.
 *
 * @param sigma the kernel's standard deviation, model units (arc length).
 */
export function lowPass(
  points: Float64Array,
  arcLength: Float64Array,
  loopLength: number,
  closed: boolean,
  sigma: number,
): Float64Array {
  const n = points.length / 3;
  if (n < 3 || !(sigma > 0)) return points.slice();
  // A box of half-width h has variance h²/3; two passes add up: h = σ·√(3/2).
  const half = sigma * Math.sqrt(1.5);
  // Unrolled over three laps for closed loops, so windows wrap around without special cases.
  const laps = closed ? 3 : 1;
  const m = n * laps;
  // The arc length of every unrolled point (lap −1, 0, +1 for closed loops).
  const at = new Float64Array(m);
  for (let lap = 0; lap < laps; lap++) {
    const offset = closed ? (lap - 1) * loopLength : 0;
    for (let i = 0; i < n; i++) at[lap * n + i] = arcLength[i] + offset;
  }
  // Weight of point i: half the lengths of its two segments.
  const weight = new Float64Array(m);
  for (let i = 0; i < m; i++) {
    const prev = i > 0 ? at[i] - at[i - 1] : 0;
    const next = i + 1 < m ? at[i + 1] - at[i] : 0;
    weight[i] = 0.5 * (prev + next) + 1e-300;
  }
  return boxPass(boxPass(points, at, weight, closed, half), at, weight, closed, half);
}

/**
 * One moving average with window [s − half, s + half] around each point's arc length s; `at` and `weight`
 * are the unrolled points' arc lengths and weights.
 */
function boxPass(
  points: Float64Array,
  at: Float64Array,
  weight: Float64Array,
  closed: boolean,
  half: number,
): Float64Array {
  const n = points.length / 3;
  const m = at.length;
  const sums = new Float64Array((m + 1) * 4);
  for (let i = 0; i < m; i++) {
    const j = (i % n) * 3;
    const w = weight[i];
    sums[(i + 1) * 4] = sums[i * 4] + w * points[j];
    sums[(i + 1) * 4 + 1] = sums[i * 4 + 1] + w * points[j + 1];
    sums[(i + 1) * 4 + 2] = sums[i * 4 + 2] + w * points[j + 2];
    sums[(i + 1) * 4 + 3] = sums[i * 4 + 3] + w;
  }
  const out = new Float64Array(n * 3);
  const first = closed ? n : 0;
  let lo = 0;
  let hi = 0;
  for (let i = first; i < first + n; i++) {
    const s = at[i];
    while (lo < m && at[lo] < s - half) lo++;
    if (hi < i) hi = i;
    while (hi + 1 < m && at[hi + 1] <= s + half) hi++;
    const o = (i - first) * 3;
    const total = sums[(hi + 1) * 4 + 3] - sums[lo * 4 + 3];
    for (let c = 0; c < 3; c++) out[o + c] = (sums[(hi + 1) * 4 + c] - sums[lo * 4 + c]) / total;
  }
  return out;
}
