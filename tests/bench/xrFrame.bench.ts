/**
 * The XR frame loop in Node over fake XR frames, on the generated rock (1M triangles; 4M without --quick): per
 * frame, what the app does between the browser's XR callback and the render — the input tracker reads two
 * sources (a jointed right hand pinching and drawing, a HoloLens-style left hand hovering), the router hit-tests
 * the panel and handles and feeds the drawing tool, the tool projects by mimicry (the pen tip sweeps the rock's
 * front at ~1 cm per frame while the ray stays aimed at its point), gap-fills and appends, the frame's stamps are
 * written (the CPU half of the paint submit; the GPU half needs a browser: see the `browser: xr frame` entry),
 * the cursor of each source is picked, and the panel updates.
 *
 * The fake frame hands out preallocated poses, so the bytes per frame are ours alone (a browser's getPose
 * allocates its own XRPose objects, which no page can avoid).
 */
import { BufferAttribute, BufferGeometry, DoubleSide, Group, Mesh, MeshBasicMaterial, Vector3 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { SAMPLE_STRIDE } from '../../src/core/document/samples';
import { STAMP_FLOATS, writeStrokeStamps } from '../../src/core/paint/strokeStamps';
import { XrInputTracker, type XrSourceState } from '../../src/input/xr/XrInputTracker';
import { SurfaceHit } from '../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../src/scene/projection/SurfaceProjector';
import { FreehandTool } from '../../src/tools/FreehandTool';
import { createHandleHit, ModelHandles } from '../../src/xr/handles/ModelHandles';
import { createPanelHit, XrPanel } from '../../src/xr/panel/XrPanel';
import { XrPointerRouter, type XrRouterTargets } from '../../src/xr/XrPointerRouter';
import { aimQuaternion } from '../helpers/aimQuaternion';
import { type BenchEntry, type BenchOptions, collectGarbage, measureHeap, once } from './bench';
import { rockFixture } from './fixtures';

const FULL = { label: '4M', targetTriangles: 4_000_000, frames: 1_200, passes: 5 };
const QUICK = { label: '1M', targetTriangles: 1_000_000, frames: 600, passes: 3 };
/** The rock's front face depth (model = world here: placement at 1:1). */
const FRONT_Z = 0.225;

/** A pose the fake frame returns: preallocated and mutated in place. */
class FakePose {
  readonly transform = { position: { x: 0, y: 0, z: 0, w: 1 }, orientation: { x: 0, y: 0, z: 0, w: 1 } };
  set(x: number, y: number, z: number, q?: { x: number; y: number; z: number; w: number }): void {
    const p = this.transform.position;
    p.x = x;
    p.y = y;
    p.z = z;
    if (q) Object.assign(this.transform.orientation, q);
  }
}

interface FakeSpace {
  pose: FakePose;
}

function space(): FakeSpace {
  return { pose: new FakePose() };
}

const _dir = new Vector3();
const _q = { x: 0, y: 0, z: 0, w: 1 };

export function entries(options: BenchOptions): BenchEntry[] {
  const plan = options.quick ? QUICK : FULL;
  const fixture = rockFixture(plan.targetTriangles, options.log);
  const meta: Record<string, unknown> = {
    triangles: fixture.triangles,
    frames: plan.frames,
    passes: plan.passes,
    sources: 2,
    of: 'tracker + router + panel/handle hit tests + mimicry projection + gap fill + append + stamps + 2 cursor picks + panel update',
  };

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
    const placement = new Group();
    const root = new Group();
    root.add(mesh);
    placement.add(root);
    placement.updateMatrixWorld(true);
    return { mesh, root, placement, box: geometry.boundingBox!.clone() };
  });

  return [
    {
      name: `node: xr frame (2 sources, drawing by mimicry), rock ${plan.label}`,
      unit: 'µs/frame',
      meta,
      async run() {
        const { mesh, root, placement, box } = await scene();
        const projector = new SurfaceProjector([mesh], root);
        const doc = new DrawingDocument();
        const brush = { color: [1, 0, 0] as [number, number, number], radius: 0.008, projection: 'spraycan' as const };
        const tool = new FreehandTool(
          doc,
          projector,
          null,
          null,
          () => brush,
          () => {},
        );
        const panel = new XrPanel([
          {
            label: 'Tool',
            items: [
              { id: 'a', label: 'A' },
              { id: 'b', label: 'B' },
            ],
          },
          { label: 'Edit', items: [{ id: 'c', label: 'C' }] },
        ]);
        panel.object.position.set(-0.6, 1.3, 0.7);
        panel.object.updateMatrixWorld(true);
        const handles = new ModelHandles(placement, (out) => out.copy(box));
        const panelHit = createPanelHit();
        const handleHit = createHandleHit();
        const cursor = new SurfaceHit();
        const stamps = new Float32Array(4096 * STAMP_FLOATS);
        let stamped = 0;
        const targets: XrRouterTargets = {
          uiUnderRay: (st) => {
            const p = panel.hitTest(st.ray, panelHit);
            const h = handles.hitTest(st.ray, handleHit);
            return h ? 'handle' : p ? 'panel' : null;
          },
          pressUi: () => {},
          beginHandleDrag: () => false,
          updateHandleDrag: () => {},
          isNearHandle: () => false,
          beginDirectGrab: () => false,
          updateDirectGrab: () => {},
          endDrag: () => {},
          claim: (sample) => tool.claim(sample),
          handlePointer: (sample) => tool.handle(sample),
        };

        // Two sources: a jointed right hand (draws by pinching), a joint-less left hand (hovers).
        const rightRay = space();
        const index = space();
        const thumb = space();
        const leftRay = space();
        const jointed = {
          handedness: 'right',
          targetRayMode: 'tracked-pointer',
          profiles: ['generic-hand'],
          targetRaySpace: rightRay,
          gripSpace: undefined,
          hand: new Map([
            ['index-finger-tip', index],
            ['thumb-tip', thumb],
          ]),
        };
        const jointless = {
          handedness: 'left',
          targetRayMode: 'tracked-pointer',
          profiles: ['generic-hand-select'],
          targetRaySpace: leftRay,
          gripSpace: undefined,
          hand: null,
        };
        const session = Object.assign(new EventTarget(), { inputSources: [jointed, jointless] });
        const frame = {
          session,
          getPose: (s: FakeSpace) => s.pose,
          getJointPose: (s: FakeSpace) => s.pose,
        } as unknown as XRFrame;
        const refSpace = {} as XRReferenceSpace;
        const tracker = new XrInputTracker();
        tracker.attach(session as unknown as XRSession);
        const router = new XrPointerRouter(tracker, targets, () => 0);
        leftRay.pose.set(-0.3, 1.0, 1.0, aimQuaternion(0.3 / 1.1, -0.4 / 1.1, -0.85, _q));

        const target = new Vector3();
        const pen = new Vector3();
        let timeMs = 0;
        /** One pass of frames: `mode` 'stroke' draws one stroke and releases it at the end, 'hover' never
         * pinches, 'harness' only moves the fake poses (what this bench itself allocates, to subtract). */
        let mode: 'stroke' | 'hover' | 'harness' = 'stroke';
        const pass = () => {
          for (let i = 0; i < plan.frames; i++) {
            timeMs += 1000 / 60;
            // The pen sweeps the face (~1 cm/frame) 35 cm in front of it; the ray aims at the point below it.
            const a = (i / plan.frames) * Math.PI * 4;
            target.set(0.7 * Math.sin(a), 0.55 + 0.3 * Math.sin(a * 1.7), FRONT_Z);
            pen.set(target.x, target.y + 0.05, target.z + 0.35);
            _dir.subVectors(target, pen).normalize();
            rightRay.pose.set(pen.x, pen.y, pen.z, aimQuaternion(_dir.x, _dir.y, _dir.z, _q));
            // Pinched for the whole pass but its last frames: one long stroke per pass.
            const pinched = mode === 'stroke' && i < plan.frames - 3;
            const gap = pinched ? 0.004 : 0.05;
            index.pose.set(pen.x + gap / 2, pen.y, pen.z);
            thumb.pose.set(pen.x - gap / 2, pen.y, pen.z);

            if (mode === 'harness') continue;
            tracker.update(frame, refSpace, timeMs);
            router.route();
            const states = tracker.states;
            for (let k = 0; k < states.length; k++) pickCursor(states[k]);
            const samples = tool.liveSamples;
            if (samples && samples.length > stamped) {
              writeStrokeStamps(samples.raw, stamped, samples.length, brush, stamps, 0);
              stamped = samples.length;
            } else if (!samples) stamped = 0;
            panel.update(timeMs);
          }
        };
        const pickCursor = (st: XrSourceState) => {
          if (router.gestureOf(st) !== 'draw') projector.picker.pick(st.ray, cursor);
        };

        pass(); // warm-up (JIT)
        const samples: number[] = [];
        for (let p = 0; p < plan.passes; p++) {
          collectGarbage();
          const t0 = performance.now();
          pass();
          samples.push(((performance.now() - t0) * 1000) / plan.frames);
        }
        meta.strokes = doc.getStrokes().length;
        meta.samplesPerStroke = Math.round(
          doc.getStrokes().reduce((n, s) => n + s.samples.length / SAMPLE_STRIDE, 0) /
            Math.max(1, doc.getStrokes().length),
        );
        // Whole strokes: includes the stroke's own storage (a SampleBuffer per stroke, doubling as it grows) and
        // its commit to the document at release.
        const whole = measureHeap(pass, plan.frames);
        meta.wholeStrokeBytesPerFrame = whole.allocatedBytesPerFrame;
        mode = 'hover';
        pass();
        meta.hoverBytesPerFrame = measureHeap(pass, plan.frames).allocatedBytesPerFrame;
        mode = 'harness';
        pass();
        meta.harnessBytesPerFrame = measureHeap(pass, plan.frames).allocatedBytesPerFrame;
        mode = 'stroke';
        return samples;
      },
    },
  ];
}
