/**
 * A Gaussian low-pass of a polyline along its arc length, to choose key candidates on the hand's intended
 * path rather than on tremor peaks (8–12 Hz tremor leaves wiggles of a few mm to cm at drawing speeds).
 * Only key *selection* sees the filtered copy; key positions are fitted to the recorded samples.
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
  const out = new Float64Array(points.length);
  if (n < 3 || !(sigma > 0)) {
    out.set(points);
    return out;
  }
  const reach = 3 * sigma;
  const inv = 1 / (2 * sigma * sigma);
  for (let i = 0; i < n; i++) {
    let x = 0;
    let y = 0;
    let z = 0;
    let total = 0;
    const add = (j: number, distance: number) => {
      const w = Math.exp(-distance * distance * inv);
      x += w * points[j * 3];
      y += w * points[j * 3 + 1];
      z += w * points[j * 3 + 2];
      total += w;
    };
    add(i, 0);
    // Walk both ways until the kernel's reach; closed loops wrap around (at most once).
    for (let step = 1; step < n; step++) {
      const j = i + step;
      if (j >= n && !closed) break;
      const d = j < n ? arcLength[j] - arcLength[i] : arcLength[j - n] + loopLength - arcLength[i];
      if (d > reach) break;
      add(j % n, d);
    }
    for (let step = 1; step < n; step++) {
      const j = i - step;
      if (j < 0 && !closed) break;
      const d = j >= 0 ? arcLength[i] - arcLength[j] : arcLength[i] + loopLength - arcLength[j + n];
      if (d > reach) break;
      add((j + n) % n, d);
    }
    out[i * 3] = x / total;
    out[i * 3 + 1] = y / total;
    out[i * 3 + 2] = z / total;
  }
  return out;
}
