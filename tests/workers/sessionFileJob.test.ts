import { describe, expect, it } from 'vitest';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import type { LayerId } from '../../src/core/document/ids';
import { serializeDocument } from '../../src/core/document/serialize';
import { parseSessionFile, type SessionFile, writeSessionFile } from '../../src/core/session/sessionFile';
import { isAbortError } from '../../src/workers/abort';
import { serveAsyncJobs, type WorkerScope } from '../../src/workers/protocol';
import { SessionFileClient } from '../../src/workers/SessionFileClient';
import { readSessionFileJob, type SessionFileRequest } from '../../src/workers/sessionFileJob';
import { curveInput, makeSamples, strokeInput, testDocument } from '../core/document/fixtures';

/**
 * The session reader worker: the same parse as `parseSessionFile` (same result, same messages), answered with the
 * document's typed arrays transferred, through the real job loop and client (a MessageChannel stands in for the
 * Worker); a newer read supersedes an older one.
 */
const L1 = 'layer:t00000001' as LayerId;

function sessionText(strokes = 3): string {
  const doc = testDocument();
  for (let i = 0; i < strokes; i++)
    doc.apply({ type: 'addStroke', stroke: strokeInput(L1, { samples: makeSamples(20 + i, undefined, true) }) });
  doc.apply({ type: 'addCurve', curve: curveInput(L1) });
  const session: SessionFile = {
    savedAt: '2026-12-24T20:00:00.000Z',
    app: '0.1.0',
    model: { kind: 'file', name: 'rock.glb', contentHash: 'abc', triangleCount: 200, diagonal: 2 },
    bvh: { library: 'three-mesh-bvh@0.9.18', options: 'default', triangleCount: 200 },
    settings: { brushRadius: 0.01 },
    document: doc.getSnapshot(),
  };
  return writeSessionFile(session);
}

/** The real worker loop behind a MessageChannel; `sent` keeps what the worker side answered (before transfer). */
function channelClient() {
  const sent: SessionFile[] = [];
  const workers: { terminated: boolean }[] = [];
  const client = new SessionFileClient(() => {
    const { port1, port2 } = new MessageChannel();
    const record = { terminated: false };
    workers.push(record);
    serveAsyncJobs(port2 as unknown as WorkerScope, async (request: SessionFileRequest, progress) => {
      const answer = await readSessionFileJob(request, progress);
      sent.push(answer.result);
      return answer;
    });
    return {
      set onmessage(f: ((e: MessageEvent) => void) | null) {
        port1.onmessage = f;
      },
      onerror: null,
      postMessage: (m: unknown, t?: Transferable[]) => port1.postMessage(m, t as Transferable[]),
      terminate() {
        record.terminated = true;
        port1.close();
        port2.close();
      },
    } as unknown as Worker;
  });
  return { client, sent, workers };
}

describe('session reader worker', () => {
  it('reads a File or a text exactly as parseSessionFile does', async () => {
    const text = sessionText();
    const direct = parseSessionFile(text, 'site.d2v.json');
    for (const source of [text, new Blob([text])]) {
      const { result } = await readSessionFileJob({ source, fileName: 'site.d2v.json' });
      expect(serializeDocument(result.document)).toBe(serializeDocument(direct.document));
      expect(result.model).toEqual(direct.model);
      expect(result.settings).toEqual(direct.settings);
    }
  });

  it('refuses bad files with parseSessionFile’s own messages, through the client', async () => {
    const { client, workers } = channelClient();
    const bad = [
      '{"format": "draw2vector-session", "version": 1',
      JSON.stringify({ format: 'other', version: 1 }),
      sessionText().replace('"version":1', '"version":99'),
    ];
    for (const text of bad) {
      let expected = '';
      try {
        parseSessionFile(text, 'bad.d2v.json');
      } catch (error) {
        expected = (error as Error).message;
      }
      expect(expected).toMatch(/^bad\.d2v\.json: /);
      await expect(client.read(new Blob([text]), 'bad.d2v.json')).rejects.toThrow(expected);
    }
    // Idle between files: each worker ended after its answer.
    expect(workers.every((w) => w.terminated)).toBe(true);
    expect(client.pendingJobs).toBe(0);
  });

  it('transfers every typed array of the document back instead of copying it', async () => {
    const { client, sent } = channelClient();
    const text = sessionText(4);
    const session = await client.read(new Blob([text]), 'site.d2v.json');
    expect(serializeDocument(session.document)).toBe(serializeDocument(parseSessionFile(text, 's').document));
    const worker = sent[0].document.records;
    const arrays = worker.flatMap((r) =>
      r.typeName === 'stroke' ? [r.samples] : r.typeName === 'curve' ? [r.keys, r.points, r.keyIndex] : [],
    );
    expect(arrays.length).toBe(4 + 3);
    // Detached on the worker's side: moved, not copied.
    for (const a of arrays) expect(a.buffer.byteLength).toBe(0);
    const strokes = session.document.records.filter((r) => r.typeName === 'stroke');
    expect(strokes.every((r) => r.samples instanceof Float64Array && r.samples.length > 0)).toBe(true);
  });

  it('hands the document over frozen (checked in the worker), so loading it skips the per-sample checks', async () => {
    const { client } = channelClient();
    const text = sessionText(3);
    const session = await client.read(new Blob([text]), 'site.d2v.json');
    expect(Object.isFrozen(session.document)).toBe(true);
    expect(Object.isFrozen(session.document.records)).toBe(true);
    expect(session.document.records.every((r) => Object.isFrozen(r))).toBe(true);
    const doc = new DrawingDocument();
    doc.load(session.document);
    expect(serializeDocument(doc)).toBe(serializeDocument(parseSessionFile(text, 's').document));
  });

  it('drops a read that a newer one superseded', async () => {
    const { client } = channelClient();
    const first = client.read(new Blob([sessionText(2)]), 'first.d2v.json');
    const second = client.read(new Blob([sessionText(5)]), 'second.d2v.json');
    const dropped = await first.then(
      () => false,
      (error: unknown) => isAbortError(error),
    );
    expect(dropped).toBe(true);
    const newer = await second;
    expect(newer.document.records.filter((r) => r.typeName === 'stroke')).toHaveLength(5);
  });
});
