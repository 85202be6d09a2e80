import { fetchFailureReason } from '../../core/files/modelUrl';
import { MAX_FILE_BYTES } from '../../core/model/parseLimits';
import { abortError, isAbortError } from '../../workers/abort';
import { yieldToMain } from '../scheduling';
import { errorText, formatBytes, ModelLoadError } from './modelLoadError';

export interface DownloadOptions {
  fetchImpl: typeof fetch;
  /** The page's address: relative URLs resolve against it, and a failed fetch is explained from it (CORS, CSP). */
  pageHref: string;
  onProgress: (fraction: number) => void;
  signal?: AbortSignal;
  /**
   * On the main thread, chunks already buffered resolve `read()` in microtasks of one task: the task is ended after
   * this many ms of reading. A worker reads straight through (null).
   */
  sliceMs?: number | null;
}

/** A download job for the download worker: `url` as the user gave it, resolved against `pageHref` there. */
export interface DownloadRequest {
  url: string;
  pageHref: string;
}

/** The file, transferred; or the problem a ModelLoadError reports after "<url>: ". */
export type DownloadReply = { bytes: ArrayBuffer } | { problem: string };

/**
 * The download worker's job: the file, or the problem of the ModelLoadError it failed with (other errors, an abort
 * among them, reject as they are). The worker has no signal: the app terminates it to abort, closing the connection.
 */
export async function downloadJob(
  request: DownloadRequest,
  onProgress: (fraction: number) => void,
  fetchImpl: typeof fetch = fetch,
): Promise<DownloadReply> {
  try {
    const bytes = await downloadModel(request.url, {
      fetchImpl,
      pageHref: request.pageHref,
      onProgress,
      sliceMs: null,
    });
    return { bytes };
  } catch (error) {
    if (error instanceof ModelLoadError) return { problem: error.problem };
    // Anything else but an abort is still this download's problem, named with the address like the others.
    if (isAbortError(error)) throw error;
    return { problem: `could not be downloaded (${errorText(error)})` };
  }
}

/** The main thread's side of {@link downloadJob}: its file, or its problem thrown again as a ModelLoadError. */
export function fromDownloadReply(url: string, reply: DownloadReply): ArrayBuffer {
  if ('problem' in reply) throw new ModelLoadError(url, reply.problem);
  return reply.bytes;
}

/** The longest stretch of one main-thread task that reads the body (chunks keep arriving while it runs). */
const READ_SLICE_MS = 25;

/**
 * Downloads a model's main file (an address already allowed by `refusedModelUrl`). Fails with a ModelLoadError
 * that names `url` and the problem (HTTP status, a web page instead of a model, too big, broken off, CORS), or
 * with an AbortError when `signal` aborts. The body streams for the progress bar: with a Content-Length, chunks go
 * straight into one buffer of that size (a second full copy of a big model costs ~100 ms).
 *
 * The app runs it in a worker (workers/download.worker.ts): each chunk the network delivers is then copied off
 * the main thread, which receives the whole file as one transferred buffer.
 */
export async function downloadModel(url: string, options: DownloadOptions): Promise<ArrayBuffer> {
  const { fetchImpl, pageHref, signal } = options;
  let response: Response;
  try {
    response = await fetchImpl(new URL(url, pageHref).href, { signal });
  } catch (error) {
    if (signal?.aborted || isAbortError(error)) throw abortError(signal);
    throw new ModelLoadError(url, fetchFailureReason(url, pageHref, errorText(error)));
  }
  if (!response.ok) {
    void response.body?.cancel();
    throw new ModelLoadError(
      url,
      `the server answered HTTP ${response.status}${response.statusText ? ` ${response.statusText}` : ''}`,
    );
  }
  if ((response.headers.get('content-type') ?? '').startsWith('text/html')) {
    void response.body?.cancel();
    throw new ModelLoadError(url, 'the server returned a web page (HTML), not a model: check the address');
  }
  const total = Number(response.headers.get('content-length')) || 0;
  if (total > MAX_FILE_BYTES) {
    void response.body?.cancel();
    throw new ModelLoadError(
      url,
      `the file is ${formatBytes(total)}, more than the ${formatBytes(MAX_FILE_BYTES)} a browser tab can load`,
    );
  }
  return readBody(url, response, total, options);
}

async function readBody(
  url: string,
  response: Response,
  total: number,
  options: DownloadOptions,
): Promise<ArrayBuffer> {
  const { onProgress, signal } = options;
  const sliceMs = options.sliceMs === undefined ? READ_SLICE_MS : options.sliceMs;
  if (!response.body) return response.arrayBuffer();
  const reader = response.body.getReader();
  let bytes = new Uint8Array(total > 0 ? total : 1 << 20);
  let received = 0;
  let sliceStart = performance.now();
  try {
    for (;;) {
      if (sliceMs !== null && performance.now() - sliceStart > sliceMs) {
        await yieldToMain();
        sliceStart = performance.now();
      }
      const { done, value } = await reader.read();
      if (done) break;
      if (received + value.length > MAX_FILE_BYTES)
        throw new ModelLoadError(url, `the download exceeds ${formatBytes(MAX_FILE_BYTES)}`);
      if (received + value.length > bytes.length) {
        // No or wrong Content-Length (compressed transfer): grow geometrically.
        const grown = new Uint8Array(Math.max(bytes.length * 2, received + value.length));
        grown.set(bytes.subarray(0, received));
        bytes = grown;
      }
      bytes.set(value, received);
      received += value.length;
      if (total > 0) onProgress(Math.min(1, received / total));
    }
  } catch (error) {
    // Aborting the fetch's signal errors the body stream: the connection is closed, the bytes are dropped.
    if (signal?.aborted || isAbortError(error)) throw abortError(signal);
    void reader.cancel().catch(() => {});
    if (error instanceof ModelLoadError) throw error;
    throw new ModelLoadError(url, `the download broke off after ${formatBytes(received)} (${errorText(error)})`);
  }
  return received === bytes.length ? bytes.buffer : bytes.buffer.slice(0, received);
}
