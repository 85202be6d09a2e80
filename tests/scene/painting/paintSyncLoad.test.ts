/**
 * PaintSync with whole documents loaded at once (an opened session, a restored autosave): the paint stays equal to
 * the document, and the first undo after such a load replays only what changed since, not the whole layer.
 */
import { describe, expect, it } from 'vitest';
import { DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { createIdFactory, type LayerId } from '../../../src/core/document/ids';
import type { DocumentSnapshot } from '../../../src/core/document/records';
import { SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { History } from '../../../src/core/history/History';
import { isEraseStamp, STAMP_FLOATS } from '../../../src/core/paint/strokeStamps';
import type { LayerSnapshot, PaintEngine } from '../../../src/scene/painting/PaintEngine';
import { CHECKPOINT_EVERY, PaintSync, type PaintSyncOptions } from '../../../src/scene/painting/PaintSync';

/** A CPU stand-in for the GPU engine: per layer, the end x of every stamp it was given (negated for erase stamps). */
class RecordingEngine {
  readonly layers = new Map<string, number[]>();
  deferLinkFinish = false;
  private readonly snapshots = new WeakMap<LayerSnapshot, number[]>();
  stamp(layerId: string, stamps: Float32Array, count: number) {
    const list = this.layers.get(layerId) ?? [];
    for (let i = 0; i < count; i++)
      list.push(isEraseStamp(stamps, i) ? -stamps[i * STAMP_FLOATS + 3] : stamps[i * STAMP_FLOATS + 3]);
    this.layers.set(layerId, list);
  }
  clearLayer(layerId: string) {
    this.layers.set(layerId, []);
  }
  setLayers() {}
  flush() {}
  prepareReplay(_gpuIdle?: () => boolean) {
    return true;
  }
  snapshotLayer(layerId: string): LayerSnapshot {
    const snapshot: LayerSnapshot = { targets: new Map() };
    this.snapshots.set(snapshot, [...(this.layers.get(layerId) ?? [])]);
    return snapshot;
  }
  restoreLayer(layerId: string, snapshot: LayerSnapshot) {
    this.layers.set(layerId, [...(this.snapshots.get(snapshot) ?? [])]);
  }
  disposeSnapshot() {}
  snapshotBytes() {
    return 0;
  }
}

function samples(x: number): Float64Array {
  const s = new Float64Array(2 * SAMPLE_STRIDE);
  s[0] = x;
  s[SAMPLE_STRIDE] = x;
  s[5] = s[SAMPLE_STRIDE + 5] = 1;
  return s;
}

/** A document of `count` strokes on one layer (x = first + i), made elsewhere (its own ids and clock). */
function drawing(count: number, first: number, prefix: string): DocumentSnapshot {
  let clock = 1000 * first;
  const doc = new DrawingDocument({ ids: createIdFactory(prefix), now: () => ++clock });
  for (let i = 0; i < count; i++) {
    doc.apply({
      type: 'addStroke',
      stroke: {
        layerId: doc.activeLayerId,
        color: [1, 0, 0],
        radius: 0.01,
        projection: 'spraycan',
        device: 'mouse',
        samples: samples(first + i),
      },
    });
  }
  return doc.getSnapshot();
}

function setup(options?: PaintSyncOptions) {
  let clock = 0;
  const doc = new DrawingDocument({ ids: createIdFactory('t'), now: () => 1e9 + ++clock });
  const history = new History(doc);
  const engine = new RecordingEngine();
  const sync = new PaintSync(doc, engine as unknown as PaintEngine, options);
  const add = (x: number) =>
    doc.apply({
      type: 'addStroke',
      stroke: {
        layerId: doc.activeLayerId,
        color: [0, 0, 1],
        radius: 0.01,
        projection: 'spraycan',
        device: 'mouse',
        samples: samples(x),
      },
    });
  const expected = (layer: LayerId) => doc.getStrokes(layer).flatMap((s) => [s.samples[0], s.samples[SAMPLE_STRIDE]]);
  return { doc, history, engine, sync, add, expected };
}

describe('PaintSync after a whole document is loaded', () => {
  it('paints the loaded strokes once, and the first undo after a new stroke replays none of them', () => {
    const { doc, history, engine, sync, add, expected } = setup();
    doc.load(drawing(10 * CHECKPOINT_EVERY + 5, 0, 'a'));
    const layer = doc.activeLayerId;
    expect(engine.layers.get(layer)).toEqual(expected(layer));
    expect(sync.lastRebuild).toMatchObject({ layers: 1, strokes: 10 * CHECKPOINT_EVERY + 5 });
    add(9999);
    expect(engine.layers.get(layer)).toEqual(expected(layer));
    expect(history.undo()).toBe(true);
    expect(engine.layers.get(layer)).toEqual(expected(layer));
    expect(sync.lastReplayCount).toBe(0);
    expect(history.redo()).toBe(true);
    expect(engine.layers.get(layer)).toEqual(expected(layer));
  });

  it('stays exact when a drawing with strokes since its last checkpoint is replaced by a loaded one', () => {
    const { doc, engine, add, expected } = setup();
    // One stroke short of a checkpoint: the load's newest stroke must not complete it with the old paint.
    for (let i = 0; i < CHECKPOINT_EVERY - 1; i++) add(500 + i);
    const loaded = drawing(3 * CHECKPOINT_EVERY, 0, 'b');
    doc.load({
      records: loaded.records.map((r) =>
        r.typeName === 'layer'
          ? { ...r, id: doc.activeLayerId }
          : r.typeName === 'stroke'
            ? { ...r, layerId: doc.activeLayerId }
            : r,
      ),
      activeLayerId: doc.activeLayerId,
    });
    const layer = doc.activeLayerId;
    expect(engine.layers.get(layer)).toEqual(expected(layer));
    // A later rebuild (a removal) restores from a checkpoint that really holds those strokes.
    const last = doc.getStrokes(layer).at(-1)!;
    doc.apply({ type: 'removeStrokes', ids: [last.id] });
    expect(engine.layers.get(layer)).toEqual(expected(layer));
  });
});

/** A second layer holding `count` strokes of x = first + i, added to a snapshot (a session of two layers). */
function withSecondLayer(snapshot: DocumentSnapshot, count: number, first: number): DocumentSnapshot {
  const doc = new DrawingDocument({ ids: createIdFactory('two'), now: () => 5e8 });
  doc.load(snapshot);
  doc.apply({ type: 'addLayer', name: 'Second' });
  const second = doc.getLayers().at(-1)!.id;
  for (let i = 0; i < count; i++)
    doc.apply({
      type: 'addStroke',
      stroke: {
        layerId: second,
        color: [0, 1, 0],
        radius: 0.01,
        projection: 'spraycan',
        device: 'mouse',
        samples: samples(first + i),
      },
    });
  return doc.getSnapshot();
}

describe('PaintSync replaying a large load in slices', () => {
  /** One stroke per slice; `between(slice)` runs between slices, as a change coming in from the UI would. */
  function sliced(between: (slice: number) => void = () => {}) {
    let slice = 0;
    return setup({ slicedFrom: 2 * CHECKPOINT_EVERY, sliceMs: 0, yieldBetweenSlices: async () => between(++slice) });
  }
  const oneShot = () => setup({ slicedFrom: Number.POSITIVE_INFINITY });

  it('ends with exactly the paint and checkpoints of the one-shot replay, with progress meanwhile', async () => {
    const loaded = withSecondLayer(drawing(4 * CHECKPOINT_EVERY + 3, 0, 'a'), 2 * CHECKPOINT_EVERY + 1, 700);
    const a = oneShot();
    const b = sliced();
    const progress: [number, number][] = [];
    b.sync.onReplayProgress = (done, total) => progress.push([done, total]);
    a.doc.load(loaded);
    b.doc.load(loaded);
    expect(a.sync.replaying).toBe(false);
    expect(b.sync.replaying).toBe(true);
    const total = 6 * CHECKPOINT_EVERY + 4;
    expect(b.sync.replayPending).toBe(total);
    await b.sync.whenReplayed();
    expect(b.sync.replaying).toBe(false);
    expect(b.sync.replayPending).toBe(0);
    for (const layer of a.doc.getLayers()) {
      expect(b.engine.layers.get(layer.id)).toEqual(a.engine.layers.get(layer.id));
      expect(b.engine.layers.get(layer.id)).toEqual(b.expected(layer.id));
    }
    expect(b.sync.lastRebuild).toMatchObject({ layers: 2, strokes: total });
    expect(a.sync.lastRebuild).toMatchObject({ layers: 2, strokes: total });
    // Progress counts up to the whole replay, then says it is over.
    expect(progress.at(-1)).toEqual([0, 0]);
    expect(progress.slice(0, -1).every(([done, all], i) => all === total && done === i + 1)).toBe(true);
    expect(progress.length).toBe(total);
    // The same checkpoints: the next undo after a new stroke replays nothing on either, an old removal as many.
    for (const s of [a, b]) {
      s.add(9999);
      expect(s.history.undo()).toBe(true);
      expect(s.sync.lastReplayCount).toBe(0);
      const third = s.doc.getStrokes(s.doc.activeLayerId)[3 * CHECKPOINT_EVERY + 1];
      s.doc.apply({ type: 'removeStrokes', ids: [third.id] });
      await s.sync.whenReplayed();
      expect(s.engine.layers.get(s.doc.activeLayerId)).toEqual(s.expected(s.doc.activeLayerId));
    }
    expect(b.sync.lastReplayCount).toBe(a.sync.lastReplayCount);
  });

  it('honours a removal, an added stroke and a live-painted stroke arriving during the replay', async () => {
    let s!: ReturnType<typeof setup>;
    s = sliced((slice) => {
      const layer = s.doc.activeLayerId;
      if (slice === 5) s.doc.apply({ type: 'removeStrokes', ids: [s.doc.getStrokes(layer)[2].id] });
      if (slice === 9) s.add(4242);
      if (slice === 14) {
        // A stroke the tool painted live (out of order, on a half-replayed layer) before committing it.
        const id = s.doc.createId('stroke');
        const stamps = new Float32Array(STAMP_FLOATS);
        stamps[3] = 4343;
        s.engine.stamp(layer, stamps, 1);
        s.sync.markLivePainted(id);
        s.doc.apply({
          type: 'addStroke',
          stroke: {
            id,
            layerId: layer,
            color: [0, 0, 1],
            radius: 0.01,
            projection: 'spraycan',
            device: 'mouse',
            samples: samples(4343),
          },
        });
      }
    });
    s.doc.load(drawing(3 * CHECKPOINT_EVERY, 0, 'c'));
    await s.sync.whenReplayed();
    const layer = s.doc.activeLayerId;
    expect(s.doc.getStrokes(layer)).toHaveLength(3 * CHECKPOINT_EVERY + 1);
    expect(s.engine.layers.get(layer)).toEqual(s.expected(layer));
  });

  it('leaves no paint of a load that a newer load superseded during its replay', async () => {
    let s!: ReturnType<typeof setup>;
    const newer = drawing(2 * CHECKPOINT_EVERY, 300, 'e');
    s = sliced((slice) => {
      if (slice === 7) s.doc.load(newer);
    });
    s.doc.load(drawing(4 * CHECKPOINT_EVERY, 0, 'd'));
    await s.sync.whenReplayed();
    expect(s.doc.getLayers()).toHaveLength(1);
    const layer = s.doc.activeLayerId;
    expect(s.engine.layers.get(layer)).toEqual(s.expected(layer));
    expect(s.engine.layers.get(layer)?.every((x) => x >= 300)).toBe(true);
    // The sliced replay kept the newer load's checkpoint: undoing a stroke drawn after it replays nothing.
    s.add(9999);
    expect(s.history.undo()).toBe(true);
    expect(s.sync.lastReplayCount).toBe(0);
    expect(s.engine.layers.get(layer)).toEqual(s.expected(layer));
  });

  it("waits for the stamp program to link, and takes each layer's checkpoint first in the slice after its last stroke", async () => {
    const events: string[] = [];
    let linking = 3;
    const s = setup({
      slicedFrom: 2 * CHECKPOINT_EVERY,
      sliceMs: Number.POSITIVE_INFINITY,
      yieldBetweenSlices: async () => {
        events.push('yield');
      },
    });
    const engine = s.engine as RecordingEngine & Record<string, unknown>;
    const stamp = engine.stamp.bind(engine);
    const snapshot = engine.snapshotLayer.bind(engine);
    engine.prepareReplay = () => linking-- <= 0;
    engine.stamp = (layerId: string, stamps: Float32Array, count: number) => {
      if (events.at(-1) !== 'stamp') events.push('stamp');
      stamp(layerId, stamps, count);
    };
    engine.snapshotLayer = (layerId: string) => {
      events.push('checkpoint');
      return snapshot(layerId);
    };
    const loaded = withSecondLayer(drawing(3 * CHECKPOINT_EVERY, 0, 'g'), 2 * CHECKPOINT_EVERY, 700);
    s.doc.load(loaded);
    await s.sync.whenReplayed();
    // Three polls while the program links, then a layer's strokes in one slice (no time limit here) and its
    // checkpoint at the start of the next slice, before any stamp of the next layer.
    expect(events).toEqual([
      'yield',
      'yield',
      'yield',
      'yield',
      'stamp',
      'yield',
      'checkpoint',
      'stamp',
      'yield',
      'checkpoint',
    ]);
    for (const layer of s.doc.getLayers()) expect(s.engine.layers.get(layer.id)).toEqual(s.expected(layer.id));
  });

  it('tells the engine to leave links to the slices (finished when the GPU is idle) while a sliced replay runs, and only then', async () => {
    const gpuIdle = () => true;
    const s = setup({ slicedFrom: 2 * CHECKPOINT_EVERY, sliceMs: 0, yieldBetweenSlices: async () => {}, gpuIdle });
    const asked = new Set<unknown>();
    const engine = s.engine as RecordingEngine & Record<string, unknown>;
    engine.prepareReplay = (idle: unknown) => asked.add(idle).size > 0;
    const seen = new Set<boolean>();
    const stamp = s.engine.stamp.bind(s.engine);
    s.engine.stamp = (layerId: string, stamps: Float32Array, count: number) => {
      seen.add(s.engine.deferLinkFinish);
      stamp(layerId, stamps, count);
    };
    s.doc.load(drawing(3 * CHECKPOINT_EVERY, 0, 'd'));
    await s.sync.whenReplayed();
    expect([...seen]).toEqual([true]);
    expect(s.engine.deferLinkFinish).toBe(false);
    // The engine finishes links when the probe says the GPU is idle: it is handed the probe.
    expect([...asked]).toEqual([gpuIdle]);
    seen.clear();
    s.add(42);
    s.doc.load(drawing(3, 0, 'e'));
    expect([...seen]).toEqual([false]);
  });

  it('keeps small loads immediate', () => {
    const s = setup();
    s.doc.load(drawing(CHECKPOINT_EVERY, 0, 'f'));
    expect(s.sync.replaying).toBe(false);
    expect(s.engine.layers.get(s.doc.activeLayerId)).toEqual(s.expected(s.doc.activeLayerId));
  });
});
