/**
 * Where long main-thread work is split so that input and rendering keep going: the model upload, glTF buffer views
 * and the autosave's decoding yield through {@link yieldToMain}; the paint replay waits for a frame (the viewer's,
 * `Viewer.nextFrame`; {@link yieldToFrame} without a viewer).
 */

/**
 * Ends the current task and resumes in a new one, so that a long piece of main-thread work split at
 * these points lets input, rendering and other tasks run in between. `scheduler.yield()` where the
 * browser has it (it resumes before other queued tasks); else a MessageChannel message, which, unlike
 * setTimeout, is neither clamped to 4 ms when nested nor throttled to 1 s in background tabs.
 */
export function yieldToMain(): Promise<void> {
  const scheduler = (globalThis as { scheduler?: { yield?: () => Promise<void> } }).scheduler;
  if (typeof scheduler?.yield === 'function') return scheduler.yield();
  return new Promise((resolve) => {
    const channel = new MessageChannel();
    channel.port1.onmessage = () => {
      channel.port1.close();
      resolve();
    };
    channel.port2.postMessage(null);
  });
}

/**
 * Resumes after the next window frame, so that work split at these points lets every queued task, input and a
 * render run in between (a chain of `scheduler.yield()` continuations runs ahead of ordinary tasks). A hidden tab
 * has no frames: a timer resumes it then (throttled by the browser, but never stalled). Without frames (Node), it is
 * {@link yieldToMain}. Window frames stop in an immersive XR session: the app paces its work by the viewer's
 * frames instead (`Viewer.nextFrame`, which follows the session's).
 */
export function yieldToFrame(timeoutMs = FRAME_WAIT_MAX_MS): Promise<void> {
  if (typeof requestAnimationFrame !== 'function') return yieldToMain();
  return new Promise((resolve) => {
    const timer = setTimeout(() => {
      cancelAnimationFrame(frame);
      resolve();
    }, timeoutMs);
    const frame = requestAnimationFrame(() => {
      clearTimeout(timer);
      resolve();
    });
  });
}

/** The longest a wait for a frame lasts before a timer resumes the work (a hidden tab renders no frames). */
export const FRAME_WAIT_MAX_MS = 100;
