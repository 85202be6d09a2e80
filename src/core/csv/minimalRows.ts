import { formatNumber } from './numberFormat';

/**
 * The minimal CSV columns, shared by the exporter, the CLI and the data-size metric so that "bytes before and
 * after" compare like with like: `stroke_id,stage,kind,point_index,x,y,z`. Freehand rows leave `kind` empty;
 * vector rows say `key` or `curve`.
 */
export const MINIMAL_COLUMNS = ['stroke_id', 'stage', 'kind', 'point_index', 'x', 'y', 'z'] as const;

export type Stage = 'freehand' | 'vector';
export type RowKind = '' | 'key' | 'curve';

/**
 * The byte count (UTF-8, one "\n" per row, no header) of the minimal rows of `points` (xyz, stride `stride`,
 * position first), written with `decimals` decimals.
 */
export function minimalRowsBytes(
  strokeId: string,
  stage: Stage,
  kind: RowKind,
  points: Float64Array,
  stride: number,
  decimals: number,
): number {
  const prefix = `${strokeId},${stage},${kind},`;
  const prefixBytes = new TextEncoder().encode(prefix).length;
  let bytes = 0;
  for (let i = 0, n = points.length / stride; i < n; i++) {
    const b = i * stride;
    // All the rest is ASCII: digits, '-', '.', ','.
    const rest = `${i},${formatNumber(points[b], decimals)},${formatNumber(points[b + 1], decimals)},${formatNumber(points[b + 2], decimals)}\n`;
    bytes += prefixBytes + rest.length;
  }
  return bytes;
}
