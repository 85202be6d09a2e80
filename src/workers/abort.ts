/**
 * A load or job that a newer request superseded rejects with an AbortError (a DOMException, as `fetch`
 * rejects when its signal aborts): callers treat it as "dropped", never as a failure to report.
 */
export function abortError(signal?: AbortSignal): Error {
  const reason: unknown = signal?.reason;
  if (isAbortError(reason)) return reason as Error;
  return new DOMException('The load was superseded by a newer one.', 'AbortError');
}

export function isAbortError(error: unknown): boolean {
  return typeof error === 'object' && error !== null && (error as { name?: unknown }).name === 'AbortError';
}

/** Throws the signal's AbortError if it has aborted: the checkpoint between stages of a load. */
export function throwIfAborted(signal: AbortSignal | undefined): void {
  if (signal?.aborted) throw abortError(signal);
}
