import type { Material, Texture, WebGLRenderer } from 'three';
import { finishLink, linkDone, onContextRestored, startLink } from './rawGl';

interface DisplayProgram {
  program: WebGLProgram;
  texel: WebGLUniformLocation | null;
  /** The texel size last sent (the uniform keeps its value between draws). */
  texelValue: number;
}

/**
 * The display pass (composite + seam dilation over a full-screen triangle) drawn with WebGL
 * directly: renderer.render() costs far more main-thread time than this one draw needs (render
 * lists, background, lights, program checks, uniform uploads). Every piece of state three.js
 * caches — framebuffer, viewport, scissor, program, blending and depth, texture units — is set
 * through three's own renderer.state, so its cache stays true; the vertex array is our own, and
 * the one bound before the draw (three's, which it assumes still bound) is bound again after it.
 * After a context loss, programs and buffers are made again on the next draw.
 */
export class RawDisplayPass {
  private readonly gl: WebGL2RenderingContext;
  private programs: (DisplayProgram | undefined)[] = [];
  /** Programs started by {@link prepare} whose link may still run in the background, by layer count. */
  private linking: (WebGLProgram | undefined)[] = [];
  private vao: WebGLVertexArrayObject | null = null;
  private buffer: WebGLBuffer | null = null;
  private readonly unsubscribe: () => void;

  constructor(
    private readonly renderer: WebGLRenderer,
    private readonly vertexShader: string,
    /** The fragment shader compositing `layers` layers (samplers layer0…, islandMask, uniform texel). */
    private readonly fragmentShader: (layers: number) => string,
    /** Blending, depth and culling of the draw (three's state.setMaterial reads them). */
    private readonly settings: Material,
  ) {
    this.gl = renderer.getContext() as WebGL2RenderingContext;
    this.unsubscribe = onContextRestored(renderer, () => {
      // Every handle died with the context.
      this.programs = [];
      this.linking = [];
      this.vao = null;
      this.buffer = null;
    });
  }

  /**
   * Draws into the bound render target (bound with rawGl's bindTarget, scissor included). Leaves
   * its vertex array bound: the caller restores three's (PaintEngine.restoreRawState). False when
   * the context is lost.
   */
  draw(layers: readonly Texture[], islandMask: Texture, texelSize: number): boolean {
    const gl = this.gl;
    if (gl.isContextLost()) return false;
    const state = this.renderer.state;
    const p = this.program(layers.length);
    const vao = this.vao ?? this.createVertexArray();
    state.setMaterial(this.settings, false, 0);
    state.useProgram(p.program);
    if (p.texelValue !== texelSize) {
      gl.uniform2f(p.texel, texelSize, texelSize);
      p.texelValue = texelSize;
    }
    this.bindTexture(0, islandMask);
    for (let i = 0; i < layers.length; i++) this.bindTexture(i + 1, layers[i]);
    gl.bindVertexArray(vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    return true;
  }

  dispose(): void {
    this.unsubscribe();
    const gl = this.gl;
    if (gl.isContextLost()) return;
    for (const p of this.programs) if (p) gl.deleteProgram(p.program);
    for (const p of this.linking) if (p) gl.deleteProgram(p);
    gl.deleteVertexArray(this.vao);
    gl.deleteBuffer(this.buffer);
  }

  /** The full-screen triangle of three's FullScreenQuad: position xy, uv. */
  private createVertexArray(): WebGLVertexArrayObject {
    const gl = this.gl;
    const previous = gl.getParameter(gl.VERTEX_ARRAY_BINDING) as WebGLVertexArrayObject | null;
    this.buffer = gl.createBuffer()!;
    this.vao = gl.createVertexArray()!;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, 3, 0, 2, -1, -1, 0, 0, 3, -1, 2, 0]), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 16, 0);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribPointer(1, 2, gl.FLOAT, false, 16, 8);
    gl.bindVertexArray(previous);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    return this.vao;
  }

  private bindTexture(unit: number, texture: Texture): void {
    const state = this.renderer.state;
    // Render-target textures exist on the GPU from the target's first use (the engine clears them).
    const handle = (this.renderer.properties.get(texture) as { __webglTexture: WebGLTexture }).__webglTexture;
    state.activeTexture(this.gl.TEXTURE0 + unit);
    state.bindTexture(this.gl.TEXTURE_2D, handle);
  }

  /**
   * Starts linking the program for `layers` layers in the background and says whether it is ready (see
   * RawStampPass.prepare): a replay asks before its first slice, so that no frame waits for the compiler.
   * `finish` false only starts the link: finishing it asks the GPU process for the link status and the uniform
   * locations, a round trip behind every command queued before it (see PaintEngine.deferLinkFinish).
   */
  prepare(layers: number, finish = true): boolean {
    if (this.programs[layers] || this.gl.isContextLost()) return true;
    this.linking[layers] ??= this.startLink(layers);
    if (!finish || !linkDone(this.gl, this.linking[layers])) return false;
    this.program(layers);
    return true;
  }

  private startLink(layers: number): WebGLProgram {
    return startLink(this.gl, this.vertexShader, this.fragmentShader(layers), ['position', 'uv']);
  }

  private program(layers: number): DisplayProgram {
    let p = this.programs[layers];
    if (p) return p;
    const gl = this.gl;
    const program = finishLink(gl, this.linking[layers] ?? this.startLink(layers), 'paint display pass');
    this.linking[layers] = undefined;
    // Sampler units are fixed per program: the island mask on 0, layer i on i + 1.
    const previous = gl.getParameter(gl.CURRENT_PROGRAM) as WebGLProgram | null;
    gl.useProgram(program);
    gl.uniform1i(gl.getUniformLocation(program, 'islandMask'), 0);
    for (let i = 0; i < layers; i++) gl.uniform1i(gl.getUniformLocation(program, `layer${i}`), i + 1);
    gl.useProgram(previous);
    p = { program, texel: gl.getUniformLocation(program, 'texel'), texelValue: -1 };
    this.programs[layers] = p;
    return p;
  }
}
