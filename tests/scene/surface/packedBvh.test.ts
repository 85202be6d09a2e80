/**
 * PackedBvh's own traversals against three-mesh-bvh's: thousands of seeded queries per BVH layout
 * (plain, indirect, with groups = several roots, both, non-indexed, a real multi-mesh scan), which
 * must give the same faces, points and distances. Allocation is measured in the projection bench,
 * not here.
 */
import {
  Box3,
  BufferAttribute,
  BufferGeometry,
  DoubleSide,
  InterleavedBuffer,
  InterleavedBufferAttribute,
  SphereGeometry,
  Vector3,
} from 'three';
import { type HitPointInfo, MeshBVH } from 'three-mesh-bvh';
import { describe, expect, it } from 'vitest';
import { loadModelFile } from '../../../src/cli/loadModelFile';
import { createRandom, type Random } from '../../../src/core/math/random';
import { generateRockSlab } from '../../../src/core/model/rockSlab';
import { packedNodesOf } from '../../../src/core/surface/bvhNodes';
import { BvhHit, ClosestPointQuery, PackedBvh, RayQuery } from '../../../src/scene/surface/packedBvh';
import { requireSharedModel } from '../../helpers/sharedModels';

const MARS = 'mars-landform-terrain/mars_terrain_lod3_merged.glb';

/** The generated rock (≈ 38k triangles), optionally cut into index groups (one BVH root each). */
function rockGeometry(groups = 0): BufferGeometry {
  const rock = generateRockSlab({ cellSizeM: 0.02, textureSize: 0 });
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new BufferAttribute(rock.positions, 3));
  geometry.setIndex(new BufferAttribute(rock.index, 1));
  const triangles = rock.index.length / 3;
  for (let g = 0; g < groups; g++) {
    const start = 3 * Math.floor((g * triangles) / groups);
    const end = 3 * Math.floor(((g + 1) * triangles) / groups);
    geometry.addGroup(start, end - start, g);
  }
  return geometry;
}

interface Tally {
  queries: number;
  hits: number;
  misses: number;
  /** Results whose point, distance and face are bit for bit three-mesh-bvh's. */
  identical: number;
  /** Same distance, another face (an exact tie: either is right). */
  ties: number;
}

function tally(): Tally {
  return { queries: 0, hits: 0, misses: 0, identical: 0, ties: 0 };
}

function expectSameHit(hit: BvhHit, point: Vector3, distance: number, face: number, t: Tally): void {
  const scale = 1 + point.length();
  expect(hit.point.distanceTo(point)).toBeLessThanOrEqual(1e-9 * scale);
  expect(Math.abs(hit.distance - distance)).toBeLessThanOrEqual(1e-9 * scale);
  if (hit.faceIndex !== face) {
    expect(hit.distance).toBe(distance);
    t.ties++;
  } else if (hit.point.equals(point) && hit.distance === distance) {
    t.identical++;
  }
}

/** A random point in `box` grown by `margin` on every side. */
function pointNear(random: Random, box: Box3, margin: number, out = new Vector3()): Vector3 {
  return out.set(
    box.min.x - margin + random() * (box.max.x - box.min.x + 2 * margin),
    box.min.y - margin + random() * (box.max.y - box.min.y + 2 * margin),
    box.min.z - margin + random() * (box.max.z - box.min.z + 2 * margin),
  );
}

function compareClosest(bvh: MeshBVH, seed: number, count: number, t: Tally): void {
  const packed = new PackedBvh(bvh);
  const box = bvh.getBoundingBox(new Box3());
  const diagonal = box.getSize(new Vector3()).length();
  const random = createRandom(seed);
  const info: HitPointInfo = { point: new Vector3(), distance: 0, faceIndex: 0 };
  const hit = new BvhHit();
  const query = new ClosestPointQuery();
  const p = query.point;
  for (let q = 0; q < count; q++) {
    pointNear(random, box, 0.2 * diagonal, p);
    const kind = q % 4;
    // Unbounded; bounded (often nothing that close); tiny; zero (nothing unless on the surface).
    const max = kind === 0 ? Infinity : kind === 1 ? random() * 0.1 * diagonal : kind === 2 ? 1e-4 * diagonal : 0;
    const expected = bvh.closestPointToPoint(p, info, 0, max);
    // three-mesh-bvh may return a triangle beyond the limit (it only prunes boxes by it): not a result here.
    const within = expected !== null && expected.point.distanceToSquared(p) <= max * max;
    query.maxDistance = max;
    const found = packed.closestPoint(query, hit);
    t.queries++;
    expect(found).toBe(within);
    if (!within) {
      t.misses++;
      continue;
    }
    t.hits++;
    expectSameHit(hit, expected.point, expected.distance, expected.faceIndex, t);
  }
}

const AXES = [
  [1, 0, 0],
  [-1, 0, 0],
  [0, 1, 0],
  [0, -1, 0],
  [0, 0, 1],
  [0, 0, -1],
  [Math.SQRT1_2, -Math.SQRT1_2, 0],
  [0, Math.SQRT1_2, Math.SQRT1_2],
  [-0.6, 0, 0.8],
];

/**
 * Rays of five kinds: from outside the box at it; from inside the box (inside many node boxes);
 * axis-parallel or with one zero component, from random points and from vertices (so the origin
 * lies on node bounds: the slab test's 0 · ∞); with random near/far; with a non-unit direction.
 */
function compareRays(bvh: MeshBVH, seed: number, count: number, t: Tally): void {
  const packed = new PackedBvh(bvh);
  const box = bvh.getBoundingBox(new Box3());
  const diagonal = box.getSize(new Vector3()).length();
  const center = box.getCenter(new Vector3());
  const position = bvh.geometry.getAttribute('position');
  const random = createRandom(seed);
  const hit = new BvhHit();
  const query = new RayQuery();
  const ray = query.ray;
  const target = new Vector3();
  for (let q = 0; q < count; q++) {
    const kind = q % 5;
    let near = 0;
    let far = Infinity;
    if (kind === 0 || kind === 3) {
      ray.origin
        .set(random() - 0.5, random() - 0.5, random() - 0.5)
        .normalize()
        .multiplyScalar(diagonal)
        .add(center);
      pointNear(random, box, 0, target);
      ray.direction.subVectors(target, ray.origin).normalize();
      if (kind === 3) {
        near = random() * diagonal;
        far = near + random() * diagonal;
      }
    } else if (kind === 1) {
      pointNear(random, box, 0, ray.origin);
      ray.direction.set(random() - 0.5, random() - 0.5, random() - 0.5).normalize();
    } else if (kind === 2) {
      const axis = AXES[Math.floor(random() * AXES.length)];
      if (random() < 0.5) pointNear(random, box, 0.05 * diagonal, ray.origin);
      else ray.origin.fromBufferAttribute(position, Math.floor(random() * position.count));
      ray.direction.fromArray(axis);
    } else {
      pointNear(random, box, 0.3 * diagonal, ray.origin);
      ray.direction.set(random() - 0.5, random() - 0.5, random() - 0.5).multiplyScalar(0.1 + 3 * random());
    }
    const expected = bvh.raycastFirst(ray, DoubleSide, near, far);
    query.near = near;
    query.far = far;
    const found = packed.raycastFirst(query, hit);
    t.queries++;
    expect(found).toBe(expected !== null);
    if (!expected) {
      t.misses++;
      continue;
    }
    t.hits++;
    expectSameHit(hit, expected.point, expected.distance, expected.faceIndex!, t);
  }
}

function expectMostlyIdentical(t: Tally): void {
  expect(t.hits).toBeGreaterThan(t.queries / 10);
  expect(t.misses).toBeGreaterThan(t.queries / 50);
  expect(t.identical + t.ties).toBe(t.hits);
}

const LAYOUTS = [
  { name: 'rock', groups: 0, indirect: false, roots: 1 },
  { name: 'rock, indirect', groups: 0, indirect: true, roots: 1 },
  { name: 'rock with 3 groups', groups: 3, indirect: false, roots: 3 },
  // (An indirect BVH ignores groups: one root over every triangle.)
  { name: 'rock with 3 groups, indirect', groups: 3, indirect: true, roots: 1 },
];

describe('PackedBvh against three-mesh-bvh', () => {
  for (const layout of LAYOUTS) {
    describe(layout.name, () => {
      const bvh = new MeshBVH(rockGeometry(layout.groups), { indirect: layout.indirect });

      it('reads the BVH directly, with every root', () => {
        expect(new PackedBvh(bvh).direct).toBe(true);
        expect(packedNodesOf(bvh)).toHaveLength(layout.roots);
      });

      it('finds the same closest points, within a limit or not', () => {
        const t = tally();
        compareClosest(bvh, 31, 3000, t);
        expectMostlyIdentical(t);
      });

      it('finds the same first ray hits (inside boxes, axis-parallel, near/far)', () => {
        const t = tally();
        compareRays(bvh, 32, 4000, t);
        expectMostlyIdentical(t);
      });
    });
  }

  it('a non-indexed geometry with an indirect BVH', () => {
    const geometry = new SphereGeometry(1, 48, 32).toNonIndexed();
    const bvh = new MeshBVH(geometry, { indirect: true });
    expect(new PackedBvh(bvh).direct).toBe(true);
    const t = tally();
    compareClosest(bvh, 41, 1000, t);
    compareRays(bvh, 42, 1000, t);
    expectMostlyIdentical(t);
  });

  it('falls back to three-mesh-bvh for interleaved positions, with the same results', () => {
    const sphere = new SphereGeometry(1, 24, 16);
    const plain = sphere.getAttribute('position');
    const data = new Float32Array(plain.count * 4);
    for (let i = 0; i < plain.count; i++) {
      data[4 * i] = plain.getX(i);
      data[4 * i + 1] = plain.getY(i);
      data[4 * i + 2] = plain.getZ(i);
    }
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new InterleavedBufferAttribute(new InterleavedBuffer(data, 4), 3, 0));
    geometry.setIndex(sphere.index);
    const bvh = new MeshBVH(geometry);
    expect(new PackedBvh(bvh).direct).toBe(false);
    const t = tally();
    compareClosest(bvh, 51, 400, t);
    compareRays(bvh, 52, 400, t);
    expectMostlyIdentical(t);
  });

  it('on every tile of the Mars terrain scan', async (ctx) => {
    const { model } = await loadModelFile(requireSharedModel(ctx, MARS));
    expect(model.meshes.length).toBeGreaterThan(1);
    const t = tally();
    let direct = 0;
    model.meshes.forEach((mesh, i) => {
      const bvh = mesh.geometry.boundsTree as MeshBVH;
      if (new PackedBvh(bvh).direct) direct++;
      compareClosest(bvh, 100 + i, 60, t);
      compareRays(bvh, 200 + i, 60, t);
    });
    expect(direct).toBe(model.meshes.length);
    expectMostlyIdentical(t);
  });
});
