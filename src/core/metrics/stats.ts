/** Summary statistics of a sample, for the metrics. Population standard deviation (divide by n). */
export interface SampleStats {
  count: number;
  mean: number;
  max: number;
  std: number;
}

/** Mean, max and population standard deviation of `values`; all 0 for an empty sample. */
export function sampleStats(values: ArrayLike<number>): SampleStats {
  const n = values.length;
  if (n === 0) return { count: 0, mean: 0, max: 0, std: 0 };
  let sum = 0;
  let max = Number.NEGATIVE_INFINITY;
  for (let i = 0; i < n; i++) {
    sum += values[i];
    if (values[i] > max) max = values[i];
  }
  const mean = sum / n;
  // Two passes: the one-pass Σx² − n·mean² cancels badly for tiny deviations of big coordinates.
  let sq = 0;
  for (let i = 0; i < n; i++) sq += (values[i] - mean) ** 2;
  return { count: n, mean, max, std: Math.sqrt(sq / n) };
}

/** Arithmetic mean of the finite entries (NaN when there are none). */
export function meanOf(values: readonly number[]): number {
  let sum = 0;
  let n = 0;
  for (const v of values) {
    if (Number.isFinite(v)) {
      sum += v;
      n++;
    }
  }
  return n > 0 ? sum / n : Number.NaN;
}

/** Largest finite entry (NaN when there are none). */
export function maxOf(values: readonly number[]): number {
  let max = Number.NaN;
  for (const v of values) if (Number.isFinite(v) && !(v <= max)) max = v;
  return max;
}
