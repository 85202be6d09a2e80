/// <reference lib="webworker" />
import { payloadToScene } from '../scene/export/exportScenePayload';
import { type GlbJob, writeGlb } from '../scene/export/glbExport';
import { serveAsyncJobs } from './protocol';

/**
 * GLTFExporter off the main thread: the export scene arrives as a payload (built and read from the GPU on the
 * main thread), is rebuilt here and written as GLB; images are encoded through OffscreenCanvas. The GLB's
 * bytes go back transferred.
 */
serveAsyncJobs<GlbJob, ArrayBuffer>(self as unknown as DedicatedWorkerGlobalScope, async (job) => {
  try {
    const scene = payloadToScene(job.scene);
    const glb = await writeGlb(scene, job.georeference, scene.name || 'the model');
    return { result: glb, transfer: [glb] };
  } finally {
    // The bitmaps hold decoded images outside the JS heap until closed.
    for (const image of job.scene.images) if (image.kind === 'bitmap') image.bitmap.close();
  }
});
