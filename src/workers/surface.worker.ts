/// <reference lib="webworker" />
// xatlas's WebAssembly ships in the npm package; Vite emits it as an asset of our own origin.
import xatlasWasmUrl from 'xatlas-web/dist/xatlas-web.wasm?url';
import { serveJobs } from './protocol';
import { prepareSurfaces, type SurfaceJobMesh, surfaceResultTransferables } from './surfaceJob';
import { loadXatlasWasm, setXatlasUnavailable } from './xatlasRuntime';

const scope = self as unknown as DedicatedWorkerGlobalScope;

// Compiled once when the worker starts; jobs wait for it. If it cannot be had, meshes without UVs
// still load (the atlas step reports why it was skipped).
const xatlasReady = loadXatlasWasm(fetch(xatlasWasmUrl)).catch((error: unknown) => {
  setXatlasUnavailable(error instanceof Error ? error.message : String(error));
});

const jobs: { onmessage: ((event: MessageEvent) => void) | null; postMessage: typeof scope.postMessage } = {
  onmessage: null,
  postMessage: (message: unknown, transfer?: Transferable[] | StructuredSerializeOptions) =>
    scope.postMessage(message, transfer as Transferable[]),
};
serveJobs(jobs, (meshes: SurfaceJobMesh[], progress) => {
  const result = prepareSurfaces(meshes, progress);
  return { result, transfer: surfaceResultTransferables(result.meshes) };
});
// Requests keep their order: each waits for the same promise.
scope.onmessage = (event) => {
  void xatlasReady.then(() => jobs.onmessage?.(event));
};
