import { yieldToMain } from './yieldToMain';

/**
 * Resumes after the next frame, so that work split at these points lets every queued task, input and a render run
 * in between (a chain of `scheduler.yield()` continuations runs ahead of ordinary tasks). A hidden tab has no
 * frames: a timer resumes it then (throttled by the browser, but never stalled). Without frames (Node), it is
 * {@link yieldToMain}.
 */
export function yieldToFrame(timeoutMs = 100): Promise<void> {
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
