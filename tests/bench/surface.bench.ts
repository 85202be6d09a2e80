/**
 * Surface benches in Node, on generated rocks of about 1M and 4M triangles: BVH build time with
 * three-mesh-bvh's defaults, and the cost of one surface pick with our SurfacePicker next to
 * three's plain Raycaster (its own Mesh.raycast, which tests every triangle) on the same seeded rays.
 */
import {
  type Box3,
  BufferAttribute,
  BufferGeometry,
  DoubleSide,
  Group,
  Mesh,
  MeshBasicMaterial,
  Ray,
  Raycaster,
  Sphere,
  Vector3,
} from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { createRandom } from '../../src/core/math/random';
import { SurfaceHit, SurfacePicker } from '../../src/scene/picking/SurfacePicker';
import { type BenchEntry, type BenchOptions, collectGarbage, median, once } from './bench';
import { rockFixture } from './fixtures';

interface SizePlan {
  label: string;
  targetTriangles: number;
  buildRepeats: number;
  /** Picker: `pickPasses` timed passes over `pickRays` rays (after one warm-up pass). */
  pickRays: number;
  pickPasses: number;
  /** Raycaster: the first `bruteRays` of the same rays, `brutePasses` times. */
  bruteRays: number;
  brutePasses: number;
}

const FULL: SizePlan[] = [
  {
    label: '1M',
    targetTriangles: 1_000_000,
    buildRepeats: 5,
    pickRays: 20_000,
    pickPasses: 5,
    bruteRays: 50,
    brutePasses: 2,
  },
  {
    label: '4M',
    targetTriangles: 4_000_000,
    buildRepeats: 3,
    pickRays: 20_000,
    pickPasses: 5,
    bruteRays: 30,
    brutePasses: 2,
  },
];
const QUICK: SizePlan[] = [
  {
    label: '1M',
    targetTriangles: 1_000_000,
    buildRepeats: 2,
    pickRays: 5_000,
    pickPasses: 3,
    bruteRays: 10,
    brutePasses: 1,
  },
];

const RAY_SEED = 20_240_611;

export function entries(options: BenchOptions): BenchEntry[] {
  return (options.quick ? QUICK : FULL).flatMap((plan) => sizeEntries(plan, options));
}

function sizeEntries(plan: SizePlan, options: BenchOptions): BenchEntry[] {
  const fixture = rockFixture(plan.targetTriangles, options.log);
  const meta = { triangles: fixture.triangles };
  const buildMeta: Record<string, unknown> = {
    ...meta,
    repeats: plan.buildRepeats,
    options: 'three-mesh-bvh defaults',
  };
  const pickerMeta: Record<string, unknown> = { ...meta, rays: plan.pickRays, passes: plan.pickPasses };
  const bruteMeta: Record<string, unknown> = { ...meta, rays: plan.bruteRays, passes: plan.brutePasses };

  const rock = once(async () => {
    const generated = await fixture.mesh();
    for (const m of [buildMeta, pickerMeta, bruteMeta]) m.vertices = generated.positions.length / 3;
    return generated;
  });

  /** One mesh with a BVH, shared by the pick entries (the build entry times its own builds). */
  const scene = once(async () => {
    const r = await rock();
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(r.positions, 3));
    geometry.setAttribute('normal', new BufferAttribute(r.normals, 3));
    geometry.setAttribute('uv', new BufferAttribute(r.uvs, 2));
    geometry.setIndex(new BufferAttribute(r.index.slice(), 1));
    geometry.boundsTree = new MeshBVH(geometry);
    geometry.computeBoundingBox();
    geometry.computeBoundingSphere();
    const mesh = new Mesh(geometry, new MeshBasicMaterial({ side: DoubleSide }));
    const root = new Group();
    root.add(mesh);
    root.updateMatrixWorld(true);
    const rays = seededRays(RAY_SEED, plan.pickRays, geometry.boundingBox!);
    return { mesh, root, rays, picker: new SurfacePicker([mesh], root) };
  });

  const pickerSamples = once(async () => {
    const { picker, rays } = await scene();
    const hit = new SurfaceHit();
    let hits = 0;
    for (let i = 0; i < Math.min(2_000, rays.length); i++) picker.pick(rays[i], hit); // warm-up (JIT)
    const samples: number[] = [];
    for (let pass = 0; pass < plan.pickPasses; pass++) {
      hits = 0;
      const t0 = performance.now();
      for (const ray of rays) if (picker.pick(ray, hit)) hits++;
      samples.push(((performance.now() - t0) * 1000) / rays.length);
    }
    pickerMeta.hitRate = round(hits / rays.length, 3);
    return samples;
  });

  const bruteSamples = once(async () => {
    const { mesh, picker, rays } = await scene();
    const raycaster = new Raycaster();
    const hit = new SurfaceHit();
    const subset = rays.slice(0, plan.bruteRays);
    let agree = 0;
    const samples: number[] = [];
    for (let pass = 0; pass < plan.brutePasses; pass++) {
      let elapsed = 0;
      for (const ray of subset) {
        raycaster.set(ray.origin, ray.direction);
        const t0 = performance.now();
        const first = raycaster.intersectObject(mesh, false)[0];
        elapsed += performance.now() - t0;
        if (pass > 0) continue;
        // Sanity check, untimed: both find the same first hit.
        const found = picker.pick(ray, hit);
        if (found === Boolean(first) && (!first || Math.abs(first.distance - hit.distance) < 1e-6)) agree++;
      }
      samples.push((elapsed * 1000) / subset.length);
    }
    bruteMeta.agreesWithPicker = `${agree}/${subset.length}`;
    return samples;
  });

  return [
    {
      name: `node: BVH build, rock ${plan.label}`,
      unit: 'ms',
      meta: buildMeta,
      async run() {
        const r = await rock();
        const geometry = new BufferGeometry();
        geometry.setAttribute('position', new BufferAttribute(r.positions, 3));
        const samples: number[] = [];
        for (let i = 0; i < plan.buildRepeats; i++) {
          // A fresh copy of the file-order index each time: MeshBVH reorders the index in place.
          geometry.setIndex(new BufferAttribute(r.index.slice(), 1));
          collectGarbage();
          const t0 = performance.now();
          new MeshBVH(geometry);
          samples.push(performance.now() - t0);
        }
        geometry.setIndex(null);
        return samples;
      },
    },
    { name: `node: SurfacePicker.pick, rock ${plan.label}`, unit: 'µs/ray', meta: pickerMeta, run: pickerSamples },
    {
      name: `node: Raycaster.intersectObject (brute force), rock ${plan.label}`,
      unit: 'µs/ray',
      meta: bruteMeta,
      run: bruteSamples,
    },
    {
      name: `node: Raycaster ÷ SurfacePicker, rock ${plan.label}`,
      unit: '×',
      meta: { ...meta, of: 'median µs/ray' },
      async run() {
        return [median(await bruteSamples()) / median(await pickerSamples())];
      },
    },
  ];
}

/**
 * Rays from random points on a sphere around the box (1.5 × its bounding radius) towards
 * uniformly random points inside the box, so most of them hit the rock.
 */
export function seededRays(seed: number, count: number, box: Box3): Ray[] {
  const random = createRandom(seed);
  const sphere = box.getBoundingSphere(new Sphere());
  const size = box.getSize(new Vector3());
  const rays: Ray[] = [];
  const dir = new Vector3();
  while (rays.length < count) {
    dir.set(random() * 2 - 1, random() * 2 - 1, random() * 2 - 1);
    const lengthSq = dir.lengthSq();
    if (lengthSq > 1 || lengthSq < 1e-6) continue; // inside the unit ball: uniform directions
    const origin = dir
      .clone()
      .normalize()
      .multiplyScalar(sphere.radius * 1.5)
      .add(sphere.center);
    const target = new Vector3(random(), random(), random()).multiply(size).add(box.min);
    rays.push(new Ray(origin, target.sub(origin).normalize()));
  }
  return rays;
}

function round(x: number, digits: number): number {
  const f = 10 ** digits;
  return Math.round(x * f) / f;
}
