/// <reference lib="webworker" />
import { BvhSurfaceQuery, type SerializedSurfaces } from '../scene/surface/BvhSurfaceQuery';
import type { WorkerReply, WorkerRequest } from './protocol';
import { SUPERSEDED, type VectorizeRequest, type VectorizeResult, VectorizeService } from './vectorizeJob';

const scope = self as unknown as DedicatedWorkerGlobalScope;
// The section walk's triangle adjacency is built when the surface arrives, so the first job does not pay it.
const service = new VectorizeService<SerializedSurfaces>((payload) => {
  const surface = BvhSurfaceQuery.fromSerialized(payload);
  surface.prepareSectionWalk();
  return surface;
});

// Jobs queue up while one runs; before running a job we look ahead, so that of several queued jobs for the
// same stroke (a key point dragged, re-vectorized every frame) only the newest runs.
const queue: WorkerRequest<VectorizeRequest<SerializedSurfaces>>[] = [];
let draining = false;

scope.onmessage = (event: MessageEvent<WorkerRequest<VectorizeRequest<SerializedSurfaces>>>) => {
  queue.push(event.data);
  if (!draining) {
    draining = true;
    setTimeout(drain, 0);
  }
};

function drain(): void {
  const job = queue.shift();
  if (!job) {
    draining = false;
    return;
  }
  const { jobId, request } = job;
  try {
    if (
      request.kind === 'vectorize' &&
      queue.some((later) => later.request.kind === 'vectorize' && later.request.strokeKey === request.strokeKey)
    ) {
      throw new Error(SUPERSEDED);
    }
    const { result, transfer } = service.handle(request);
    scope.postMessage({ jobId, kind: 'done', result } satisfies WorkerReply<VectorizeResult>, transfer);
  } catch (error) {
    const message = error instanceof Error ? error.message : String(error);
    scope.postMessage({ jobId, kind: 'error', message } satisfies WorkerReply<VectorizeResult>);
  }
  // Yield between jobs so newly arrived messages join the queue before the next look-ahead.
  setTimeout(drain, 0);
}
