import { parseSessionFile, type SessionFile } from '../core/session/sessionFile';

/** A session file to read off the main thread: the File itself (read in the worker) or a text already read. */
export interface SessionFileRequest {
  source: Blob | string;
  fileName: string;
}

/**
 * The session reader worker's job: read, JSON.parse, validate and base64-decode a session file (`parseSessionFile`,
 * whose messages name the file and the field), answering with every typed array of the document transferred.
 * On the main thread, a 5,000-stroke session's parse and decode alone took ~10 s in one task.
 */
export async function readSessionFileJob(
  request: SessionFileRequest,
  progress: (fraction: number) => void = () => {},
): Promise<{ result: SessionFile; transfer: Transferable[] }> {
  const text = typeof request.source === 'string' ? request.source : await request.source.text();
  progress(0.4);
  const session = parseSessionFile(text, request.fileName);
  return { result: session, transfer: sessionTransferables(session) };
}

/** The distinct buffers under a session's typed arrays (samples, keys, curve points and key indices). */
export function sessionTransferables(session: SessionFile): ArrayBuffer[] {
  const buffers = new Set<ArrayBuffer>();
  const add = (array: ArrayBufferView) => {
    if (array.buffer instanceof ArrayBuffer) buffers.add(array.buffer);
  };
  for (const r of session.document.records) {
    if (r.typeName === 'stroke') add(r.samples);
    else if (r.typeName === 'curve') {
      add(r.keys);
      add(r.points);
      add(r.keyIndex);
    }
  }
  return [...buffers];
}
