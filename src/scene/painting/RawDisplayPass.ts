import type { Material, Texture, WebGLRenderer } from 'three';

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
 * through three's own renderer.state, so its cache stays true; the vertex array is our own and
 * is unbound again afterwards, which is the state three leaves between renders.
 */
export class RawDisplayPass {
  private readonly gl: WebGL2RenderingContext;
  private readonly programs: (DisplayProgram | undefined)[] = [];
  private readonly vao: WebGLVertexArrayObject;
  private readonly buffer: WebGLBuffer;

  constructor(
    private readonly renderer: WebGLRenderer,
    private readonly vertexShader: string,
    /** The fragment shader compositing `layers` layers (samplers layer0…, islandMask, uniform texel). */
    private readonly fragmentShader: (layers: number) => string,
    /** Blending, depth and culling of the draw (three's state.setMaterial reads them). */
    private readonly settings: Material,
  ) {
    const gl = renderer.getContext() as WebGL2RenderingContext;
    this.gl = gl;
    // The full-screen triangle of three's FullScreenQuad: position xy, uv.
    this.buffer = gl.createBuffer()!;
    this.vao = gl.createVertexArray()!;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, 3, 0, 2, -1, -1, 0, 0, 3, -1, 2, 0]), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 16, 0);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribPointer(1, 2, gl.FLOAT, false, 16, 8);
    gl.bindVertexArray(null);
  }

  /** Draws into the current render target (set with renderer.setRenderTarget, scissor included). */
  draw(layers: readonly Texture[], islandMask: Texture, texelSize: number): void {
    const gl = this.gl;
    const state = this.renderer.state;
    const p = this.program(layers.length);
    state.setMaterial(this.settings, false, 0);
    state.useProgram(p.program);
    if (p.texelValue !== texelSize) {
      gl.uniform2f(p.texel, texelSize, texelSize);
      p.texelValue = texelSize;
    }
    this.bindTexture(0, islandMask);
    for (let i = 0; i < layers.length; i++) this.bindTexture(i + 1, layers[i]);
    gl.bindVertexArray(this.vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
  }

  dispose(): void {
    const gl = this.gl;
    for (const p of this.programs) if (p) gl.deleteProgram(p.program);
    gl.deleteVertexArray(this.vao);
    gl.deleteBuffer(this.buffer);
  }

  private bindTexture(unit: number, texture: Texture): void {
    const state = this.renderer.state;
    // Render-target textures exist on the GPU from the target's first use (the engine clears them).
    const handle = (this.renderer.properties.get(texture) as { __webglTexture: WebGLTexture }).__webglTexture;
    state.activeTexture(this.gl.TEXTURE0 + unit);
    state.bindTexture(this.gl.TEXTURE_2D, handle);
  }

  private program(layers: number): DisplayProgram {
    let p = this.programs[layers];
    if (p) return p;
    const gl = this.gl;
    const program = gl.createProgram()!;
    const shaders = [
      this.compile(gl.VERTEX_SHADER, this.vertexShader),
      this.compile(gl.FRAGMENT_SHADER, this.fragmentShader(layers)),
    ];
    for (const s of shaders) gl.attachShader(program, s);
    gl.bindAttribLocation(program, 0, 'position');
    gl.bindAttribLocation(program, 1, 'uv');
    gl.linkProgram(program);
    for (const s of shaders) gl.deleteShader(s);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS))
      throw new Error(`paint display pass: ${gl.getProgramInfoLog(program)}`);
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

  private compile(type: number, source: string): WebGLShader {
    const gl = this.gl;
    const shader = gl.createShader(type)!;
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS))
      throw new Error(`paint display pass: ${gl.getShaderInfoLog(shader)}`);
    return shader;
  }
}
