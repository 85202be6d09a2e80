import type { BufferGeometry } from 'three';
import type { Line2 } from 'three/addons/lines/Line2.js';
import type { LineSegments2 } from 'three/addons/lines/LineSegments2.js';
import type { BatchRange } from '../../../src/scene/curves/CurveBatches';
import type { CurveViews } from '../../../src/scene/curves/CurveViews';

/** How one curve is drawn now: in a merged batch or by its own line (colour linear, as the GPU gets it). */
export interface DrawnCurve {
  by: 'batch' | 'own';
  /** Its own line is drawn over its entry in a batch (the hovered curve; the selected one leaves its batch). */
  overBatch?: boolean;
  visible: boolean;
  width: number;
  color: [number, number, number];
  segments: number;
  /** x of its first segment's start, relative to the origin. */
  firstX: number;
}

/** Every curve the group draws, by id, after the pending batch rebuilds (the scene graph read back). */
export function drawnCurves(views: CurveViews, flush = true): Map<string, DrawnCurve> {
  if (flush) views.flush();
  const out = new Map<string, DrawnCurve>();
  const ownLines = new Set<string>();
  const inBatches = new Set<string>();
  for (const o of views.group.children) {
    const line = o as Line2;
    if (line.isLine2 && o.name.startsWith('curve:') && !o.name.endsWith(':overlay')) {
      const c = line.material.color;
      if (ownLines.has(o.name)) throw new Error(`${o.name} has two own lines`);
      ownLines.add(o.name);
      // The hovered curve's own, wider line draws over its batch's: that one is what shows.
      const under = inBatches.has(o.name);
      out.set(o.name, {
        by: 'own',
        overBatch: under,
        visible: o.visible,
        width: line.material.linewidth,
        color: [c.r, c.g, c.b],
        segments: line.geometry.getAttribute('instanceStart').count,
        firstX: line.geometry.getAttribute('instanceStart').getX(0),
      });
    } else if ((o as LineSegments2).isLineSegments2 && !line.isLine2 && o.name.startsWith('curves:')) {
      const batch = o as LineSegments2;
      const start = batch.geometry.getAttribute('instanceStart');
      const colors = batch.geometry.getAttribute('instanceColorStart');
      for (const r of batch.userData.ranges as BatchRange[]) {
        if (inBatches.has(r.id)) throw new Error(`${r.id} drawn twice in batches`);
        inBatches.add(r.id);
        const s = r.firstSegment;
        const own = out.get(r.id);
        if (own) {
          own.overBatch = true;
          continue;
        }
        out.set(r.id, {
          by: 'batch',
          overBatch: false,
          visible: o.visible,
          width: batch.material.linewidth,
          color: [colors.getX(s), colors.getY(s), colors.getZ(s)],
          segments: r.segments,
          firstX: start.getX(s),
        });
      }
    }
  }
  return out;
}

/** Merged lines in the group (each is one draw call). */
export function batchLines(views: CurveViews): LineSegments2[] {
  return views.group.children.filter(
    (o) => (o as LineSegments2).isLineSegments2 && !(o as Line2).isLine2,
  ) as LineSegments2[];
}

/** The ids of the curves drawn and visible. */
export function visibleIds(views: CurveViews): string[] {
  return [...drawnCurves(views)]
    .filter(([, d]) => d.visible)
    .map(([id]) => id)
    .sort();
}

/** Every geometry under the group, for dispose checks. */
export function geometriesOf(views: CurveViews): BufferGeometry[] {
  const out = new Set<BufferGeometry>();
  views.group.traverse((o) => {
    const g = (o as { geometry?: BufferGeometry }).geometry;
    if (g) out.add(g);
  });
  return [...out];
}
