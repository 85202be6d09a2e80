/**
 * Reference vectorizers to measure ours against, on the same stages and the same projection:
 * - `rdpCatmullRom`: keys by Ramer–Douglas–Peucker over the raw samples (the keys are recorded samples),
 *   then Catmull-Rom and path projection; the usual textbook pipeline.
 * - `paperPipeline`: the paper's order: path walking merges collinear segments, its vertices are the keys,
 *   then Catmull-Rom and projection.
 */
import type { SurfaceQuery } from '../surface/SurfaceQuery';
import { createSurfacePoint } from '../surface/SurfaceQuery';
import { joinSamples } from './joinSamples';
import { DEFAULT_SETTINGS } from './options';
import { pathWalk } from './pathWalk';
import { projectPath } from './projectPath';
import { simplify } from './simplify';
import { KEY_STRIDE, type StrokeInput, type VectorCurve } from './types';
import { smoothKeys } from './vectorizeStroke';

export function rdpCatmullRom(
  input: StrokeInput,
  surface: SurfaceQuery,
  tolerance: number,
  modelDiagonal: number,
): VectorCurve {
  const joined = joinSamples(input.points, 1e-7 * modelDiagonal, DEFAULT_SETTINGS.closeDistance * modelDiagonal);
  const all = Int32Array.from({ length: joined.points.length / 3 }, (_, i) => i);
  return fromKeyIndices(
    joined.points,
    joined.closed,
    simplify(joined.points, joined.closed, all, tolerance * modelDiagonal),
    surface,
    tolerance * modelDiagonal,
  );
}

export function paperPipeline(
  input: StrokeInput,
  surface: SurfaceQuery,
  angleDeg: number,
  modelDiagonal: number,
): VectorCurve {
  const joined = joinSamples(input.points, 1e-7 * modelDiagonal, DEFAULT_SETTINGS.closeDistance * modelDiagonal);
  const keys = pathWalk(joined.points, joined.closed, (angleDeg * Math.PI) / 180, 0);
  return fromKeyIndices(joined.points, joined.closed, keys, surface, DEFAULT_SETTINGS.tolerance * modelDiagonal);
}

function fromKeyIndices(
  points: Float64Array,
  closed: boolean,
  indices: Int32Array,
  surface: SurfaceQuery,
  tolerance: number,
): VectorCurve {
  const count = indices.length;
  const keys = new Float64Array(count * KEY_STRIDE);
  const hit = createSurfacePoint();
  for (let k = 0; k < count; k++) {
    const i = indices[k];
    surface.closestPoint(points[i * 3], points[i * 3 + 1], points[i * 3 + 2], Infinity, hit);
    keys.set([hit.x, hit.y, hit.z, hit.nx, hit.ny, hit.nz, hit.mesh, hit.face], k * KEY_STRIDE);
  }
  const isClosed = closed && count >= 3;
  const smoothed = smoothKeys(keys, isClosed, DEFAULT_SETTINGS);
  const path = projectPath(smoothed, surface, () => false, tolerance);
  return { keys, curve: path.points, closed: isClosed };
}
