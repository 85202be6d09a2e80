import { describe, expect, it } from 'vitest';
import type { CurveId } from '../../src/core/document/ids';
import { S, SAMPLE_STRIDE, SampleBuffer } from '../../src/core/document/samples';
import { EraserCurvePreview } from '../../src/tools/eraserPreview';
import { curveInput, testDocument } from '../core/document/fixtures';

/** A straight curve along x from 0 to 1 at y = z = 0 (11 points, keys at its ends). */
function lineCurve() {
  const points = new Float64Array(Array.from({ length: 11 }, (_, i) => [i / 10, 0, 0]).flat());
  const keys = new Float64Array(16);
  keys.set([0, 0, 0, 0, 0, 1, 0, 0], 0);
  keys.set([1, 0, 0, 0, 0, 1, 0, 0], 8);
  return { points, keys, keyIndex: Int32Array.from([0, 10]) };
}

function appendSample(buffer: SampleBuffer, x: number, y: number): void {
  const o = buffer.appendSlot();
  buffer.raw.fill(0, o, o + SAMPLE_STRIDE);
  buffer.raw[o + S.px] = x;
  buffer.raw[o + S.py] = y;
  buffer.raw[o + S.nz] = 1;
}

describe('EraserCurvePreview (the eraser stroke shows live what it will leave of the curves)', () => {
  it('shows the kept parts of the touched curves as the stroke grows, and nothing once it ends', () => {
    const doc = testDocument();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, lineCurve()) });
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId) }); // elsewhere (x ≈ 1, y ≈ 2, z = 3)
    const [line] = doc.getCurves();
    const shown: (ReadonlyMap<CurveId, readonly Float64Array[]> | null)[] = [];
    const preview = new EraserCurvePreview(doc, { setErasePreview: (kept) => shown.push(kept && new Map(kept)) });
    const samples = new SampleBuffer(4);
    // Down far from the line: nothing to show yet.
    appendSample(samples, 0.5, 0.5);
    preview.frame(samples, 0.05);
    expect(shown).toEqual([]);
    // Across the line at x = 0.5 (y from 0.5 to −0.5), a few samples per frame.
    for (const y of [0.25, 0, -0.25, -0.5]) {
      appendSample(samples, 0.5, y);
      preview.frame(samples, 0.05);
    }
    const last = shown.at(-1)!;
    expect([...last.keys()]).toEqual([line.id]);
    const [left, right] = last.get(line.id)!;
    expect(left[0]).toBe(0);
    expect(left.at(-3)).toBeCloseTo(0.45, 9);
    expect(right[0]).toBeCloseTo(0.55, 9);
    expect(right.at(-3)).toBe(1);
    // The same samples again: nothing new to measure or show.
    const count = shown.length;
    preview.frame(samples, 0.05);
    expect(shown.length).toBe(count);
    // The stroke ended: the curves show as the document has them.
    preview.frame(null, 0.05);
    expect(shown.at(-1)).toBeNull();
  });

  it('leaves hidden curves alone', () => {
    const doc = testDocument();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, { ...lineCurve(), visible: false }) });
    const shown: unknown[] = [];
    const preview = new EraserCurvePreview(doc, { setErasePreview: (kept) => shown.push(kept) });
    const samples = new SampleBuffer(4);
    appendSample(samples, 0.5, 0.5);
    appendSample(samples, 0.5, -0.5);
    preview.frame(samples, 0.05);
    preview.frame(null, 0.05);
    expect(shown).toEqual([]);
  });

  it('leaves curves the view hides alone (study references)', () => {
    const doc = testDocument();
    doc.apply({ type: 'addCurve', curve: curveInput(doc.activeLayerId, lineCurve()) });
    const [line] = doc.getCurves();
    const shown: unknown[] = [];
    const view = { setErasePreview: (kept: unknown) => shown.push(kept), hides: (id: CurveId) => id === line.id };
    const preview = new EraserCurvePreview(doc, view);
    const samples = new SampleBuffer(4);
    appendSample(samples, 0.5, 0.5);
    appendSample(samples, 0.5, -0.5);
    preview.frame(samples, 0.05);
    preview.frame(null, 0.05);
    expect(shown).toEqual([]);
  });
});
