import { basename } from 'node:path';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { type Bounds3, boundsDiagonal } from '../../src/core/model/inspectMesh';
import { generateRockSlab, type RockSlabOptions } from '../../src/core/model/rockSlab';
import { loadModel } from '../../src/scene/loading/loadModel';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { buildGlb } from './glb';
import { nodeServices } from './nodeServices';

/** A model's surface, ready for the vectorizer and the corpus generator. */
export interface TestSurface {
  name: string;
  surface: BvhSurfaceQuery;
  bounds: Bounds3;
  diagonal: number;
  triangleCount: number;
}

async function fromBytes(name: string, bytes: ArrayBuffer): Promise<TestSurface> {
  const model = await loadModel({ kind: 'bytes', name, bytes }, nodeServices());
  return {
    name,
    surface: BvhSurfaceQuery.fromModel(model),
    bounds: model.bounds,
    diagonal: boundsDiagonal(model.bounds),
    triangleCount: model.triangleCount,
  };
}

/**
 * A model file loaded in Node as the CLI loads it (the app's loader and checks; BVHs built inline; Draco
 * decoded in-process; textures skipped).
 */
export async function loadTestSurface(path: string): Promise<TestSurface> {
  const { model, diagonal } = await loadModelFile(path);
  return {
    name: basename(path),
    surface: BvhSurfaceQuery.fromModel(model),
    bounds: model.bounds,
    diagonal,
    triangleCount: model.triangleCount,
  };
}

/** The generated rock slab (the app's default model), through a GLB like any file. */
export function rockSlabSurface(options: RockSlabOptions = { textureSize: 0 }): Promise<TestSurface> {
  const rock = generateRockSlab(options);
  const glb = buildGlb([{ positions: rock.positions, index: rock.index, translation: [0, 0, 0], name: 'rock' }]);
  return fromBytes('rock-slab.glb', glb);
}
