import { describe, expect, it } from 'vitest';
import { boundsSize, inspectTriangleMesh } from '../../src/core/model/inspectMesh';
import { generateRockSlab, rockSlabCellSizeFor, rockSlabTriangleCount } from '../../src/core/model/rockSlab';

describe('generateRockSlab', () => {
  const slab = generateRockSlab({ cellSizeM: 0.05, textureSize: 64 });

  it('has the study model size and the promised triangle count', () => {
    const check = inspectTriangleMesh(slab.positions, slab.index);
    expect(check.triangleCount).toBe(rockSlabTriangleCount({ cellSizeM: 0.05 }));
    expect(check.nonFiniteVertexCount).toBe(0);
    expect(check.outOfRangeIndexCount).toBe(0);
    expect(check.degenerateTriangleCount).toBe(0);
    const [w, h, d] = boundsSize(check.bounds!);
    // Relief adds a few centimetres around the 2 × 1.16 × 0.45 m box.
    expect(w).toBeGreaterThan(1.95);
    expect(w).toBeLessThan(2.1);
    expect(h).toBeGreaterThan(1.12);
    expect(h).toBeLessThan(1.22);
    expect(d).toBeGreaterThan(0.4);
    expect(d).toBeLessThan(0.52);
    expect(check.bounds!.min[1]).toBeGreaterThan(-0.03);
  });

  it('winds every triangle outwards and its normals agree with the winding', () => {
    const { positions: p, index, normals } = slab;
    let inward = 0;
    for (let t = 0; t < index.length; t += 3) {
      const [a, b, c] = [index[t], index[t + 1], index[t + 2]];
      const e1 = [p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]];
      const e2 = [p[3 * c] - p[3 * a], p[3 * c + 1] - p[3 * a + 1], p[3 * c + 2] - p[3 * a + 2]];
      const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      const out = [p[3 * a], p[3 * a + 1] - 0.58, p[3 * a + 2]];
      if (n[0] * out[0] + n[1] * out[1] + n[2] * out[2] <= 0) inward++;
      if (n[0] * normals[3 * a] + n[1] * normals[3 * a + 1] + n[2] * normals[3 * a + 2] <= 0) inward++;
    }
    expect(inward).toBe(0);
  });

  it('keeps UVs inside the atlas and is deterministic', () => {
    for (const x of slab.uvs) {
      expect(x).toBeGreaterThanOrEqual(0);
      expect(x).toBeLessThanOrEqual(1);
    }
    const again = generateRockSlab({ cellSizeM: 0.05, textureSize: 64 });
    expect(again.positions).toEqual(slab.positions);
    expect(again.texture!.data).toEqual(slab.texture!.data);
  });

  it('paints a dark fault trace across the front face', () => {
    const tex = slab.texture!;
    let dark = 0;
    for (let i = 0; i < tex.data.length; i += 4) if (tex.data[i] < 40) dark++;
    expect(dark).toBeGreaterThan(10);
  });

  it('sizes its grid for a requested triangle count', () => {
    const cell = rockSlabCellSizeFor(1_000_000);
    const count = rockSlabTriangleCount({ cellSizeM: cell });
    expect(count).toBeGreaterThan(900_000);
    expect(count).toBeLessThan(1_100_000);
  });
});
