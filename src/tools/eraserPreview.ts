import { ErasePreview } from '../core/curves/erasePreview';
import type { DrawingDocument } from '../core/document/DrawingDocument';
import type { CurveId } from '../core/document/ids';
import { S, SAMPLE_STRIDE, type SampleBuffer } from '../core/document/samples';

/** Where the preview shows: each touched curve's kept parts in place of the curve, or nothing. */
export interface ErasePreviewView {
  setErasePreview(kept: ReadonlyMap<CurveId, readonly Float64Array[]> | null): void;
  /** Curves kept out of sight by the view (study references): the eraser leaves them alone. */
  hides?(id: CurveId): boolean;
}

/**
 * The vector eraser's live preview: while an eraser stroke is drawn, the curves it touches show only what
 * it will leave of them, as the paint under it disappears (the cut itself is made when the stroke ends, in
 * one undo step with its paint; core/curves/erasePreview.ts measures the same intervals). Feed it the
 * stroke's samples once per frame; it measures only the samples added since the last frame.
 */
export class EraserCurvePreview {
  private preview: ErasePreview | null = null;
  /** The stroke's points so far, xyz (grown, never shrunk, across strokes). */
  private points = new Float64Array(3 * 256);
  private count = 0;
  private readonly kept = new Map<CurveId, readonly Float64Array[]>();

  constructor(
    private readonly doc: DrawingDocument,
    private readonly view: ErasePreviewView,
  ) {}

  /** The eraser stroke's samples so far (null: no stroke), with its brush radius (model units). */
  frame(samples: SampleBuffer | null, radius: number): void {
    if (!samples) {
      this.end();
      return;
    }
    if (!this.preview) this.start(radius);
    const n = samples.length;
    if (n === this.count) return;
    this.append(samples, n);
    const curves = this.doc.getCurves().filter((c) => this.doc.isShown(c) && !this.view.hides?.(c.id));
    const grown = this.preview!.update(curves, this.points.subarray(0, this.count * 3));
    if (grown.length === 0) return;
    for (const id of grown) this.kept.set(id as CurveId, this.preview!.kept(id) ?? []);
    this.view.setErasePreview(this.kept);
  }

  /** The stroke ended (or was cancelled): the curves show as the document has them. */
  end(): void {
    if (!this.preview) return;
    this.preview = null;
    this.count = 0;
    if (this.kept.size > 0) this.view.setErasePreview(null);
    this.kept.clear();
  }

  private start(radius: number): void {
    this.preview = new ErasePreview(radius);
    this.count = 0;
    this.kept.clear();
  }

  private append(samples: SampleBuffer, n: number): void {
    if (this.points.length < n * 3) {
      const grown = new Float64Array(Math.max(n * 3, this.points.length * 2));
      grown.set(this.points.subarray(0, this.count * 3));
      this.points = grown;
    }
    const raw = samples.raw;
    for (let i = this.count; i < n; i++) {
      const o = i * SAMPLE_STRIDE;
      this.points[i * 3] = raw[o + S.px];
      this.points[i * 3 + 1] = raw[o + S.py];
      this.points[i * 3 + 2] = raw[o + S.pz];
    }
    this.count = n;
  }
}
