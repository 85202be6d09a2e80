import './nodeGlobals';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import type { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { GLTFLoader, type GLTFLoaderPlugin, type GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { generateRockSlab } from '../core/model/rockSlab';
import type { ModelLoaderServices } from '../scene/loading/loadModel';
import { parseMeshFile } from '../scene/loading/parseMeshFile';
import { prepareSurfaces } from '../workers/surfaceJob';
import { NodeDracoDecoder } from './nodeDraco';

export interface NodeServiceOptions {
  /**
   * A plugin that reads glTF textures itself (`NodeTextures.gltfPlugin`, which decodes base colours with
   * pngjs and jpeg-js); without one, every texture is skipped.
   */
  gltfTextures?: (parser: GLTFParser) => GLTFLoaderPlugin;
}

/**
 * `loadModel`'s services for Node: parsing and surface preparation run inline (no workers), glTF gets a
 * Draco decoder that works in Node and meshopt, and the CLI's needs shape the rest: it only asks the
 * surface for geometry, so textures are not decoded (Node has no image decoder; `options.gltfTextures` can
 * read the base colours) and meshes without texture coordinates get no UV atlas (painting needs one; the
 * vectorizer does not, and it costs seconds).
 */
export function createNodeServices(options: NodeServiceOptions = {}): ModelLoaderServices {
  const draco = new NodeDracoDecoder();
  const textures = options.gltfTextures ?? ((parser: GLTFParser) => new SkipTexturesPlugin(parser));
  return {
    createGLTFLoader(manager) {
      return (
        new GLTFLoader(manager)
          // GLTFLoader only calls preload() and decodeDracoFile(), which NodeDracoDecoder has.
          .setDRACOLoader(draco as unknown as DRACOLoader)
          .setMeshoptDecoder(MeshoptDecoder)
          .register(textures)
      );
    },
    parseMeshFile: async (format, bytes) => parseMeshFile(format, bytes),
    prepareSurfaces: async (meshes, onProgress) =>
      prepareSurfaces(
        meshes.map((m) => ({ ...m, needsUVs: false })),
        onProgress,
      ),
    generateRockSlab: async (options) => generateRockSlab(options),
    // SkipTexturesPlugin or NodeTextures' plugin: each reads (within the model's folder) or skips every image.
    readsTexturesItself: true,
  };
}

/**
 * Removes images, textures and every material's texture references before GLTFLoader builds anything,
 * so that no image is fetched or decoded: materials keep their factors (colours), meshes are untouched.
 */
export class SkipTexturesPlugin implements GLTFLoaderPlugin {
  readonly name = 'D2V_skip_textures';

  constructor(private readonly parser: GLTFParser) {}

  beforeRoot(): null {
    const json = this.parser.json as Record<string, unknown>;
    delete json.images;
    delete json.textures;
    delete json.samplers;
    for (const material of (json.materials as Record<string, unknown>[] | undefined) ?? []) dropTextureRefs(material);
    return null;
  }
}

/** Deletes every `…Texture: { index }` entry of a material, its pbr block and its extensions. */
export function dropTextureRefs(object: Record<string, unknown>): void {
  for (const [key, value] of Object.entries(object)) {
    if (!value || typeof value !== 'object' || Array.isArray(value)) continue;
    if (key.endsWith('Texture') && 'index' in value) delete object[key];
    else dropTextureRefs(value as Record<string, unknown>);
  }
}
