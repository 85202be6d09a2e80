/// <reference lib="webworker" />
import { setConsoleFunction } from 'three';
import { payloadTransferables } from '../scene/loading/meshPayload';
import { parseMeshFile } from '../scene/loading/parseMeshFile';
import { serveJobs } from './protocol';

// three's loaders log console errors for bad geometry (a NaN bounding sphere, say). Bad input is
// the app's normal business here: the surface checks report it in the UI, so these are warnings.
setConsoleFunction((level: string, message: string, ...params: unknown[]) => {
  if (level === 'error') console.warn(message, ...params);
  else (console as unknown as Record<string, (...a: unknown[]) => void>)[level]?.(message, ...params);
});

serveJobs(self as unknown as DedicatedWorkerGlobalScope, (req: { format: 'obj' | 'ply'; bytes: ArrayBuffer }) => {
  const result = parseMeshFile(req.format, req.bytes);
  return { result, transfer: payloadTransferables(result.meshes) };
});
