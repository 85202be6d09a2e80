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
