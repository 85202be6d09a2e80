/// <reference lib="webworker" />
import { type ExportJobRequest, type ExportJobResult, runExportJob } from './exportJob';
import { serveJobs } from './protocol';

// The files' bytes go back by transfer, not copied.
serveJobs<ExportJobRequest, ExportJobResult>(self as unknown as DedicatedWorkerGlobalScope, (request, progress) => {
  const result = runExportJob(request, progress);
  return { result, transfer: result.files.map((f) => f.data.buffer as ArrayBuffer) };
});
