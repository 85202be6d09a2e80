/// <reference lib="webworker" />
import { type DownloadReply, type DownloadRequest, downloadJob } from '../scene/loading/downloadModel';
import { serveAsyncJobs } from './protocol';

// Downloads one model file off the main thread; the app terminates the worker to abort the fetch.
serveAsyncJobs<DownloadRequest, DownloadReply>(
  self as unknown as DedicatedWorkerGlobalScope,
  async (request, progress) => {
    const reply = await downloadJob(request, progress);
    return { result: reply, transfer: 'bytes' in reply ? [reply.bytes] : [] };
  },
);
