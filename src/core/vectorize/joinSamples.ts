/**
 * Stage (a): join the recorded samples into one polyline of segments. Drops repeated points (a pen at rest
 * records the same point every frame), keeps for every kept point the index of the sample it came from (for
 * its ray direction), computes the arc length, and decides whether the stroke outlines an area (ends where
 * it started), in which case the polyline is closed. Units: model units throughout.
 */
export interface JoinedStroke {
  /** Kept points, xyz stride 3. A closed stroke does not repeat its first point at the end. */
  points: Float64Array;
  /** For each kept point, the index of its sample in the input. */
  sourceIndex: Int32Array;
  /** Arc length at each kept point from the first, model units; for closed strokes `length` includes the closing segment. */
  arcLength: Float64Array;
  length: number;
  closed: boolean;
}

/**
 * @param points xyz stride 3, model units.
 * @param minSpacing points closer than this to the previous kept point are dropped (model units).
 * @param binLength consecutive samples whose guide points lie within this distance of the first one's are
 *   joined into their average (model units; 0 keeps every sample). A slow hand records many samples per millimetre: joining
 *   them keeps the work proportional to the stroke's length, not its duration, and averages out sensor
 *   noise. The first and the last sample are always kept as they are: where the pen went down and up.
 * @param closeDistance ends closer than this close the stroke, if it is at least 4× as long (model units).
 * @param guide per sample, where binning measures it (xyz, like `points`): a low-passed copy of the stroke,
 *   so bins follow the hand's path, not its tremor; the samples themselves by default.
 */
export function joinSamples(
  points: Float64Array,
  minSpacing: number,
  closeDistance: number,
  binLength = 0,
  guide: Float64Array | null = null,
): JoinedStroke {
  const n = points.length / 3;
  const kept = new Float64Array(points.length);
  const sourceIndex = new Int32Array(n);
  let count = 0;
  const minSpacing2 = minSpacing * minSpacing;
  const bin2 = binLength * binLength;
  const emit = (x: number, y: number, z: number, source: number, isLast: boolean) => {
    if (count > 0) {
      const b = (count - 1) * 3;
      const dx = x - kept[b];
      const dy = y - kept[b + 1];
      const dz = z - kept[b + 2];
      // The last sample always stays (it is where the user lifted the pen); it replaces a too-close predecessor.
      if (dx * dx + dy * dy + dz * dz < minSpacing2) {
        if (isLast && count > 1) count--;
        else return;
      }
    }
    kept[count * 3] = x;
    kept[count * 3 + 1] = y;
    kept[count * 3 + 2] = z;
    sourceIndex[count] = source;
    count++;
  };
  let binFirst = -1;
  let binSize = 0;
  let sx = 0;
  let sy = 0;
  let sz = 0;
  const flush = () => {
    if (binSize > 0) emit(sx / binSize, sy / binSize, sz / binSize, binFirst + (binSize >> 1), false);
    binSize = 0;
  };
  for (let i = 0; i < n; i++) {
    const x = points[i * 3];
    const y = points[i * 3 + 1];
    const z = points[i * 3 + 2];
    if (i === 0 || i === n - 1) {
      flush();
      emit(x, y, z, i, i === n - 1);
      continue;
    }
    if (binSize > 0) {
      // Measured on the guide (the tremor-free path) when given: tremor and noise then do not end bins early.
      const g = guide ?? points;
      const dx = g[i * 3] - g[binFirst * 3];
      const dy = g[i * 3 + 1] - g[binFirst * 3 + 1];
      const dz = g[i * 3 + 2] - g[binFirst * 3 + 2];
      if (dx * dx + dy * dy + dz * dz >= bin2) flush();
    }
    if (binSize === 0) {
      binFirst = i;
      sx = 0;
      sy = 0;
      sz = 0;
    }
    sx += x;
    sy += y;
    sz += z;
    binSize++;
  }
  let arc = arcLengths(kept, count, false);
  let length = arc[count - 1] ?? 0;
  let closed = false;
  if (count >= 4) {
    const gap = distance(kept, 0, count - 1);
    if (gap <= closeDistance && length >= 4 * closeDistance) {
      closed = true;
      // The last point sits on top of the first when the user came back exactly: drop it.
      if (gap < minSpacing) count--;
      arc = arcLengths(kept, count, true);
      length = arc[count];
    }
  }
  return {
    points: kept.slice(0, count * 3),
    sourceIndex: sourceIndex.slice(0, count),
    arcLength: arc.slice(0, count),
    length,
    closed,
  };
}

function distance(p: Float64Array, a: number, b: number): number {
  const dx = p[b * 3] - p[a * 3];
  const dy = p[b * 3 + 1] - p[a * 3 + 1];
  const dz = p[b * 3 + 2] - p[a * 3 + 2];
  return Math.sqrt(dx * dx + dy * dy + dz * dz); // not Math.hypot: several times slower in V8
}

/** Arc length at every point; closed strokes get one more entry: the whole loop. */
function arcLengths(p: Float64Array, count: number, closed: boolean): Float64Array {
  const arc = new Float64Array(closed ? count + 1 : count);
  for (let i = 1; i < count; i++) arc[i] = arc[i - 1] + distance(p, i - 1, i);
  if (closed) arc[count] = arc[count - 1] + distance(p, count - 1, 0);
  return arc;
}

/** Arc length at every point of an open polyline (xyz stride 3), and the total. */
export function polylineArc(points: Float64Array): { arc: Float64Array; length: number } {
  const n = points.length / 3;
  const arc = arcLengths(points, n, false);
  return { arc, length: n > 0 ? arc[n - 1] : 0 };
}
