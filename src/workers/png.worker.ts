/// <reference lib="webworker" />
import { encodePng, type PngOptions } from '../scene/export/pngEncode';
import { serveJobs } from './protocol';

/** PNG encoding off the main thread (texture maps: about a second per 2048² image with the pure encoder). */
export interface PngJob {
  width: number;
  height: number;
  rgba: Uint8Array;
  options: PngOptions;
}

serveJobs<PngJob, Uint8Array>(self as unknown as DedicatedWorkerGlobalScope, (job) => {
  const png = encodePng(job.width, job.height, job.rgba, job.options);
  return { result: png, transfer: [png.buffer as ArrayBuffer] };
});
