/**
 * The projector's crossings between world and model units at the ends of the display scales the app produces
 * (Mars's XR placement, 0.005, and 2×): its closest points against BvhSurfaceQuery's model-space ones (one
 * implementation, two frames), `maxJump` (a hand's length: world units at any scale), and transforms read
 * after a placement change that nothing has rendered yet.
 */
import { Matrix4, PlaneGeometry, Ray, Vector3 } from 'three';
import { beforeAll, describe, expect, it } from 'vitest';
import { createRandom } from '../../../src/core/math/random';
import { createSurfacePoint } from '../../../src/core/surface/SurfaceQuery';
import { type LoadedModel, loadModel } from '../../../src/scene/loading/loadModel';
import { SurfaceHit } from '../../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../../src/scene/projection/SurfaceProjector';
import { BvhSurfaceQuery } from '../../../src/scene/surface/BvhSurfaceQuery';
import { nodeServices } from '../../helpers/nodeServices';
import { MARS_SCALE, placeAt } from '../../helpers/placement';
import { bvhMesh, rootOf } from './helpers';

describe.each([MARS_SCALE, 2])('SurfaceProjector at display scale %s', (scale) => {
  let rock: LoadedModel;
  let surface: BvhSurfaceQuery;
  beforeAll(async () => {
    rock = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.03, textureSize: 0 } },
      nodeServices(),
    );
    surface = BvhSurfaceQuery.fromModel(rock);
  });

  it('finds the closest point BvhSurfaceQuery finds in model space, its limit and distance scaled', () => {
    const placement = placeAt(rock.root, scale);
    try {
      const projector = new SurfaceProjector(rock.meshes, rock.root);
      expect(projector.worldPerModel).toBeCloseTo(scale, 12);
      const random = createRandom(7);
      const expected = createSurfacePoint();
      const hit = new SurfaceHit();
      for (let i = 0; i < 300; i++) {
        const p = [(random() - 0.5) * 2.6, random() * 1.4 - 0.1, (random() - 0.5) * 0.8];
        expect(surface.closestPoint(p[0], p[1], p[2], Infinity, expected)).toBe(true);
        const d = Math.hypot(expected.x - p[0], expected.y - p[1], expected.z - p[2]);
        const world = placement.toWorld(p[0], p[1], p[2]);
        // A limit half the distance finds nothing; twice the distance finds the same point.
        expect(projector.closestPoint(world, hit, 0.5 * d * scale), `#${i}`).toBe(false);
        expect(projector.closestPoint(world, hit, 2 * d * scale), `#${i}`).toBe(true);
        // The same point (its face may be the neighbour across an edge or vertex it lies on: a tie).
        expect(hit.meshIndex).toBe(expected.mesh);
        expect(hit.pointModel.distanceTo(new Vector3(expected.x, expected.y, expected.z))).toBeLessThan(1e-9);
        expect(hit.distance / scale).toBeCloseTo(d, 9);
      }
    } finally {
      placement.restore();
    }
  });

  it('keeps maxJump in world units: a hand lifted past it pauses mimicry whatever the scale', () => {
    // Large enough (60 model units) for 11 cm of hand motion at Mars's scale.
    const mesh = bvhMesh(new PlaneGeometry(60, 60, 30, 30));
    const root = rootOf(mesh);
    const placement = placeAt(root, scale);
    const projector = new SurfaceProjector([mesh], root, { maxJump: 0.1 });
    const normal = placement.directionToWorld(0, 0, 1);
    const along = placement.directionToWorld(1, 0, 0);
    const start = placement.toWorld(-0.2, 0, 0);
    const down = new Ray(start.clone().addScaledVector(normal, 0.5), normal.clone().negate());
    const hit = new SurfaceHit();
    // Lifted in one frame by 5 cm (world) and moved 0.1 model units: within maxJump, the stroke goes on.
    const lift = (height: number) =>
      start
        .clone()
        .addScaledVector(normal, 0.01 + height)
        .addScaledVector(along, 0.1 * scale);
    expect(projector.beginStroke('mimicry', down, hit, start.clone().addScaledVector(normal, 0.01))).toBe(true);
    expect(projector.continueStroke(null, hit, lift(0.05))).toBe(true);
    expect(hit.pointModel.distanceTo(new Vector3(-0.1, 0, 0))).toBeLessThan(1e-6);
    // By 15 cm: past maxJump, paused.
    expect(projector.beginStroke('mimicry', down, hit, start.clone().addScaledVector(normal, 0.01))).toBe(true);
    expect(projector.continueStroke(null, hit, lift(0.15))).toBe(false);
    // A fast move of 11 cm along the surface (more than maxJump) that ends 3 cm over it: the stroke goes on.
    expect(projector.beginStroke('mimicry', down, hit, start.clone())).toBe(true);
    expect(
      projector.continueStroke(null, hit, start.clone().addScaledVector(along, 0.11).addScaledVector(normal, 0.03)),
    ).toBe(true);
    expect(hit.distance).toBeCloseTo(0.03, 9);
    expect(hit.pointModel.distanceTo(new Vector3(-0.2 + 0.11 / scale, 0, 0))).toBeLessThan(1e-6 / Math.min(1, scale));
  });

  it('reads a placement set on the pivot that nothing has rendered (or updated) yet', () => {
    const mesh = bvhMesh(new PlaneGeometry(2, 2, 20, 20));
    const root = rootOf(mesh);
    const placement = placeAt(root, 1);
    const projector = new SurfaceProjector([mesh], root);
    // An XR scale handle sets the pivot's scale; the frame's projection runs before any render.
    const pivot = placement.pivot;
    pivot.scale.setScalar(scale);
    // Where the model now is (the root sits at the pivot's origin), computed apart from the scene graph.
    const pivotMatrix = new Matrix4().compose(pivot.position, pivot.quaternion, pivot.scale);
    const target = new Vector3(0.3, -0.4, 0).applyMatrix4(pivotMatrix);
    const normal = new Vector3(0, 0, 1).transformDirection(pivotMatrix);
    projector.updateTransforms();
    expect(projector.worldPerModel).toBeCloseTo(scale, 12);
    const hit = new SurfaceHit();
    expect(projector.pick(new Ray(target.clone().addScaledVector(normal, 0.2), normal.clone().negate()), hit)).toBe(
      true,
    );
    expect(hit.pointModel.distanceTo(new Vector3(0.3, -0.4, 0))).toBeLessThan(1e-9);
    expect(hit.pointWorld.distanceTo(target)).toBeLessThan(1e-9);
  });
});
