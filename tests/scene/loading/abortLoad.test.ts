import { createServer, type Server } from 'node:http';
import type { AddressInfo } from 'node:net';
import type { Mesh } from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { afterAll, beforeAll, describe, expect, it, vi } from 'vitest';
import type { Bounds3 } from '../../../src/core/model/inspectMesh';
import { loadModel, type ModelLoaderServices } from '../../../src/scene/loading/loadModel';
import { QuietTexturesPlugin } from '../../../src/scene/loading/quietTextures';
import { serveAsyncJobs, type WorkerScope } from '../../../src/workers/protocol';
import { prepareSurfaces, type SurfaceJobMesh, type SurfaceJobResult } from '../../../src/workers/surfaceJob';
import { WorkerClient } from '../../../src/workers/WorkerClient';
import { cubeArrays } from '../../helpers/fixtures';
import { buildGlb } from '../../helpers/glb';
import { nodeServices } from '../../helpers/nodeServices';
import { encodePng } from '../../helpers/png';

/**
 * A load superseded by a newer one (its AbortSignal aborted) stops where it waits: the download's connection
 * is closed, the worker job is abandoned (the worker terminated, so the next job does not queue behind it),
 * the meshes built so far are disposed, and the load rejects with an AbortError, not a load error.
 */
const cube = () => {
  const { positions, index } = cubeArrays();
  return buildGlb([{ positions, index }]);
};

type SurfaceResult = { meshes: SurfaceJobResult[]; bounds: Bounds3 | null };

/**
 * The surface worker's real job loop (serveAsyncJobs + prepareSurfaces) behind a MessageChannel, as a Worker
 * for WorkerClient. Node has no module workers for Vite's worker URLs; the channel keeps the message passing
 * (structured clone, transfers, asynchronous delivery). `hold` keeps jobs running until released.
 */
function channelSurfaceWorkers() {
  let hold: Promise<void> = Promise.resolve();
  let release = () => {};
  const workers: { terminated: boolean; started: number }[] = [];
  const client = new WorkerClient<SurfaceJobMesh[], SurfaceResult>('Surface worker', () => {
    const { port1, port2 } = new MessageChannel();
    const record = { terminated: false, started: 0 };
    workers.push(record);
    const gate = hold;
    serveAsyncJobs(port2 as unknown as WorkerScope, async (meshes: SurfaceJobMesh[], progress) => {
      record.started++;
      await gate;
      return { result: prepareSurfaces(meshes, progress), transfer: [] };
    });
    const worker = {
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
    };
    return worker as unknown as Worker;
  });
  return {
    client,
    workers,
    holdNextWorker() {
      hold = new Promise<void>((r) => {
        release = r;
      });
    },
    releaseHeld: () => release(),
    letNextWorkerRun() {
      hold = Promise.resolve();
    },
  };
}

function servicesWith(client: WorkerClient<SurfaceJobMesh[], SurfaceResult>, disposed: { count: number }) {
  const services: ModelLoaderServices = {
    ...nodeServices(),
    // The real GLTFLoader; its scene is watched for the geometries' dispose events.
    createGLTFLoader(manager) {
      const loader = new GLTFLoader(manager);
      const parse = loader.parseAsync.bind(loader);
      loader.parseAsync = async (data, path) => {
        const gltf = await parse(data, path);
        gltf.scene.traverse((o) => {
          if ((o as Mesh).isMesh) (o as Mesh).geometry.addEventListener('dispose', () => disposed.count++);
        });
        return gltf;
      };
      return loader;
    },
    prepareSurfaces: (meshes, onProgress, signal) => client.run(meshes, [], onProgress, signal),
  };
  return services;
}

describe('an aborted load', () => {
  it('in the surface stage: rejects with AbortError, abandons the job, disposes the meshes; the next load runs at once', async () => {
    const workers = channelSurfaceWorkers();
    const disposed = { count: 0 };
    const services = servicesWith(workers.client, disposed);
    const controller = new AbortController();
    workers.holdNextWorker();
    const first = loadModel({ kind: 'bytes', name: 'first.glb', bytes: cube() }, services, () => {}, controller.signal);
    await vi.waitFor(() => expect(workers.workers[0]?.started).toBe(1));
    controller.abort();
    const error = await first.then(
      () => null,
      (e: unknown) => e as Error,
    );
    expect(error?.name).toBe('AbortError');
    expect(workers.client.pendingJobs).toBe(0);
    expect(workers.workers[0].terminated).toBe(true);
    expect(disposed.count).toBe(1);

    // The first job is still "running" in its (terminated) worker: the next load gets a new worker.
    workers.letNextWorkerRun();
    const second = await loadModel({ kind: 'bytes', name: 'second.glb', bytes: cube() }, services);
    expect(second.name).toBe('second.glb');
    expect(workers.workers).toHaveLength(2);
    expect(workers.client.pendingJobs).toBe(0);
    workers.releaseHeld();
    workers.client.dispose();
  });

  it('aborted before it starts rejects at once and runs nothing', async () => {
    const workers = channelSurfaceWorkers();
    const services = servicesWith(workers.client, { count: 0 });
    const controller = new AbortController();
    controller.abort();
    await expect(
      loadModel({ kind: 'bytes', name: 'cube.glb', bytes: cube() }, services, () => {}, controller.signal),
    ).rejects.toMatchObject({ name: 'AbortError' });
    expect(workers.workers).toHaveLength(0);
  });

  describe('during the download', () => {
    let server: Server;
    let url = '';
    let halfSent: Promise<void>;
    let closedEarly: Promise<void>;
    beforeAll(async () => {
      const glb = Buffer.from(cube());
      let onHalf = () => {};
      let onClosed = () => {};
      halfSent = new Promise((r) => {
        onHalf = r;
      });
      closedEarly = new Promise((r) => {
        onClosed = r;
      });
      // Sends half the body, then holds the rest until the client goes away.
      server = createServer((_, res) => {
        res.writeHead(200, { 'content-type': 'model/gltf-binary', 'content-length': String(glb.length) });
        res.write(glb.subarray(0, glb.length >> 1), () => onHalf());
        res.on('close', () => {
          if (!res.writableFinished) onClosed();
        });
      });
      await new Promise<void>((r) => server.listen(0, '127.0.0.1', r));
      url = `http://127.0.0.1:${(server.address() as AddressInfo).port}/held.glb`;
    });
    afterAll(() => new Promise<void>((r) => server.close(() => r())));

    it('closes the connection and rejects with AbortError, not a ModelLoadError', async () => {
      const controller = new AbortController();
      const stages: string[] = [];
      const load = loadModel(
        { kind: 'url', url },
        nodeServices(fetch),
        (stage, f) => stages.push(`${stage} ${f}`),
        controller.signal,
      );
      load.catch(() => {});
      await halfSent;
      await vi.waitFor(() => expect(stages.some((s) => s.startsWith('download 0.'))).toBe(true));
      controller.abort();
      await expect(load).rejects.toMatchObject({ name: 'AbortError' });
      await closedEarly; // the server saw the connection closed before the body was complete
      expect(stages).not.toContain('parse 0');
    });
  });
});

describe('textures that cannot be decoded', () => {
  // GLTFLoader reaches URL through `self`, which Node lacks; its image loader then fails for want of a DOM.
  const hadSelf = 'self' in globalThis;
  beforeAll(() => {
    if (!hadSelf) (globalThis as { self?: unknown }).self = globalThis;
  });
  afterAll(() => {
    if (!hadSelf) delete (globalThis as { self?: unknown }).self;
  });
  const texturedCube = () => {
    const { positions, index } = cubeArrays();
    const uvs = new Float32Array((positions.length / 3) * 2);
    const png = encodePng(2, 2, new Uint8Array(16).fill(200));
    return buildGlb([{ positions, index, uvs, texture: { mimeType: 'image/png', bytes: png } }]);
  };

  it('load quietly through QuietTexturesPlugin, with the app’s own warning instead of a console error', async () => {
    // Node has no image decoder: the texture fails as a corrupt one does in a browser.
    const services: ModelLoaderServices = {
      ...nodeServices(),
      createGLTFLoader: (manager) => new GLTFLoader(manager).register((parser) => new QuietTexturesPlugin(parser)),
    };
    const consoleError = vi.spyOn(console, 'error').mockImplementation(() => {});
    try {
      const model = await loadModel({ kind: 'bytes', name: 'textured.glb', bytes: texturedCube() }, services);
      expect(consoleError).not.toHaveBeenCalled();
      expect(model.warnings.join('\n')).toMatch(/textured\.glb: the textures of 1 material\(s\) could not be decoded/);
      const material = model.meshes[0].material as unknown as { map: unknown };
      expect(material.map).toBeNull();
    } finally {
      consoleError.mockRestore();
    }
  });

  it('without the plugin, GLTFLoader logs the failure to the console (what the plugin prevents)', async () => {
    const consoleError = vi.spyOn(console, 'error').mockImplementation(() => {});
    try {
      await loadModel({ kind: 'bytes', name: 'textured.glb', bytes: texturedCube() }, nodeServices());
      expect(consoleError.mock.calls.map((c) => c.join(' ')).join('\n')).toMatch(/Couldn't load texture/);
    } finally {
      consoleError.mockRestore();
    }
  });
});
