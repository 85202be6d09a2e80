import {
  ACESFilmicToneMapping,
  Color,
  DirectionalLight,
  Group,
  HemisphereLight,
  MOUSE,
  type Object3D,
  PerspectiveCamera,
  type Quaternion,
  type Ray,
  Scene,
  SRGBColorSpace,
  Vector2,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { boundsCenter, boundsDiagonal } from '../core/model/inspectMesh';
import { phaseTimes } from '../core/perf/phaseTimes';
import { GpuIdleProbe } from './gpuFence';
import { disposeModelTree } from './loading/disposeModel';
import type { LoadedModel } from './loading/loadModel';
import { finishFirstUse, type ThreeProgram } from './programFirstUse';
import { FRAME_WAIT_MAX_MS } from './scheduling';
import type { AntialiasChoice } from './softwareRenderer';

const _ndc = new Vector2();
const _v = new Vector3();

/** Longest wait for a model's shaders before frames go on regardless (they then compile on first use). */
const COMPILE_WAIT_MAX_MS = 2000;

/**
 * The desktop 3D view: renderer, camera with orbit/pan/zoom (mouse and touch), lights, and the
 * model under a display pivot that re-centres it. The model's own group keeps the file's
 * coordinates, so everything recorded in model space stays exactly as the file had it.
 *
 * Renders on demand (after input, a load or a change), because idle frames are wasted power on
 * a headset and very slow under software WebGL.
 */
export class Viewer {
  readonly renderer: WebGLRenderer;
  readonly scene = new Scene();
  readonly camera = new PerspectiveCamera(45, 1, 0.01, 100);
  readonly controls: OrbitControls;
  /**
   * Where the model stands in the world: identity on the desktop (the camera orbits the origin); in an
   * immersive session its position, yaw and scale (the XR placement, which the user moves and scales).
   */
  readonly placement = new Group();
  /** Parent of the model's root, under the placement: it re-centres the model and holds the desktop scale. */
  readonly modelPivot = new Group();
  /** Called once per rendered frame, before rendering (cursor updates hook in here). */
  beforeRender: () => void = () => {};
  /** Called once per XR frame while a session is presenting, before {@link beforeRender} and the render. */
  xrFrame: ((timeMs: number, frame: XRFrame) => void) | null = null;

  private model: LoadedModel | null = null;
  private scale = 1;
  private needsRender = true;
  private paused = false;
  /** Automatic frames wait while a model's shaders compile ({@link compileBeforeShowing}). */
  private compiling = 0;
  private rendered = 0;
  /** Work waiting for the next tick ({@link nextFrame}). */
  private readonly frameWaiters: (() => void)[] = [];
  private readonly light = new DirectionalLight(0xffffff, 2.2);
  /** True until the user navigates: a resize then re-frames instead of cropping the model. */
  private isFramed = false;

  /** `rendering.antialias`: MSAA for the view (`chooseAntialias` turns it off under software WebGL). */
  constructor(
    readonly canvas: HTMLCanvasElement,
    readonly rendering: AntialiasChoice = { antialias: true, rendererName: '', software: false },
  ) {
    this.renderer = new WebGLRenderer({ canvas, antialias: rendering.antialias, powerPreference: 'high-performance' });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.outputColorSpace = SRGBColorSpace;
    this.renderer.toneMapping = ACESFilmicToneMapping;
    this.scene.background = new Color(0x1d2127);
    this.scene.add(new HemisphereLight(0xf2f4ff, 0x3a3128, 1.1));
    // A head-light: scans are lit from the viewer's side wherever the user orbits.
    this.camera.add(this.light);
    this.light.position.set(-0.6, 0.8, 0.3);
    this.placement.add(this.modelPivot);
    this.scene.add(this.camera, this.placement);

    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = false;
    this.controls.screenSpacePanning = true;
    // Left drag on the model draws (the drawing tools claim it first); everywhere else, and with
    // the middle button or Alt+left anywhere, it orbits. Right drag pans, the wheel zooms.
    this.controls.mouseButtons = { LEFT: MOUSE.ROTATE, MIDDLE: MOUSE.ROTATE, RIGHT: MOUSE.PAN };
    this.controls.addEventListener('change', () => this.requestRender());
    this.controls.addEventListener('start', () => {
      this.isFramed = false;
    });

    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
    this.renderer.setAnimationLoop((time, frame) => this.tick(time, frame));
  }

  get frameCount(): number {
    return this.rendered;
  }

  /**
   * Resumes after the viewer's next animation-loop tick: a window frame on the desktop, the session's frame in an
   * immersive session (where window frames stop). Sliced work paced by this keeps the headset's frame rate. A
   * hidden tab ticks no frames: a timer resumes the work after {@link FRAME_WAIT_MAX_MS} then.
   */
  nextFrame(): Promise<void> {
    return new Promise((resolve) => {
      const timer = setTimeout(() => {
        const at = this.frameWaiters.indexOf(done);
        if (at >= 0) this.frameWaiters.splice(at, 1);
        resolve();
      }, FRAME_WAIT_MAX_MS);
      const done = () => {
        clearTimeout(timer);
        resolve();
      };
      this.frameWaiters.push(done);
    });
  }

  get currentModel(): LoadedModel | null {
    return this.model;
  }

  /** Shows `model` instead of the current one and frames it; the old model's GPU memory is freed. */
  setModel(model: LoadedModel): void {
    if (this.model) {
      this.modelPivot.remove(this.model.root);
      disposeModelTree(this.model.root);
    }
    this.model = model;
    this.modelPivot.add(model.root);
    this.scale = 1;
    this.placePivot();
    this.frameModel();
  }

  /** World units per model unit (the display scale: 1 after a load on the desktop; the XR placement's in XR). */
  get modelScale(): number {
    return this.inXr ? this.placement.scale.x : this.scale;
  }

  /** True while an immersive session presents: the camera is the headset's, the model stands at its placement. */
  get inXr(): boolean {
    return this.renderer.xr.isPresenting;
  }

  /**
   * Scales the model about its centre for display. Everything drawn lives in model space under the model's
   * root, so strokes and curves scale with it exactly; the camera keeps its view of the centre. Call the
   * projector's `updateTransforms` afterwards (picking reads world matrices).
   */
  setModelScale(scale: number): void {
    if (!(scale > 0) || !Number.isFinite(scale)) return;
    if (this.inXr) {
      // In XR the placement scales about the model's centre (the placement's origin); the headset is the camera.
      this.placement.scale.setScalar(scale);
      this.placement.updateMatrixWorld(true);
      return;
    }
    const ratio = scale / this.scale;
    this.scale = scale;
    this.placePivot();
    // Keep the same framing: the camera moves with the scaled model (it orbits the centre at the origin).
    this.camera.position.multiplyScalar(ratio);
    this.camera.near *= ratio;
    this.camera.far *= ratio;
    this.camera.updateProjectionMatrix();
    this.controls.minDistance *= ratio;
    this.controls.maxDistance *= ratio;
    this.controls.target.multiplyScalar(ratio);
    this.controls.update();
    this.requestRender();
  }

  /** Re-centres for display (keeps world coordinates small: float32 precision on the GPU), at the display scale. */
  private placePivot(): void {
    if (!this.model) return;
    const [cx, cy, cz] = boundsCenter(this.model.bounds);
    const s = this.scale;
    this.modelPivot.scale.setScalar(s);
    this.modelPivot.position.set(-s * cx, -s * cy, -s * cz);
    this.placement.updateMatrixWorld(true);
  }

  /** Points the camera at the whole model from the front, slightly above, fitting its box on screen. */
  frameModel(): void {
    // In XR the headset is the camera: the placement frames the model.
    if (!this.model || this.inXr) return;
    const b = this.model.bounds;
    const s = this.scale;
    const radius = Math.max((s * boundsDiagonal(b)) / 2, 1e-9);
    const view = _v.set(0, 0.3, 1).normalize();
    const right = new Vector3(1, 0, 0);
    const up = new Vector3().crossVectors(view, right);
    const tanV = Math.tan((this.camera.fov * Math.PI) / 360);
    const tanH = tanV * this.camera.aspect;
    // Fit the eight corners of the (re-centred) box: the sphere would leave the slab tiny.
    let distance = 0;
    const h = [(s * (b.max[0] - b.min[0])) / 2, (s * (b.max[1] - b.min[1])) / 2, (s * (b.max[2] - b.min[2])) / 2];
    const corner = new Vector3();
    for (let i = 0; i < 8; i++) {
      corner.set(i & 1 ? h[0] : -h[0], i & 2 ? h[1] : -h[1], i & 4 ? h[2] : -h[2]);
      const along = corner.dot(view);
      distance = Math.max(
        distance,
        along + Math.abs(corner.dot(right)) / tanH,
        along + Math.abs(corner.dot(up)) / tanV,
      );
    }
    distance *= 1.08;
    this.camera.near = radius / 200;
    this.camera.far = distance + radius * 20;
    this.camera.position.copy(view).multiplyScalar(distance);
    this.camera.up.set(0, 1, 0);
    this.camera.updateProjectionMatrix();
    this.controls.target.set(0, 0, 0);
    this.controls.minDistance = radius / 100;
    this.controls.maxDistance = radius * 20;
    this.controls.update();
    this.isFramed = true;
    this.requestRender();
  }

  requestRender(): void {
    this.needsRender = true;
  }

  /**
   * Compiles the programs of the model's materials (as patched by the paint engine) and waits until they
   * are linked, with automatic desktop frames held meanwhile: with KHR_parallel_shader_compile the GPU
   * process compiles them while the main thread runs, where the first frame would block on them
   * (0.1–0.3 s under software WebGL). Frames rendered on request ({@link renderNow}) and XR frames
   * do not wait: they compile what they still need, as before. Resolves when the programs are ready (without
   * KHR_parallel_shader_compile: once the GPU has caught up and their status was read; see below).
   */
  async compileBeforeShowing(root: Object3D): Promise<void> {
    if (!this.renderer.extensions.has('KHR_parallel_shader_compile')) return this.compileThenFinishWhenIdle(root);
    this.compiling++;
    try {
      // Bounded: a lost context never reports its programs linked, and frames must not wait forever.
      let timer: ReturnType<typeof setTimeout> | undefined;
      const timeout = new Promise<void>((resolve) => {
        timer = setTimeout(resolve, COMPILE_WAIT_MAX_MS);
      });
      await Promise.race([this.renderer.compileAsync(root, this.camera, this.scene), timeout]);
      clearTimeout(timer);
    } finally {
      this.compiling--;
      this.requestRender();
    }
  }

  /**
   * Without KHR_parallel_shader_compile a program's status cannot be asked without blocking: the programs are
   * started, and three's first-use queries (link status, logs, uniforms: round trips behind every queued command)
   * run once the GPU has caught up with the model's upload and the paint's island masks, frames held meanwhile:
   * in the first frame they waited 0.3 s for that queue under software WebGL.
   */
  private async compileThenFinishWhenIdle(root: Object3D): Promise<void> {
    // The whole scene, not only the model: what the first frame shows beside it (cursor, curves, presence) too.
    this.renderer.compile(root.parent ? this.scene : root, this.camera, this.scene);
    const gl = this.renderer.getContext() as WebGL2RenderingContext;
    const idle = new GpuIdleProbe(gl, () => this.rendered);
    const started = performance.now();
    this.compiling++;
    try {
      while (!idle.idle()) {
        if (performance.now() - started > COMPILE_WAIT_MAX_MS) return;
        await this.nextFrame();
      }
      for (const program of this.renderer.info.programs ?? []) finishFirstUse(program as unknown as ThreeProgram);
    } finally {
      idle.dispose();
      this.compiling--;
      this.requestRender();
    }
  }

  /** Pauses rendering (benchmarks measure loading without software-GL frames in the way). */
  setPaused(paused: boolean): void {
    this.paused = paused;
    if (!paused) this.requestRender();
  }

  /** Renders now, synchronously: pixels can be read back in the same task. */
  renderNow(): void {
    const started = phaseTimes.start('render');
    this.beforeRender();
    this.renderer.render(this.scene, this.camera);
    this.rendered++;
    this.needsRender = false;
    phaseTimes.end('render', started);
  }

  /** The world-space ray under a client (CSS pixel) position. */
  rayFromClient(clientX: number, clientY: number, out: Ray): Ray {
    const rect = this.canvas.getBoundingClientRect();
    _ndc.set(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    out.origin.setFromMatrixPosition(this.camera.matrixWorld);
    out.direction.set(_ndc.x, _ndc.y, 0.5).unproject(this.camera).sub(out.origin).normalize();
    return out;
  }

  /** Client (CSS pixel) position of a world point, and whether it is in front of the camera and inside the canvas. */
  clientFromWorld(world: Vector3): { x: number; y: number; inView: boolean } {
    const rect = this.canvas.getBoundingClientRect();
    this.camera.updateMatrixWorld();
    _v.copy(world).project(this.camera);
    const inView = _v.z > -1 && _v.z < 1 && Math.abs(_v.x) <= 1 && Math.abs(_v.y) <= 1;
    return { x: rect.left + ((_v.x + 1) / 2) * rect.width, y: rect.top + ((1 - _v.y) / 2) * rect.height, inView };
  }

  private resize(): void {
    if (this.inXr) return; // three sizes the XR framebuffer; the desktop size comes back on exit
    const w = this.canvas.clientWidth || 1;
    const h = this.canvas.clientHeight || 1;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    if (this.isFramed) this.frameModel();
    this.requestRender();
  }

  /**
   * Enters the XR view: the desktop camera and scale are kept for {@link exitXrView}; the model is re-centred
   * at scale 1 under the placement, which the XR controller places. Depth range fits a room (metres).
   */
  enterXrView(): void {
    this.desktopView = {
      position: this.camera.position.clone(),
      quaternion: this.camera.quaternion.clone(),
      near: this.camera.near,
      far: this.camera.far,
      target: this.controls.target.clone(),
      scale: this.scale,
      model: this.model,
    };
    this.controls.enabled = false;
    this.scale = 1;
    this.placePivot();
    this.camera.near = 0.02;
    this.camera.far = 200;
    this.camera.updateProjectionMatrix();
  }

  /** Back to the desktop view as it was before {@link enterXrView}: camera, orbit target and model scale. */
  exitXrView(): void {
    const v = this.desktopView;
    this.placement.position.set(0, 0, 0);
    this.placement.quaternion.identity();
    this.placement.scale.setScalar(1);
    this.controls.enabled = true;
    if (v && v.model !== this.model) {
      // Another model was opened in XR: frame it anew rather than restore the old model's view.
      this.scale = 1;
      this.placePivot();
      this.desktopView = null;
      this.placement.updateMatrixWorld(true);
      this.resize();
      this.frameModel();
      return;
    }
    if (v) {
      this.scale = v.scale;
      this.placePivot();
      this.camera.position.copy(v.position);
      this.camera.quaternion.copy(v.quaternion);
      this.camera.near = v.near;
      this.camera.far = v.far;
      this.controls.target.copy(v.target);
    }
    this.placement.updateMatrixWorld(true);
    this.desktopView = null;
    this.resize();
    this.controls.update();
    this.requestRender();
  }

  private desktopView: {
    position: Vector3;
    quaternion: Quaternion;
    near: number;
    far: number;
    target: Vector3;
    scale: number;
    model: LoadedModel | null;
  } | null = null;

  private tick(time: number, frame?: XRFrame): void {
    const started = phaseTimes.start('frame');
    this.runFrame(time, frame);
    phaseTimes.end('frame', started);
  }

  private runFrame(time: number, frame?: XRFrame): void {
    if (this.frameWaiters.length > 0) this.releaseFrameWaiters();
    if (frame && this.renderer.xr.isPresenting) {
      // A headset needs every frame rendered; the XR work (input, paint, panel) runs first.
      this.xrFrame?.(time, frame);
      this.renderNow();
      return;
    }
    if (this.paused || this.compiling > 0 || !this.needsRender) return;
    this.renderNow();
  }

  /** Resumes the work waiting for a frame, after this tick's render (a microtask runs after the tick returns). */
  private releaseFrameWaiters(): void {
    const waiting = this.frameWaiters.splice(0);
    for (const resume of waiting) resume();
  }
}
