/** Longest wait for one fence: past it the replay goes on (a driver that never signals must not stall it). */
export const GPU_WAIT_MAX_MS = 10_000;

/** How often {@link gpuCaughtUp} asks a fence between tasks (a timer: the thread is free meanwhile). */
export const GPU_POLL_MS = 4;

const pollTimer = (): Promise<void> => new Promise((resolve) => setTimeout(resolve, GPU_POLL_MS));

/**
 * Resolves after the next frame (`nextFrame`, which renders what changed) once the GPU has run every command
 * submitted up to and including that frame's render: a WebGL2 fence issued after it, asked with `getSyncParameter`
 * (whose status a browser updates between tasks) every {@link GPU_POLL_MS} by a timer, never by blocking.
 *
 * Why: GL calls only queue commands, and a browser blocks the calling thread only when its command buffer is full.
 * A replay that submits faster than the GPU draws (software WebGL, a HoloLens under load) therefore runs ahead and
 * then stalls inside a GL call for as long as the backlog takes: 2–7 s in one task for the 5,000-stroke session on
 * SwiftShader. The fence goes after the frame, not before it: the 1 M-triangle render takes that GPU 0.3–0.6 s, and a
 * slice submitted behind it stalled that long (the app's phase timers showed replay slices of 0.46–0.54 s).
 */
export async function gpuCaughtUp(
  gl: WebGL2RenderingContext,
  nextFrame: () => Promise<void>,
  poll: () => Promise<void> = pollTimer,
): Promise<void> {
  await nextFrame();
  const fence = new GpuFence(gl);
  try {
    while (!fence.signaled) await poll();
  } finally {
    fence.dispose();
  }
}

/**
 * A fence checked without blocking: signalled once the GPU has run every command issued before it. Without
 * KHR_parallel_shader_compile (SwiftShader, some drivers) this is how to know that a program issued earlier has
 * linked: a link is one of those commands, so its status can then be read without waiting for the compiler.
 */
export class GpuFence {
  private sync: WebGLSync | null;
  private readonly issuedAt = performance.now();

  constructor(private readonly gl: WebGL2RenderingContext) {
    this.sync = gl.isContextLost() ? null : gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    // Without a flush the fence may sit in the command buffer and never reach the GPU.
    if (this.sync) gl.flush();
  }

  /**
   * Whether the GPU has passed the fence: true once it has, when the context is lost (nothing will run) or was lost
   * and restored since the fence was made (it belongs to no live context), and after {@link GPU_WAIT_MAX_MS} (a driver
   * that never signals must not hold a replay back for ever).
   */
  get signaled(): boolean {
    const { gl, sync } = this;
    if (!sync) return true;
    const status = gl.isContextLost() ? null : gl.getSyncParameter(sync, gl.SYNC_STATUS);
    if (status === null) {
      // Lost, or from before a restore: there is nothing to wait for, nor to delete (deleting it would be an error).
      this.sync = null;
      return true;
    }
    if (status !== gl.SIGNALED && performance.now() - this.issuedAt < GPU_WAIT_MAX_MS) return false;
    this.dispose();
    return true;
  }

  dispose(): void {
    if (this.sync && !this.gl.isContextLost()) this.gl.deleteSync(this.sync);
    this.sync = null;
  }
}

/**
 * Says when a query that waits for the GPU (a link's status, a program's uniform locations: a round trip behind every
 * command queued before it) can run at once: when a fence issued after the last frame's render has passed and no
 * frame has rendered since (in XR, where every frame renders, one frame may have). Each "not yet" re-arms it. Under
 * software GL a 1M-triangle frame keeps the GPU busy for 0.3–0.6 s: a query right after it blocks that long.
 */
export class GpuIdleProbe {
  private fence: GpuFence | null = null;
  private framesAtFence = -1;
  private askedSince = -1;

  constructor(
    private readonly gl: WebGL2RenderingContext,
    /** Frames rendered so far. */
    private readonly frames: () => number,
    /** Whether every frame renders (an XR session): waiting for a frame without a render would never end. */
    private readonly continuous: () => boolean = () => false,
  ) {}

  /** Whether the GPU has caught up with everything submitted; past {@link GPU_WAIT_MAX_MS} of asking, true. */
  idle(): boolean {
    const now = performance.now();
    if (this.askedSince < 0) this.askedSince = now;
    const since = this.frames() - this.framesAtFence;
    const quiet = this.fence !== null && since <= (this.continuous() ? 1 : 0);
    if ((quiet && this.fence!.signaled) || now - this.askedSince > GPU_WAIT_MAX_MS) {
      this.fence?.dispose();
      this.fence = null;
      this.askedSince = -1;
      return true;
    }
    if (!quiet) {
      this.fence?.dispose();
      this.fence = new GpuFence(this.gl);
      this.framesAtFence = this.frames();
    }
    return false;
  }

  dispose(): void {
    this.fence?.dispose();
    this.fence = null;
  }
}
