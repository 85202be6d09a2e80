/// <reference lib="webworker" />
import { payloadTransferables } from '../scene/loading/meshPayload';
import { parseMeshFile } from '../scene/loading/parseMeshFile';
import { serveJobs } from './protocol';

serveJobs(self as unknown as DedicatedWorkerGlobalScope, (req: { format: 'obj' | 'ply'; bytes: ArrayBuffer }) => {
  const result = parseMeshFile(req.format, req.bytes);
  return { result, transfer: payloadTransferables(result.meshes) };
});
