/**
 * The one message protocol between the app and its workers: a request carries a job id; the
 * worker answers with throttled progress, then exactly one `done` or `error` for that id.
 */
export type WorkerReply<Result> =
  | { jobId: number; kind: 'progress'; fraction: number }
  | { jobId: number; kind: 'done'; result: Result }
  | { jobId: number; kind: 'error'; message: string };

export interface WorkerRequest<Request> {
  jobId: number;
  request: Request;
}

/** What a worker's global scope offers its job loop (a fake one in Node tests). */
export interface WorkerScope {
  onmessage: ((event: MessageEvent) => void) | null;
  postMessage(message: unknown, transfer?: Transferable[]): void;
}

/**
 * Worker side: runs `handle` for each request and posts its result with the buffers it names
 * transferred. Progress is throttled to one message per 30 ms.
 */
export function serveJobs<Request, Result>(
  scope: WorkerScope,
  handle: (request: Request, progress: (fraction: number) => void) => { result: Result; transfer: Transferable[] },
): void {
  scope.onmessage = (event: MessageEvent<WorkerRequest<Request>>) => {
    const { jobId, request } = event.data;
    const progress = throttledProgress(scope, jobId);
    try {
      const { result, transfer } = handle(request, progress);
      scope.postMessage({ jobId, kind: 'done', result } satisfies WorkerReply<Result>, transfer);
    } catch (error) {
      const message = error instanceof Error ? error.message : String(error);
      scope.postMessage({ jobId, kind: 'error', message } satisfies WorkerReply<Result>);
    }
  };
}

/**
 * Worker side of the same protocol for a handler that is asynchronous (it awaits inside, such as an exporter
 * reading its Blobs back): each request's result or error is posted when its Promise settles.
 */
export function serveAsyncJobs<Request, Result>(
  scope: WorkerScope,
  handle: (
    request: Request,
    progress: (fraction: number) => void,
  ) => Promise<{ result: Result; transfer: Transferable[] }>,
): void {
  scope.onmessage = (event: MessageEvent<WorkerRequest<Request>>) => {
    const { jobId, request } = event.data;
    const progress = throttledProgress(scope, jobId);
    // Promise.resolve().then: a handler that throws before its first await is reported like one that rejects.
    Promise.resolve()
      .then(() => handle(request, progress))
      .then(
        ({ result, transfer }) =>
          scope.postMessage({ jobId, kind: 'done', result } satisfies WorkerReply<Result>, transfer),
        (error: unknown) => {
          const message = error instanceof Error ? error.message : String(error);
          scope.postMessage({ jobId, kind: 'error', message } satisfies WorkerReply<Result>);
        },
      );
  };
}

/** Posts a job's progress, at most one message per 30 ms. */
function throttledProgress(scope: WorkerScope, jobId: number): (fraction: number) => void {
  let last = 0;
  return (fraction) => {
    const now = performance.now();
    if (now - last < 30) return;
    last = now;
    scope.postMessage({ jobId, kind: 'progress', fraction } satisfies WorkerReply<never>);
  };
}
