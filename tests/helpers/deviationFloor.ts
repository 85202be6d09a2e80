/**
 * The least "max deviation to a polyline" any path on a triangle surface between two points can have: a
 * bottleneck path search over surface samples. The quality test uses it to show where a deviation target
 * is out of reach of every curve that stays on the surface (not a product feature: a measuring tool).
 *
 * The surface near the polyline is sampled on a barycentric grid per triangle, no two neighbours farther
 * apart than `step`; samples are added in order of their distance to the polyline, joined to the
 * samples already added within 1.5 × `step` (union-find), until the start's and the end's samples
 * connect: the distance of the last sample added is the sampled floor. Any continuous surface path
 * passes within `step` of samples joined this way, and the distance to the polyline is 1-Lipschitz, so
 * no path can do better than (sampled floor − step).
 */
import { PolylineDistanceIndex } from '../../src/core/metrics';

export interface FloorInput {
  /** Model-space triangles, 9 numbers each. */
  triangles: Float64Array;
  /** The polyline whose distance is minimised, xyz stride 3. */
  polyline: Float64Array;
  closed: boolean;
  /** The path's ends, model space (on the surface). */
  from: [number, number, number];
  to: [number, number, number];
  /** Sampling step, model units. */
  step: number;
  /** Samples farther than this from the polyline are left out (no path of interest goes there). */
  reach: number;
}

export interface Floor {
  /** The largest polyline distance along the best sampled path (model units). */
  sampledFloor: number;
  /** The bound for every continuous path: sampledFloor − step. */
  lowerBound: number;
  /** The sample where the bottleneck sits. */
  at: [number, number, number];
  samples: number;
}

export function deviationFloor(input: FloorInput): Floor | null {
  const { points, values } = sampleNear(input);
  const n = values.length;
  if (n === 0) return null;
  const start = nearestSample(points, input.from);
  const end = nearestSample(points, input.to);
  const link = 1.5 * input.step;
  const cells = new SpatialHash(points, link);
  const parent = new Int32Array(n).fill(-1);
  const find = (i: number): number => {
    while (parent[i] !== i) {
      parent[i] = parent[parent[i]];
      i = parent[i];
    }
    return i;
  };
  const order = Array.from({ length: n }, (_, i) => i).sort((a, b) => values[a] - values[b]);
  for (const i of order) {
    parent[i] = i;
    cells.forNear(i, (j) => {
      if (parent[j] < 0) return;
      const a = find(i);
      const b = find(j);
      if (a !== b) parent[a] = b;
    });
    if (parent[start] >= 0 && parent[end] >= 0 && find(start) === find(end)) {
      return {
        sampledFloor: values[i],
        lowerBound: values[i] - input.step,
        at: [points[i * 3], points[i * 3 + 1], points[i * 3 + 2]],
        samples: n,
      };
    }
  }
  return null;
}

/** Barycentric grid samples of the triangles near the polyline, with their distance to it. */
function sampleNear(input: FloorInput): { points: Float64Array; values: Float64Array } {
  const index = new PolylineDistanceIndex(input.polyline, input.closed);
  const t = input.triangles;
  const points: number[] = [];
  const values: number[] = [];
  for (let o = 0; o < t.length; o += 9) {
    const edge = Math.max(
      Math.hypot(t[o] - t[o + 3], t[o + 1] - t[o + 4], t[o + 2] - t[o + 5]),
      Math.hypot(t[o + 3] - t[o + 6], t[o + 4] - t[o + 7], t[o + 5] - t[o + 8]),
      Math.hypot(t[o] - t[o + 6], t[o + 1] - t[o + 7], t[o + 2] - t[o + 8]),
    );
    // Every point of the triangle is within `edge` of its first corner.
    if (index.distance(t[o], t[o + 1], t[o + 2]) - edge > input.reach) continue;
    const m = Math.max(1, Math.ceil(edge / input.step));
    for (let i = 0; i <= m; i++)
      for (let j = 0; j <= m - i; j++) {
        const u = i / m;
        const w = j / m;
        const s = 1 - u - w;
        const x = s * t[o] + u * t[o + 3] + w * t[o + 6];
        const y = s * t[o + 1] + u * t[o + 4] + w * t[o + 7];
        const z = s * t[o + 2] + u * t[o + 5] + w * t[o + 8];
        const d = index.distance(x, y, z);
        if (d > input.reach) continue;
        points.push(x, y, z);
        values.push(d);
      }
  }
  return { points: new Float64Array(points), values: new Float64Array(values) };
}

function nearestSample(points: Float64Array, p: [number, number, number]): number {
  let best = -1;
  let bestD = Infinity;
  for (let i = 0; i < points.length / 3; i++) {
    const d = Math.hypot(points[i * 3] - p[0], points[i * 3 + 1] - p[1], points[i * 3 + 2] - p[2]);
    if (d < bestD) {
      bestD = d;
      best = i;
    }
  }
  return best;
}

/** Samples bucketed in cubes of the link distance: a sample's neighbours are in the 27 cubes around it. */
class SpatialHash {
  private readonly buckets = new Map<string, number[]>();

  constructor(
    private readonly points: Float64Array,
    private readonly link: number,
  ) {
    for (let i = 0; i < points.length / 3; i++) {
      const key = this.key(
        Math.floor(points[i * 3] / link),
        Math.floor(points[i * 3 + 1] / link),
        Math.floor(points[i * 3 + 2] / link),
      );
      const bucket = this.buckets.get(key);
      if (bucket) bucket.push(i);
      else this.buckets.set(key, [i]);
    }
  }

  /** Calls `visit` with every other sample within the link distance of sample i. */
  forNear(i: number, visit: (j: number) => void): void {
    const p = this.points;
    const x = p[i * 3];
    const y = p[i * 3 + 1];
    const z = p[i * 3 + 2];
    const cx = Math.floor(x / this.link);
    const cy = Math.floor(y / this.link);
    const cz = Math.floor(z / this.link);
    for (let dx = -1; dx <= 1; dx++)
      for (let dy = -1; dy <= 1; dy++)
        for (let dz = -1; dz <= 1; dz++) {
          const bucket = this.buckets.get(this.key(cx + dx, cy + dy, cz + dz));
          if (!bucket) continue;
          for (const j of bucket)
            if (j !== i && Math.hypot(p[j * 3] - x, p[j * 3 + 1] - y, p[j * 3 + 2] - z) <= this.link) visit(j);
        }
  }

  private key(x: number, y: number, z: number): string {
    return `${x},${y},${z}`;
  }
}
