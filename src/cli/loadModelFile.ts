import { boundsDiagonal } from '../core/model/inspectMesh';
import { type LoadedModel, loadModel } from '../scene/loading/loadModel';
import { readModelSource } from './files';
import { createNodeServices } from './nodeServices';

export interface CliModel {
  model: LoadedModel;
  /** The model's bounding-box diagonal D, in model units. */
  diagonal: number;
  /** Warnings that matter without a display (colours and textures do not). */
  warnings: string[];
}

/**
 * Loads a model file as the app does (same checks, same ModelLoadError messages), with Node services.
 * Messages name the file as given on the command line.
 */
export async function loadModelFile(path: string): Promise<CliModel> {
  const source = await readModelSource(path);
  const model = await loadModel(source, createNodeServices()).catch((error: unknown) => {
    // ModelLoadError names the file by its base name; the user typed a path, which says more.
    if (error instanceof Error && path !== source.name && error.message.startsWith(`${source.name}: `)) {
      error.message = `${path}: ${error.message.slice(source.name.length + 2)}`;
    }
    throw error;
  });
  return {
    model,
    diagonal: boundsDiagonal(model.bounds),
    warnings: model.warnings.filter((w) => !/material library|texture coordinates/.test(w)),
  };
}
