import type { LoadingManager } from 'three';
import type { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import type { KTX2Loader } from 'three/addons/loaders/KTX2Loader.js';

/**
 * GLTFLoaders whose decoder workers live only while a glTF file is parsed. Left alone, a DRACOLoader adds a worker
 * per decode up to four, each keeping the decoder's WebAssembly heap at its largest mesh (wasm memory never
 * shrinks), and keeps the .wasm bytes on the main thread, all for the life of the page; the KTX2 transcoder's pool
 * does the same. So every load gets its own DRACOLoader, disposed when its parse settles, and the one KTX2Loader
 * (three warns about several) lets its workers go once no parse is running; both come back on the next file that
 * needs them (the decoder files are in the HTTP cache by then).
 */
export function scopedGltfLoaders(
  createDraco: () => DRACOLoader,
  ktx2: KTX2Loader,
): (manager: LoadingManager) => GLTFLoader {
  let parsing = 0;
  return (manager) => {
    const draco = createDraco();
    const loader = new ScopedGltfLoader(manager, {
      start: () => parsing++,
      end: () => {
        draco.dispose();
        if (--parsing === 0) ktx2.workerPool.dispose();
      },
    });
    return loader.setDRACOLoader(draco).setKTX2Loader(ktx2);
  };
}

class ScopedGltfLoader extends GLTFLoader {
  constructor(
    manager: LoadingManager,
    private readonly parseScope: { start(): void; end(): void },
  ) {
    super(manager);
  }

  // parseAsync goes through parse too.
  override parse(
    data: string | ArrayBuffer,
    path: string,
    onLoad: Parameters<GLTFLoader['parse']>[2],
    onError?: Parameters<GLTFLoader['parse']>[3],
  ): void {
    this.parseScope.start();
    let ended = false;
    const end = () => {
      if (ended) return;
      ended = true;
      this.parseScope.end();
    };
    try {
      super.parse(
        data,
        path,
        (gltf) => {
          end();
          onLoad(gltf);
        },
        (error) => {
          end();
          onError?.(error);
        },
      );
    } catch (error) {
      end();
      throw error;
    }
  }
}
