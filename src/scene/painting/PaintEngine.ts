import {
  Box3,
  type BufferAttribute,
  BufferGeometry,
  DoubleSide,
  Float32BufferAttribute,
  LinearFilter,
  type Material,
  Matrix3,
  Matrix4,
  Mesh,
  NoBlending,
  type Object3D,
  OrthographicCamera,
  RawShaderMaterial,
  RGBAFormat,
  type ShaderMaterialParameters,
  type Texture,
  UnsignedByteType,
  Vector3,
  Vector4,
  type WebGLProgramParametersWithUniforms,
  type WebGLRenderer,
  WebGLRenderTarget,
} from 'three';
import type { MeshBVH } from 'three-mesh-bvh';
import compositeFrag from '../../../shaders/compositeLayer.frag.glsl?raw';
import dilateFrag from '../../../shaders/dilate.frag.glsl?raw';
import fullscreenVert from '../../../shaders/fullscreen.vert.glsl?raw';
import islandMaskFrag from '../../../shaders/islandMask.frag.glsl?raw';
import stampFrag from '../../../shaders/paintStamp.frag.glsl?raw';
import uvSpaceVert from '../../../shaders/uvSpace.vert.glsl?raw';
import { isEraseStamp, STAMP_FLOATS, STAMP_RADIUS, stampOpacity } from '../../core/paint/strokeStamps';
import { phaseTimes } from '../../core/perf/phaseTimes';
import { GpuFence } from '../gpuFence';
import { preparedSurfaceArea, preparedUVGroups } from '../loading/preparedMeshes';
import { finishFirstUse, type ThreeProgram } from '../programFirstUse';
import { PREMULTIPLIED_OVER } from './blending';
import { NearbyTriangles } from './NearbyTriangles';
import { RawDisplayPass } from './RawDisplayPass';
import { RawStampPass, STAMP_DATA_FLOATS, STAMPS_PER_DRAW } from './RawStampPass';
import { bindTarget, onContextRestored } from './rawGl';

export { STAMPS_PER_DRAW };

/** Floats per stamp: the layout of core/paint/strokeStamps.ts. */
const STAMP_STRIDE = STAMP_FLOATS;
/** Layers the display pass composites itself; with more, they are blended into a scratch target first. */
const MAX_DISPLAY_LAYERS = 8;

/** Texels per paint layer for the whole model, split between meshes by surface area. */
export const DEFAULT_TEXEL_BUDGET = 2048 * 2048;

/** A copy of one layer's paint on every mesh; opaque outside the engine. */
export interface LayerSnapshot {
  targets: Map<object, WebGLRenderTarget>;
}

interface MeshSurface {
  mesh: Mesh;
  geometry: BufferGeometry;
  size: number;
  /**
   * The stamp pass rasterizes only the triangles near the stamps (their vertex indices, found by
   * `triangles`), so the GPU cost follows the brush area, not the mesh size.
   */
  triangles: NearbyTriangles;
  /** Bumped when the triangles change: the stamp pass updates its draw once per change. */
  indexVersion: number;
  /** UV rectangle painted since the last flush (u0, v0, u1, v1); composite and dilation stay inside it. */
  dirty: Float64Array;
  /** Whether the surface is in the engine's list to recomposite. */
  queued: boolean;
  /** Model → mesh-local, and the local re-centring offset the shaders subtract. */
  modelToLocal: Matrix4;
  localCenter: Vector3;
  /** The local centre in model space: stamps are sent relative to it. */
  modelCenter: Vector3;
  /** Linear parts of mesh-local → model for points and normals (uniforms of the UV-space passes). */
  localToModel3: Matrix3;
  normalToModel3: Matrix3;
  /** Upper bound of local units per model unit (for the conservative triangle search box). */
  localScale: number;
  /** Mesh bounds in model space, for culling stamps. */
  modelBox: Box3;
  layers: Map<string, WebGLRenderTarget>;
  mask: WebGLRenderTarget;
  display: WebGLRenderTarget;
}

const _a = new Vector3();
const _b = new Vector3();
const _n = new Vector3();
const _box = new Box3();
const _scissor = new Vector4();

/** The GLSL ES 1.00 preamble the raw materials need (three adds none to them). */
const RAW_VERTEX_HEADER =
  'precision highp float;\nprecision highp int;\nattribute vec3 position;\nattribute vec3 normal;\nattribute vec2 uv;\n';
const RAW_FRAGMENT_HEADER = 'precision highp float;\nprecision highp int;\n';

/**
 * Texture painting in UV space on the GPU (after S. Shahrabi's technique): every paint layer has
 * a render target per mesh; brush stamps are drawn by rasterizing the mesh at its UVs and testing
 * each fragment's surface point against the stamp capsules in 3D. The visible layers are then
 * composited and dilated across UV seams into one display texture per mesh, which the mesh's
 * own material blends over its colour: the model's textures are never modified.
 *
 * The per-frame path (stamp + flush) allocates nothing, and a painted frame costs two draws per
 * mesh, both issued with WebGL directly (a handful of GL calls each, no renderer.render): the
 * stamps over the triangles near them (RawStampPass), then one display pass that composites and
 * dilates together (RawDisplayPass).
 *
 * Paint is derived state: the document's strokes are the truth, and {@link clearLayer} plus
 * replaying strokes rebuilds a layer exactly.
 */
export class PaintEngine {
  readonly surfaces: MeshSurface[] = [];
  /** The paint surface of each mesh of the model, by mesh index; null for meshes without UVs. */
  private readonly byMesh: (MeshSurface | null)[] = [];
  private readonly camera = new OrthographicCamera();
  /** The stamp pass, drawn without renderer.render (see RawStampPass). */
  private readonly stampPass: RawStampPass;
  /** One draw's stamps, as the stamp shader reads them. */
  private readonly stampData = new Float32Array(STAMPS_PER_DRAW * STAMP_DATA_FLOATS);
  private readonly maskMaterial: RawShaderMaterial;
  private readonly blendMaterial: RawShaderMaterial;
  private readonly copyMaterial: RawShaderMaterial;
  /** The display pass, drawn without renderer.render (see RawDisplayPass). */
  private readonly displayPass: RawDisplayPass;
  /** The island-mask pass: a whole mesh at its UVs. */
  private readonly uvMesh: Mesh;
  /** The full-screen passes (display, copy, blend). */
  private readonly quad: Mesh;
  /** The copy material's background compile (see prepareReplay): passed once compiled; null before it started. */
  private copyCompiled: GpuFence | null = null;
  /** Whether the copy material's program has had its first use (status and uniforms read; see prepareReplay). */
  private copyFinished = false;
  private readonly scratch = new Map<number, WebGLRenderTarget>();
  private readonly patchedMaterials: Material[] = [];
  private layerOrder: { id: string; visible: boolean }[] = [];
  /** Per stamp of the current {@link stamp} call: whether it reaches the mesh being drawn. */
  private touches = new Uint8Array(4096);
  /** Surfaces whose display must be recomposited before the next frame (flagged by `queued`). */
  private readonly dirty: MeshSurface[] = [];
  /** The visible layer textures of the surface being displayed. */
  private readonly visible: Texture[] = [];
  /** Renderer state saved by {@link beginPasses}. */
  private savedTarget: WebGLRenderTarget | null = null;
  private savedAutoClear = true;
  private savedXr = false;
  /** Three's state saved while raw passes draw (see saveRawState), and whether a batch is open. */
  private rawStateSaved = false;
  private rawSavedTarget: WebGLRenderTarget | null = null;
  private rawSavedVertexArray: WebGLVertexArrayObject | null = null;
  private inBatch = false;
  private readonly gl: WebGL2RenderingContext;
  private readonly unsubscribeRestore: () => void;
  drawCalls = 0;
  /**
   * Set while a sliced replay runs (PaintSync): the GPU then has a slice of stamps queued almost all the time, and a
   * frame that finished a display program's link (a status query, uniform locations: round trips behind the queue)
   * would wait for the whole slice — 0.6 s under software GL. Frames then only start links; the replay finishes them
   * in prepareReplay, at the start of a slice, when the GPU has caught up.
   */
  deferLinkFinish = false;
  /**
   * Called after the WebGL context came back from a loss. Every paint target is empty then (the
   * island masks are redrawn here): the owner repaints the layers from the document.
   */
  onContextRestored: (() => void) | null = null;

  constructor(
    private readonly renderer: WebGLRenderer,
    meshes: readonly Mesh[],
    modelRoot: Object3D,
    texelBudget = DEFAULT_TEXEL_BUDGET,
    /** Draw the triangles near the stamps as runs of each mesh's index when possible (false: tests of the fallback). */
    drawRanges = true,
  ) {
    this.gl = renderer.getContext() as WebGL2RenderingContext;
    this.stampPass = new RawStampPass(
      renderer,
      RAW_VERTEX_HEADER + uvSpaceVert,
      RAW_FRAGMENT_HEADER + stampFrag,
      RAW_FRAGMENT_HEADER,
    );
    this.maskMaterial = sharedMaskMaterial(renderer);
    this.blendMaterial = rawMaterial(fullscreenVert, compositeFrag, {
      uniforms: { layer: { value: null } },
      ...PREMULTIPLIED_OVER,
    });
    this.copyMaterial = rawMaterial(fullscreenVert, compositeFrag, {
      uniforms: { layer: { value: null } },
      blending: NoBlending,
    });
    this.uvMesh = passMesh(new BufferGeometry(), this.maskMaterial);
    // The full-screen triangle of three's FullScreenQuad.
    const quad = new BufferGeometry();
    quad.setAttribute('position', new Float32BufferAttribute([-1, 3, 0, -1, -1, 0, 3, -1, 0], 3));
    quad.setAttribute('uv', new Float32BufferAttribute([0, 2, 0, 0, 2, 0], 2));
    this.quad = passMesh(quad, this.copyMaterial);
    this.camera.matrixAutoUpdate = false;
    this.displayPass = new RawDisplayPass(
      renderer,
      RAW_VERTEX_HEADER + fullscreenVert,
      (layers) => RAW_FRAGMENT_HEADER + compositeFunction(layers) + dilateFrag,
      rawMaterial('', '', { side: DoubleSide, blending: NoBlending }),
    );
    this.camera.matrixWorldAutoUpdate = false;

    const areas = meshes.map((m) => (m.geometry.getAttribute('uv') ? surfaceArea(m) : 0));
    const totalArea = areas.reduce((s, a) => s + a, 0) || 1;
    const maxSize = Math.min(4096, renderer.capabilities.maxTextureSize);
    modelRoot.updateMatrixWorld(true);
    meshes.forEach((mesh, i) => {
      this.byMesh[i] = null;
      if (!mesh.geometry.getAttribute('uv')) return;
      const size = clampPow2(Math.sqrt((texelBudget * areas[i]) / totalArea), 64, maxSize);
      const modelToLocal = new Matrix4().copy(mesh.matrixWorld).invert().multiply(modelRoot.matrixWorld);
      mesh.geometry.computeBoundingBox();
      const localBox = mesh.geometry.boundingBox!;
      const localToModel = new Matrix4().copy(modelToLocal).invert();
      const localCenter = localBox.getCenter(new Vector3());
      const e = modelToLocal.elements;
      const maxScale = Math.max(
        Math.hypot(e[0], e[1], e[2]),
        Math.hypot(e[4], e[5], e[6]),
        Math.hypot(e[8], e[9], e[10]),
      );
      const uv = mesh.geometry.getAttribute('uv') as BufferAttribute;
      const bvh = mesh.geometry.boundsTree as MeshBVH;
      // Runs of the mesh's own index need a BVH that keeps triangles in index order, and multi-draw.
      const copyIndices = bvh.indirect || !this.stampPass.drawsRanges || !drawRanges;
      const groups = preparedUVGroups(mesh.geometry) ?? undefined;
      const triangles = new NearbyTriangles(bvh, mesh.geometry.index!.array, uv, 4096, copyIndices, groups);
      const surface: MeshSurface = {
        mesh,
        geometry: mesh.geometry,
        size,
        triangles,
        indexVersion: 0,
        dirty: new Float64Array([1, 1, 0, 0]),
        queued: false,
        modelToLocal,
        localCenter,
        modelCenter: localCenter.clone().applyMatrix4(localToModel),
        localToModel3: new Matrix3().setFromMatrix4(localToModel),
        normalToModel3: new Matrix3().getNormalMatrix(localToModel),
        localScale: maxScale,
        modelBox: localBox.clone().applyMatrix4(localToModel),
        layers: new Map(),
        mask: createTarget(size),
        display: createTarget(size),
      };
      this.surfaces.push(surface);
      this.byMesh[i] = surface;
      this.renderIslandMask(surface);
      this.clearTarget(surface.display);
      this.patchMaterial(mesh, surface.display.texture);
    });
    this.unsubscribeRestore = onContextRestored(renderer, () => {
      // three compiles its programs again: the copy's is prepared again before the next replay.
      this.copyCompiled = null;
      this.copyFinished = false;
      for (const s of this.surfaces) {
        this.renderIslandMask(s);
        this.markAllDirty(s);
      }
      this.onContextRestored?.();
    });
  }

  /** Whether any mesh can be painted (meshes without UVs cannot, yet). */
  get isPaintable(): boolean {
    return this.surfaces.length > 0;
  }

  /** GPU memory of the paint targets, bytes (RGBA8). */
  get gpuBytes(): number {
    let texels = 0;
    for (const s of this.surfaces) texels += s.size * s.size * (2 + s.layers.size);
    for (const t of this.scratch.values()) texels += t.width * t.height;
    return texels * 4;
  }

  /** The layers to composite, bottom first; changes recomposite every mesh. */
  setLayers(layers: { id: string; visible: boolean }[]): void {
    this.layerOrder = layers.map((l) => ({ id: l.id, visible: l.visible }));
    for (const s of this.surfaces) {
      for (const l of layers) this.layerTarget(s, l.id);
      for (const [id, target] of s.layers) {
        if (!layers.some((l) => l.id === id)) {
          target.dispose();
          s.layers.delete(id);
        }
      }
      this.markAllDirty(s);
    }
  }

  private markAllDirty(s: MeshSurface): void {
    s.dirty[0] = 0;
    s.dirty[1] = 0;
    s.dirty[2] = 1;
    s.dirty[3] = 1;
    this.queue(s);
  }

  private queue(s: MeshSurface): void {
    if (s.queued) return;
    s.queued = true;
    this.dirty.push(s);
  }

  /**
   * Draws stamps (model space, laid out by core/paint/strokeStamps.ts) into a layer, on every mesh
   * they touch. Erase stamps (negated opacity, `StampStyle.erase`) remove the layer's paint where
   * their brush covers instead; paint and erase stamps may be mixed and apply in order.
   * Allocation-free; display textures update at the next {@link flush}. A no-op while the WebGL
   * context is lost.
   */
  stamp(layerId: string, stamps: Float32Array | Float64Array, count: number): void {
    if (this.touches.length < count) this.touches = new Uint8Array(count * 2);
    const touches = this.touches;
    for (const s of this.surfaces) {
      // Which stamps reach this mesh: tested once, then reused by the triangle search and the draw.
      let first = -1;
      for (let i = 0; i < count; i++) {
        touches[i] = this.stampTouches(s, stamps, i) ? 1 : 0;
        if (touches[i] && first < 0) first = i;
      }
      if (first < 0) continue;
      if (!this.collectNearby(s, stamps, first, count)) continue;
      this.saveRawState();
      const target = this.layerTarget(s, layerId);
      // Batches of up to STAMPS_PER_DRAW; a change between painting and erasing starts a new one
      // (a draw has one blend state), so mixed calls keep their order.
      let n = 0;
      let erase = false;
      for (let i = first; i < count; i++) {
        if (!touches[i]) continue;
        const eraseStamp = isEraseStamp(stamps, i);
        if (n > 0 && eraseStamp !== erase) {
          this.drawStamps(s, target, n, erase);
          n = 0;
        }
        erase = eraseStamp;
        this.writeStampData(s, stamps, i, n++);
        if (n === STAMPS_PER_DRAW) {
          this.drawStamps(s, target, n, erase);
          n = 0;
        }
      }
      if (n > 0) this.drawStamps(s, target, n, erase);
      this.queue(s);
    }
    if (!this.inBatch) this.restoreRawState();
  }

  /**
   * Starts a batch of {@link stamp} and {@link flush} calls (a frame's paint submit): between them
   * the raw passes leave their framebuffer and vertex array bound, and {@link endBatch} gives three
   * its own back once, instead of after every call. Nothing may render with three in between.
   */
  beginBatch(): void {
    this.inBatch = true;
  }

  endBatch(): void {
    this.inBatch = false;
    this.restoreRawState();
  }

  /** Remembers three's render target and vertex array before the first raw draw changes them. */
  private saveRawState(): void {
    if (this.rawStateSaved) return;
    this.rawStateSaved = true;
    this.rawSavedTarget = this.renderer.getRenderTarget();
    this.rawSavedVertexArray = this.gl.getParameter(this.gl.VERTEX_ARRAY_BINDING) as WebGLVertexArrayObject | null;
  }

  /**
   * Rebinds what the raw passes changed: three's vertex array (three assumes its own stays bound
   * between its draws) and its render target (framebuffer, viewport, scissor).
   */
  private restoreRawState(): void {
    if (!this.rawStateSaved) return;
    this.rawStateSaved = false;
    if (!this.gl.isContextLost()) this.gl.bindVertexArray(this.rawSavedVertexArray);
    this.renderer.setRenderTarget(this.rawSavedTarget);
    this.rawSavedTarget = null;
    this.rawSavedVertexArray = null;
  }

  /**
   * Points the surface's nearby index at the triangles within reach of stamps [first, count) —
   * reusing the previous set when it still covers them — and grows its dirty UV rectangle by
   * theirs. False when no triangle is near.
   */
  private collectNearby(s: MeshSurface, stamps: ArrayLike<number>, first: number, count: number): boolean {
    let x0 = Infinity;
    let y0 = Infinity;
    let z0 = Infinity;
    let x1 = -Infinity;
    let y1 = -Infinity;
    let z1 = -Infinity;
    for (let i = first; i < count; i++) {
      if (!this.touches[i]) continue;
      const o = i * STAMP_STRIDE;
      const r = stamps[o + STAMP_RADIUS] * s.localScale;
      _a.set(stamps[o], stamps[o + 1], stamps[o + 2]).applyMatrix4(s.modelToLocal);
      _b.set(stamps[o + 3], stamps[o + 4], stamps[o + 5]).applyMatrix4(s.modelToLocal);
      x0 = Math.min(x0, _a.x - r, _b.x - r);
      y0 = Math.min(y0, _a.y - r, _b.y - r);
      z0 = Math.min(z0, _a.z - r, _b.z - r);
      x1 = Math.max(x1, _a.x + r, _b.x + r);
      y1 = Math.max(y1, _a.y + r, _b.y + r);
      z1 = Math.max(z1, _a.z + r, _b.z + r);
    }
    const triangles = s.triangles;
    if (triangles.query(x0, y0, z0, x1, y1, z1)) s.indexVersion++;
    if (triangles.count === 0) return false;
    const r = triangles.uvRect;
    const d = s.dirty;
    if (r[0] < d[0]) d[0] = r[0];
    if (r[1] < d[1]) d[1] = r[1];
    if (r[2] > d[2]) d[2] = r[2];
    if (r[3] > d[3]) d[3] = r[3];
    return true;
  }

  /**
   * Copies a layer's paint on every mesh (a checkpoint that repaints can restart from). The copy
   * costs one layer's worth of GPU memory until {@link disposeSnapshot}.
   */
  snapshotLayer(layerId: string): LayerSnapshot {
    const targets = new Map<MeshSurface, WebGLRenderTarget>();
    for (const s of this.surfaces) {
      const source = s.layers.get(layerId);
      if (!source) continue;
      const copy = createTarget(s.size);
      this.copyTexture(source, copy);
      targets.set(s, copy);
    }
    return { targets };
  }

  /** Replaces a layer's paint with a snapshot of it. */
  restoreLayer(layerId: string, snapshot: LayerSnapshot): void {
    for (const s of this.surfaces) {
      const target = this.layerTarget(s, layerId);
      const copy = snapshot.targets.get(s);
      if (copy) this.copyTexture(copy, target);
      else this.clearTarget(target);
      this.markAllDirty(s);
    }
  }

  disposeSnapshot(snapshot: LayerSnapshot): void {
    for (const t of snapshot.targets.values()) t.dispose();
    snapshot.targets.clear();
  }

  /** GPU bytes a snapshot holds. */
  snapshotBytes(snapshot: LayerSnapshot): number {
    let texels = 0;
    for (const t of snapshot.targets.values()) texels += t.width * t.height;
    return texels * 4;
  }

  private copyTexture(from: WebGLRenderTarget, to: WebGLRenderTarget): void {
    this.beginPasses();
    this.copyMaterial.uniforms.layer.value = from.texture;
    this.quad.material = this.copyMaterial;
    this.pass(this.quad, to);
    this.endPasses();
  }

  /** Empties a layer on every mesh. */
  clearLayer(layerId: string): void {
    for (const s of this.surfaces) {
      const t = s.layers.get(layerId);
      if (t) this.clearTarget(t);
      this.markAllDirty(s);
    }
  }

  /**
   * Whether a sliced replay may stamp now: false while a program it draws with still links in the background (asking
   * starts it), so that no slice waits for the shader compiler. A linked program is finished (its status and uniform
   * locations read: round trips behind every queued command) only when `gpuIdle` says nothing is queued, else the
   * query would wait for the last frame's render or slice. Live strokes do not ask: the drawing controller asks from the
   * session's start, each time the GPU has caught up (`gpuCaughtUp`), so that the first stroke does not link in its frame.
   */
  prepareReplay(gpuIdle: () => boolean = () => true): boolean {
    if (this.preparedFor(false)) return true;
    if (!gpuIdle()) return false;
    const started = phaseTimes.start('paintPrepare');
    const ready = this.preparedFor(true);
    phaseTimes.end('paintPrepare', started);
    return ready;
  }

  /** Starts what prepareReplay needs; with `finish`, finishes what has linked. Whether all of it is ready. */
  private preparedFor(finish: boolean): boolean {
    let ready = this.stampPass.prepare(finish);
    ready = this.stampPass.prepareSurfaces(this.surfaces, finish) && ready;
    for (const surface of this.surfaces)
      ready = this.displayPass.prepare(this.displayedLayerCount(surface), finish) && ready;
    // The checkpoints' copy (a three material): compiled now, in the background, so that its first use does not wait;
    // linked once a fence issued after it has passed (that works with or without KHR_parallel_shader_compile).
    if (this.copyCompiled === null) {
      // Compiled for a render target like the layers' (a program's key includes the target's colour space).
      const previous = this.renderer.getRenderTarget();
      this.renderer.setRenderTarget(this.surfaces[0]?.display ?? null);
      this.renderer.compile(passMesh(this.quad.geometry, this.copyMaterial), this.camera);
      this.renderer.setRenderTarget(previous);
      this.copyCompiled = new GpuFence(this.renderer.getContext() as WebGL2RenderingContext);
    }
    if (this.copyFinished) return ready;
    // With KHR_parallel_shader_compile a link may finish after the fence: three's program then says when it is ready.
    const copy = this.renderer.properties.get(this.copyMaterial) as { currentProgram?: ThreeProgram };
    const linked = this.copyCompiled.signaled && (copy.currentProgram?.isReady() ?? true);
    if (!linked || !finish) return false;
    // Three reads a program's status and uniforms at its first use: here, while the GPU is idle, not at a checkpoint.
    finishFirstUse(copy.currentProgram);
    this.copyFinished = true;
    return ready;
  }

  /**
   * Recomposites the meshes painted since the last call. Call once per frame, before rendering. Until the display
   * program for the layers shown has linked (in the background, after a change of the layer count: an opened
   * session's three layers), a frame keeps showing the paint as it was and a later one composites it, so that no
   * frame waits for the shader compiler (0.1–1 s under software GL); `now` composites at once (read-backs).
   * Returns false when paint is left to composite: the caller must render another frame (rendering is on demand).
   */
  flush(now = false): boolean {
    if (this.dirty.length === 0) return true;
    if (!now) {
      let ready = true;
      const finish = !this.deferLinkFinish;
      for (const surface of this.dirty)
        ready = this.displayPass.prepare(this.displayedLayerCount(surface), finish) && ready;
      // Held for a replay, the composite waits for its next slice, which asks for a frame: frames rendered meanwhile
      // would keep the GPU busy and the replay from finishing the link (see prepareReplay).
      if (!ready) return this.deferLinkFinish;
    }
    // display() saves three's state before its raw pass (after a >8-layer blend, three drew meanwhile).
    for (let k = 0; k < this.dirty.length; k++) this.display(this.dirty[k]);
    this.dirty.length = 0;
    if (!this.inBatch) this.restoreRawState();
    return true;
  }

  /** How many layer textures the display pass composites on a mesh: its visible layers, or one after a blend pass. */
  private displayedLayerCount(s: MeshSurface): number {
    let shown = 0;
    for (const l of this.layerOrder) if (l.visible && s.layers.has(l.id)) shown++;
    return shown > MAX_DISPLAY_LAYERS ? 1 : shown;
  }

  /** Composites and dilates the painted UV rectangle (plus the dilation reach) of one mesh. */
  private display(s: MeshSurface): void {
    s.queued = false;
    const d = s.dirty;
    const x0 = Math.max(0, Math.floor(d[0] * s.size) - 4);
    const y0 = Math.max(0, Math.floor(d[1] * s.size) - 4);
    const x1 = Math.min(s.size, Math.ceil(d[2] * s.size) + 4);
    const y1 = Math.min(s.size, Math.ceil(d[3] * s.size) + 4);
    d[0] = d[1] = 1;
    d[2] = d[3] = 0;
    if (x1 <= x0 || y1 <= y0) return;
    const visible = this.visible;
    visible.length = 0;
    for (let i = 0; i < this.layerOrder.length; i++) {
      const l = this.layerOrder[i];
      const t = l.visible ? s.layers.get(l.id) : undefined;
      if (t) visible.push(t.texture);
    }
    if (visible.length > MAX_DISPLAY_LAYERS) {
      // More layers than texture units to spare: blend them into a scratch target first.
      const temp = this.scratchTarget(s.size);
      this.beginPasses();
      temp.scissor.set(x0, y0, x1 - x0, y1 - y0);
      temp.scissorTest = true;
      this.renderer.setRenderTarget(temp);
      this.renderer.setClearColor(0x000000, 0);
      this.renderer.clear(true, false, false);
      this.quad.material = this.blendMaterial;
      for (const texture of visible) {
        this.blendMaterial.uniforms.layer.value = texture;
        this.pass(this.quad, temp);
      }
      temp.scissorTest = false;
      this.endPasses();
      visible.length = 1;
      visible[0] = temp.texture;
    }
    // The target's framebuffer, viewport and scissor, through three's state cache.
    this.saveRawState();
    bindTarget(this.renderer, s.display, _scissor.set(x0, y0, x1 - x0, y1 - y0));
    if (this.displayPass.draw(visible, s.mask.texture, 1 / s.size)) this.drawCalls++;
  }

  /** Reads one texel of a layer (or of the composited display with layerId null) at a UV. RGBA 0..255. */
  readTexel(meshIndex: number, layerId: string | null, u: number, v: number): [number, number, number, number] | null {
    const s = this.byMesh[meshIndex];
    if (!s) return null;
    const target = layerId === null ? s.display : s.layers.get(layerId);
    if (!target) return null;
    this.flush(true);
    const x = Math.min(s.size - 1, Math.max(0, Math.floor(u * s.size)));
    const y = Math.min(s.size - 1, Math.max(0, Math.floor(v * s.size)));
    const out = new Uint8Array(4);
    this.renderer.readRenderTargetPixels(target, x, y, 1, 1, out);
    return [out[0], out[1], out[2], out[3]];
  }

  /** All texels of one layer on one mesh (RGBA rows from v = 0), with its size. For QA and tests. */
  readLayer(meshIndex: number, layerId: string): { size: number; pixels: Uint8Array } | null {
    const s = this.byMesh[meshIndex];
    const target = s?.layers.get(layerId);
    if (!s || !target) return null;
    const pixels = new Uint8Array(s.size * s.size * 4);
    this.renderer.readRenderTargetPixels(target, 0, 0, s.size, s.size, pixels);
    return { size: s.size, pixels };
  }

  /**
   * All texels of one mesh's display texture: the visible layers composited and dilated across UV seams, as
   * the model shows them (RGBA rows from v = 0, premultiplied linear), with its size. Flushes pending paint
   * first. Null when the mesh cannot be painted. For export.
   */
  readDisplay(meshIndex: number): { size: number; pixels: Uint8Array } | null {
    const s = this.byMesh[meshIndex];
    if (!s) return null;
    this.flush(true);
    const pixels = new Uint8Array(s.size * s.size * 4);
    this.renderer.readRenderTargetPixels(s.display, 0, 0, s.size, s.size, pixels);
    return { size: s.size, pixels };
  }

  /** Meshes the engine was made for, painted or not (the indices of `readLayer`, `sizeOf`…). */
  get meshCount(): number {
    return this.byMesh.length;
  }

  /** Ids of the layers that have paint targets on a mesh (every layer of {@link setLayers}); [] when not paintable. */
  layerIds(meshIndex: number): string[] {
    return [...(this.byMesh[meshIndex]?.layers.keys() ?? [])];
  }

  /** The renderer the paint targets live on: exports read the model's textures back through it. */
  get glRenderer(): WebGLRenderer {
    return this.renderer;
  }

  /** Texture size of a mesh's paint targets, or 0 when it cannot be painted. */
  sizeOf(meshIndex: number): number {
    return this.byMesh[meshIndex]?.size ?? 0;
  }

  dispose(): void {
    for (const s of this.surfaces) {
      for (const t of s.layers.values()) t.dispose();
      s.mask.dispose();
      s.display.dispose();
    }
    for (const t of this.scratch.values()) t.dispose();
    for (const m of this.patchedMaterials) {
      m.onBeforeCompile = () => {};
      m.needsUpdate = true;
    }
    this.unsubscribeRestore();
    this.stampPass.dispose();
    this.blendMaterial.dispose();
    this.copyMaterial.dispose();
    this.copyCompiled?.dispose();
    this.displayPass.dispose();
    this.quad.geometry.dispose();
  }

  private stampTouches(s: MeshSurface, stamps: ArrayLike<number>, i: number): boolean {
    const o = i * STAMP_STRIDE;
    const r = stamps[o + STAMP_RADIUS];
    _box.min.set(
      Math.min(stamps[o], stamps[o + 3]) - r,
      Math.min(stamps[o + 1], stamps[o + 4]) - r,
      Math.min(stamps[o + 2], stamps[o + 5]) - r,
    );
    _box.max.set(
      Math.max(stamps[o], stamps[o + 3]) + r,
      Math.max(stamps[o + 1], stamps[o + 4]) + r,
      Math.max(stamps[o + 2], stamps[o + 5]) + r,
    );
    return _box.intersectsBox(s.modelBox);
  }

  /** Packs stamp i into slot `slot` of the draw's data (paintStamp.frag.glsl's four vec4). */
  private writeStampData(s: MeshSurface, stamps: ArrayLike<number>, i: number, slot: number): void {
    const o = i * STAMP_STRIDE;
    const d = this.stampData;
    const k = slot * STAMP_DATA_FLOATS;
    // Model space relative to the mesh centre, in doubles here, so float32 on the GPU is exact enough.
    const c = s.modelCenter;
    const radius = stamps[o + STAMP_RADIUS];
    d[k] = stamps[o] - c.x;
    d[k + 1] = stamps[o + 1] - c.y;
    d[k + 2] = stamps[o + 2] - c.z;
    d[k + 3] = radius;
    d[k + 4] = stamps[o + 3] - c.x;
    d[k + 5] = stamps[o + 4] - c.y;
    d[k + 6] = stamps[o + 5] - c.z;
    // A soft edge of a fifth of the radius.
    d[k + 7] = radius * 0.2;
    d[k + 8] = stamps[o + 7];
    d[k + 9] = stamps[o + 8];
    d[k + 10] = stamps[o + 9];
    // Erase stamps carry their strength negated; the blend state, not the sign, makes them erase.
    d[k + 11] = stampOpacity(stamps, i);
    d[k + 12] = stamps[o + 11];
    d[k + 13] = stamps[o + 12];
    d[k + 14] = stamps[o + 13];
    d[k + 15] = 0;
  }

  private drawStamps(s: MeshSurface, target: WebGLRenderTarget, n: number, erase: boolean): void {
    if (this.stampPass.draw(s, target, this.stampData, n, erase)) this.drawCalls++;
  }

  /**
   * Saves what the passes change on the renderer. WebXR is switched off meanwhile, as three's
   * Reflector does: while presenting, render() would otherwise draw the pass once per eye.
   */
  private beginPasses(): void {
    const renderer = this.renderer;
    // Three draws now: it must find its own vertex array and target bound.
    this.restoreRawState();
    this.savedTarget = renderer.getRenderTarget();
    this.savedAutoClear = renderer.autoClear;
    this.savedXr = renderer.xr.enabled;
    renderer.autoClear = false;
    renderer.xr.enabled = false;
  }

  private endPasses(): void {
    const renderer = this.renderer;
    renderer.xr.enabled = this.savedXr;
    renderer.setRenderTarget(this.savedTarget);
    renderer.autoClear = this.savedAutoClear;
    this.savedTarget = null;
  }

  /** One draw: a single pass mesh rendered as the whole "scene", between begin/endPasses. */
  private pass(mesh: Mesh, target: WebGLRenderTarget): void {
    this.renderer.setRenderTarget(target);
    this.renderer.render(mesh, this.camera);
    this.drawCalls++;
  }

  private layerTarget(s: MeshSurface, layerId: string): WebGLRenderTarget {
    let t = s.layers.get(layerId);
    if (!t) {
      t = createTarget(s.size);
      this.clearTarget(t);
      s.layers.set(layerId, t);
    }
    return t;
  }

  private scratchTarget(size: number): WebGLRenderTarget {
    let t = this.scratch.get(size);
    if (!t) {
      t = createTarget(size);
      this.scratch.set(size, t);
    }
    return t;
  }

  private clearTarget(target: WebGLRenderTarget): void {
    const renderer = this.renderer;
    const previous = renderer.getRenderTarget();
    renderer.setRenderTarget(target);
    renderer.setClearColor(0x000000, 0);
    renderer.clear(true, false, false);
    renderer.setRenderTarget(previous);
  }

  private renderIslandMask(s: MeshSurface): void {
    this.clearTarget(s.mask);
    this.uvMesh.geometry = s.mesh.geometry;
    this.uvMesh.material = this.maskMaterial;
    (this.maskMaterial.uniforms.localCenter.value as Vector3).copy(s.localCenter);
    (this.maskMaterial.uniforms.localToModel.value as Matrix3).copy(s.localToModel3);
    this.beginPasses();
    this.pass(this.uvMesh, s.mask);
    this.endPasses();
    this.drawCalls--; // set-up, not painting
  }

  /** Blends the mesh's display texture over its material's colour, through the mesh's own UVs. */
  private patchMaterial(mesh: Mesh, paint: Texture): void {
    const materials = Array.isArray(mesh.material) ? mesh.material : [mesh.material];
    // Each mesh gets its own material copies: shared materials would share one paint texture.
    const own = materials.map((m) => m.clone());
    mesh.material = Array.isArray(mesh.material) ? own : own[0];
    for (const m of own) {
      m.onBeforeCompile = (shader: WebGLProgramParametersWithUniforms) => {
        shader.uniforms.paintMap = { value: paint };
        shader.vertexShader = shader.vertexShader
          .replace('#include <common>', '#include <common>\nvarying vec2 vPaintUv;')
          .replace('#include <uv_vertex>', '#include <uv_vertex>\nvPaintUv = uv;');
        shader.fragmentShader = shader.fragmentShader
          .replace('#include <common>', '#include <common>\nuniform sampler2D paintMap;\nvarying vec2 vPaintUv;')
          .replace(
            '#include <map_fragment>',
            '#include <map_fragment>\nvec4 paintSample = texture2D(paintMap, vPaintUv);\ndiffuseColor.rgb = diffuseColor.rgb * (1.0 - paintSample.a) + paintSample.rgb;',
          );
      };
      m.customProgramCacheKey = () => 'draw2vector-paint';
      m.needsUpdate = true;
      this.patchedMaterials.push(m);
    }
  }
}

/** GLSL of composite(q): the layers layer0… blended bottom first, premultiplied "over". */
function compositeFunction(layers: number): string {
  let source = '';
  let body = '';
  for (let i = 0; i < layers; i++) {
    source += `uniform sampler2D layer${i};\n`;
    body += `  l = texture2D(layer${i}, q);\n  c = l + c * (1.0 - l.a);\n`;
  }
  return `${source}vec4 composite(vec2 q) {\n  vec4 c = vec4(0.0);\n  vec4 l;\n${body}  return c;\n}\n`;
}

const maskMaterials = new WeakMap<WebGLRenderer, RawShaderMaterial>();

/**
 * The island-mask material, one per renderer and never disposed: every engine sets its uniforms before
 * its pass, and its program outlives the engines, so the next model's engine does not compile it again
 * in the task that shows the model (~0.1 s under software WebGL).
 */
function sharedMaskMaterial(renderer: WebGLRenderer): RawShaderMaterial {
  let material = maskMaterials.get(renderer);
  if (!material) {
    material = rawMaterial(uvSpaceVert, islandMaskFrag, {
      uniforms: {
        localCenter: { value: new Vector3() },
        localToModel: { value: new Matrix3() },
        normalToModel: { value: new Matrix3() },
      },
      side: DoubleSide,
      blending: NoBlending,
    });
    maskMaterials.set(renderer, material);
  }
  return material;
}

/** A raw shader pass material: GLSL ES 1.00 with our own preamble, no depth. */
function rawMaterial(vertex: string, fragment: string, parameters: ShaderMaterialParameters): RawShaderMaterial {
  return new RawShaderMaterial({
    vertexShader: RAW_VERTEX_HEADER + vertex,
    fragmentShader: RAW_FRAGMENT_HEADER + fragment,
    depthTest: false,
    depthWrite: false,
    ...parameters,
  });
}

/** A mesh rendered alone as a pass: no culling, no matrix updates (the shaders ignore matrices). */
function passMesh(geometry: BufferGeometry, material: Material): Mesh {
  const mesh = new Mesh(geometry, material);
  mesh.frustumCulled = false;
  mesh.matrixAutoUpdate = false;
  mesh.matrixWorldAutoUpdate = false;
  return mesh;
}

function createTarget(size: number): WebGLRenderTarget {
  return new WebGLRenderTarget(size, size, {
    format: RGBAFormat,
    type: UnsignedByteType,
    minFilter: LinearFilter,
    magFilter: LinearFilter,
    generateMipmaps: false,
    depthBuffer: false,
    samples: 0,
  });
}

function clampPow2(x: number, lo: number, hi: number): number {
  const p = 2 ** Math.round(Math.log2(Math.max(1, x)));
  return Math.min(hi, Math.max(lo, p));
}

function surfaceArea(mesh: Mesh): number {
  const g = mesh.geometry;
  const p = g.getAttribute('position');
  const index = g.index;
  const n = index ? index.count : p.count;
  const scale = new Vector3().setFromMatrixScale(mesh.matrixWorld);
  const s2 = Math.abs(scale.x * scale.y);
  // Measured by the surface worker while the model loaded (~0.1 s of main thread at 1M triangles).
  const measured = preparedSurfaceArea(g);
  if (measured !== null) return measured * s2;
  let area = 0;
  for (let i = 0; i < n; i += 3) {
    const a = index ? index.getX(i) : i;
    const b = index ? index.getX(i + 1) : i + 1;
    const c = index ? index.getX(i + 2) : i + 2;
    _a.fromBufferAttribute(p, b).sub(_n.fromBufferAttribute(p, a));
    _b.fromBufferAttribute(p, c).sub(_n);
    area += _a.cross(_b).length() / 2;
  }
  return area * s2;
}
