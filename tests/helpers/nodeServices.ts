import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { generateRockSlab } from '../../src/core/model/rockSlab';
import type { ModelLoaderServices } from '../../src/scene/loading/loadModel';
import { parseMeshFile } from '../../src/scene/loading/parseMeshFile';
import { prepareSurfaces } from '../../src/workers/surfaceJob';

/** The loader's services run inline, as the workers would run them, for Node tests. */
export function nodeServices(fetchImpl?: typeof fetch): ModelLoaderServices {
  return {
    createGLTFLoader: (manager) => new GLTFLoader(manager),
    parseMeshFile: async (format, bytes) => parseMeshFile(format, bytes),
    prepareSurfaces: async (meshes, onProgress) => prepareSurfaces(meshes, onProgress),
    generateRockSlab: async (options) => generateRockSlab(options),
    fetch: fetchImpl,
  };
}
