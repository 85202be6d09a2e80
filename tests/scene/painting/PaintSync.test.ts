import { describe, expect, it } from 'vitest';
import { DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { createIdFactory, type StrokeId } from '../../../src/core/document/ids';
import { SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { isEraseStamp, STAMP_FLOATS } from '../../../src/core/paint/strokeStamps';
import type { LayerSnapshot, PaintEngine } from '../../../src/scene/painting/PaintEngine';
import { CHECKPOINT_EVERY, PaintSync } from '../../../src/scene/painting/PaintSync';
import { curveInput } from '../../core/document/fixtures';

/**
 * A CPU stand-in for the GPU engine that keeps, per layer, the list of stamp first-points it was
 * given: enough to check that PaintSync's rebuilds reproduce exactly the document's strokes.
 */
class RecordingEngine {
  readonly layers = new Map<string, number[]>();
  restores = 0;
  clears = 0;
  /** Stamps' end x, negated for erase stamps. */
  stamp(layerId: string, stamps: Float32Array, count: number) {
    const list = this.layers.get(layerId) ?? [];
    for (let i = 0; i < count; i++)
      list.push(isEraseStamp(stamps, i) ? -stamps[i * STAMP_FLOATS + 3] : stamps[i * STAMP_FLOATS + 3]);
    this.layers.set(layerId, list);
  }
  clearLayer(layerId: string) {
    this.clears++;
    this.layers.set(layerId, []);
  }
  setLayers() {}
  flush() {}
  prepareReplay() {
    return true;
  }
  private readonly snapshots = new WeakMap<LayerSnapshot, number[]>();
  snapshotLayer(layerId: string): LayerSnapshot {
    const snapshot: LayerSnapshot = { targets: new Map() };
    this.snapshots.set(snapshot, [...(this.layers.get(layerId) ?? [])]);
    return snapshot;
  }
  restoreLayer(layerId: string, snapshot: LayerSnapshot) {
    this.restores++;
    this.layers.set(layerId, [...(this.snapshots.get(snapshot) ?? [])]);
  }
  disposeSnapshot() {}
  snapshotBytes() {
    return 0;
  }
}

function strokeSamples(x: number): Float64Array {
  const s = new Float64Array(2 * SAMPLE_STRIDE);
  s[0] = x;
  s[SAMPLE_STRIDE] = x;
  s[3 + 2] = s[SAMPLE_STRIDE + 3 + 2] = 1;
  return s;
}

describe('PaintSync', () => {
  function setup() {
    let clock = 0;
    const doc = new DrawingDocument({ ids: createIdFactory('t'), now: () => ++clock });
    const engine = new RecordingEngine();
    const sync = new PaintSync(doc, engine as unknown as PaintEngine);
    const add = (x: number) => {
      const id = doc.createId('stroke');
      doc.apply({
        type: 'addStroke',
        stroke: {
          id,
          layerId: doc.activeLayerId,
          color: [1, 0, 0],
          radius: 0.01,
          projection: 'spraycan',
          device: 'mouse',
          samples: strokeSamples(x),
        },
      });
      return id;
    };
    const expected = () => doc.getStrokes(doc.activeLayerId).flatMap((s) => [s.samples[0], s.samples[SAMPLE_STRIDE]]);
    return { doc, engine, sync, add, expected };
  }

  it('paints added strokes and rebuilds exactly after removals', () => {
    const { doc, engine, add, expected } = setup();
    const ids: StrokeId[] = [];
    for (let i = 0; i < 5; i++) ids.push(add(i));
    expect(engine.layers.get(doc.activeLayerId)).toEqual(expected());
    doc.apply({ type: 'removeStrokes', ids: [ids[2]] });
    expect(engine.layers.get(doc.activeLayerId)).toEqual(expected());
  });

  it('restarts rebuilds from a checkpoint: removing the newest stroke replays few strokes, not the document', () => {
    const { doc, engine, sync, add, expected } = setup();
    const ids: StrokeId[] = [];
    for (let i = 0; i < 5 * CHECKPOINT_EVERY + 3; i++) ids.push(add(i));
    doc.apply({ type: 'removeStrokes', ids: [ids[ids.length - 1]] });
    expect(engine.layers.get(doc.activeLayerId)).toEqual(expected());
    expect(engine.restores).toBe(1);
    expect(sync.lastReplayCount).toBeLessThanOrEqual(CHECKPOINT_EVERY);
    // Removing an old stroke invalidates the checkpoints after it: a full, still exact, rebuild.
    doc.apply({ type: 'removeStrokes', ids: [ids[3]] });
    expect(engine.layers.get(doc.activeLayerId)).toEqual(expected());
    expect(sync.lastReplayCount).toBe(doc.getStrokes(doc.activeLayerId).length);
  });

  it('strokes painted live are not painted twice', () => {
    const { doc, engine, sync } = setup();
    const id = doc.createId('stroke');
    engine.stamp(doc.activeLayerId, new Float32Array(STAMP_FLOATS * 2).fill(7), 2);
    sync.markLivePainted(id);
    doc.apply({
      type: 'addStroke',
      stroke: {
        id,
        layerId: doc.activeLayerId,
        color: [1, 0, 0],
        radius: 0.01,
        projection: 'spraycan',
        device: 'mouse',
        samples: strokeSamples(7),
      },
    });
    expect(engine.layers.get(doc.activeLayerId)).toEqual([7, 7]);
  });

  it('hidden strokes paint nothing, eraser strokes replay as erase stamps, curves never touch the paint', () => {
    const { doc, engine, add } = setup();
    const a = add(1);
    add(2);
    const layer = doc.activeLayerId;
    doc.apply({
      type: 'addStroke',
      stroke: {
        layerId: layer,
        color: [0, 0, 0],
        radius: 0.02,
        projection: 'spraycan',
        device: 'mouse',
        samples: strokeSamples(3),
        erase: true,
      },
    });
    expect(engine.layers.get(layer)).toEqual([1, 1, 2, 2, -3, -3]);
    const clears = engine.clears;
    doc.apply({ type: 'addCurve', curve: curveInput(layer) });
    doc.apply({ type: 'removeCurves', ids: [doc.getCurves()[0].id] });
    expect(engine.clears).toBe(clears);
    doc.apply({ type: 'setStrokesVisible', ids: [a], visible: false });
    expect(engine.layers.get(layer)).toEqual([2, 2, -3, -3]);
    doc.apply({ type: 'setStrokesVisible', ids: [a], visible: true });
    expect(engine.layers.get(layer)).toEqual([1, 1, 2, 2, -3, -3]);
  });

  it('after a lost context, repaintAll drops the checkpoints and replays every layer', () => {
    const { doc, engine, sync, add, expected } = setup();
    for (let i = 0; i < CHECKPOINT_EVERY + 2; i++) add(i);
    const restores = engine.restores;
    engine.layers.clear(); // what a context loss leaves
    sync.repaintAll();
    expect(engine.restores).toBe(restores);
    expect(engine.layers.get(doc.activeLayerId)).toEqual(expected());
    expect(sync.lastReplayCount).toBe(CHECKPOINT_EVERY + 2);
  });
});
