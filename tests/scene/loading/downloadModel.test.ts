import { describe, expect, it } from 'vitest';
import { downloadJob, downloadModel, fromDownloadReply } from '../../../src/scene/loading/downloadModel';
import { ModelLoadError } from '../../../src/scene/loading/modelLoadError';

const PAGE = 'http://app.test/draw2vector/';

function chunked(bytes: Uint8Array, chunk: number): ReadableStream<Uint8Array> {
  return new ReadableStream<Uint8Array>({
    start(controller) {
      for (let i = 0; i < bytes.length; i += chunk) controller.enqueue(bytes.slice(i, i + chunk));
      controller.close();
    },
  });
}

const payload = Uint8Array.from({ length: 10_000 }, (_, i) => (i * 7) & 255);

describe('downloadJob (the download worker)', () => {
  it('returns the whole body, read in chunks, with progress up to 1, from the address resolved against the page', async () => {
    const asked: string[] = [];
    const fetchImpl = (async (input: RequestInfo | URL) => {
      asked.push(String(input));
      return new Response(chunked(payload, 999), { headers: { 'content-length': String(payload.length) } });
    }) as typeof fetch;
    const fractions: number[] = [];
    const reply = await downloadJob({ url: 'models/rock.glb', pageHref: PAGE }, (f) => fractions.push(f), fetchImpl);
    expect(asked).toEqual(['http://app.test/draw2vector/models/rock.glb']);
    if (!('bytes' in reply)) throw new Error(`expected bytes, got ${reply.problem}`);
    expect(new Uint8Array(reply.bytes)).toEqual(payload);
    // One buffer of the announced length: nothing to copy again before it is transferred.
    expect(reply.bytes.byteLength).toBe(payload.length);
    expect(fractions.length).toBeGreaterThan(5);
    expect(fractions.at(-1)).toBe(1);
  });

  it('grows its buffer when the server sends no Content-Length', async () => {
    const fetchImpl = (async () => new Response(chunked(payload, 4096))) as typeof fetch;
    const reply = await downloadJob({ url: 'http://files.test/a.glb', pageHref: PAGE }, () => {}, fetchImpl);
    if (!('bytes' in reply)) throw new Error(reply.problem);
    expect(new Uint8Array(reply.bytes)).toEqual(payload);
  });

  it.each([
    ['an HTTP error', () => new Response('gone', { status: 404, statusText: 'Not Found' }), /HTTP 404 Not Found/],
    [
      'a web page',
      () => new Response('<!doctype html>', { headers: { 'content-type': 'text/html; charset=utf-8' } }),
      /web page \(HTML\), not a model/,
    ],
    [
      'an announced size over the limit',
      () => new Response('x', { headers: { 'content-length': String(2 * 1024 ** 3) } }),
      /more than the 1\.50 GiB a browser tab can load/,
    ],
    [
      'a body that breaks off',
      () =>
        new Response(
          new ReadableStream<Uint8Array>({
            // The first read gets 2 KiB, the second an error (an error in start would drop the chunk queued).
            pull(controller) {
              if (controller.desiredSize === null) return;
              if (!(controller as { sent?: boolean }).sent) {
                (controller as { sent?: boolean }).sent = true;
                controller.enqueue(new Uint8Array(2048));
              } else controller.error(new TypeError('network error'));
            },
          }),
        ),
      /broke off after 2\.0 KiB \(network error\)/,
    ],
  ])('reports %s as the problem a ModelLoadError names', async (_what, answer, problem) => {
    const fetchImpl = (async () => answer()) as typeof fetch;
    const reply = await downloadJob({ url: 'http://files.test/a.glb', pageHref: PAGE }, () => {}, fetchImpl);
    expect('problem' in reply && reply.problem).toMatch(problem);
  });

  it('explains a fetch that got no answer (CORS, server down), and an http: address on another server', async () => {
    const failing = (async () => {
      throw new TypeError('Failed to fetch');
    }) as typeof fetch;
    const reply = await downloadJob(
      { url: 'http://other.test/a.glb', pageHref: 'https://app.test/' },
      () => {},
      failing,
    );
    expect('problem' in reply && reply.problem).toMatch(/CORS.*Failed to fetch.*over https: only/);
  });

  it('reports any other failure of the download as its problem', async () => {
    const broken = (async () => ({
      ok: true,
      status: 200,
      headers: new Headers(),
      body: null,
      arrayBuffer: async () => {
        throw new TypeError('body stream already read');
      },
    })) as unknown as typeof fetch;
    const reply = await downloadJob({ url: 'http://files.test/a.glb', pageHref: PAGE }, () => {}, broken);
    expect(reply).toEqual({ problem: 'could not be downloaded (body stream already read)' });
  });

  it('rejects with an abort as it is', async () => {
    const aborting = (async () => {
      throw new DOMException('stopped', 'AbortError');
    }) as typeof fetch;
    await expect(downloadJob({ url: 'http://files.test/a.glb', pageHref: PAGE }, () => {}, aborting)).rejects.toThrow(
      /superseded|stopped/,
    );
  });
});

describe('fromDownloadReply (the main thread)', () => {
  it('gives the bytes, or throws the problem again as a ModelLoadError naming the address', () => {
    const bytes = new ArrayBuffer(4);
    expect(fromDownloadReply('http://files.test/a.glb', { bytes })).toBe(bytes);
    let thrown: unknown = null;
    try {
      fromDownloadReply('http://files.test/a.glb', { problem: 'the server answered HTTP 500' });
    } catch (error) {
      thrown = error;
    }
    expect(thrown).toBeInstanceOf(ModelLoadError);
    expect((thrown as ModelLoadError).message).toBe('http://files.test/a.glb: the server answered HTTP 500');
  });
});

describe('downloadModel on the main thread', () => {
  it('ends its task now and then while it copies chunks already buffered', async () => {
    const fetchImpl = (async () => new Response(chunked(payload, 10))) as typeof fetch;
    let ticks = 0;
    const ticker = setInterval(() => ticks++, 0);
    // A slice of 0 ms ends the task before every chunk, so timers run in between.
    const bytes = await downloadModel('http://files.test/a.glb', {
      fetchImpl,
      pageHref: PAGE,
      onProgress: () => {},
      sliceMs: 0,
    });
    clearInterval(ticker);
    expect(new Uint8Array(bytes)).toEqual(payload);
    expect(ticks).toBeGreaterThan(0);
  });
});
