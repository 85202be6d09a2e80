import { eraseFromCurve } from '../core/curves/eraseCurve';
import type { DocOp, DrawingDocument } from '../core/document/DrawingDocument';
import type { CurveId } from '../core/document/ids';
import type { SurfaceQuery } from '../core/surface/SurfaceQuery';
import { strokeInputFromSamples } from '../core/vectorize/strokeInput';

/**
 * The eraser's changes to curves: every visible curve on a visible layer that the eraser stroke touches is
 * removed, and what is left of it comes back as new curves (new ids: a split curve is new curves). Curves the
 * view `hides` (study references, out of sight) are left alone: nothing is erased that cannot be seen.
 */
export function curveEraseOps(
  doc: DrawingDocument,
  samples: Float64Array,
  radius: number,
  surface: SurfaceQuery,
  hides: (id: CurveId) => boolean = () => false,
): DocOp[] {
  const path = strokeInputFromSamples(samples).points;
  const ops: DocOp[] = [];
  for (const curve of doc.getCurves()) {
    if (!doc.isShown(curve) || hides(curve.id)) continue;
    const cut = eraseFromCurve(curve, path, radius, surface);
    if (!cut) continue;
    ops.push({ type: 'removeCurves', ids: [curve.id] });
    for (const piece of cut.pieces) {
      ops.push({
        type: 'addCurve',
        curve: {
          layerId: curve.layerId,
          color: curve.color,
          width: curve.width,
          closed: false,
          smoothing: curve.smoothing,
          // A followed curve's pieces stay followed, with its cost settings.
          follow: curve.follow,
          spline: curve.spline,
          keys: piece.keys,
          points: piece.points,
          keyIndex: piece.keyIndex,
          visible: true,
          createdAt: curve.createdAt,
        },
      });
    }
  }
  return ops;
}
