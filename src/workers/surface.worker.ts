/// <reference lib="webworker" />
import { serveJobs } from './protocol';
import { prepareSurfaces, type SurfaceJobMesh, surfaceResultTransferables } from './surfaceJob';

serveJobs(self as unknown as DedicatedWorkerGlobalScope, (meshes: SurfaceJobMesh[], progress) => {
  const result = prepareSurfaces(meshes, progress);
  return { result, transfer: surfaceResultTransferables(result.meshes) };
});
