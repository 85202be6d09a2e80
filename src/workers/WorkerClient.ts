import { abortError } from './abort';
import type { WorkerReply, WorkerRequest } from './protocol';

/**
 * Main-thread side of {@link serveJobs}: one worker, any number of queued jobs, each a Promise.
 * A crashed worker rejects every pending job with the worker's error, and is recreated on the
 * next request, so one bad file never leaves the app without its workers.
 *
 * A job whose `signal` aborts rejects at once with an AbortError. A job cannot be interrupted inside the
 * worker (its stages are synchronous), so when it was the worker's only job the worker is terminated and a
 * new one starts with the next request, which then does not wait behind the abandoned job; with other
 * jobs queued the worker is kept and the abandoned job's answer is ignored.
 */
export class WorkerClient<Request, Result> {
  private worker: Worker | null = null;
  private nextJobId = 1;
  private readonly pending = new Map<
    number,
    { resolve: (r: Result) => void; reject: (e: Error) => void; onProgress?: (f: number) => void }
  >();

  constructor(
    private readonly name: string,
    private readonly createWorker: () => Worker,
    /**
     * Terminate the worker as soon as it has no job left (the next request starts a new one): for workers that
     * hold nothing between jobs, so an idle one does not keep its heap (or a WebAssembly heap that never shrinks).
     */
    private readonly releaseWhenIdle = false,
  ) {}

  run(
    request: Request,
    transfer: Transferable[] = [],
    onProgress?: (fraction: number) => void,
    signal?: AbortSignal,
  ): Promise<Result> {
    if (signal?.aborted) return Promise.reject(abortError(signal));
    const worker = this.ensureWorker();
    const jobId = this.nextJobId++;
    const job = new Promise<Result>((resolve, reject) => {
      this.pending.set(jobId, { resolve, reject, onProgress });
      worker.postMessage({ jobId, request } satisfies WorkerRequest<Request>, transfer);
    });
    if (!signal) return job;
    const abandon = () => this.abandon(jobId, signal);
    signal.addEventListener('abort', abandon, { once: true });
    const settled = () => signal.removeEventListener('abort', abandon);
    job.then(settled, settled);
    return job;
  }

  /** Jobs sent and not yet answered (for tests and the QA handle: none may be left behind a dropped load). */
  get pendingJobs(): number {
    return this.pending.size;
  }

  dispose(): void {
    this.worker?.terminate();
    this.worker = null;
    this.failAll(`${this.name}: disposed.`);
  }

  private ensureWorker(): Worker {
    if (this.worker) return this.worker;
    const worker = this.createWorker();
    worker.onmessage = (event: MessageEvent<WorkerReply<Result>>) => {
      const reply = event.data;
      const job = this.pending.get(reply.jobId);
      if (!job) return;
      if (reply.kind === 'progress') {
        job.onProgress?.(reply.fraction);
        return;
      }
      this.pending.delete(reply.jobId);
      if (this.releaseWhenIdle && this.pending.size === 0) {
        this.worker?.terminate();
        this.worker = null;
      }
      if (reply.kind === 'done') job.resolve(reply.result);
      else job.reject(new Error(reply.message));
    };
    worker.onerror = (event: ErrorEvent) => {
      event.preventDefault();
      this.worker?.terminate();
      this.worker = null;
      this.failAll(`${this.name} crashed: ${event.message || 'out of memory or a script error'}`);
    };
    this.worker = worker;
    return worker;
  }

  private abandon(jobId: number, signal: AbortSignal): void {
    const job = this.pending.get(jobId);
    if (!job) return;
    this.pending.delete(jobId);
    if (this.pending.size === 0) {
      this.worker?.terminate();
      this.worker = null;
    }
    job.reject(abortError(signal));
  }

  private failAll(message: string): void {
    for (const job of this.pending.values()) job.reject(new Error(message));
    this.pending.clear();
  }
}
