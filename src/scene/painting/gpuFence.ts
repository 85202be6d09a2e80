/** Longest wait for one fence: past it the replay goes on (a driver that never signals must not stall it). */
export const GPU_WAIT_MAX_MS = 10_000;

/**
 * Resolves once the GPU has run every command submitted so far, checked once per frame (`nextFrame`) and never by
 * blocking: a WebGL2 fence, polled with `getSyncParameter`, whose status a browser updates between tasks.
 *
 * Why: GL calls only queue commands, and a browser blocks the calling thread only when its command buffer is full.
 * A replay that submits faster than the GPU draws (software WebGL, a HoloLens under load) therefore runs ahead and
 * then stalls inside a GL call for as long as the backlog takes: 2–7 s in one task for the 5,000-stroke session on
 * SwiftShader. Waiting for the fence between slices keeps at most one slice of work queued.
 */
export async function gpuCaughtUp(gl: WebGL2RenderingContext, nextFrame: () => Promise<void>): Promise<void> {
  const sync = gl.isContextLost() ? null : gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
  if (!sync) return nextFrame();
  // Without a flush the fence may sit in the command buffer and never reach the GPU.
  gl.flush();
  const started = performance.now();
  try {
    do await nextFrame();
    while (
      !gl.isContextLost() &&
      gl.getSyncParameter(sync, gl.SYNC_STATUS) !== gl.SIGNALED &&
      performance.now() - started < GPU_WAIT_MAX_MS
    );
  } finally {
    gl.deleteSync(sync);
  }
}
