/**
 * Limits of the drawing files the app opens (strokes CSV, session files, bundles): far above any drawing the
 * app makes — the long-session target, 1 M freehand points with their curves, is about 2 M CSV rows — and far
 * below what would exhaust a tab. Each is checked as the file is read, so an oversized file is refused before it
 * is held in memory.
 *
 * The session file's size and the bundle's limits live beside their readers: `MAX_SESSION_BYTES`
 * (`session/sessionFile.ts`) and `DEFAULT_ZIP_LIMITS` (`bundle/zipBundle.ts`).
 *
 * Pure: no DOM.
 */

import type { DocumentSnapshot } from '../document/records';
import { S, SAMPLE_STRIDE } from '../document/samples';

/** Longest strokes CSV, in characters (UTF-16 code units; the same as bytes for the ASCII the app writes). */
export const MAX_CSV_CHARS = 512 * 1024 * 1024;

/** Most CSV records (rows, the header and blank rows included). A row costs ~150 bytes of memory once read. */
export const MAX_CSV_ROWS = 4_000_000;

/** Most columns in a CSV header (the format has 27; unknown ones are ignored but still cost a field per row). */
export const MAX_CSV_COLUMNS = 256;

/** Longest `stroke_id` or `layer` cell: they become ids and names the panel shows. */
export const MAX_CSV_TEXT_CELL = 4096;

/** Unknown CSV columns warned about one by one; beyond this many, one warning lists them all. */
export const MAX_UNKNOWN_COLUMN_WARNINGS = 5;

/**
 * Largest magnitude of any number in a drawing's points (CSV cells, session samples, keys and curve points): a
 * million kilometres in metres. Finite but absurd values (1e308) would overflow to Infinity in squared distances
 * and bounding spheres.
 */
export const MAX_ABS_COORDINATE = 1e12;

/**
 * Where a snapshot holds a number beyond {@link MAX_ABS_COORDINATE} (a stroke's sample, a curve's key or point),
 * as `records[3].samples[5].px is 1e+300`, or null. NaN texture coordinates (a mesh without UVs) are fine.
 */
export function outOfRangeValue(snapshot: DocumentSnapshot): string | null {
  for (let r = 0; r < snapshot.records.length; r++) {
    const record = snapshot.records[r];
    if (record.typeName === 'stroke') {
      const at = firstBeyond(record.samples);
      if (at >= 0) {
        const field = Object.keys(S).find((k) => S[k as keyof typeof S] === at % SAMPLE_STRIDE);
        return `records[${r}].samples[${Math.floor(at / SAMPLE_STRIDE)}].${field} is ${record.samples[at]}`;
      }
    } else if (record.typeName === 'curve') {
      for (const name of ['keys', 'points'] as const) {
        const at = firstBeyond(record[name]);
        if (at >= 0) return `records[${r}].${name} holds ${record[name][at]}`;
      }
    }
  }
  return null;
}

/** Index of the first value of magnitude above {@link MAX_ABS_COORDINATE}, or −1 (NaN passes). */
function firstBeyond(values: Float64Array): number {
  for (let i = 0; i < values.length; i++) if (Math.abs(values[i]) > MAX_ABS_COORDINATE) return i;
  return -1;
}
