/// <reference lib="webworker" />
import { BvhSurfaceQuery, type SerializedSurfaces } from '../scene/surface/BvhSurfaceQuery';
import { serveVectorizeJobs, VectorizeService } from './vectorizeJob';

// The section walk's triangle adjacency is built when the surface arrives, so the first job does not pay it.
const service = new VectorizeService<SerializedSurfaces>((payload) => {
  const surface = BvhSurfaceQuery.fromSerialized(payload);
  surface.prepareSectionWalk();
  return surface;
});

serveVectorizeJobs(self as unknown as DedicatedWorkerGlobalScope, service);
