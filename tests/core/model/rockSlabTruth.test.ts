import { createHash } from 'node:crypto';
import { BufferAttribute, BufferGeometry, Matrix4 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { beforeAll, describe, expect, it } from 'vitest';
import {
  atlasSizeM,
  type GeneratedMesh,
  generateRockSlab,
  resolveRockSlabOptions,
  STRATA_COLOURS,
} from '../../../src/core/model/rockSlab';
import {
  ROCK_DEFAULT_MIN_CONTRAST,
  ROCK_FAULT_NORMAL,
  rockSlabTruthTraces,
  type TruthTrace,
} from '../../../src/core/model/rockSlabTruth';
import { fitPlane, Y_UP_AXES } from '../../../src/core/orientation/planeFit';
import { createSurfacePoint } from '../../../src/core/surface/SurfaceQuery';
import { BvhSurfaceQuery } from '../../../src/scene/surface/BvhSurfaceQuery';
import { rockSlabSurface } from '../../helpers/surfaces';

const SPACING = 0.0005;

/** The generated rock with its texture, and its mesh's surface with a UV lookup at the closest point. */
class TexturedRock {
  readonly rock: GeneratedMesh;
  private readonly query: BvhSurfaceQuery;
  /** The BVH's (reordered) index: a SurfacePoint's face indexes it. */
  private readonly index: Uint32Array;
  private readonly hit = createSurfacePoint();

  constructor() {
    this.rock = generateRockSlab();
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(this.rock.positions, 3));
    geometry.setIndex(new BufferAttribute(this.rock.index.slice(), 1));
    geometry.boundsTree = new MeshBVH(geometry);
    this.index = geometry.index!.array as Uint32Array;
    this.query = new BvhSurfaceQuery([{ geometry, matrix: new Matrix4() }]);
  }

  /** The mesh's UV at the point closest to (x, y, z): its triangle's UVs, barycentric; and that point's normal. */
  closest(x: number, y: number, z: number): { u: number; v: number; distance: number; normal: number[] } {
    const h = this.hit;
    if (!this.query.closestPoint(x, y, z, 0.1, h)) throw new Error('no surface near the point');
    const p = this.rock.positions;
    const uv = this.rock.uvs;
    const [a, b, c] = [this.index[3 * h.face], this.index[3 * h.face + 1], this.index[3 * h.face + 2]];
    const e0 = [p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]];
    const e1 = [p[3 * c] - p[3 * a], p[3 * c + 1] - p[3 * a + 1], p[3 * c + 2] - p[3 * a + 2]];
    const e2 = [h.x - p[3 * a], h.y - p[3 * a + 1], h.z - p[3 * a + 2]];
    const dot = (s: number[], t: number[]) => s[0] * t[0] + s[1] * t[1] + s[2] * t[2];
    const [d00, d01, d11, d20, d21] = [dot(e0, e0), dot(e0, e1), dot(e1, e1), dot(e2, e0), dot(e2, e1)];
    const det = d00 * d11 - d01 * d01;
    const wb = (d11 * d20 - d01 * d21) / det;
    const wc = (d00 * d21 - d01 * d20) / det;
    const wa = 1 - wb - wc;
    return {
      u: wa * uv[2 * a] + wb * uv[2 * b] + wc * uv[2 * c],
      v: wa * uv[2 * a + 1] + wb * uv[2 * b + 1] + wc * uv[2 * c + 1],
      distance: Math.hypot(h.x - x, h.y - y, h.z - z),
      normal: [h.nx, h.ny, h.nz],
    };
  }

  /** The texel at (u, v) (row 0 at v = 0), sRGB bytes. */
  texel(u: number, v: number): [number, number, number] {
    const t = this.rock.texture!;
    const x = Math.min(t.width - 1, Math.max(0, Math.floor(u * t.width)));
    const y = Math.min(t.height - 1, Math.max(0, Math.floor(v * t.height)));
    const k = 4 * (y * t.width + x);
    return [t.data[k], t.data[k + 1], t.data[k + 2]];
  }

  /** Bilinear texture colour at (u, v), sRGB bytes. */
  bilinear(u: number, v: number, out: number[]): void {
    const t = this.rock.texture!;
    const fx = u * t.width - 0.5;
    const fy = v * t.height - 0.5;
    const x0 = Math.floor(fx);
    const y0 = Math.floor(fy);
    out.fill(0);
    for (const [dx, dy, w] of [
      [0, 0, (1 - (fx - x0)) * (1 - (fy - y0))],
      [1, 0, (fx - x0) * (1 - (fy - y0))],
      [0, 1, (1 - (fx - x0)) * (fy - y0)],
      [1, 1, (fx - x0) * (fy - y0)],
    ]) {
      const x = Math.min(t.width - 1, Math.max(0, x0 + dx));
      const y = Math.min(t.height - 1, Math.max(0, y0 + dy));
      const k = 4 * (y * t.width + x);
      for (let i = 0; i < 3; i++) out[i] += w * t.data[k + i];
    }
  }
}

const luminance = ([r, g, b]: number[]) => 0.2126 * r + 0.7152 * g + 0.0722 * b;

function polylineLength(p: Float64Array): number {
  let length = 0;
  for (let i = 3; i < p.length; i += 3) length += Math.hypot(p[i] - p[i - 3], p[i + 1] - p[i - 2], p[i + 2] - p[i - 1]);
  return length;
}

describe('rockSlabTruthTraces', () => {
  let traces: TruthTrace[];
  let fault: Float64Array;
  let contacts: TruthTrace[];
  beforeAll(() => {
    traces = rockSlabTruthTraces();
    const faults = traces.filter((t) => t.kind === 'fault');
    expect(faults).toHaveLength(1);
    fault = faults[0].points;
    contacts = traces.filter((t) => t.kind === 'contact');
  });

  it('leaves the generated rock bit-identical (hashes pinned before the truth tracer shared its evaluation)', () => {
    const rock = generateRockSlab({ cellSizeM: 0.04, textureSize: 128 });
    const hash = (a: ArrayBufferView) =>
      createHash('sha256')
        .update(new Uint8Array(a.buffer, a.byteOffset, a.byteLength))
        .digest('hex');
    expect(hash(rock.positions)).toBe('ca7570c81adaf69e4e9f85c7f00a64d4c5b07911bcfad7220daa8f8c3b603340');
    expect(hash(rock.normals)).toBe('35c2940a43f5ddb222b320f118155c9fd67672a801f94df1a2728ec3f7dd082f');
    expect(hash(rock.uvs)).toBe('f3d642164d1f47006a6dc2c32ae571b067a74c3998b491d3f04e0e5a8bd77c54');
    expect(hash(rock.index)).toBe('a16ac291b366d5d98852206240e4d227399e4629b9e7ac946a8556649a492e86');
    expect(hash(rock.texture!.data)).toBe('5605f006048aed4881d1b1371194174b56ca9d4329658e5ec475b7c151720926');
  });

  it('exports the fault as one closed loop around the slab and the strong contacts on both walls', () => {
    const loop = traces[0];
    expect(loop.kind).toBe('fault');
    expect(loop.closed).toBe(true);
    expect(fault.slice(-3)).toEqual(fault.slice(0, 3));
    // Front, top, back and base: about 2 × (1.35 + 0.45) m.
    expect(polylineLength(fault)).toBeGreaterThan(3.3);
    expect(polylineLength(fault)).toBeLessThan(3.6);
    expect(contacts.length).toBeGreaterThanOrEqual(12);
    for (const c of contacts) {
      expect(c.contrast).toBeGreaterThanOrEqual(ROCK_DEFAULT_MIN_CONTRAST);
      expect(Number.isInteger(c.band)).toBe(true);
      expect(polylineLength(c.points)).toBeGreaterThanOrEqual(0.05);
    }
    for (const wall of ['footwall', 'hangingWall'])
      expect(contacts.filter((c) => c.wall === wall).length).toBeGreaterThanOrEqual(6);
    // The weak pale-brown/brown contact (ΔE 14.9) is left out by default and comes back with a lower threshold.
    expect(contacts.some((c) => ((c.band! % 7) + 7) % 7 === 0)).toBe(false);
    const all = rockSlabTruthTraces({}, { minContrast: 10 });
    expect(all.some((c) => c.kind === 'contact' && ((c.band! % 7) + 7) % 7 === 0)).toBe(true);
  });

  it('spaces consecutive points at most 0.5 mm apart', () => {
    for (const t of traces) {
      const p = t.points;
      let longest = 0;
      for (let i = 3; i < p.length; i += 3)
        longest = Math.max(longest, Math.hypot(p[i] - p[i - 3], p[i + 1] - p[i - 2], p[i + 2] - p[i - 1]));
      expect(longest).toBeLessThanOrEqual(SPACING);
      expect(p.length / 3).toBeGreaterThan(polylineLength(p) / SPACING);
    }
  });

  it('is deterministic', () => {
    const again = rockSlabTruthTraces();
    expect(again.length).toBe(traces.length);
    for (let i = 0; i < traces.length; i++) expect(again[i].points).toEqual(traces[i].points);
  });

  it('lies on the generated mesh (rock-slab-hd, 1M triangles)', async () => {
    // The mesh interpolates the surface linearly over 3.85 mm cells: the fault's groove (curvature ≈ 100 /m)
    // and the ridged relief's creases put it up to about 0.4 mm off. At the base's relief step (y < 3 cm) the
    // trace bridges the step straight where the mesh bridges it with a row of triangles: up to 2 mm.
    const hd = await rockSlabSurface({ cellSizeM: 0.00385, textureSize: 0 });
    expect(hd.triangleCount).toBeGreaterThan(1_000_000);
    const hit = createSurfacePoint();
    let worst = 0;
    let worstAtStep = 0;
    for (const t of traces) {
      const p = t.points;
      for (let i = 0; i < p.length; i += 3) {
        expect(hd.surface.closestPoint(p[i], p[i + 1], p[i + 2], 0.05, hit)).toBe(true);
        const d = Math.hypot(hit.x - p[i], hit.y - p[i + 1], hit.z - p[i + 2]);
        if (p[i + 1] > 0.03) worst = Math.max(worst, d);
        else worstAtStep = Math.max(worstAtStep, d);
      }
    }
    expect(worst).toBeLessThan(0.0005);
    expect(worstAtStep).toBeLessThan(0.002);
  });

  describe('on the default rock’s texture', () => {
    let rock: TexturedRock;
    beforeAll(() => {
      rock = new TexturedRock();
    });

    it('is dark along the fault trace and not 2 cm to either side', () => {
      // The trace colour (0.08, 0.05, 0.04) has luminance 14.3 of 255; the darkest rock (deep hollow, dark
      // speckle, darkest stratum) stays above 45.
      const onTrace: number[] = [];
      const beside: number[] = [];
      for (let i = 3; i < fault.length - 3; i += 6) {
        const c = rock.closest(fault[i], fault[i + 1], fault[i + 2]);
        onTrace.push(luminance(rock.texel(c.u, c.v)));
        // Across the trace, in the surface: tangent × normal.
        const t = [fault[i + 3] - fault[i - 3], fault[i + 4] - fault[i - 2], fault[i + 5] - fault[i - 1]];
        const n = c.normal;
        const s = [t[1] * n[2] - t[2] * n[1], t[2] * n[0] - t[0] * n[2], t[0] * n[1] - t[1] * n[0]];
        const l = Math.hypot(s[0], s[1], s[2]);
        for (const side of [1, -1]) {
          const k = (side * 0.02) / l;
          const b = rock.closest(fault[i] + k * s[0], fault[i + 1] + k * s[1], fault[i + 2] + k * s[2]);
          beside.push(luminance(rock.texel(b.u, b.v)));
        }
      }
      expect(onTrace.length).toBeGreaterThan(1000);
      expect(Math.max(...onTrace)).toBeLessThan(25);
      expect(Math.min(...beside)).toBeGreaterThan(45);
    });

    it('puts each contact where the texture’s colour changes fastest across it', () => {
      // On the front and back faces (where the atlas' v runs up the slab, towards the next stratum), profiles
      // of the texture across each contact, ±30 mm in 1 mm steps, averaged along it so that speckle and
      // shading cancel, and taken along the two strata colours' difference. The blend's slope is within 4 % of
      // its peak over its middle 5 mm and texels are 3.3 mm, so where it changes fastest is measured as the
      // centroid of the slope above half its peak, and as where the colour is half-way: both within 1 mm
      // (measured: within 0.5 mm).
      const atlasM = atlasSizeM(resolveRockSlabOptions({})); // the atlas edge, metres of surface
      const farFromFault = (x: number, y: number, z: number) => {
        for (let i = 0; i < fault.length; i += 30)
          if (Math.hypot(fault[i] - x, fault[i + 1] - y, fault[i + 2] - z) < 0.05) return false;
        return true;
      };
      const colour = [0, 0, 0];
      let checked = 0;
      for (const contact of contacts) {
        const p = contact.points;
        const profile = Array.from({ length: 61 }, () => [0, 0, 0]);
        let samples = 0;
        for (let i = 30; i < p.length / 3 - 30; i += 20) {
          const [x, y, z] = [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
          if (Math.abs(z) < 0.19 || y < 0.1 || y > 1.05 || Math.abs(x) > 0.9 || !farFromFault(x, y, z)) continue;
          const c = rock.closest(x, y, z);
          const before = rock.closest(p[3 * i - 12], p[3 * i - 11], p[3 * i - 10]);
          const after = rock.closest(p[3 * i + 12], p[3 * i + 13], p[3 * i + 14]);
          let nu = -(after.v - before.v);
          let nv = after.u - before.u;
          const l = Math.hypot(nu, nv);
          if (nv < 0) [nu, nv] = [-nu, -nv];
          for (let k = -30; k <= 30; k++) {
            const o = (k * 0.001) / atlasM / l;
            rock.bilinear(c.u + o * nu, c.v + o * nv, colour);
            for (let j = 0; j < 3; j++) profile[k + 30][j] += colour[j];
          }
          samples++;
        }
        if (samples < 20) continue;
        checked++;
        // The colour along the strata's difference, and its change per millimetre.
        const lower = STRATA_COLOURS[((contact.band! % 7) + 7) % 7];
        const upper = STRATA_COLOURS[(((contact.band! + 1) % 7) + 7) % 7];
        const expected = [0, 1, 2].map((j) => upper[j] - lower[j]);
        const unit = expected.map((e) => e / Math.hypot(...expected));
        const along = profile.map((c) => (c[0] * unit[0] + c[1] * unit[1] + c[2] * unit[2]) / samples);
        const change = along.slice(1).map((v, k) => v - along[k]);
        const steepest = Math.max(...change);
        let weight = 0;
        let moment = 0;
        for (let k = 0; k < 60; k++) {
          if (change[k] < 0.5 * steepest) continue;
          weight += change[k];
          moment += change[k] * (k - 29.5);
        }
        const centroid = moment / weight;
        const half = 0.5 * (along[0] + along[60]);
        let crossing = Number.NaN;
        for (let k = 0; k < 60; k++)
          if (along[k] < half && along[k + 1] >= half)
            crossing = k - 30 + (half - along[k]) / (along[k + 1] - along[k]);
        const seen = [0, 1, 2].map((j) => (profile[55][j] - profile[5][j]) / samples);
        const cosine =
          (expected[0] * seen[0] + expected[1] * seen[1] + expected[2] * seen[2]) /
          (Math.hypot(...expected) * Math.hypot(...seen));
        expect(Math.abs(centroid)).toBeLessThan(1);
        expect(Math.abs(crossing)).toBeLessThan(1);
        expect(cosine).toBeGreaterThan(0.99);
      }
      expect(checked).toBeGreaterThanOrEqual(10);
    });
  });

  it('crosses from the front face onto the top face over the rounded edge', () => {
    // Front: z beyond the rounded edge's start (box z 0.155), top: y above it (box y 1.09), with relief.
    const region = (i: number) => {
      const [y, z] = [fault[i + 1], fault[i + 2]];
      if (z > 0.17 && y < 1.05) return 'front';
      if (y > 1.12 && z < 0.12) return 'top';
      if (y >= 1.05 && z >= 0.12) return 'edge';
      return 'other';
    };
    const sequence: string[] = [];
    for (let i = 0; i < fault.length; i += 3) {
      const r = region(i);
      if (sequence[sequence.length - 1] !== r) sequence.push(r);
    }
    const path = sequence.join(' ');
    expect(path.includes('front edge top') || path.includes('top edge front')).toBe(true);
  });

  it('fits the nominal fault plane: dip ≈ 60°, dip direction ≈ 98°', () => {
    const [nx, ny, nz] = ROCK_FAULT_NORMAL;
    const dip = (Math.acos(ny) * 180) / Math.PI;
    const dipDirection = (Math.atan2(nx, -nz) * 180) / Math.PI;
    expect(dip).toBeCloseTo(60.06, 1);
    expect(dipDirection).toBeCloseTo(97.94, 1);
    // The plane's 12 mm wobble over a 3.4 m loop tilts the best fit by well under a degree (measured: 0.1° in
    // dip, 0.7° in dip direction).
    const fit = fitPlane(fault, Y_UP_AXES);
    expect(fit.undefinedReason).toBeNull();
    expect(Math.abs(fit.dip - dip)).toBeLessThan(1);
    expect(Math.abs(fit.dipDirection - dipDirection)).toBeLessThan(1.5);
  });
});
