/**
 * Curves on a real multi-mesh scan: the Mars terrain's 64 tiles, each its own mesh. A Tapline-style curve
 * whose keys sit on different tiles must be laid on the surface across tile borders, and the eraser and
 * the measurements must work there too.
 */
import { describe, expect, it } from 'vitest';
import { buildCurve } from '../../../src/core/curves/buildCurve';
import { eraseFromCurve } from '../../../src/core/curves/eraseCurve';
import { curveLength, enclosedArea } from '../../../src/core/curves/measure';
import { createSurfacePoint } from '../../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE, writeKey } from '../../../src/core/vectorize/types';
import { requireSharedModel } from '../../helpers/sharedModels';
import { loadTestSurface } from '../../helpers/surfaces';

const MARS = 'mars-landform-terrain/mars_terrain_lod3_merged.glb';

describe('curves across the tiles of the Mars terrain', () => {
  it('lays open and closed curves over several tiles on the surface; erases and measures them', async (ctx) => {
    const { surface, bounds, diagonal } = await loadTestSurface(requireSharedModel(ctx, MARS));
    // Keys: closest surface points to a loop over the middle of the terrain (x, z span most tiles).
    const [x0, , z0] = bounds.min;
    const [x1, y1, z1] = bounds.max;
    const loop: [number, number][] = [
      [0.25, 0.25],
      [0.75, 0.3],
      [0.7, 0.75],
      [0.3, 0.7],
    ];
    const keys = new Float64Array(loop.length * KEY_STRIDE);
    const hit = createSurfacePoint();
    const meshes = new Set<number>();
    loop.forEach(([u, w], k) => {
      expect(surface.closestPoint(x0 + u * (x1 - x0), y1, z0 + w * (z1 - z0), Number.POSITIVE_INFINITY, hit)).toBe(
        true,
      );
      writeKey(keys, k, hit);
      meshes.add(hit.mesh);
    });
    expect(meshes.size).toBeGreaterThan(1);

    const p = createSurfacePoint();
    const offSurface = (points: Float64Array) => {
      let worst = 0;
      for (let i = 0; i < points.length; i += 3) {
        surface.closestPoint(points[i], points[i + 1], points[i + 2], Number.POSITIVE_INFINITY, p);
        worst = Math.max(worst, Math.hypot(p.x - points[i], p.y - points[i + 1], p.z - points[i + 2]));
      }
      return worst;
    };
    for (const smoothing of ['none', 'catmull-rom'] as const) {
      const closed = buildCurve(keys, true, smoothing, surface, diagonal);
      expect(closed.closed).toBe(true);
      expect(offSurface(closed.points)).toBeLessThan(1e-4 * diagonal);
      const length = curveLength(closed.points);
      // The loop spans about half the terrain each way: its length is over the flat perimeter of its keys.
      expect(length).toBeGreaterThan(1.4 * (x1 - x0));
      const area = enclosedArea(closed.points, surface);
      expect(area.error).toBeUndefined();
      // Relief only adds area to the projection, and not much on this terrain.
      expect(area.area).toBeGreaterThanOrEqual(area.projectedArea);
      expect(area.area).toBeLessThan(1.5 * area.projectedArea);
    }

    const open = buildCurve(keys, false, 'catmull-rom', surface, diagonal);
    const mid = Math.floor(open.points.length / 6) * 3;
    const eraser = open.points.slice(mid, mid + 3);
    const cut = eraseFromCurve({ ...open, keys }, eraser, 0.02 * diagonal, surface);
    expect(cut?.pieces).toHaveLength(2);
    for (const piece of cut!.pieces) expect(offSurface(piece.points)).toBeLessThan(1e-4 * diagonal);
  });
});
