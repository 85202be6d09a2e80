import { describe, expect, it } from 'vitest';
import {
  type DocumentDiff,
  diffRecordSets,
  emptyDiff,
  isEmptyDiff,
  reverseDiff,
  squashDiffs,
} from '../../../src/core/document/diff';
import type { LayerId } from '../../../src/core/document/ids';
import { type LayerRecord, recordsEqual } from '../../../src/core/document/records';
import { makeSamples } from './fixtures';

const a0: LayerRecord = { typeName: 'layer', id: 'layer:a' as LayerId, name: 'A', visible: true, order: 0 };
const a1: LayerRecord = { ...a0, name: 'A1' };
const a2: LayerRecord = { ...a0, name: 'A2' };
const b0: LayerRecord = { typeName: 'layer', id: 'layer:b' as LayerId, name: 'B', visible: true, order: 1 };

const add = (r: LayerRecord): DocumentDiff => ({ added: { [r.id]: r }, updated: {}, removed: {} });
const update = (from: LayerRecord, to: LayerRecord): DocumentDiff => ({
  added: {},
  updated: { [from.id]: [from, to] },
  removed: {},
});
const remove = (r: LayerRecord): DocumentDiff => ({ added: {}, updated: {}, removed: { [r.id]: r } });

describe('reverseDiff', () => {
  it('swaps added and removed and flips updates', () => {
    const d: DocumentDiff = { added: { [a0.id]: a0 }, updated: { [b0.id]: [b0, { ...b0, order: 0 }] }, removed: {} };
    expect(reverseDiff(d)).toEqual({
      added: {},
      updated: { [b0.id]: [{ ...b0, order: 0 }, b0] },
      removed: { [a0.id]: a0 },
    });
    expect(reverseDiff(reverseDiff(d))).toEqual(d);
  });
});

describe('squashDiffs', () => {
  it.each<[string, DocumentDiff, DocumentDiff, DocumentDiff]>([
    ['added then removed is nothing', add(a0), remove(a0), emptyDiff()],
    ['added then updated is added as updated', add(a0), update(a0, a1), add(a1)],
    ['updated twice keeps the first from and the last to', update(a0, a1), update(a1, a2), update(a0, a2)],
    ['updated and back is nothing', update(a0, a1), update(a1, { ...a0 }), emptyDiff()],
    ['updated then removed removes the original', update(a0, a1), remove(a1), remove(a0)],
    ['removed then added back unchanged is nothing', remove(a0), add({ ...a0 }), emptyDiff()],
    ['removed then added changed is an update', remove(a0), add(a1), update(a0, a1)],
    [
      'independent records merge',
      add(a0),
      remove(b0),
      { added: { [a0.id]: a0 }, updated: {}, removed: { [b0.id]: b0 } },
    ],
  ])('%s', (_, a, b, expected) => {
    const aCopy = structuredClone(a);
    expect(squashDiffs(a, b)).toEqual(expected);
    expect(a).toEqual(aCopy);
  });

  it.each<[string, DocumentDiff, DocumentDiff]>([
    ['added twice', add(a0), add(a1)],
    ['updated after removal', remove(a0), update(a0, a1)],
    ['removed twice', remove(a0), remove(a0)],
  ])('refuses diffs that cannot follow each other: %s', (_, a, b) => {
    expect(() => squashDiffs(a, b)).toThrow(/squashDiffs: the second diff does not follow the first: "layer:a" is/);
  });
});

describe('isEmptyDiff, diffRecordSets, recordsEqual', () => {
  it('isEmptyDiff looks at all three parts', () => {
    expect(isEmptyDiff(emptyDiff())).toBe(true);
    expect(isEmptyDiff(add(a0))).toBe(false);
    expect(isEmptyDiff(update(a0, a1))).toBe(false);
    expect(isEmptyDiff(remove(a0))).toBe(false);
  });

  it('diffRecordSets turns one set of records into another', () => {
    expect(diffRecordSets([a0, b0], [a1, { ...b0 }])).toEqual(update(a0, a1));
    expect(diffRecordSets([a0], [b0])).toEqual({ added: { [b0.id]: b0 }, updated: {}, removed: { [a0.id]: a0 } });
  });

  it('recordsEqual compares samples element-wise with NaN equal to NaN', () => {
    const stroke = {
      typeName: 'stroke',
      id: 'stroke:s',
      layerId: 'layer:a',
      color: [1, 0, 0],
      radius: 0.01,
      projection: 'spraycan',
      device: 'mouse',
      samples: makeSamples(2, undefined, true),
      createdAt: 1,
    } as const;
    const same = { ...stroke, color: [1, 0, 0], samples: makeSamples(2, undefined, true) } as const;
    expect(recordsEqual(stroke as never, same as never)).toBe(true);
    const moved = makeSamples(2, undefined, true);
    moved[0] += 1e-12;
    expect(recordsEqual(stroke as never, { ...same, samples: moved } as never)).toBe(false);
    expect(recordsEqual(stroke as never, { ...same, color: [1, 0, 0.5] } as never)).toBe(false);
    expect(recordsEqual(a0, b0)).toBe(false);
  });
});
