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
import { CHECKPOINT_EVERY, PaintSync } from '../../../src/scene/painting/PaintSync';

/** A CPU stand-in for the GPU engine: per layer, the end x of every stamp it was given (negated for erase stamps). */
class RecordingEngine {
  readonly layers = new Map<string, number[]>();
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

function setup() {
  let clock = 0;
  const doc = new DrawingDocument({ ids: createIdFactory('t'), now: () => 1e9 + ++clock });
  const history = new History(doc);
  const engine = new RecordingEngine();
  const sync = new PaintSync(doc, engine as unknown as PaintEngine);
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
