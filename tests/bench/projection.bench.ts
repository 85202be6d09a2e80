/**
 * Per-frame cost of projecting a pointer onto the surface while drawing, in Node, on the generated
 * rock (4M triangles; 1M with --quick): the hot path "projection + writeSample into a SampleBuffer"
 * for spraycan (ray hit), mimicry with the mouse's virtual pen tip, and mimicry with an XR-style
 * pen tip, over a seeded smooth stroke sweeping the front face at about 1 cm per frame; then gap
 * filling on a fast stroke (10 cm per frame, step 5 mm = a 1 cm brush radius / 2).
 *
 * Allocation: after the timed passes each entry runs one more pass after a `gc()` (run.mjs passes
 * --expose-gc) and records `process.memoryUsage().heapUsed` growth over its frames, what is retained
 * after collecting, and the bytes allocated per frame (see {@link measureHeap}). Our code allocates
 * nothing per frame; three-mesh-bvh does (typed-array views and callback objects per query).
 */
import { BufferAttribute, BufferGeometry, DoubleSide, Group, Mesh, MeshBasicMaterial, Ray, Vector3 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { SampleBuffer } from '../../src/core/document/samples';
import { createRandom } from '../../src/core/math/random';
import { SurfaceHit } from '../../src/scene/picking/SurfacePicker';
import { fillGap } from '../../src/scene/projection/fillGap';
import { type ProjectionMethod, SurfaceProjector } from '../../src/scene/projection/SurfaceProjector';
import { writeSample } from '../../src/scene/projection/writeSample';
import { type BenchEntry, type BenchOptions, collectGarbage, measureHeap, once } from './bench';
import { rockFixture } from './fixtures';

interface Plan {
  label: string;
  targetTriangles: number;
  /** Frames per pass of the 1 cm/frame stroke, and timed passes (after one warm-up pass). */
  frames: number;
  passes: number;
  /** Frames per pass of the fast stroke. */
  fastFrames: number;
}

const FULL: Plan = { label: '4M', targetTriangles: 4_000_000, frames: 10_000, passes: 5, fastFrames: 1_000 };
const QUICK: Plan = { label: '1M', targetTriangles: 1_000_000, frames: 2_000, passes: 3, fastFrames: 300 };

const PATH_SEED = 20_260_101;
const EYE = new Vector3(0, 0.58, 2.5);
/** The front face's mean depth; path points are aimed at it. */
const FRONT_Z = 0.225;
const GAP_STEP_M = 0.005;

/**
 * A seeded smooth path over the front face at `speedM` per frame, as mouse rays from EYE:
 * 6 numbers per frame (origin, unit direction). Its heading turns smoothly; it bounces at the
 * face's borders, staying clear of the rounded edges.
 */
function strokeRays(seed: number, frames: number, speedM: number): Float64Array {
  const random = createRandom(seed);
  const out = new Float64Array(frames * 6);
  let x = (random() - 0.5) * 1.2;
  let y = 0.3 + random() * 0.5;
  let heading = random() * 2 * Math.PI;
  let turn = 0;
  const dir = new Vector3();
  for (let i = 0; i < frames; i++) {
    turn = 0.9 * turn + (random() - 0.5) * 0.04;
    heading += turn;
    x += speedM * Math.cos(heading);
    y += speedM * Math.sin(heading);
    if (x < -0.85 || x > 0.85) {
      heading = Math.PI - heading;
      x = Math.max(-0.85, Math.min(0.85, x));
    }
    if (y < 0.15 || y > 1.0) {
      heading = -heading;
      y = Math.max(0.15, Math.min(1.0, y));
    }
    dir.set(x, y, FRONT_Z).sub(EYE).normalize();
    out.set([EYE.x, EYE.y, EYE.z, dir.x, dir.y, dir.z], i * 6);
  }
  return out;
}

export function entries(options: BenchOptions): BenchEntry[] {
  const plan = options.quick ? QUICK : FULL;
  const fixture = rockFixture(plan.targetTriangles, options.log);
  const base = { triangles: fixture.triangles, frames: plan.frames, passes: plan.passes, cmPerFrame: 1 };

  const scene = once(async () => {
    const r = await fixture.mesh();
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(r.positions, 3));
    geometry.setAttribute('normal', new BufferAttribute(r.normals, 3));
    geometry.setAttribute('uv', new BufferAttribute(r.uvs, 2));
    geometry.setIndex(new BufferAttribute(r.index.slice(), 1));
    geometry.boundsTree = new MeshBVH(geometry);
    geometry.computeBoundingBox();
    const mesh = new Mesh(geometry, new MeshBasicMaterial({ side: DoubleSide }));
    const root = new Group();
    root.add(mesh);
    root.updateMatrixWorld(true);
    return {
      projector: new SurfaceProjector([mesh], root),
      slow: strokeRays(PATH_SEED, plan.frames, 0.01),
      fast: strokeRays(PATH_SEED + 1, plan.fastFrames, 0.1),
    };
  });

  type Mode = ProjectionMethod | 'mimicry-pen';

  /** One stroke over `rays`: projection + writeSample per frame. Returns frames that produced a sample. */
  function makeStroke(projector: SurfaceProjector, rays: Float64Array, mode: Mode) {
    const ray = new Ray();
    const hit = new SurfaceHit();
    const origin = new Vector3();
    const dir = new Vector3();
    const pen = new Vector3();
    const frames = rays.length / 6;
    const buffer = new SampleBuffer(frames + 1);
    const method: ProjectionMethod = mode === 'spraycan' ? 'spraycan' : 'mimicry';
    return () => {
      buffer.truncate(0);
      let sampled = 0;
      for (let i = 0; i < frames; i++) {
        const k = i * 6;
        ray.origin.set(rays[k], rays[k + 1], rays[k + 2]);
        ray.direction.set(rays[k + 3], rays[k + 4], rays[k + 5]);
        let ok: boolean;
        if (mode === 'mimicry-pen') {
          // An XR-style pen tip 3 cm in front of the surface along the ray.
          pen
            .copy(ray.direction)
            .multiplyScalar(EYE.z - FRONT_Z - 0.03)
            .add(ray.origin);
          ok = i === 0 ? projector.beginStroke(method, ray, hit, pen) : projector.continueStroke(ray, hit, pen);
        } else {
          ok = i === 0 ? projector.beginStroke(method, ray, hit) : projector.continueStroke(ray, hit);
        }
        if (!ok) continue;
        projector.rayToModel(ray, origin, dir);
        writeSample(buffer, hit, origin, dir, i * 16.7, 0.5, false);
        sampled++;
      }
      projector.endStroke();
      return sampled;
    };
  }

  function strokeEntry(mode: Mode, title: string): BenchEntry {
    const meta: Record<string, unknown> = { ...base };
    return {
      name: `node: projection ${title} + writeSample, rock ${plan.label}`,
      unit: 'µs/frame',
      meta,
      async run() {
        const { projector, slow } = await scene();
        const stroke = makeStroke(projector, slow, mode);
        stroke(); // warm-up (JIT)
        const samples: number[] = [];
        let sampled = 0;
        for (let pass = 0; pass < plan.passes; pass++) {
          collectGarbage();
          const t0 = performance.now();
          sampled = stroke();
          samples.push(((performance.now() - t0) * 1000) / plan.frames);
        }
        meta.sampleRate = round(sampled / plan.frames, 4);
        Object.assign(meta, measureHeap(stroke, plan.frames));
        return samples;
      },
    };
  }

  const gapMeta: Record<string, unknown> = {
    triangles: fixture.triangles,
    frames: plan.fastFrames,
    passes: plan.passes,
    cmPerFrame: 10,
    stepMm: GAP_STEP_M * 1000,
    of: 'fillGap + writeSample of the filled points, per frame (the frame’s own mimicry sample is extra)',
  };
  const gapEntry: BenchEntry = {
    name: `node: projection gap filling, fast stroke, rock ${plan.label}`,
    unit: 'µs/frame',
    meta: gapMeta,
    async run() {
      const { projector, fast } = await scene();
      const ray = new Ray();
      const hit = new SurfaceHit();
      const prev = new SurfaceHit();
      const origin = new Vector3();
      const dir = new Vector3();
      const buffer = new SampleBuffer(plan.fastFrames * 32);
      const frames = fast.length / 6;
      let filled = 0;
      let incomplete = 0;
      let fillMs = 0;
      let frameMs = 0;
      let tMs = 0;
      const emit = (h: SurfaceHit) => {
        writeSample(buffer, h, origin, dir, tMs, 0.5, true);
        filled++;
      };
      const pass = () => {
        buffer.truncate(0);
        filled = 0;
        incomplete = 0;
        fillMs = 0;
        const t0 = performance.now();
        for (let i = 0; i < frames; i++) {
          const k = i * 6;
          ray.origin.set(fast[k], fast[k + 1], fast[k + 2]);
          ray.direction.set(fast[k + 3], fast[k + 4], fast[k + 5]);
          tMs = i * 16.7;
          const ok = i === 0 ? projector.beginStroke('mimicry', ray, hit) : projector.continueStroke(ray, hit);
          if (!ok) continue;
          projector.rayToModel(ray, origin, dir);
          if (i > 0) {
            const f0 = performance.now();
            if (!fillGap(projector, prev, hit, GAP_STEP_M, emit)) incomplete++;
            fillMs += performance.now() - f0;
          }
          writeSample(buffer, hit, origin, dir, tMs, 0.5, false);
          prev.copy(hit);
        }
        frameMs = performance.now() - t0;
        projector.endStroke();
      };
      pass(); // warm-up
      const samples: number[] = [];
      for (let p = 0; p < plan.passes; p++) {
        collectGarbage();
        pass();
        samples.push((fillMs * 1000) / frames);
      }
      gapMeta.filledPointsPerFrame = round(filled / frames, 2);
      gapMeta.usPerFilledPoint = round((fillMs * 1000) / Math.max(1, filled), 2);
      gapMeta.usPerFrameTotal = round((frameMs * 1000) / frames, 1);
      gapMeta.incompleteGaps = incomplete;
      Object.assign(gapMeta, measureHeap(pass, frames));
      return samples;
    },
  };

  return [
    strokeEntry('spraycan', 'spraycan'),
    strokeEntry('mimicry', 'mimicry (mouse, virtual pen tip)'),
    strokeEntry('mimicry-pen', 'mimicry (pen tip)'),
    gapEntry,
  ];
}

function round(x: number, digits: number): number {
  const f = 10 ** digits;
  return Math.round(x * f) / f;
}
