/// <reference lib="webworker" />
import { serveAsyncJobs } from './protocol';
import { readSessionFileJob } from './sessionFileJob';

serveAsyncJobs(self as unknown as DedicatedWorkerGlobalScope, readSessionFileJob);
