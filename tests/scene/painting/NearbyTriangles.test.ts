import { Box3, BufferAttribute, type BufferGeometry, SphereGeometry, Triangle, Vector3 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { describe, expect, it } from 'vitest';
import { NearbyTriangles } from '../../../src/scene/painting/NearbyTriangles';

/** Triangles (by their three vertex indices, sorted) that the box touches, by the exact SAT test. */
function bruteForce(geometry: BufferGeometry, box: Box3): Set<string> {
  const index = geometry.index!;
  const p = geometry.getAttribute('position');
  const tri = new Triangle();
  const hit = new Set<string>();
  for (let t = 0; t < index.count / 3; t++) {
    const v = [index.getX(3 * t), index.getX(3 * t + 1), index.getX(3 * t + 2)];
    tri.a.fromBufferAttribute(p, v[0]);
    tri.b.fromBufferAttribute(p, v[1]);
    tri.c.fromBufferAttribute(p, v[2]);
    if (box.intersectsTriangle(tri)) hit.add(key(v));
  }
  return hit;
}

function collected(nearby: NearbyTriangles): Set<string> {
  const out = new Set<string>();
  for (let t = 0; t < nearby.count; t++) out.add(key([...nearby.index.subarray(3 * t, 3 * t + 3)]));
  return out;
}

function key(v: number[]): string {
  return [...v].sort((a, b) => a - b).join(',');
}

function sphere(): BufferGeometry {
  const g = new SphereGeometry(1, 96, 64);
  return g;
}

describe('NearbyTriangles', () => {
  for (const indirect of [false, true]) {
    it(`finds every triangle a box touches, and few others (indirect: ${indirect})`, () => {
      const geometry = sphere();
      const bvh = new MeshBVH(geometry, { indirect });
      const nearby = new NearbyTriangles(bvh, geometry.index!.array, geometry.getAttribute('uv') as BufferAttribute, 4);
      const total = geometry.index!.count / 3;
      let seed = 7;
      const random = () => {
        seed = (seed * 16807) % 2147483647;
        return seed / 2147483647;
      };
      for (let q = 0; q < 40; q++) {
        const c = new Vector3(random() * 2 - 1, random() * 2 - 1, random() * 2 - 1).normalize();
        const h = 0.02 + random() * 0.1;
        const box = new Box3(c.clone().subScalar(h), c.clone().addScalar(h));
        nearby.invalidate();
        expect(nearby.query(box.min.x, box.min.y, box.min.z, box.max.x, box.max.y, box.max.z)).toBe(true);
        const exact = bruteForce(geometry, box);
        const got = collected(nearby);
        for (const t of exact) expect(got.has(t)).toBe(true);
        expect(got.size).toBeLessThan(Math.max(64, 4 * exact.size));
        expect(got.size).toBeLessThan(total / 4);
        // The UV rectangle covers every collected vertex.
        const uv = geometry.getAttribute('uv');
        for (let i = 0; i < 3 * nearby.count; i++) {
          const u = uv.getX(nearby.index[i]);
          const v = uv.getY(nearby.index[i]);
          expect(u >= nearby.uvRect[0] && u <= nearby.uvRect[2]).toBe(true);
          expect(v >= nearby.uvRect[1] && v <= nearby.uvRect[3]).toBe(true);
        }
      }
    });
  }

  it('also returns the triangles as a few runs of the index: the same triangles, merged, in order', () => {
    const geometry = sphere();
    const bvh = new MeshBVH(geometry);
    const index = geometry.index!.array;
    const uv = geometry.getAttribute('uv') as BufferAttribute;
    const copying = new NearbyTriangles(bvh, index, uv);
    const runsOnly = new NearbyTriangles(bvh, index, uv, 4096, false);
    expect(runsOnly.index.length).toBe(0);
    for (const box of [
      [0.9, -0.1, -0.1, 1.1, 0.1, 0.1],
      [-0.3, 0.8, -0.3, 0.3, 1.1, 0.3],
      [-2, -2, -2, 2, 2, 2],
    ]) {
      const [x0, y0, z0, x1, y1, z1] = box;
      copying.query(x0, y0, z0, x1, y1, z1);
      runsOnly.query(x0, y0, z0, x1, y1, z1);
      expect(runsOnly.count).toBe(copying.count);
      expect([...runsOnly.uvRect]).toEqual([...copying.uvRect]);
      // The runs, expanded through the geometry's index, are exactly the copied triangles.
      const fromRuns = new Set<string>();
      let total = 0;
      let end = -1;
      for (let r = 0; r < runsOnly.rangeCount; r++) {
        const first = runsOnly.ranges[2 * r];
        const count = runsOnly.ranges[2 * r + 1];
        // Sorted, and merged: a run never starts where the previous one ended.
        expect(first).toBeGreaterThan(end);
        end = first + count;
        total += count;
        for (let t = first; t < first + count; t++)
          fromRuns.add(key([index[3 * t], index[3 * t + 1], index[3 * t + 2]]));
      }
      expect(total).toBe(copying.count);
      expect(fromRuns).toEqual(collected(copying));
      expect(runsOnly.rangeCount).toBeLessThan(copying.count / 4);
    }
    // The whole sphere: one run.
    expect(runsOnly.rangeCount).toBe(1);
  });

  it('reuses the last triangles while the box stays inside the last query box', () => {
    const geometry = sphere();
    const bvh = new MeshBVH(geometry);
    const nearby = new NearbyTriangles(bvh, geometry.index!.array, geometry.getAttribute('uv') as BufferAttribute);
    expect(nearby.query(0.9, -0.1, -0.1, 1.1, 0.1, 0.1)).toBe(true);
    const count = nearby.count;
    expect(count).toBeGreaterThan(0);
    expect(nearby.query(0.95, -0.05, -0.05, 1.05, 0.05, 0.05)).toBe(false);
    expect(nearby.count).toBe(count);
    expect(nearby.query(0.95, -0.05, -0.05, 1.05, 0.15, 0.05)).toBe(true);
    expect(nearby.query(5, 5, 5, 6, 6, 6)).toBe(true);
    expect(nearby.count).toBe(0);
  });

  it('reads normalized (quantized) UVs through the attribute', () => {
    const geometry = sphere();
    const uv = geometry.getAttribute('uv');
    const q = new Uint16Array(uv.count * 2);
    for (let i = 0; i < uv.count; i++) {
      q[2 * i] = Math.round(uv.getX(i) * 65535);
      q[2 * i + 1] = Math.round(uv.getY(i) * 65535);
    }
    geometry.setAttribute('uv', new BufferAttribute(q, 2, true));
    const bvh = new MeshBVH(geometry);
    const nearby = new NearbyTriangles(bvh, geometry.index!.array, geometry.getAttribute('uv') as BufferAttribute);
    nearby.query(0.9, -0.1, -0.1, 1.1, 0.1, 0.1);
    expect(nearby.uvRect[0]).toBeGreaterThanOrEqual(0);
    expect(nearby.uvRect[2]).toBeLessThanOrEqual(1);
    expect(nearby.uvRect[2]).toBeGreaterThan(nearby.uvRect[0]);
  });
});
