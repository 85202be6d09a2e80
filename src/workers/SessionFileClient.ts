import { type DocumentSnapshot, validateSnapshot } from '../core/document/records';
import type { SessionFile } from '../core/session/sessionFile';
import type { SessionFileRequest } from './sessionFileJob';
import { WorkerClient } from './WorkerClient';

/**
 * Reads session files in a worker ({@link readSessionFileJob}), one at a time: a newer read supersedes the one under
 * way, whose promise rejects with an AbortError (its worker ends). The worker holds nothing between files, so it
 * ends when idle: its heap held the whole JSON text and its parse.
 */
export class SessionFileClient {
  private readonly worker: WorkerClient<SessionFileRequest, SessionFile>;
  private current: AbortController | null = null;

  constructor(
    createWorker = () => new Worker(new URL('./sessionFile.worker.ts', import.meta.url), { type: 'module' }),
  ) {
    this.worker = new WorkerClient<SessionFileRequest, SessionFile>('Session reader', createWorker, true);
  }

  /** The parsed session; rejects with `parseSessionFile`'s message (it starts with `fileName`). */
  async read(source: Blob | string, fileName: string, onProgress?: (fraction: number) => void): Promise<SessionFile> {
    this.current?.abort();
    const controller = new AbortController();
    this.current = controller;
    try {
      const session = await this.worker.run({ source, fileName }, [], onProgress, controller.signal);
      return { ...session, document: checkedInWorker(session.document, `${fileName}: document`) };
    } finally {
      if (this.current === controller) this.current = null;
    }
  }

  get pendingJobs(): number {
    return this.worker.pendingJobs;
  }

  dispose(): void {
    this.current?.abort();
    this.worker.dispose();
  }
}

/**
 * The worker's document, checked there whole by `parseSessionFile`. Its structured clone arrives unfrozen, so
 * `DrawingDocument.load` would check every sample again on the main thread (~0.3 s at a million points): frozen
 * and passed through the structural checks only, it is known valid and loads without that pass.
 */
function checkedInWorker(document: DocumentSnapshot, where: string): DocumentSnapshot {
  for (const record of document.records) Object.freeze(record);
  const snapshot = Object.freeze({ ...document, records: Object.freeze([...document.records]) });
  validateSnapshot(snapshot, where, true);
  return snapshot;
}
