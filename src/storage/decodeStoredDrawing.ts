/**
 * Decodes an autosaved drawing a slice per task, so that restoring 5,000 strokes never blocks the main thread
 * for long: format 1 rows hold base64 (decoding a million samples takes seconds), format 2 rows typed arrays.
 */
import { checkRecordFields, type DocRecord, type DocumentSnapshot, validateSnapshot } from '../core/document/records';
import { decodeStoredRecords } from '../core/document/serialize';
import { phaseTimes } from '../core/perf/phaseTimes';
import { yieldToMain } from '../scene/scheduling';
import type { StoredDrawing } from './AutosaveStore';

/**
 * A slice holds records of about this many bytes of arrays (base64 text counts its decoded size): ~1/2 MiB
 * of samples per ms to check, ~1/10 MiB per ms to decode from base64 (Node, 2 loaded cores).
 */
export const DECODE_SLICE_BYTES = 1024 ** 2;

/**
 * The snapshot of a stored drawing, validated like a session file's document (a `DocumentError` names the
 * problem); yields to the main thread between slices. `isCurrent` false stops early (the drawing is no longer
 * wanted): resolves null.
 */
export async function decodeStoredDrawing(
  drawing: StoredDrawing,
  rows: readonly Record<string, unknown>[],
  where: string,
  isCurrent: () => boolean = () => true,
): Promise<DocumentSnapshot | null> {
  const records: DocRecord[] = [];
  let start = 0;
  while (start < rows.length) {
    let end = start;
    let bytes = 0;
    while (end < rows.length && (end === start || bytes + rowBytes(rows[end]) <= DECODE_SLICE_BYTES))
      bytes += rowBytes(rows[end++]);
    const sliceStarted = phaseTimes.start('restoreDecode');
    const slice = decodeStoredRecords(rows.slice(start, end), drawing.schemaVersion, where, start);
    // The samples' checks are most of the validation: made here, a slice per task, not once over all of them.
    slice.forEach((record, i) => {
      checkRecordFields(record, `${where}: records[${start + i}]`);
      records.push(record);
    });
    phaseTimes.end('restoreDecode', sliceStarted);
    start = end;
    if (start < rows.length) {
      await yieldToMain();
      if (!isCurrent()) return null;
    }
  }
  // In id order, as stored: the document sorts what it loads. Frozen, so that loading it does not check it again.
  const snapshot = Object.freeze({ records: Object.freeze(records), activeLayerId: drawing.activeLayerId });
  validateSnapshot(snapshot as DocumentSnapshot, where, true);
  return snapshot as DocumentSnapshot;
}

function rowBytes(row: Record<string, unknown>): number {
  let bytes = 0;
  for (const field of ['samples', 'keys', 'points']) {
    const value = row[field];
    if (typeof value === 'string') bytes += value.length * 0.75;
    else if (value instanceof Float64Array) bytes += value.byteLength;
  }
  return bytes;
}
