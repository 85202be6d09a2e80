import { DoubleSide, type Mesh, Ray, Raycaster, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { createRandom } from '../../src/core/math/random';
import { generateRockSlab } from '../../src/core/model/rockSlab';
import { loadModel } from '../../src/scene/loading/loadModel';
import { SurfaceHit, SurfacePicker } from '../../src/scene/picking/SurfacePicker';
import { buildGlb } from '../helpers/glb';
import { nodeServices } from '../helpers/nodeServices';

/** Seeded rays from a shell around the model towards random points inside its box. */
function randomRays(seed: number, count: number, center: Vector3, radius: number): Ray[] {
  const random = createRandom(seed);
  const rays: Ray[] = [];
  for (let i = 0; i < count; i++) {
    const origin = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5)
      .normalize()
      .multiplyScalar(radius * 2)
      .add(center);
    const target = new Vector3(random() - 0.5, random() - 0.5, random() - 0.5).multiplyScalar(radius).add(center);
    rays.push(new Ray(origin, target.sub(origin).normalize()));
  }
  return rays;
}

function bruteForce(meshes: Mesh[], ray: Ray) {
  const raycaster = new Raycaster(ray.origin.clone(), ray.direction.clone());
  // three's own Mesh.raycast tests every triangle: the oracle.
  return raycaster.intersectObjects(meshes, false)[0] ?? null;
}

describe('SurfacePicker', () => {
  it.each([11, 12, 13])('matches a brute-force Raycaster on a generated rock (seed %i)', async (seed) => {
    const model = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.04, textureSize: 0, seed } },
      nodeServices(),
    );
    for (const m of model.meshes) (m.material as { side: number }).side = DoubleSide;
    const picker = new SurfacePicker(model.meshes, model.root);
    const hit = new SurfaceHit();
    let hits = 0;
    for (const ray of randomRays(seed, 300, new Vector3(0, 0.58, 0), 1.2)) {
      const expected = bruteForce(model.meshes, ray);
      const found = picker.pick(ray, hit);
      expect(found).toBe(expected !== null);
      if (!expected) continue;
      hits++;
      expect(hit.distance).toBeCloseTo(expected.distance, 6);
      expect(hit.pointWorld.distanceTo(expected.point)).toBeLessThan(1e-6);
      expect(hit.faceIndex).toBe(expected.faceIndex);
      expect(hit.uv.distanceTo(expected.uv!)).toBeLessThan(1e-6);
      expect(Math.abs(hit.normalWorld.dot(expected.face!.normal))).toBeCloseTo(1, 6);
    }
    expect(hits).toBeGreaterThan(100);
  });

  it('picks the nearest of several translated meshes and reports model-space points', async () => {
    const rock = generateRockSlab({ cellSizeM: 0.08, textureSize: 0 });
    const glb = buildGlb([
      { positions: rock.positions, index: rock.index, translation: [0, 0, 0], name: 'near' },
      { positions: rock.positions, index: rock.index, translation: [0, 0, -3], name: 'far' },
      { positions: rock.positions, index: rock.index, translation: [5000, 0, 0], name: 'offside' },
    ]);
    const model = await loadModel({ kind: 'bytes', name: 'three.glb', bytes: glb }, nodeServices());
    expect(model.meshes).toHaveLength(3);
    for (const m of model.meshes) (m.material as { side: number }).side = DoubleSide;
    // Display the model re-centred, as the viewer does: model-space answers must not change.
    model.root.position.set(-2500, -0.5, 1.5);
    model.root.updateMatrixWorld(true);
    const picker = new SurfacePicker(model.meshes, model.root);
    const hit = new SurfaceHit();
    let hits = 0;
    for (const ray of randomRays(5, 400, new Vector3(-2500, 0.1, 0), 3)) {
      const expected = bruteForce(model.meshes, ray);
      expect(picker.pick(ray, hit)).toBe(expected !== null);
      if (!expected) continue;
      hits++;
      expect(model.meshes[hit.meshIndex]).toBe(expected.object);
      expect(hit.pointWorld.distanceTo(expected.point)).toBeLessThan(1e-6);
      const modelPoint = expected.point.clone().sub(model.root.position);
      expect(hit.pointModel.distanceTo(modelPoint)).toBeLessThan(1e-6);
    }
    expect(hits).toBeGreaterThan(100);
  });

  it('misses cleanly when the ray passes the model', async () => {
    const model = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.1, textureSize: 0 } },
      nodeServices(),
    );
    const picker = new SurfacePicker(model.meshes, model.root);
    const hit = new SurfaceHit();
    expect(picker.pick(new Ray(new Vector3(0, 5, 5), new Vector3(0, 0, 1)), hit)).toBe(false);
  });
});
