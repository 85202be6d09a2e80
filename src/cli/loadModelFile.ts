import { boundsDiagonal } from '../core/model/inspectMesh';
import type { UvImage } from '../core/surface/UvImage';
import { type LoadedModel, loadModel, type ModelSource } from '../scene/loading/loadModel';
import { CliError } from './errors';
import { readModelSource } from './files';
import { LIBRARY_MODEL_IDS, librarySource } from './libraryModels';
import { createNodeServices } from './nodeServices';
import { type ImageProblem, type NodeTextureOptions, NodeTextures } from './nodeTextures';

export interface CliModel {
  model: LoadedModel;
  /** The model's bounding-box diagonal D, in model units. */
  diagonal: number;
  /** Warnings that matter without a display (colours and textures do not). */
  warnings: string[];
}

export interface CliModelWithImages extends CliModel {
  /** The base-colour image of each `model.meshes[i]`, in its UV layout; null without one (or see `imageProblems`). */
  images: (UvImage | null)[];
  /**
   * Textures that are named but could not be read (KTX2, WebP, a UV transform, a missing file, a size limit…),
   * with the meshes each leaves without an image. Not thrown: a caller that can do without colour warns with
   * `message` (e.g. `warning: ${message}; using curvature only`), one that cannot throws `new CliError(message)`.
   */
  imageProblems: ImageProblem[];
}

/**
 * Loads a model file as the app does (same checks, same ModelLoadError messages), with Node services, or a
 * library model by its id (`rock-slab`, `rock-slab-hd`, … generated as the app generates it). Messages name
 * the file as given on the command line.
 */
export async function loadModelFile(pathOrId: string): Promise<CliModel> {
  const generated = librarySource(pathOrId);
  if (generated) return cliModel(await loadModel(generated, createNodeServices()));
  const source = await readModelSource(pathOrId).catch(withLibraryHint(pathOrId));
  return cliModel(await loadModel(source, createNodeServices()).catch(renamed(pathOrId, source)));
}

/**
 * {@link loadModelFile} with each mesh's base-colour image decoded in Node (PNG and JPEG: embedded in a GLB,
 * beside a .gltf or in a data: URI, an OBJ's MTL `map_Kd`; the generated rock's texture), for the
 * feature-following vectorizer. Companion files are read only from the model's folder and below (a
 * reference elsewhere is a CliError); textures that cannot be read are listed in `imageProblems`.
 */
export async function loadModelWithImages(
  pathOrId: string,
  options: NodeTextureOptions = {},
): Promise<CliModelWithImages> {
  const textures = new NodeTextures(pathOrId, options);
  const generated = librarySource(pathOrId);
  let model: LoadedModel;
  if (generated) {
    model = await loadModel(generated, createNodeServices());
  } else {
    const source = await readModelSource(pathOrId).catch(withLibraryHint(pathOrId));
    await textures.prepare(source);
    model = await loadModel(source, createNodeServices({ gltfTextures: textures.gltfPlugin })).catch(
      (error: unknown) => {
        // A refused texture reference fails the glTF parse; GLTFLoader's error would call the file corrupt.
        throw textures.fatal ?? renamed(pathOrId, source)(error);
      },
    );
  }
  const { images, problems } = await textures.imagesOf(model);
  return { ...cliModel(model), images, imageProblems: problems };
}

function cliModel(model: LoadedModel): CliModel {
  return {
    model,
    diagonal: boundsDiagonal(model.bounds),
    warnings: model.warnings.filter((w) => !/material library|texture coordinates/.test(w)),
  };
}

/** ModelLoadError names the file by its base name; the user typed a path, which says more. */
function renamed(path: string, source: Extract<ModelSource, { kind: 'bytes' }>) {
  return (error: unknown): never => {
    if (error instanceof Error && path !== source.name && error.message.startsWith(`${source.name}: `)) {
      error.message = `${path}: ${error.message.slice(source.name.length + 2)}`;
    }
    throw error;
  };
}

/** A missing file whose name looks like an id: say which ids there are. */
function withLibraryHint(value: string) {
  return (error: unknown): never => {
    if (error instanceof CliError && !/[./\\]/.test(value) && error.message.endsWith('no such file')) {
      error.message += ` (nor a built-in model: ${LIBRARY_MODEL_IDS.join(', ')})`;
    }
    throw error;
  };
}
