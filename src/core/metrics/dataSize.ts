/**
 * Data size (the paper's first metric): the bytes of a stroke's freehand rows against the bytes of its
 * vector stage's key rows, both written as the same minimal CSV rows with the same decimals, so that the
 * reduction reflects the point counts and not the formatting.
 */
import { minimalRowsBytes } from '../csv/minimalRows';
import { KEY_STRIDE } from '../vectorize/types';

export interface DataSize {
  /** Decimals the coordinates were written with. */
  decimals: number;
  /** Bytes of the freehand rows (`stage` freehand, one row per point). */
  freehandBytes: number;
  /** Bytes of the vector stage's key rows (`kind` key): the curve as stored and edited. */
  keyBytes: number;
  /** Bytes of the dense curve rows (`kind` curve), for reference; not part of the reduction. */
  curveBytes: number;
  /** (1 − keyBytes / freehandBytes) × 100; 0 when there are no freehand bytes. */
  reductionPct: number;
}

/** Percentage saved going from `before` to `after` bytes: (1 − after / before) × 100 (0 when before is 0). */
export function reductionPct(before: number, after: number): number {
  return before > 0 ? (1 - after / before) * 100 : 0;
}

/**
 * Minimal-row byte counts of a stroke's stages: `freehand` xyz stride 3, `keys` stride {@link KEY_STRIDE},
 * `curve` xyz stride 3, coordinates with `decimals` decimals.
 */
export function strokeDataSize(
  strokeId: string,
  freehand: Float64Array,
  keys: Float64Array,
  curve: Float64Array,
  decimals: number,
): DataSize {
  const freehandBytes = minimalRowsBytes(strokeId, 'freehand', '', freehand, 3, decimals);
  const keyBytes = minimalRowsBytes(strokeId, 'vector', 'key', keys, KEY_STRIDE, decimals);
  const curveBytes = minimalRowsBytes(strokeId, 'vector', 'curve', curve, 3, decimals);
  return { decimals, freehandBytes, keyBytes, curveBytes, reductionPct: reductionPct(freehandBytes, keyBytes) };
}
