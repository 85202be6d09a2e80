import type { Vector4, WebGLRenderer, WebGLRenderTarget } from 'three';

/**
 * Small helpers shared by the paint engine's raw WebGL passes (RawStampPass, RawDisplayPass):
 * the per-frame draws bypass renderer.render(), whose fixed cost per call (render lists, lights,
 * program and uniform checks) is far more than one draw needs.
 */

/** Compiles and links a program with fixed attribute locations (attributes[i] at location i). */
export function linkProgram(
  gl: WebGL2RenderingContext,
  vertexSource: string,
  fragmentSource: string,
  attributes: readonly string[],
  label: string,
): WebGLProgram {
  const program = gl.createProgram()!;
  const shaders = [
    compile(gl, gl.VERTEX_SHADER, vertexSource, label),
    compile(gl, gl.FRAGMENT_SHADER, fragmentSource, label),
  ];
  for (const s of shaders) gl.attachShader(program, s);
  for (let i = 0; i < attributes.length; i++) gl.bindAttribLocation(program, i, attributes[i]);
  gl.linkProgram(program);
  for (const s of shaders) gl.deleteShader(s);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS) && !gl.isContextLost())
    throw new Error(`${label}: ${gl.getProgramInfoLog(program)}`);
  return program;
}

function compile(gl: WebGL2RenderingContext, type: number, source: string, label: string): WebGLShader {
  const shader = gl.createShader(type)!;
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS) && !gl.isContextLost())
    throw new Error(`${label}: ${gl.getShaderInfoLog(shader)}`);
  return shader;
}

/**
 * Calls `onRestored` after the renderer's context comes back from a loss: every WebGL object made
 * before it is gone, so the raw passes drop theirs and make them again on their next draw
 * (three.js re-creates its own). Returns the unsubscribe function.
 */
export function onContextRestored(renderer: WebGLRenderer, onRestored: () => void): () => void {
  const canvas = renderer.domElement as HTMLCanvasElement | undefined;
  if (!canvas?.addEventListener) return () => {};
  // After three's own listener (registered first, when the renderer was made) has re-initialized.
  const listener = () => onRestored();
  canvas.addEventListener('webglcontextrestored', listener);
  return () => canvas.removeEventListener('webglcontextrestored', listener);
}

/**
 * Makes a render target the draw target through three's state cache — framebuffer, viewport,
 * scissor — without renderer.setRenderTarget() (whose bookkeeping the raw passes do not need).
 * Three's own notion of its current target is left alone: the caller restores it afterwards with
 * renderer.setRenderTarget(renderer.getRenderTarget()), which rebinds what these changed.
 * `scissor` limits drawing to a rectangle (pixels), null for none.
 */
export function bindTarget(renderer: WebGLRenderer, target: WebGLRenderTarget, scissor: Vector4 | null): void {
  const framebuffer = (renderer.properties.get(target) as { __webglFramebuffer?: WebGLFramebuffer }).__webglFramebuffer;
  if (!framebuffer) {
    // Not set up yet (first use, or after a context loss): let three make it.
    target.scissorTest = scissor !== null;
    if (scissor) target.scissor.copy(scissor);
    renderer.setRenderTarget(target);
    target.scissorTest = false;
    return;
  }
  const state = renderer.state;
  const gl = renderer.getContext();
  state.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
  state.viewport(target.viewport);
  state.setScissorTest(scissor !== null);
  if (scissor) state.scissor(scissor);
}
