import { S, SAMPLE_STRIDE } from '../document/samples';
import type { StrokeInput } from './types';

/** The vectorizer's input from a document stroke's samples (layout of `document/samples.ts`), model space. */
export function strokeInputFromSamples(samples: Float64Array): StrokeInput {
  const n = Math.floor(samples.length / SAMPLE_STRIDE);
  const points = new Float64Array(n * 3);
  const rayDirections = new Float64Array(n * 3);
  const normals = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) {
    const b = i * SAMPLE_STRIDE;
    points[i * 3] = samples[b + S.px];
    points[i * 3 + 1] = samples[b + S.py];
    points[i * 3 + 2] = samples[b + S.pz];
    rayDirections[i * 3] = samples[b + S.dx];
    rayDirections[i * 3 + 1] = samples[b + S.dy];
    rayDirections[i * 3 + 2] = samples[b + S.dz];
    normals[i * 3] = samples[b + S.nx];
    normals[i * 3 + 1] = samples[b + S.ny];
    normals[i * 3 + 2] = samples[b + S.nz];
  }
  return { points, rayDirections, normals };
}
