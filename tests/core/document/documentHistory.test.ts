/**
 * Seeded random sequences of ops (pinned seeds): the diffs they return must undo and redo exactly, and reverse
 * and squash must agree with applying them one by one. A failing seed is reported in the test name; pin it in
 * a literal test when fixing it.
 */
import { describe, expect, it } from 'vitest';
import { type DocOp, DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { type DocumentDiff, reverseDiff, squashDiffs } from '../../../src/core/document/diff';
import { type CurveId, createIdFactory, type LayerId, type StrokeId } from '../../../src/core/document/ids';
import { type DocRecord, DocumentError, type DocumentSnapshot, recordsEqual } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { createRandom, type Random } from '../../../src/core/math/random';
import { curveInput, makeCurveGeometry, makeSamples, strokeInput } from './fixtures';

const SEEDS = Array.from({ length: 20 }, (_, i) => 1000 + i);
const STEPS = 500;

function pick<T>(random: Random, items: readonly T[]): T {
  return items[Math.floor(random() * items.length)];
}

/** One random op; about 1 in 25 is invalid, and some name records that are gone. */
function randomOp(doc: DrawingDocument, random: Random, gone: string[]): DocOp {
  const layers = doc.getLayers();
  const strokes = doc.getStrokes();
  const layerId = (): LayerId =>
    random() < 0.15 && gone.length ? (pick(random, gone) as LayerId) : pick(random, layers).id;
  const strokeId = (): StrokeId =>
    (random() < 0.2 && gone.length
      ? pick(random, gone)
      : strokes.length
        ? pick(random, strokes).id
        : 'stroke:none') as StrokeId;
  const r = random();
  if (r < 0.06) return { type: 'addLayer', name: `L${Math.floor(random() * 100)}` };
  if (r < 0.12)
    return {
      type: 'renameLayer',
      id: layerId(),
      name: random() < 0.05 ? '' : pick(random, ['Ink', 'Faults', 'Notes']),
    };
  if (r < 0.2) return { type: 'setLayerVisible', id: layerId(), visible: random() < 0.5 };
  if (r < 0.25) return { type: 'removeLayer', id: layerId() };
  if (r < 0.32) return { type: 'moveLayer', id: layerId(), toIndex: Math.floor(random() * (layers.length + 2)) - 1 };
  if (r < 0.36) return { type: 'clearLayer', layerId: layerId() };
  if (r < 0.46) return { type: 'removeStrokes', ids: Array.from({ length: 1 + Math.floor(random() * 3) }, strokeId) };
  const curves = doc.getCurves();
  const curveId = (): CurveId =>
    (random() < 0.2 && gone.length
      ? pick(random, gone)
      : curves.length
        ? pick(random, curves).id
        : 'curve:none') as CurveId;
  if (r < 0.5) return { type: 'setStrokesVisible', ids: [strokeId()], visible: random() < 0.5 };
  if (r < 0.58)
    return {
      type: 'addCurve',
      curve: curveInput(random() < 0.02 ? ('layer:gone' as LayerId) : layerId(), {
        width: random() < 0.02 ? 0 : 1 + random() * 8,
        closed: random() < 0.3,
        ...makeCurveGeometry(1 + Math.floor(random() * 6), random),
      }),
    };
  if (r < 0.66) {
    const geometry = makeCurveGeometry(1 + Math.floor(random() * 6), random);
    return {
      type: 'updateCurve',
      id: curveId(),
      changes: random() < 0.5 ? { color: [random(), random(), random()], width: 1 + random() * 4 } : geometry,
    };
  }
  if (r < 0.7) return { type: 'removeCurves', ids: [curveId(), curveId()] };
  const samples = makeSamples(1 + Math.floor(random() * 6), random, random() < 0.3);
  if (random() < 0.025)
    samples[Math.floor((random() * samples.length) / SAMPLE_STRIDE) * SAMPLE_STRIDE + S.pz] = Number.NaN;
  const radius = random() < 0.01 ? 0 : 0.001 + random() * 0.05;
  return {
    type: 'addStroke',
    stroke: strokeInput(random() < 0.01 ? ('layer:gone' as LayerId) : layerId(), {
      samples,
      radius,
      color: [random(), random(), random()],
      device: pick(random, ['mouse', 'pen', 'touch', 'xr-controller', 'xr-hand'] as const),
      projection: pick(random, ['spraycan', 'mimicry'] as const),
    }),
  };
}

function sameRecords(a: readonly DocRecord[], b: readonly DocRecord[]): boolean {
  return a.length === b.length && a.every((r, i) => recordsEqual(r, b[i]));
}

/** Dense layer orders, a valid active layer, every stroke and curve on an existing layer. */
function expectConsistent(doc: DrawingDocument): void {
  const layers = doc.getLayers();
  expect(layers.map((l) => l.order)).toEqual(layers.map((_, i) => i));
  expect(doc.getLayer(doc.activeLayerId)).toBeDefined();
  expect(doc.getStrokes().filter((s) => !doc.getLayer(s.layerId))).toEqual([]);
  expect(doc.getCurves().filter((c) => !doc.getLayer(c.layerId))).toEqual([]);
}

interface Run {
  doc: DrawingDocument;
  initial: DocumentSnapshot;
  diffs: DocumentDiff[];
  states: (readonly DocRecord[])[];
  refused: number;
}

function runOps(seed: number): Run {
  const random = createRandom(seed);
  let clock = 0;
  const doc = new DrawingDocument({
    ids: createIdFactory(`s${seed}-`),
    now: () => (clock += Math.floor(random() * 3)),
  });
  doc.apply({ type: 'addLayer', name: 'Ink' });
  const initial = doc.getSnapshot();
  const diffs: DocumentDiff[] = [];
  const states = [initial.records];
  const published: DocumentDiff[] = [];
  const off = doc.subscribe((diff, source) => {
    expect(source).toBe('user');
    published.push(diff);
  });
  const gone: string[] = [];
  let refused = 0;
  for (let step = 0; step < STEPS; step++) {
    if (random() < 0.1) doc.setActiveLayer(pick(random, doc.getLayers()).id);
    const batch = Array.from({ length: random() < 0.2 ? 2 + Math.floor(random() * 3) : 1 }, () =>
      randomOp(doc, random, gone),
    );
    const before = doc.getSnapshot().records;
    let diff: DocumentDiff;
    try {
      diff = doc.apply(batch);
    } catch (error) {
      expect(error).toBeInstanceOf(DocumentError);
      expect(sameRecords(doc.getSnapshot().records, before)).toBe(true);
      refused++;
      continue;
    }
    for (const id of Object.keys(diff.removed)) gone.push(id);
    expectConsistent(doc);
    expect(reverseDiff(reverseDiff(diff))).toEqual(diff);
    diffs.push(diff);
    states.push(doc.getSnapshot().records);
  }
  off();
  expect(published).toEqual(
    diffs.filter(
      (d) => Object.keys(d.added).length + Object.keys(d.updated).length + Object.keys(d.removed).length > 0,
    ),
  );
  return { doc, initial, diffs, states, refused };
}

describe('DrawingDocument history properties (seeded random ops)', () => {
  it.each(SEEDS)(
    'seed %i: undoing every diff in reverse order returns the initial document, redoing returns the final one',
    (seed) => {
      const { doc, initial, diffs, states, refused } = runOps(seed);
      expect(diffs.length).toBeGreaterThan(STEPS * 0.8);
      expect(refused).toBeGreaterThan(0);
      expect(doc.strokeCount + doc.curveCount).toBeGreaterThan(0);
      expect(diffs.some((d) => Object.values(d.updated).some(([, to]) => to.typeName === 'curve'))).toBe(true);
      const final = doc.getSnapshot().records;
      for (let i = diffs.length - 1; i >= 0; i--) {
        doc.applyDiff(reverseDiff(diffs[i]), 'undo');
        expect(sameRecords(doc.getSnapshot().records, states[i])).toBe(true);
        expectConsistent(doc);
      }
      expect(doc.getSnapshot().records).toEqual(initial.records);
      for (let i = 0; i < diffs.length; i++) {
        doc.applyDiff(diffs[i], 'redo');
        expect(sameRecords(doc.getSnapshot().records, states[i + 1])).toBe(true);
      }
      expect(doc.getSnapshot().records).toEqual(final);
    },
  );

  it.each(SEEDS)('seed %i: squash(a, b) has the effect of a then b, pairwise and over the whole run', (seed) => {
    const { initial, diffs, states } = runOps(seed);
    const replay = new DrawingDocument({ snapshot: initial });
    for (let i = 0; i + 1 < diffs.length; i += 2) {
      replay.applyDiff(squashDiffs(diffs[i], diffs[i + 1]), 'redo');
      expect(sameRecords(replay.getSnapshot().records, states[i + 2])).toBe(true);
    }
    const all = diffs.reduce(squashDiffs);
    const fresh = new DrawingDocument({ snapshot: initial });
    fresh.applyDiff(all, 'redo');
    expect(fresh.getSnapshot().records).toEqual(states[diffs.length]);
    fresh.applyDiff(reverseDiff(all), 'undo');
    expect(fresh.getSnapshot().records).toEqual(initial.records);
  });
});
