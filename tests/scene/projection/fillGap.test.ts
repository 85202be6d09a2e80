import { type BufferAttribute, Matrix4, PlaneGeometry, Ray, Vector2, Vector3 } from 'three';
import type { MeshBVH } from 'three-mesh-bvh';
import { beforeAll, describe, expect, it } from 'vitest';
import { createRandom } from '../../../src/core/math/random';
import { type LoadedModel, loadModel } from '../../../src/scene/loading/loadModel';
import { SurfaceHit } from '../../../src/scene/picking/SurfacePicker';
import { fillGap, MAX_GAP_POINTS } from '../../../src/scene/projection/fillGap';
import { SurfaceProjector } from '../../../src/scene/projection/SurfaceProjector';
import { nodeServices } from '../../helpers/nodeServices';
import { bvhMesh, distanceToSegment, expectFiniteHit, rootOf } from './helpers';

interface ChainPoint {
  point: Vector3;
  normal: Vector3;
  uv: Vector2;
  meshIndex: number;
  faceIndex: number;
}

function snapshot(hit: SurfaceHit): ChainPoint {
  expectFiniteHit(hit);
  return {
    point: hit.pointWorld.clone(),
    normal: hit.normalWorld.clone(),
    uv: hit.uv.clone(),
    meshIndex: hit.meshIndex,
    faceIndex: hit.faceIndex,
  };
}

/** Runs fillGap and returns the whole chain: from, the emitted points, to. */
function chain(projector: SurfaceProjector, from: SurfaceHit, to: SurfaceHit, step: number) {
  const points: ChainPoint[] = [snapshot(from)];
  const complete = fillGap(projector, from, to, step, (hit) => points.push(snapshot(hit)));
  points.push(snapshot(to));
  return { complete, points };
}

function maxLink(points: ChainPoint[]): number {
  let worst = 0;
  for (let i = 1; i < points.length; i++) worst = Math.max(worst, points[i].point.distanceTo(points[i - 1].point));
  return worst;
}

/** How far each point is from the mesh surface, by an independent closest-point query. */
function offSurface(model: LoadedModel, p: ChainPoint): number {
  const mesh = model.meshes[p.meshIndex];
  const local = p.point.clone().applyMatrix4(new Matrix4().copy(mesh.matrixWorld).invert());
  return (mesh.geometry.boundsTree as MeshBVH).closestPointToPoint(local)!.distance;
}

const STEP = 0.005; // brush radius 1 cm

describe('fillGap on the generated rock', () => {
  let model: LoadedModel;
  let projector: SurfaceProjector;
  const ray = new Ray();
  const pickAt = (origin: Vector3, direction: Vector3, out: SurfaceHit) => {
    ray.set(origin, direction);
    expect(projector.pick(ray, out)).toBe(true);
    return out;
  };
  beforeAll(async () => {
    model = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.03, textureSize: 0 } },
      nodeServices(),
    );
    projector = new SurfaceProjector(model.meshes, model.root);
  });

  it('links random front-face points 5–30 cm apart with on-surface points ≤ one step apart', () => {
    const random = createRandom(77);
    const from = new SurfaceHit();
    const to = new SurfaceHit();
    const forward = new Vector3(0, 0, -1);
    for (let pair = 0; pair < 40; pair++) {
      const x = (random() - 0.5) * 1.5;
      const y = 0.25 + random() * 0.65;
      const length = 0.05 + random() * 0.25;
      const angle = random() * 2 * Math.PI;
      pickAt(new Vector3(x, y, 3), forward, from);
      pickAt(new Vector3(x + length * Math.cos(angle), y + length * Math.sin(angle), 3), forward, to);
      const { complete, points } = chain(projector, from, to, STEP);
      expect(complete).toBe(true);
      expect(maxLink(points)).toBeLessThanOrEqual(STEP * (1 + 1e-6));
      const gap = from.pointWorld.distanceTo(to.pointWorld);
      expect(points.length - 2).toBeGreaterThanOrEqual(Math.ceil(gap / STEP) - 1);
      expect(points.length - 2).toBeLessThan((2 * gap) / STEP);
      for (const p of points) {
        expect(offSurface(model, p)).toBeLessThan(1e-6);
        // Near the straight segment (the relief is a few cm) and never on the back face (z ≈ −0.225).
        expect(distanceToSegment(p.point, from.pointWorld, to.pointWorld)).toBeLessThan(0.03);
        expect(p.point.z).toBeGreaterThan(0.15);
        expect(p.normal.z).toBeGreaterThan(0); // faces the front, like the ray hits
        expect(p.uv.y).toBeLessThan(0.5); // the front chart
      }
    }
  });

  it('crosses the rounded top edge and its UV seam from the front face to the top face', () => {
    const random = createRandom(78);
    const from = new SurfaceHit();
    const to = new SurfaceHit();
    for (let pair = 0; pair < 20; pair++) {
      const x = (random() - 0.5) * 1.5;
      pickAt(new Vector3(x, 0.92 + random() * 0.1, 3), new Vector3(0, 0, -1), from);
      pickAt(new Vector3(x + (random() - 0.5) * 0.2, 3, random() * 0.12), new Vector3(0, -1, 0), to);
      expect(from.uv.y).toBeLessThan(0.5); // front chart
      expect(to.uv.y).toBeGreaterThan(0.5); // top chart
      const { complete, points } = chain(projector, from, to, STEP);
      expect(complete).toBe(true);
      expect(maxLink(points)).toBeLessThanOrEqual(STEP * (1 + 1e-6));
      let seamCrossings = 0;
      for (let i = 0; i < points.length; i++) {
        const p = points[i];
        expect(offSurface(model, p)).toBeLessThan(1e-6);
        // It hugs the edge: near the polyline from → sharp box edge → to (rounding 7 cm, relief).
        const edge = new Vector3((from.pointWorld.x + to.pointWorld.x) / 2, to.pointWorld.y, from.pointWorld.z);
        const offPath = Math.min(
          distanceToSegment(p.point, from.pointWorld, edge),
          distanceToSegment(p.point, edge, to.pointWorld),
        );
        expect(offPath).toBeLessThan(0.05);
        // Between the two endpoints' faces: not down the front, not over to the back.
        expect(p.point.y).toBeGreaterThan(Math.min(from.pointWorld.y, to.pointWorld.y) - 0.02);
        expect(p.point.z).toBeGreaterThan(Math.min(from.pointWorld.z, to.pointWorld.z) - 0.02);
        // Outward normals all along (front +z, top +y, the edge in between).
        expect(p.normal.y + p.normal.z).toBeGreaterThan(0);
        if (i > 0 && points[i - 1].uv.y < 0.5 !== p.uv.y < 0.5) seamCrossings++;
      }
      expect(seamCrossings).toBe(1); // crossed the seam once and never went back
    }
  });

  it('stops at the point cap and rejects bad input without emitting', () => {
    const from = pickAt(new Vector3(-0.2, 0.5, 3), new Vector3(0, 0, -1), new SurfaceHit());
    const to = pickAt(new Vector3(0.2, 0.5, 3), new Vector3(0, 0, -1), new SurfaceHit());
    let count = 0;
    expect(fillGap(projector, from, to, 1e-5, () => count++)).toBe(false);
    expect(count).toBe(MAX_GAP_POINTS);
    count = 0;
    expect(fillGap(projector, from, to, 0.001, () => count++, 100)).toBe(false);
    expect(count).toBe(100);
    count = 0;
    for (const step of [Number.NaN, 0, -1, Number.POSITIVE_INFINITY]) {
      expect(fillGap(projector, from, to, step, () => count++)).toBe(false);
    }
    const broken = new SurfaceHit().copy(to);
    broken.pointWorld.x = Number.NaN;
    expect(fillGap(projector, from, broken, STEP, () => count++)).toBe(false);
    expect(count).toBe(0);
    // Already within one step: nothing to fill.
    expect(fillGap(projector, from, from, STEP, () => count++)).toBe(true);
    expect(count).toBe(0);
  });
});

describe('fillGap across meshes', () => {
  it('walks straight and evenly along a plane split into two meshes with different frames and UV charts', () => {
    // Two halves of one world plane z = 0.3: x < 0 and x > 0. The right half is built in another
    // local frame (rotated half a turn about z and offset) and has its own UV chart.
    const left = bvhMesh(new PlaneGeometry(1, 1, 10, 10).translate(-0.5, 0, 0));
    left.position.z = 0.3;
    const rightGeometry = new PlaneGeometry(1, 1, 13, 7);
    const uv = rightGeometry.getAttribute('uv') as BufferAttribute;
    for (let i = 0; i < uv.count; i++) uv.setXY(i, 0.5 + uv.getX(i) * 0.5, uv.getY(i) * 0.5);
    const right = bvhMesh(rightGeometry);
    right.rotation.z = Math.PI;
    right.position.set(0.5, 0, 0.3);
    const root = rootOf(left, right);
    const projector = new SurfaceProjector([left, right], root);
    const down = new Vector3(0, 0, -1);
    const from = new SurfaceHit();
    const to = new SurfaceHit();
    expect(projector.pick(new Ray(new Vector3(-0.31, -0.2, 2), down), from)).toBe(true);
    expect(projector.pick(new Ray(new Vector3(0.27, 0.13, 2), down), to)).toBe(true);
    expect(from.meshIndex).toBe(0);
    expect(to.meshIndex).toBe(1);
    const step = 0.01;
    const { complete, points } = chain(projector, from, to, step);
    expect(complete).toBe(true);
    const gap = from.pointWorld.distanceTo(to.pointWorld);
    const n = Math.ceil(gap / step);
    expect(points.length).toBe(n + 1); // n equal links
    let switches = 0;
    for (let i = 0; i < points.length; i++) {
      const p = points[i].point;
      // On the segment, at even spacing: the closed form on a plane.
      const expected = from.pointWorld.clone().lerp(to.pointWorld, i / n);
      expect(p.distanceTo(expected)).toBeLessThan(1e-9);
      expect(points[i].meshIndex).toBe(p.x < 0 ? 0 : 1);
      expect(Math.abs(points[i].normal.z)).toBeCloseTo(1, 9);
      expect(points[i].normal.z).toBeGreaterThan(0); // faces the ray side, like both endpoints
      // Each mesh's own UV chart, interpolated at the point.
      const expectedUV =
        p.x < 0 ? new Vector2(p.x + 1, p.y + 0.5) : new Vector2(0.5 + (1 - (p.x - 0.5 + 0.5)) * 0.5, (0.5 - p.y) * 0.5);
      if (i > 0 && i < n) expect(points[i].uv.distanceTo(expectedUV)).toBeLessThan(1e-6);
      if (i > 0 && points[i - 1].meshIndex !== points[i].meshIndex) switches++;
    }
    expect(switches).toBe(1);

    // Seen from below, the filled points' normals face down like the endpoints' (winding says up).
    const up = new Vector3(0, 0, 1);
    expect(projector.pick(new Ray(new Vector3(-0.31, -0.2, -2), up), from)).toBe(true);
    expect(projector.pick(new Ray(new Vector3(0.27, 0.13, -2), up), to)).toBe(true);
    const below = chain(projector, from, to, step);
    expect(below.complete).toBe(true);
    expect(below.points).toHaveLength(n + 1);
    for (const p of below.points) expect(p.normal.z).toBeCloseTo(-1, 9);
  });
});

describe('fillGap over a whole number of steps', () => {
  it('emits k − 1 points for a gap of k steps, never one at the endpoint (rounding either way)', () => {
    const plane = bvhMesh(new PlaneGeometry(4, 4, 8, 8));
    const projector = new SurfaceProjector([plane], rootOf(plane));
    const down = new Vector3(0, 0, -1);
    const from = new SurfaceHit();
    const to = new SurfaceHit();
    for (const step of [0.01, 0.02, 0.05, 0.1, 0.3]) {
      for (const k of [2, 3, 5, 7, 10]) {
        expect(projector.pick(new Ray(new Vector3(-1.3, 0.1, 2), down), from)).toBe(true);
        expect(projector.pick(new Ray(new Vector3(-1.3 + k * step, 0.1, 2), down), to)).toBe(true);
        const { complete, points } = chain(projector, from, to, step);
        expect(complete).toBe(true);
        expect(points.length, `step ${step}, ${k} steps`).toBe(k + 1);
        expect(points.at(-2)!.point.distanceTo(to.pointWorld), `step ${step}, ${k} steps`).toBeGreaterThan(step / 2);
      }
    }
  });
});
