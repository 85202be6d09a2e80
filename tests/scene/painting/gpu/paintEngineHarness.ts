/**
 * Runs in Chromium (served by Vite's dev server; see ../PaintEngine.gpu.test.ts): a real
 * PaintEngine on a real WebGL2 context, over a 1 × 1 plane in the XY plane (normal +Z) whose UV
 * is (x + 0.5, y + 0.5), so a model-space point's texel is known in closed form.
 */
import { Group, Mesh, MeshBasicMaterial, OrthographicCamera, PlaneGeometry, Scene, WebGLRenderer } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { S, SAMPLE_STRIDE } from '../../../../src/core/document/samples';
import { STAMP_FLOATS, writeStrokeStamps } from '../../../../src/core/paint/strokeStamps';
import { GpuIdleProbe } from '../../../../src/scene/gpuFence';
import { PaintEngine } from '../../../../src/scene/painting/PaintEngine';
import { linkDone } from '../../../../src/scene/painting/rawGl';

type Vec3 = [number, number, number];

/** One stroke segment a → b, stamped as one capsule (the stamp of the second of two samples). */
export interface HarnessStamp {
  a: Vec3;
  b: Vec3;
  radius: number;
  color?: Vec3;
  opacity?: number;
  erase?: boolean;
  normal?: Vec3;
}

export interface PaintHarness {
  /** Stamps all of them in one PaintEngine.stamp call (in order). */
  stamp(stamps: HarnessStamp[]): void;
  /**
   * A frame as the app draws it: three renders the plane, then the stamps and the composite run as
   * one batch (beginBatch … endBatch), then three renders again. Returns the canvas RGBA at the
   * model points after that second render.
   */
  batchThenRender(stamps: HarnessStamp[], points: [number, number][]): [number, number, number, number][];
  /**
   * Polls PaintEngine.prepareReplay every 10 ms until it is ready (the background links and compile a replay waits
   * for); resolves with the number of polls that said "not yet".
   */
  prepareReplay(): Promise<number>;
  /**
   * With PaintEngine.deferLinkFinish set (a sliced replay runs), paints a second layer (a new display program) and
   * flushes once at the start, once after the program's link is done, and once after prepareReplay: after each,
   * whether that program is finished. Then the composite's alpha on the stroke. `linkStarted`: whether the first
   * flush started a link (it must).
   */
  deferredLink(): Promise<{ linkStarted: boolean; flushes: boolean[]; finished: boolean[]; shownAlpha: number }>;
  /**
   * A GpuIdleProbe over a frame counter the harness moves: its answers polled until idle (at most 1,000 asks), with a
   * "frame" counted after the first ask when `renderAfterFirstAsk`.
   */
  idleProbe(renderAfterFirstAsk: boolean): Promise<{ asks: number; rearmedAfterRender: boolean }>;
  /** Layer alpha (0..255) at model points on the plane. */
  alphas(points: [number, number][]): number[];
  /** Layer RGBA at a model point. */
  texel(x: number, y: number): [number, number, number, number];
  /** RGBA of the composited display texture (what the mesh shows) at a model point. */
  displayTexel(x: number, y: number): [number, number, number, number];
  clear(): void;
  /** Loses the WebGL context and gets it back (WEBGL_lose_context); resolves once restored. */
  loseAndRestoreContext(): Promise<void>;
  drawCalls(): number;
  /** Three's shader programs in use (`renderer.info.programs`). */
  programCount(): number;
  /** Whether the stamp pass draws runs of the mesh's index (else copied indices). */
  drawsRanges: boolean;
  errors: string[];
}

const LAYER = 'layer-a';
const canvas = document.getElementById('c') as HTMLCanvasElement;
const renderer = new WebGLRenderer({ canvas });
const geometry = new PlaneGeometry(1, 1, 64, 64);
geometry.boundsTree = new MeshBVH(geometry);
const mesh = new Mesh(geometry, new MeshBasicMaterial());
const root = new Group();
root.add(mesh);
// ?copy=1: the fallback that copies and uploads the nearby triangles' indices (no multi-draw).
const drawRanges = new URLSearchParams(location.search).get('copy') !== '1';
const engine = new PaintEngine(renderer, [mesh], root, 256 * 256, drawRanges);
engine.setLayers([{ id: LAYER, visible: true }]);
engine.flush();

// The plane seen head-on, filling the canvas: model point (x, y) is at canvas pixel ((x + 0.5) w, (y + 0.5) h).
const scene = new Scene();
scene.add(root);
const camera = new OrthographicCamera(-0.5, 0.5, 0.5, -0.5, 0.1, 10);
camera.position.set(0, 0, 1);
camera.lookAt(0, 0, 0);

const samples = new Float64Array(2 * SAMPLE_STRIDE);
const out = new Float32Array(256 * STAMP_FLOATS);
const errors: string[] = [];
window.addEventListener('error', (e) => errors.push(String(e.message)));

/** Writes the harness stamps into `out`; returns their count. */
function writeStamps(stamps: HarnessStamp[]): number {
  let n = 0;
  for (const s of stamps) {
    const normal = s.normal ?? [0, 0, 1];
    for (let k = 0; k < 2; k++) {
      const o = k * SAMPLE_STRIDE;
      const p = k === 0 ? s.a : s.b;
      samples[o + S.px] = p[0];
      samples[o + S.py] = p[1];
      samples[o + S.pz] = p[2];
      samples[o + S.nx] = normal[0];
      samples[o + S.ny] = normal[1];
      samples[o + S.nz] = normal[2];
    }
    const style = { color: s.color ?? [1, 0, 0], radius: s.radius, opacity: s.opacity, erase: s.erase };
    n += writeStrokeStamps(samples, 1, 2, style, out, n);
  }
  return n;
}

const harness: PaintHarness = {
  async prepareReplay() {
    let waits = 0;
    while (!engine.prepareReplay()) {
      waits++;
      await new Promise((resolve) => setTimeout(resolve, 10));
    }
    return waits;
  },
  async deferredLink() {
    const second = 'layer-b';
    const gl = renderer.getContext() as WebGL2RenderingContext;
    const pass = (engine as unknown as { displayPass: { linking: (WebGLProgram | undefined)[]; programs: unknown[] } })
      .displayPass;
    const finished: boolean[] = [];
    const flush = () => {
      const done = engine.flush();
      finished.push(pass.programs[2] !== undefined);
      return done;
    };
    engine.deferLinkFinish = true;
    engine.setLayers([
      { id: LAYER, visible: true },
      { id: second, visible: true },
    ]);
    engine.stamp(second, out, writeStamps([{ a: [-0.2, 0.2, 0], b: [0.2, 0.2, 0], radius: 0.05 }]));
    const flushes = [flush()];
    const program = pass.linking[2];
    for (let t = 0; program && !linkDone(gl, program) && t < 1000; t++)
      await new Promise((resolve) => setTimeout(resolve, 10));
    flushes.push(flush());
    await harness.prepareReplay();
    flushes.push(flush());
    const shownAlpha = harness.displayTexel(0, 0.2)[3];
    engine.deferLinkFinish = false;
    engine.clearLayer(second);
    engine.setLayers([{ id: LAYER, visible: true }]);
    engine.flush();
    return { linkStarted: program !== undefined, flushes, finished, shownAlpha };
  },
  async idleProbe(renderAfterFirstAsk) {
    let frames = 0;
    const probe = new GpuIdleProbe(renderer.getContext() as WebGL2RenderingContext, () => frames);
    let asks = 1;
    let idle = probe.idle();
    if (renderAfterFirstAsk) frames++;
    let rearmedAfterRender = false;
    while (!idle && asks < 1000) {
      await new Promise((resolve) => setTimeout(resolve, 10));
      idle = probe.idle();
      asks++;
      if (renderAfterFirstAsk && asks === 2) rearmedAfterRender = !idle;
    }
    probe.dispose();
    return { asks: idle ? asks : -1, rearmedAfterRender };
  },
  stamp(stamps) {
    engine.stamp(LAYER, out, writeStamps(stamps));
    engine.flush();
  },
  batchThenRender(stamps, points) {
    renderer.setClearColor(0x0000ff, 1);
    renderer.render(scene, camera);
    engine.beginBatch();
    engine.stamp(LAYER, out, writeStamps(stamps));
    engine.flush();
    engine.endBatch();
    renderer.render(scene, camera);
    const gl = renderer.getContext();
    const pixel = new Uint8Array(4);
    return points.map(([x, y]) => {
      gl.readPixels(
        Math.floor((x + 0.5) * canvas.width),
        Math.floor((y + 0.5) * canvas.height),
        1,
        1,
        gl.RGBA,
        gl.UNSIGNED_BYTE,
        pixel,
      );
      return [pixel[0], pixel[1], pixel[2], pixel[3]] as [number, number, number, number];
    });
  },
  alphas(points) {
    return points.map(([x, y]) => harness.texel(x, y)[3]);
  },
  texel(x, y) {
    return engine.readTexel(0, LAYER, x + 0.5, y + 0.5) ?? [-1, -1, -1, -1];
  },
  displayTexel(x, y) {
    return engine.readTexel(0, null, x + 0.5, y + 0.5) ?? [-1, -1, -1, -1];
  },
  clear() {
    engine.clearLayer(LAYER);
    engine.flush();
  },
  loseAndRestoreContext() {
    const gl = renderer.getContext();
    const lose = gl.getExtension('WEBGL_lose_context')!;
    return new Promise((resolve) => {
      canvas.addEventListener('webglcontextlost', (e) => e.preventDefault(), { once: true });
      canvas.addEventListener('webglcontextrestored', () => setTimeout(resolve, 0), { once: true });
      lose.loseContext();
      // While lost, drawing must be a quiet no-op.
      harness.stamp([{ a: [0, 0, 0], b: [0, 0, 0], radius: 0.1 }]);
      setTimeout(() => lose.restoreContext(), 50);
    });
  },
  programCount() {
    return renderer.info.programs?.length ?? 0;
  },
  drawCalls() {
    return engine.drawCalls;
  },
  drawsRanges: drawRanges && !geometry.boundsTree.indirect,
  errors,
};

(window as unknown as { paintHarness: PaintHarness }).paintHarness = harness;
