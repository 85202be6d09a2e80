import type { LoadingManager, WebGLRenderer } from 'three';
import { LoadingManager as Manager } from 'three';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { KTX2Loader } from 'three/addons/loaders/KTX2Loader.js';
// The decoders ship with three and are served from our own origin (no CDN): Vite emits them as assets.
import basisWasmUrl from 'three/examples/jsm/libs/basis/basis_transcoder.wasm?url';
import dracoWasmUrl from 'three/examples/jsm/libs/draco/draco_decoder.wasm?url';
import dracoJsUrl from 'three/examples/jsm/libs/draco/draco_wasm_wrapper.js?url';
import type { Bounds3 } from '../../core/model/inspectMesh';
import type { GeneratedMesh, RockSlabOptions } from '../../core/model/rockSlab';
import { basisTranscoderUrl } from '../../workers/basisTranscoderEvalFree';
import type { SurfaceJobMesh, SurfaceJobResult } from '../../workers/surfaceJob';
import { WorkerClient } from '../../workers/WorkerClient';
import { type DownloadReply, type DownloadRequest, fromDownloadReply } from './downloadModel';
import type { ModelLoaderServices } from './loadModel';
import type { ParsedMeshFile } from './parseMeshFile';
import { QuietTexturesPlugin } from './quietTextures';
import { scopedGltfLoaders } from './scopedDecoders';

const DECODER_URLS: Record<string, string> = {
  'draco_wasm_wrapper.js': dracoJsUrl,
  'draco_decoder.wasm': dracoWasmUrl,
  // Behind an eval-free stand-in for `Function`: the app's CSP forbids eval, also in the blob worker.
  'basis_transcoder.js': basisTranscoderUrl(),
  'basis_transcoder.wasm': basisWasmUrl,
};

/** DRACOLoader and KTX2Loader ask for fixed file names under a path; map them to the emitted assets. */
function decoderManager(): LoadingManager {
  const manager = new Manager();
  manager.setURLModifier((url) => DECODER_URLS[url.slice(url.lastIndexOf('/') + 1)] ?? url);
  return manager;
}

/** The app's loader services: Draco/KTX2/meshopt decoders, and the parse, surface and generator workers. */
export function createBrowserServices(renderer: WebGLRenderer): ModelLoaderServices & { dispose(): void } {
  const ktx2 = new KTX2Loader(decoderManager()).setTranscoderPath('/decoders/').detectSupport(renderer);
  // Decoder workers only while a glTF is parsed: a DRACOLoader per load (scopedDecoders.ts).
  const gltfLoader = scopedGltfLoaders(() => new DRACOLoader(decoderManager()).setDecoderPath('/decoders/'), ktx2);
  const parse = new WorkerClient<{ format: 'obj' | 'ply'; bytes: ArrayBuffer }, ParsedMeshFile>(
    'Parse worker',
    () => new Worker(new URL('../../workers/parse.worker.ts', import.meta.url), { type: 'module' }),
    true,
  );
  const surface = new WorkerClient<SurfaceJobMesh[], { meshes: SurfaceJobResult[]; bounds: Bounds3 | null }>(
    'Surface worker',
    () => new Worker(new URL('../../workers/surface.worker.ts', import.meta.url), { type: 'module' }),
  );
  const generator = new WorkerClient<RockSlabOptions, GeneratedMesh>(
    'Rock generator',
    () => new Worker(new URL('../../workers/rockSlab.worker.ts', import.meta.url), { type: 'module' }),
    true,
  );
  return {
    async download(url, pageHref, onProgress, signal) {
      // A worker of its own per download: aborting the load terminates it, which closes the connection.
      const worker = new WorkerClient<DownloadRequest, DownloadReply>(
        'Download worker',
        () => new Worker(new URL('../../workers/download.worker.ts', import.meta.url), { type: 'module' }),
        true,
      );
      return fromDownloadReply(url, await worker.run({ url, pageHref }, [], onProgress, signal));
    },
    createGLTFLoader(manager: LoadingManager) {
      return gltfLoader(manager)
        .setMeshoptDecoder(MeshoptDecoder)
        .register((parser) => new QuietTexturesPlugin(parser));
    },
    parseMeshFile: (format, bytes, signal) => parse.run({ format, bytes }, [bytes], undefined, signal),
    prepareSurfaces(meshes, onProgress, signal) {
      const transfer = new Set<ArrayBuffer>();
      for (const m of meshes) {
        transfer.add(m.positions.buffer as ArrayBuffer);
        if (m.index) transfer.add(m.index.buffer as ArrayBuffer);
        if (m.uvs) transfer.add(m.uvs.buffer as ArrayBuffer);
      }
      // The vectorize worker's copy of each surface is made in the surface worker, off the main thread.
      const jobs = meshes.map((m) => ({ ...m, copyForWorkers: true }));
      return surface.run(jobs, [...transfer], onProgress, signal);
    },
    generateRockSlab: (options, signal) => generator.run(options, [], undefined, signal),
    dispose() {
      ktx2.dispose();
      parse.dispose();
      surface.dispose();
      generator.dispose();
    },
  };
}
