import { describe, expect, it } from 'vitest';
import { coordinateDecimals } from '../../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../../src/core/csv/parseStrokesCsv';
import { keyIndexOf } from '../../../src/core/curves/keyIndex';
import { DrawingDocument } from '../../../src/core/document/DrawingDocument';
import type { CurveId, LayerId, StrokeId } from '../../../src/core/document/ids';
import { createIdFactory } from '../../../src/core/document/ids';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { exportDocumentCsv } from '../../../src/core/export/documentCsv';
import { plainFrame } from '../../../src/core/georef/modelFrame';
import {
  MetricsPairCache,
  metricsPairing,
  metricsPairOfRecords,
  metricsPairsOf,
  metricsPairsOfDocument,
} from '../../../src/core/metrics/documentPairs';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';

/** The model's diagonal: 3 decimals in the CSV, so rounding shows. */
const D = 2.5;
const frame = { ...plainFrame('z'), offset: [100.25, -20.5, 3] as [number, number, number] };

/** A stroke along x at height `y` with samples whose coordinates have more digits than the CSV keeps. */
function samplesAt(y: number, n = 12): Float64Array {
  const samples = new Float64Array(n * SAMPLE_STRIDE);
  for (let i = 0; i < n; i++) {
    const b = i * SAMPLE_STRIDE;
    samples.set([i / (n - 1) + 1e-5 * Math.sin(i), y + 1.234567e-4 * i, 0.000123456], b + S.px);
    samples.set([0, 0, 1], b + S.nx);
    samples.set([Number.NaN, Number.NaN], b + S.u);
    samples.set([i / (n - 1), y, 1, 0.1234567, 0, -0.99], b + S.ox);
    samples[b + S.t] = 16 * i;
    samples[b + S.pressure] = 0.5;
  }
  return samples;
}

class Drawing {
  readonly doc = new DrawingDocument({ ids: createIdFactory('t'), now: () => 1000 });
  readonly layer = this.doc.activeLayerId;

  stroke(y: number, options: { layerId?: LayerId; erase?: boolean } = {}): StrokeId {
    const id = this.doc.createId('stroke');
    this.doc.apply({
      type: 'addStroke',
      stroke: {
        id,
        layerId: options.layerId ?? this.layer,
        color: [1, 0, 0],
        radius: 0.02,
        projection: 'spraycan',
        device: 'mouse',
        samples: samplesAt(y),
        erase: options.erase ?? false,
      },
    });
    return id;
  }

  curve(y: number, sourceStrokeId: StrokeId | null, layerId = this.layer): CurveId {
    const id = this.doc.createId('curve');
    const keys = new Float64Array(2 * KEY_STRIDE);
    keys.set([0.0000123, y + 0.0004567, 0.0001, 0, 0, 1, 0, 0], 0);
    keys.set([1.0000456, y + 0.0001234, 0.0001, 0, 0.3333333, 0.942809, 0, 1], KEY_STRIDE);
    const points = new Float64Array([
      0.0000123,
      y + 0.0004567,
      0.0001,
      0.5,
      y,
      0.0001,
      1.0000456,
      y + 0.0001234,
      0.0001,
    ]);
    this.doc.apply({
      type: 'addCurve',
      curve: {
        id,
        layerId,
        color: [0, 1, 0],
        width: 3,
        closed: false,
        smoothing: 'catmull-rom',
        keys,
        points,
        keyIndex: keyIndexOf(keys, points, 1e-9),
        sourceStrokeId,
      },
    });
    return id;
  }
}

/** Every case the rule decides: paired, stroke hidden, two curves, another layer, Tapline, eraser, removed stroke. */
function drawing() {
  const d = new Drawing();
  const paired = d.stroke(0.1);
  const pairedCurve = d.curve(0.1, paired);
  const hidden = d.stroke(0.2);
  const hiddenCurve = d.curve(0.2, hidden);
  d.doc.apply({ type: 'setStrokesVisible', ids: [hidden], visible: false });
  const twice = d.stroke(0.3);
  const twiceA = d.curve(0.3, twice);
  const twiceB = d.curve(0.31, twice);
  const other = d.doc.createId('layer');
  d.doc.apply({ type: 'addLayer', name: 'Other', id: other });
  const elsewhere = d.stroke(0.4);
  const elsewhereCurve = d.curve(0.4, elsewhere, other);
  d.curve(0.5, null);
  d.stroke(0.6, { erase: true });
  const removed = d.stroke(0.7);
  d.curve(0.7, removed);
  d.doc.apply({ type: 'removeStrokes', ids: [removed] });
  return { d, paired, pairedCurve, hidden, hiddenCurve, twiceA, twiceB, elsewhereCurve };
}

/** The stroke ids the exported strokes CSV holds with both stages: what `draw2vector metrics` pairs. */
function csvPairs(doc: DrawingDocument, includeHidden: boolean) {
  const text = exportDocumentCsv(doc.getSnapshot(), { includeHidden, frame, modelDiagonal: D });
  return [...parseStrokesCsv(text).strokes.values()].filter((s) => s.freehand && s.vector);
}

describe('the metrics pairing of a drawing', () => {
  it('pairs what the strokes CSV pairs, and says why the other curves with a stroke are not measured', () => {
    const { d, paired, pairedCurve, hiddenCurve, twiceA, twiceB, elsewhereCurve } = drawing();
    const visible = metricsPairing(d.doc, false);
    expect(visible.pairs.map((p) => [p.stroke.id, p.curve.id])).toEqual([[paired, pairedCurve]]);
    expect(visible.unpaired.map((u) => [u.curve.id, u.reason])).toEqual([
      [hiddenCurve, 'stroke-hidden'],
      [twiceA, 'several-curves'],
      [twiceB, 'several-curves'],
      [elsewhereCurve, 'other-layer'],
    ]);
    expect(csvPairs(d.doc, false).map((s) => s.id)).toEqual(visible.pairs.map((p) => p.stroke.id));
  });

  it('with Include hidden, also a curve whose stroke is hidden, as the CSV then writes it', () => {
    const { d, paired, hidden, hiddenCurve } = drawing();
    const all = metricsPairing(d.doc, true);
    expect(all.pairs.map((p) => p.stroke.id)).toEqual([paired, hidden]);
    expect(all.pairs[1].curve.id).toBe(hiddenCurve);
    expect(all.unpaired.map((u) => u.reason)).toEqual(['several-curves', 'several-curves', 'other-layer']);
    expect(csvPairs(d.doc, true).map((s) => s.id)).toEqual([paired, hidden]);
  });

  it('a layer of the same name counts as the same layer, as in the CSV (it holds layer names)', () => {
    const d = new Drawing();
    d.doc.apply({ type: 'renameLayer', id: d.layer, name: 'Rock' });
    const twin = d.doc.createId('layer');
    d.doc.apply({ type: 'addLayer', name: 'Rock', id: twin });
    const stroke = d.stroke(0.1);
    d.curve(0.1, stroke, twin);
    expect(metricsPairing(d.doc, false).pairs.map((p) => p.stroke.id)).toEqual([stroke]);
    expect(csvPairs(d.doc, false).map((s) => s.id)).toEqual([stroke]);
  });

  it('measures the coordinates the CSV holds: file space, rounded as written', () => {
    const { d } = drawing();
    const [pair] = metricsPairsOf(metricsPairing(d.doc, true).pairs, {
      offset: frame.offset,
      decimals: coordinateDecimals(D),
    });
    const fromCsv = csvPairs(d.doc, true).find((s) => s.id === pair.id)!;
    expect([...pair.freehand]).toEqual([...fromCsv.freehand!.points]);
    expect([...pair.rayDirections!]).toEqual([...fromCsv.freehand!.rayDirections!]);
    expect([...pair.vector.curve]).toEqual([...fromCsv.vector!.curve]);
    const keyPositions = [...pair.vector.keys].filter((_, i) => i % KEY_STRIDE < 3);
    expect(keyPositions).toEqual([...fromCsv.vector!.keys]);
    // metricsPairsOfDocument (the records given) keeps to the same rule.
    const written = metricsPairsOfDocument(d.doc.getStrokes(), d.doc.getCurves(), { offset: frame.offset });
    expect(written.map((p) => p.id)).toEqual(metricsPairing(d.doc, true).pairs.map((p) => p.stroke.id));
  });
});

describe('the metrics pair cache', () => {
  const options = { offset: frame.offset, decimals: coordinateDecimals(D) };

  it('gives the same pair for unchanged records, identical to a fresh one', () => {
    const { d } = drawing();
    const cache = new MetricsPairCache();
    const { pairs } = metricsPairing(d.doc, true);
    const first = cache.pairsOf(pairs, options);
    const again = cache.pairsOf(metricsPairing(d.doc, true).pairs, options);
    expect(again[0]).toBe(first[0]);
    expect(again[1]).toBe(first[1]);
    expect(first).toEqual(metricsPairsOf(pairs, options));
  });

  it('pairs a stroke again when its curve record changed, or the options did', () => {
    const { d, paired, pairedCurve } = drawing();
    const cache = new MetricsPairCache();
    const before = cache.pairsOf(metricsPairing(d.doc, false).pairs, options)[0];
    const record = d.doc.getCurve(pairedCurve)!;
    const points = record.points.slice();
    points[4] += 0.25;
    d.doc.apply({
      type: 'updateCurve',
      id: pairedCurve,
      changes: { points, keys: record.keys, keyIndex: record.keyIndex },
    });
    const after = cache.pairsOf(metricsPairing(d.doc, false).pairs, options)[0];
    expect(after).not.toBe(before);
    expect(after.id).toBe(paired);
    expect(after).toEqual(metricsPairOfRecords(d.doc.getStroke(paired)!, d.doc.getCurve(pairedCurve)!, options));
    expect(after.vector.curve[4]).not.toBe(before.vector.curve[4]);
    // Other decimals: other rounding, so another pair.
    const fine = cache.pairsOf(metricsPairing(d.doc, false).pairs, { ...options, decimals: 9 })[0];
    expect(fine).not.toBe(after);
    expect(fine).toEqual(
      metricsPairOfRecords(d.doc.getStroke(paired)!, d.doc.getCurve(pairedCurve)!, { ...options, decimals: 9 }),
    );
  });
});
