import type { WorkerReply, WorkerRequest } from './protocol';

/**
 * Main-thread side of {@link serveJobs}: one worker, any number of queued jobs, each a Promise.
 * A crashed worker rejects every pending job with the worker's error, and is recreated on the
 * next request, so one bad file never leaves the app without its workers.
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
  ) {}

  run(request: Request, transfer: Transferable[] = [], onProgress?: (fraction: number) => void): Promise<Result> {
    const worker = this.ensureWorker();
    const jobId = this.nextJobId++;
    return new Promise<Result>((resolve, reject) => {
      this.pending.set(jobId, { resolve, reject, onProgress });
      worker.postMessage({ jobId, request } satisfies WorkerRequest<Request>, transfer);
    });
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

  private failAll(message: string): void {
    for (const job of this.pending.values()) job.reject(new Error(message));
    this.pending.clear();
  }
}
