import type { Vector4, WebGLRenderer, WebGLRenderTarget } from 'three';
import { GpuFence } from '../gpuFence';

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
  return finishLink(gl, startLink(gl, vertexSource, fragmentSource, attributes), label);
}

/**
 * The first half of {@link linkProgram}: compiles and links without asking how it went, so that the browser may
 * do it in the background (KHR_parallel_shader_compile; see {@link linkDone}). Any status query waits for it.
 */
export function startLink(
  gl: WebGL2RenderingContext,
  vertexSource: string,
  fragmentSource: string,
  attributes: readonly string[],
): WebGLProgram {
  const program = gl.createProgram()!;
  const shaders = [compile(gl, gl.VERTEX_SHADER, vertexSource), compile(gl, gl.FRAGMENT_SHADER, fragmentSource)];
  for (const s of shaders) gl.attachShader(program, s);
  for (let i = 0; i < attributes.length; i++) gl.bindAttribLocation(program, i, attributes[i]);
  gl.linkProgram(program);
  // Flagged for deletion: they go with the program. Still attached, so finishLink can read their logs.
  for (const s of shaders) gl.deleteShader(s);
  return program;
}

/**
 * Whether a program from {@link startLink} can be used without waiting for its link: its completion status where
 * KHR_parallel_shader_compile exists, else a fence issued right after the link (see GpuFence).
 */
export function linkDone(gl: WebGL2RenderingContext, program: WebGLProgram): boolean {
  if (gl.isContextLost()) return true;
  const parallel = gl.getExtension('KHR_parallel_shader_compile') as { COMPLETION_STATUS_KHR: number } | null;
  if (parallel) return gl.getProgramParameter(program, parallel.COMPLETION_STATUS_KHR) === true;
  let fence = linkFences.get(program);
  if (!fence) {
    fence = new GpuFence(gl);
    linkFences.set(program, fence);
  }
  return fence.signaled;
}

/** The fence after each link that {@link linkDone} watches without the extension (made at its first ask). */
const linkFences = new WeakMap<WebGLProgram, GpuFence>();

/** The second half of {@link linkProgram}: throws with the compiler's log when the program did not link. */
export function finishLink(gl: WebGL2RenderingContext, program: WebGLProgram, label: string): WebGLProgram {
  if (gl.getProgramParameter(program, gl.LINK_STATUS) || gl.isContextLost()) return program;
  // A shader that did not compile says why in its own log (the program's says only that it failed).
  const logs = (gl.getAttachedShaders(program) ?? []).map((s) => gl.getShaderInfoLog(s)).filter(Boolean);
  throw new Error(`${label}: ${[...logs, gl.getProgramInfoLog(program)].filter(Boolean).join(' ')}`);
}

function compile(gl: WebGL2RenderingContext, type: number, source: string): WebGLShader {
  const shader = gl.createShader(type)!;
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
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
