import {
  BufferGeometry,
  CustomBlending,
  DoubleSide,
  type Matrix3,
  Mesh,
  OrthographicCamera,
  RawShaderMaterial,
  type Vector3,
  type WebGLRenderer,
  WebGLRenderTarget,
} from 'three';
import { phaseTimes } from '../../core/perf/phaseTimes';
import { GpuFence } from '../gpuFence';
import type { ThreeProgram } from '../programFirstUse';
import { ERASE, PREMULTIPLIED_OVER } from './blending';
import type { NearbyTriangles } from './NearbyTriangles';
import { bindTarget, finishLink, linkDone, onContextRestored, startLink } from './rawGl';

/** Stamps per draw call: the shader's MAX_STAMPS. */
export const STAMPS_PER_DRAW = 16;
/** Floats per stamp in {@link RawStampPass.draw}'s data: four vec4 (see paintStamp.frag.glsl). */
export const STAMP_DATA_FLOATS = 16;

/** What the stamp pass needs of a paint surface (PaintEngine's MeshSurface). */
export interface StampSurface {
  /** The mesh's geometry: the pass draws from three's own buffers of its position, normal and uv. */
  readonly geometry: BufferGeometry;
  /** Uniforms of uvSpace.vert. */
  readonly localCenter: Vector3;
  readonly localToModel3: Matrix3;
  readonly normalToModel3: Matrix3;
  /**
   * The triangles to draw: copied vertex indices (`index`, when it collects them), uploaded to an
   * index buffer of our own; else its runs (`ranges`), drawn straight from the mesh's own index
   * buffer with one multi-draw call and nothing uploaded.
   */
  readonly triangles: NearbyTriangles;
  /** Bumped whenever the triangles change. */
  readonly indexVersion: number;
}

/** Our vertex array over three's attribute (and index) buffers. */
interface SurfaceBuffers {
  vao: WebGLVertexArrayObject;
  /** Our index buffer (copied indices), or null when drawing runs of the mesh's own index. */
  indexBuffer: WebGLBuffer | null;
  /** UNSIGNED_SHORT or UNSIGNED_INT (the mesh's index type; ours is always 32-bit). */
  indexType: number;
  /** Indices our index buffer can hold. */
  capacity: number;
  /** The indexVersion uploaded (copied indices) or converted into counts/offsets (runs). */
  version: number;
  /** Per run: index count, and byte offset into the mesh's index buffer (multi-draw arguments). */
  counts: Int32Array;
  offsets: Int32Array;
}

const ATTRIBUTES = ['position', 'normal', 'uv'] as const;

/** For the one-off capture render: reads every attribute the stamp shader reads, draws nothing. */
const CAPTURE_FRAGMENT =
  'varying vec3 vLocalPos;\nvarying vec3 vLocalNormal;\nvoid main() { gl_FragColor = vec4(vLocalPos + vLocalNormal, 1.0); }\n';

/**
 * The brush-stamp pass drawn with WebGL directly: per draw, a framebuffer switch, a program, two
 * uniform uploads and one multi-draw of the runs of the mesh's index near the stamps — instead of
 * renderer.render(), whose fixed CPU cost was most of the per-frame paint submit. Nothing is
 * uploaded per frame but the stamps (a buffer upload costs the main thread far more than a draw).
 *
 * Vertex data is not duplicated: once per mesh (in the background, {@link RawStampPass.prepareSurfaces}, or at its
 * first stamp), one empty renderer.render() of it (draw range 0) makes three.js upload its attributes and index and set up its vertex
 * array, whose buffers and layouts (quantized or interleaved alike) are read back into a vertex
 * array of our own. (Without WEBGL_multi_draw, or for an indirect BVH, the nearby triangles'
 * indices are copied into a dynamic index buffer of our own instead.) Cached state three.js keeps —
 * framebuffer, viewport, program, blending, culling, depth — is set through renderer.state, so
 * its cache stays true; the vertex array bound before a draw is bound again after it.
 */
export class RawStampPass {
  private readonly gl: WebGL2RenderingContext;
  private program: WebGLProgram | null = null;
  /** A program started by {@link prepare} whose link may still run in the background. */
  private linking: WebGLProgram | null = null;
  /** Passed once the capture shader, compiled in the background by {@link prepareSurfaces}, has linked. */
  private captureCompiled: GpuFence | null = null;
  /** What the capture's empty draw renders into (1×1): never the canvas's or an XR session's framebuffer. */
  private captureTarget: WebGLRenderTarget | null = null;
  private stampsLocation: WebGLUniformLocation | null = null;
  private countLocation: WebGLUniformLocation | null = null;
  private centerLocation: WebGLUniformLocation | null = null;
  private localToModelLocation: WebGLUniformLocation | null = null;
  private normalToModelLocation: WebGLUniformLocation | null = null;
  /** The surface whose matrices the program holds (uniforms keep their values between draws). */
  private programSurface: StampSurface | null = null;
  private buffers = new Map<StampSurface, SurfaceBuffers>();
  /** Blend, cull and depth settings handed to renderer.state: premultiplied "over", and erase. */
  private readonly paintSettings: RawShaderMaterial;
  private readonly eraseSettings: RawShaderMaterial;
  private readonly captureMaterial: RawShaderMaterial;
  private readonly captureMesh: Mesh;
  private readonly captureCamera = new OrthographicCamera();
  private readonly matrix = new Float32Array(9);
  private readonly unsubscribe: () => void;
  private multiDraw: WEBGL_multi_draw | null;

  constructor(
    private readonly renderer: WebGLRenderer,
    private readonly vertexShader: string,
    private readonly fragmentShader: string,
    /** The GLSL ES 1.00 preamble that vertexShader and fragmentShader start with (for the capture shader). */
    fragmentHeader: string,
  ) {
    this.gl = renderer.getContext() as WebGL2RenderingContext;
    this.multiDraw = this.gl.getExtension('WEBGL_multi_draw');
    const common = { side: DoubleSide, depthTest: false, depthWrite: false };
    this.paintSettings = new RawShaderMaterial({ ...common, ...PREMULTIPLIED_OVER });
    this.eraseSettings = new RawShaderMaterial({ ...common, ...ERASE });
    this.captureMaterial = new RawShaderMaterial({
      vertexShader,
      fragmentShader: fragmentHeader + CAPTURE_FRAGMENT,
      uniforms: {
        localCenter: { value: null },
        localToModel: { value: null },
        normalToModel: { value: null },
      },
      ...common,
      transparent: true,
      blending: CustomBlending,
    });
    this.captureMesh = new Mesh(undefined, this.captureMaterial);
    this.captureMesh.frustumCulled = false;
    this.captureMesh.matrixAutoUpdate = false;
    this.captureMesh.matrixWorldAutoUpdate = false;
    this.captureCamera.matrixAutoUpdate = false;
    this.captureCamera.matrixWorldAutoUpdate = false;
    this.unsubscribe = onContextRestored(renderer, () => this.forget());
  }

  /**
   * Whether surfaces can be drawn as runs of their own index (WEBGL_multi_draw; widely available,
   * Chromium included). Without it, their triangles' indices must be collected and uploaded.
   */
  get drawsRanges(): boolean {
    return this.multiDraw !== null;
  }

  /**
   * Draws `count` stamps (STAMP_DATA_FLOATS floats each in `data`, at most STAMPS_PER_DRAW) over
   * the surface's triangles into `target`, painting or erasing. False when the context is lost.
   * Leaves its vertex array bound: the caller restores three's vertex array and render target
   * afterwards (PaintEngine.restoreRawState), once for all the raw draws of a frame.
   */
  draw(surface: StampSurface, target: WebGLRenderTarget, data: Float32Array, count: number, erase: boolean): boolean {
    const started = phaseTimes.start('stampDraw');
    const drawn = this.submit(surface, target, data, count, erase);
    phaseTimes.end('stampDraw', started);
    return drawn;
  }

  private submit(
    surface: StampSurface,
    target: WebGLRenderTarget,
    data: Float32Array,
    count: number,
    erase: boolean,
  ): boolean {
    const gl = this.gl;
    const triangles = surface.triangles;
    if (gl.isContextLost() || triangles.count === 0) return false;
    const buffers = this.buffers.get(surface) ?? this.capture(surface);
    const renderer = this.renderer;
    // Framebuffer, viewport and scissor through three's state cache; the caller restores its target.
    bindTarget(renderer, target, null);
    const state = renderer.state;
    state.setMaterial(erase ? this.eraseSettings : this.paintSettings, false, 0);
    const program = this.program ?? this.link();
    state.useProgram(program);
    if (this.programSurface !== surface) {
      gl.uniform3f(this.centerLocation, surface.localCenter.x, surface.localCenter.y, surface.localCenter.z);
      gl.uniformMatrix3fv(this.localToModelLocation, false, this.copy(surface.localToModel3));
      gl.uniformMatrix3fv(this.normalToModelLocation, false, this.copy(surface.normalToModel3));
      this.programSurface = surface;
    }
    gl.uniform1i(this.countLocation, count);
    gl.uniform4fv(this.stampsLocation, data, 0, count * STAMP_DATA_FLOATS);
    gl.bindVertexArray(buffers.vao);
    if (buffers.version !== surface.indexVersion) {
      const uploading = phaseTimes.start('stampUpload');
      this.update(surface, buffers);
      phaseTimes.end('stampUpload', uploading);
    }
    if (buffers.indexBuffer) gl.drawElements(gl.TRIANGLES, triangles.count * 3, gl.UNSIGNED_INT, 0);
    else if (this.multiDraw)
      this.multiDraw.multiDrawElementsWEBGL(
        gl.TRIANGLES,
        buffers.counts,
        0,
        buffers.indexType,
        buffers.offsets,
        0,
        triangles.rangeCount,
      );
    else {
      // The extension went away with a lost context: one draw per run.
      for (let i = 0; i < triangles.rangeCount; i++)
        gl.drawElements(gl.TRIANGLES, buffers.counts[i], buffers.indexType, buffers.offsets[i]);
    }
    return true;
  }

  /** Releases a surface's vertex array and index buffer (three keeps its attribute buffers). */
  release(surface: StampSurface): void {
    const b = this.buffers.get(surface);
    if (!b) return;
    if (!this.gl.isContextLost()) {
      this.gl.deleteVertexArray(b.vao);
      if (b.indexBuffer) this.gl.deleteBuffer(b.indexBuffer);
    }
    this.buffers.delete(surface);
    if (this.programSurface === surface) this.programSurface = null;
  }

  dispose(): void {
    for (const s of [...this.buffers.keys()]) this.release(s);
    if (!this.gl.isContextLost()) for (const p of [this.program, this.linking]) if (p) this.gl.deleteProgram(p);
    this.program = null;
    this.linking = null;
    this.captureCompiled?.dispose();
    this.captureCompiled = null;
    this.captureTarget?.dispose();
    this.unsubscribe();
    this.paintSettings.dispose();
    this.eraseSettings.dispose();
    this.captureMaterial.dispose();
  }

  /** After a context loss every handle is dead: make them again on the next draw. */
  private forget(): void {
    this.multiDraw = this.gl.getExtension('WEBGL_multi_draw');
    this.program = null;
    this.linking = null;
    this.captureCompiled = null;
    this.captureTarget?.dispose();
    this.captureTarget = null;
    this.programSurface = null;
    this.buffers.clear();
  }

  /**
   * Whether a first stroke on each of `surfaces` can draw without compiling anything: their vertex arrays captured.
   * Compiles the capture shader in the background at the first ask (a fence, and three's own status where
   * KHR_parallel_shader_compile exists, say when it has linked); with `finish`, once it has, captures one surface per
   * call (each is a render and ~20 queries; call when the GPU is idle: they are round trips behind every queued
   * command). Else a first stroke compiled and queried in its frame: 0.4 s under software GL.
   */
  prepareSurfaces(surfaces: readonly StampSurface[], finish = true): boolean {
    if (this.gl.isContextLost()) return true;
    let ready = true;
    let captured = false;
    for (const surface of surfaces) {
      if (this.buffers.has(surface)) continue;
      if (!this.captureCompiled) {
        // For the target the capture renders into (a program's state follows its target).
        const previous = this.renderer.getRenderTarget();
        this.renderer.setRenderTarget(this.captureTargetOf());
        this.captureMesh.geometry = this.captureGeometry(surface);
        this.renderer.compile(this.captureMesh, this.captureCamera);
        releaseCaptureGeometry(this.captureMesh.geometry);
        this.renderer.setRenderTarget(previous);
        this.captureCompiled = new GpuFence(this.gl);
      }
      if (captured || !finish || !this.captureLinked()) {
        ready = false;
        continue;
      }
      this.capture(surface);
      captured = true;
    }
    return ready;
  }

  private captureTargetOf(): WebGLRenderTarget {
    this.captureTarget ??= new WebGLRenderTarget(1, 1, { depthBuffer: false });
    return this.captureTarget;
  }

  private captureLinked(): boolean {
    if (!this.captureCompiled?.signaled) return false;
    const program = (this.renderer.properties.get(this.captureMaterial) as { currentProgram?: ThreeProgram })
      .currentProgram;
    return program?.isReady() ?? true;
  }

  /** The geometry an empty draw captures a surface's vertex array from: its attributes (and index), drawing nothing. */
  private captureGeometry(surface: StampSurface): BufferGeometry {
    const source = surface.geometry;
    const geometry = new BufferGeometry();
    for (const name of ATTRIBUTES) {
      const attribute = source.getAttribute(name);
      if (attribute) geometry.setAttribute(name, attribute);
    }
    // Drawing runs of the mesh's index: three uploads (or already has) that index buffer too.
    if (!surface.triangles.collectIndices) geometry.setIndex(source.index);
    geometry.setDrawRange(0, 0);
    return geometry;
  }

  /**
   * Starts linking the program in the background and says whether it is ready: a replay asks once per frame
   * before its first slice, so that no slice waits for the shader compiler (0.1–0.9 s under software GL).
   * `finish` false only starts the link (see RawDisplayPass.prepare).
   */
  prepare(finish = true): boolean {
    if (this.program || this.gl.isContextLost()) return true;
    this.linking ??= startLink(this.gl, this.vertexShader, this.fragmentShader, ATTRIBUTES);
    if (!finish || !linkDone(this.gl, this.linking)) return false;
    this.link();
    return true;
  }

  private link(): WebGLProgram {
    const gl = this.gl;
    const started = this.linking ?? startLink(gl, this.vertexShader, this.fragmentShader, ATTRIBUTES);
    this.linking = null;
    const program = finishLink(gl, started, 'paint stamp pass');
    this.stampsLocation = gl.getUniformLocation(program, 'stamps');
    this.countLocation = gl.getUniformLocation(program, 'stampCount');
    this.centerLocation = gl.getUniformLocation(program, 'localCenter');
    this.localToModelLocation = gl.getUniformLocation(program, 'localToModel');
    this.normalToModelLocation = gl.getUniformLocation(program, 'normalToModel');
    this.program = program;
    this.programSurface = null;
    return program;
  }

  private copy(m: Matrix3): Float32Array {
    const e = m.elements;
    for (let i = 0; i < 9; i++) this.matrix[i] = e[i];
    return this.matrix;
  }

  /** Brings the draw up to the surface's triangles: uploads copied indices, or converts runs. */
  private update(surface: StampSurface, buffers: SurfaceBuffers): void {
    const triangles = surface.triangles;
    buffers.version = surface.indexVersion;
    if (!buffers.indexBuffer) {
      const n = triangles.rangeCount;
      if (buffers.counts.length < n) {
        buffers.counts = new Int32Array(2 * n);
        buffers.offsets = new Int32Array(2 * n);
      }
      const bytes = buffers.indexType === this.gl.UNSIGNED_SHORT ? 2 : 4;
      const ranges = triangles.ranges;
      for (let i = 0; i < n; i++) {
        buffers.counts[i] = 3 * ranges[2 * i + 1];
        buffers.offsets[i] = 3 * ranges[2 * i] * bytes;
      }
      return;
    }
    const gl = this.gl;
    // The element buffer belongs to the bound vertex array (ours).
    if (triangles.index.length > buffers.capacity) {
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, triangles.index, gl.DYNAMIC_DRAW);
      buffers.capacity = triangles.index.length;
    } else {
      gl.bufferSubData(gl.ELEMENT_ARRAY_BUFFER, 0, triangles.index, 0, triangles.count * 3);
    }
  }

  /**
   * Makes three upload the surface's attributes and set up a vertex array for them (an empty
   * draw of its geometry with a shader reading position, normal and uv), then copies that vertex
   * array's attribute bindings into one of our own. Once per surface (and after a context loss).
   */
  private capture(surface: StampSurface): SurfaceBuffers {
    const gl = this.gl;
    const source = surface.geometry;
    const ownIndex = surface.triangles.collectIndices;
    const geometry = this.captureGeometry(surface);
    this.captureMesh.geometry = geometry;
    const u = this.captureMaterial.uniforms;
    u.localCenter.value = surface.localCenter;
    u.localToModel.value = surface.localToModel3;
    u.normalToModel.value = surface.normalToModel3;
    const renderer = this.renderer;
    const autoClear = renderer.autoClear;
    const xr = renderer.xr.enabled;
    const previous = renderer.getRenderTarget();
    renderer.autoClear = false;
    renderer.xr.enabled = false;
    renderer.setRenderTarget(this.captureTargetOf());
    renderer.render(this.captureMesh, this.captureCamera);
    renderer.setRenderTarget(previous);
    renderer.autoClear = autoClear;
    renderer.xr.enabled = xr;

    const threeVao = gl.getParameter(gl.VERTEX_ARRAY_BINDING) as WebGLVertexArrayObject | null;
    const threeProgram = gl.getParameter(gl.CURRENT_PROGRAM) as WebGLProgram;
    const meshIndex = ownIndex ? null : (gl.getParameter(gl.ELEMENT_ARRAY_BUFFER_BINDING) as WebGLBuffer);
    const layouts = ATTRIBUTES.map((name) => {
      const location = gl.getAttribLocation(threeProgram, name);
      if (location < 0 || !gl.getVertexAttrib(location, gl.VERTEX_ATTRIB_ARRAY_ENABLED)) return null;
      return {
        buffer: gl.getVertexAttrib(location, gl.VERTEX_ATTRIB_ARRAY_BUFFER_BINDING) as WebGLBuffer,
        size: gl.getVertexAttrib(location, gl.VERTEX_ATTRIB_ARRAY_SIZE) as number,
        type: gl.getVertexAttrib(location, gl.VERTEX_ATTRIB_ARRAY_TYPE) as number,
        normalized: gl.getVertexAttrib(location, gl.VERTEX_ATTRIB_ARRAY_NORMALIZED) as boolean,
        stride: gl.getVertexAttrib(location, gl.VERTEX_ATTRIB_ARRAY_STRIDE) as number,
        offset: gl.getVertexAttribOffset(location, gl.VERTEX_ATTRIB_ARRAY_POINTER),
      };
    });
    const vao = gl.createVertexArray()!;
    gl.bindVertexArray(vao);
    layouts.forEach((l, location) => {
      if (!l) return;
      gl.bindBuffer(gl.ARRAY_BUFFER, l.buffer);
      gl.vertexAttribPointer(location, l.size, l.type, l.normalized, l.stride, l.offset);
      gl.enableVertexAttribArray(location);
    });
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    const indexBuffer = ownIndex ? gl.createBuffer()! : null;
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, indexBuffer ?? meshIndex);
    const index = surface.triangles.index;
    if (indexBuffer) gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, index, gl.DYNAMIC_DRAW);
    gl.bindVertexArray(threeVao);
    const buffers: SurfaceBuffers = {
      vao,
      indexBuffer,
      indexType: ownIndex || source.index!.array instanceof Uint32Array ? gl.UNSIGNED_INT : gl.UNSIGNED_SHORT,
      capacity: index.length,
      version: -1,
      counts: new Int32Array(64),
      offsets: new Int32Array(64),
    };
    this.buffers.set(surface, buffers);
    releaseCaptureGeometry(geometry);
    return buffers;
  }
}

/**
 * Disposes a capture geometry without its attributes and index: that frees only three's vertex array for it, and the
 * buffers it shared with the mesh stay.
 */
function releaseCaptureGeometry(geometry: BufferGeometry): void {
  for (const name of ATTRIBUTES) geometry.deleteAttribute(name);
  geometry.setIndex(null);
  geometry.dispose();
}
