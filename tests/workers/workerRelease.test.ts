import { LoadingManager } from 'three';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { KTX2Loader } from 'three/addons/loaders/KTX2Loader.js';
import { describe, expect, it, vi } from 'vitest';
import { scopedGltfLoaders } from '../../src/scene/loading/scopedDecoders';
import { serveJobs, type WorkerScope } from '../../src/workers/protocol';
import { WorkerClient } from '../../src/workers/WorkerClient';
import { cubeArrays } from '../helpers/fixtures';
import { buildGlb } from '../helpers/glb';

/**
 * Workers that hold nothing between jobs end when idle (issue 15, memory): WorkerClient's `releaseWhenIdle`, and the
 * glTF decoders' workers, which live only while a file is parsed.
 */

/** The real job loop (serveJobs) behind a MessageChannel, as a Worker for WorkerClient; records terminations. */
function channelWorkers(releaseWhenIdle: boolean) {
  const workers: { terminated: boolean; jobs: number }[] = [];
  const client = new WorkerClient<number, number>(
    'Doubler',
    () => {
      const { port1, port2 } = new MessageChannel();
      const record = { terminated: false, jobs: 0 };
      workers.push(record);
      serveJobs(port2 as unknown as WorkerScope, (n: number) => {
        record.jobs++;
        return { result: n * 2, transfer: [] };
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
    },
    releaseWhenIdle,
  );
  return { client, workers };
}

describe('WorkerClient releaseWhenIdle', () => {
  it('terminates the worker once its last queued job is answered, and starts a new one for the next job', async () => {
    const { client, workers } = channelWorkers(true);
    await expect(Promise.all([client.run(1), client.run(2), client.run(3)])).resolves.toEqual([2, 4, 6]);
    expect(workers).toEqual([{ terminated: true, jobs: 3 }]);
    await expect(client.run(5)).resolves.toBe(10);
    expect(workers).toEqual([
      { terminated: true, jobs: 3 },
      { terminated: true, jobs: 1 },
    ]);
    expect(client.pendingJobs).toBe(0);
  });

  it('keeps the worker between jobs without it', async () => {
    const { client, workers } = channelWorkers(false);
    await client.run(1);
    await client.run(2);
    expect(workers).toEqual([{ terminated: false, jobs: 2 }]);
    client.dispose();
    expect(workers[0].terminated).toBe(true);
  });
});

describe('scopedGltfLoaders', () => {
  const glb = () => {
    const { positions, index } = cubeArrays();
    return buildGlb([{ positions, index }]);
  };

  it('gives every load its own DRACOLoader, disposed when its parse ends; the KTX2 pool goes when none runs', async () => {
    const ktx2 = new KTX2Loader();
    const ktx2Release = vi.spyOn(ktx2.workerPool, 'dispose');
    const dracos: DRACOLoader[] = [];
    const loaderFor = scopedGltfLoaders(() => {
      const draco = new DRACOLoader();
      vi.spyOn(draco, 'dispose');
      dracos.push(draco);
      return draco;
    }, ktx2);
    const first = loaderFor(new LoadingManager());
    const second = loaderFor(new LoadingManager());
    expect(dracos).toHaveLength(2);
    // Two overlapping parses (both start before either ends): each frees its own decoder, the transcoder goes once.
    await Promise.all([first.parseAsync(glb(), ''), second.parseAsync(glb(), '')]);
    expect(dracos[0].dispose).toHaveBeenCalledTimes(1);
    expect(dracos[1].dispose).toHaveBeenCalledTimes(1);
    expect(ktx2Release).toHaveBeenCalledTimes(1);
    // A later load on its own: a new decoder, freed again, and the transcoder's pool released again.
    await loaderFor(new LoadingManager()).parseAsync(glb(), '');
    expect(dracos).toHaveLength(3);
    expect(dracos[2].dispose).toHaveBeenCalledTimes(1);
    expect(ktx2Release).toHaveBeenCalledTimes(2);
  });

  it('also when the parse fails', async () => {
    const ktx2 = new KTX2Loader();
    const ktx2Release = vi.spyOn(ktx2.workerPool, 'dispose');
    let draco: DRACOLoader | null = null;
    const loader = scopedGltfLoaders(() => {
      draco = new DRACOLoader();
      vi.spyOn(draco, 'dispose');
      return draco;
    }, ktx2)(new LoadingManager());
    await expect(loader.parseAsync(glb().slice(0, 40), '')).rejects.toThrow();
    expect(draco!.dispose).toHaveBeenCalledTimes(1);
    expect(ktx2Release).toHaveBeenCalledTimes(1);
  });
});
