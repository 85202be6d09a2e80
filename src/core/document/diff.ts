/**
 * Diffs between document states, after tldraw's `RecordsDiff`: what was added, what changed (from, to)
 * and what was removed, keyed by record id. Diffs hold records by reference; treat them as immutable.
 */
import { type DocRecord, DocumentError, recordsEqual } from './records';

export interface DocumentDiff {
  added: Record<string, DocRecord>;
  updated: Record<string, [from: DocRecord, to: DocRecord]>;
  removed: Record<string, DocRecord>;
}

export function emptyDiff(): DocumentDiff {
  return { added: {}, updated: {}, removed: {} };
}

export function isEmptyDiff(diff: DocumentDiff): boolean {
  return isEmpty(diff.added) && isEmpty(diff.updated) && isEmpty(diff.removed);
}

/** The diff that undoes `diff`: added ↔ removed, and every update swapped. */
export function reverseDiff(diff: DocumentDiff): DocumentDiff {
  const reversed = emptyDiff();
  for (const [id, record] of Object.entries(diff.added)) reversed.removed[id] = record;
  for (const [id, record] of Object.entries(diff.removed)) reversed.added[id] = record;
  for (const [id, [from, to]] of Object.entries(diff.updated)) reversed.updated[id] = [to, from];
  return reversed;
}

/** One diff with the effect of `a` then `b` (for example, added then removed is nothing). Neither input changes. */
export function squashDiffs(a: DocumentDiff, b: DocumentDiff): DocumentDiff {
  const result: DocumentDiff = { added: { ...a.added }, updated: { ...a.updated }, removed: { ...a.removed } };
  squashDiffInto(result, b);
  return result;
}

/**
 * Squashes `next` into `target` in place (`target` then `next`); for accumulating many diffs in linear time.
 * Updates that end where they started are dropped. Throws a {@link DocumentError} if `next` cannot follow
 * `target` (it adds a record that `target` leaves present, or touches one that `target` removed).
 */
export function squashDiffInto(target: DocumentDiff, next: DocumentDiff): void {
  const { added, updated, removed } = target;
  for (const [id, record] of Object.entries(next.added)) {
    if (id in added || id in updated) inconsistent(id, 'added again');
    const was = removed[id];
    if (was === undefined) added[id] = record;
    else {
      delete removed[id];
      if (!recordsEqual(was, record)) updated[id] = [was, record];
    }
  }
  for (const [id, [from, to]] of Object.entries(next.updated)) {
    if (id in removed) inconsistent(id, 'updated after its removal');
    if (id in added) added[id] = to;
    else {
      const start = updated[id]?.[0] ?? from;
      if (recordsEqual(start, to)) delete updated[id];
      else updated[id] = [start, to];
    }
  }
  for (const [id, record] of Object.entries(next.removed)) {
    if (id in removed) inconsistent(id, 'removed twice');
    if (id in added) delete added[id];
    else {
      removed[id] = updated[id]?.[0] ?? record;
      delete updated[id];
    }
  }
}

/**
 * The diff that turns the records `before` into the records `after` (by id): used to load a whole document
 * as one diff, so that loading is observable (and reversible) like any other change.
 */
export function diffRecordSets(before: Iterable<DocRecord>, after: Iterable<DocRecord>): DocumentDiff {
  const diff = emptyDiff();
  const next = new Map<string, DocRecord>();
  for (const record of after) next.set(record.id, record);
  for (const record of before) {
    const to = next.get(record.id);
    if (to === undefined) diff.removed[record.id] = record;
    else if (!recordsEqual(record, to)) diff.updated[record.id] = [record, to];
    next.delete(record.id);
  }
  for (const [id, record] of next) diff.added[id] = record;
  return diff;
}

function inconsistent(id: string, what: string): never {
  throw new DocumentError(`squashDiffs: the second diff does not follow the first: "${id}" is ${what}`);
}

function isEmpty(map: object): boolean {
  for (const _ in map) return false;
  return true;
}
