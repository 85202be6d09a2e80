import { describe, expect, it } from 'vitest';
import { buildCurve } from '../../src/core/curves/buildCurve';
import { curveLength } from '../../src/core/curves/measure';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { createIdFactory } from '../../src/core/document/ids';
import { S, SAMPLE_STRIDE } from '../../src/core/document/samples';
import { History } from '../../src/core/history/History';
import { PlaneSurface } from '../../src/core/surface/analyticSurfaces';
import { curveEraseOps } from '../../src/tools/curveEraser';

/** The plane z = 0 as a surface; straight curves along x. */
const plane = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });
const D = 10;

function lineKeys(xs: number[], y = 0): Float64Array {
  const keys = new Float64Array(xs.length * 8);
  xs.forEach((x, k) => {
    keys.set([x, y, 0, 0, 0, 1, 0, -1], k * 8);
  });
  return keys;
}

/** Eraser samples along a path of (x, y) points on the plane. */
function eraserSamples(path: [number, number][]): Float64Array {
  const samples = new Float64Array(path.length * SAMPLE_STRIDE);
  path.forEach(([x, y], i) => {
    samples[i * SAMPLE_STRIDE + S.px] = x;
    samples[i * SAMPLE_STRIDE + S.py] = y;
    samples[i * SAMPLE_STRIDE + S.nz] = 1;
  });
  return samples;
}

function setup() {
  const doc = new DrawingDocument({ ids: createIdFactory('e'), now: () => 5 });
  const history = new History(doc);
  const keys = lineKeys([0, 1, 2, 3, 4]);
  const built = buildCurve(keys, false, 'none', plane, D);
  doc.apply({
    type: 'addCurve',
    curve: {
      layerId: doc.activeLayerId,
      color: [0, 1, 0],
      width: 4,
      closed: false,
      smoothing: 'none',
      keys,
      points: built.points,
      keyIndex: built.keyIndex,
    },
  });
  return { doc, history, original: doc.getCurves()[0] };
}

describe('the eraser on curves', () => {
  it('splits a curve it crosses into two new curves, in one undoable change', () => {
    const { doc, history, original } = setup();
    const ops = curveEraseOps(
      doc,
      eraserSamples([
        [2, -1],
        [2, 1],
      ]),
      0.25,
      plane,
    );
    doc.apply(ops);
    const pieces = doc.getCurves();
    expect(pieces).toHaveLength(2);
    expect(pieces.map((c) => c.id)).not.toContain(original.id);
    const lengths = pieces.map((c) => curveLength(c.points)).sort();
    expect(lengths[0]).toBeCloseTo(1.75, 6);
    expect(lengths[1]).toBeCloseTo(1.75, 6);
    for (const c of pieces) expect(c).toMatchObject({ color: [0, 1, 0], width: 4, closed: false, smoothing: 'none' });
    history.undo();
    expect(doc.getCurves()).toEqual([original]);
  });

  it('leaves a curve the view hides (a study reference) alone: nothing out of sight is erased', () => {
    const { doc, original } = setup();
    const across = eraserSamples([
      [2, -1],
      [2, 1],
    ]);
    expect(curveEraseOps(doc, across, 0.25, plane, (id) => id === original.id)).toEqual([]);
    expect(curveEraseOps(doc, across, 0.25, plane, () => false)).not.toEqual([]);
  });

  it('removes a curve it covers entirely and leaves untouched curves alone', () => {
    const { doc, original } = setup();
    expect(
      curveEraseOps(
        doc,
        eraserSamples([
          [0, 3],
          [4, 3],
        ]),
        0.5,
        plane,
      ),
    ).toEqual([]);
    const all = curveEraseOps(
      doc,
      eraserSamples([
        [-1, 0],
        [5, 0],
      ]),
      0.5,
      plane,
    );
    expect(all).toEqual([{ type: 'removeCurves', ids: [original.id] }]);
  });

  it('skips hidden curves and curves on hidden layers', () => {
    const { doc, original } = setup();
    doc.apply({ type: 'updateCurve', id: original.id, changes: { visible: false } });
    const across = eraserSamples([
      [2, -1],
      [2, 1],
    ]);
    expect(curveEraseOps(doc, across, 0.25, plane)).toEqual([]);
    doc.apply([
      { type: 'updateCurve', id: original.id, changes: { visible: true } },
      { type: 'setLayerVisible', id: doc.activeLayerId, visible: false },
    ]);
    expect(curveEraseOps(doc, across, 0.25, plane)).toEqual([]);
  });
});

describe('the eraser on a followed curve', () => {
  it('keeps both pieces followed, with the curve’s cost settings', () => {
    const doc = new DrawingDocument({ ids: createIdFactory('f'), now: () => 5 });
    const keys = lineKeys([0, 1, 2, 3, 4]);
    const built = buildCurve(keys, false, 'none', plane, D);
    const follow = { measures: { darkness: 1 }, corridor: 0.02 };
    doc.apply({
      type: 'addCurve',
      curve: {
        layerId: doc.activeLayerId,
        color: [0, 1, 0],
        width: 4,
        closed: false,
        smoothing: 'follow',
        follow,
        keys,
        points: built.points,
        keyIndex: built.keyIndex,
      },
    });
    const ops = curveEraseOps(
      doc,
      eraserSamples([
        [2, -1],
        [2, 1],
      ]),
      0.25,
      plane,
    );
    doc.apply(ops);
    const pieces = doc.getCurves();
    expect(pieces).toHaveLength(2);
    for (const piece of pieces) expect([piece.smoothing, piece.follow]).toEqual(['follow', follow]);
  });
});
