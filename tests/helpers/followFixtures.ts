/**
 * Fixtures for feature following: meshes with a texture whose pattern is known in closed form, loaded as
 * the app loads files (GLB → loadModel → BVH), with their appearance (core/surface/meshAppearance.ts).
 */
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import { meshAppearance } from '../../src/core/surface/meshAppearance';
import type { SurfaceAppearance } from '../../src/core/surface/SurfaceAppearance';
import type { UvImage } from '../../src/core/surface/UvImage';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { buildGlb } from './glb';
import { nodeServices } from './nodeServices';

export interface TexturedSurface {
  model: LoadedModel;
  surface: BvhSurfaceQuery;
  appearance: SurfaceAppearance;
  diagonal: number;
  image: UvImage;
  /** The mesh's UVs (vertex order of the surface's triangles). */
  uvs: Float32Array;
}

/**
 * A `size` × `size` square in the z = height(x, y) sheet (x, y in [0, size]), `cells` quads a side, UVs
 * u = x / size, v = y / size, and a `textureSize`² image painted by `paint(u, v)` at texel centres (sRGB 0..1).
 */
export async function texturedSheet(options: {
  size: number;
  cells: number;
  textureSize: number;
  paint: (u: number, v: number, out: number[]) => void;
  height?: (x: number, y: number) => number;
  /** Cells whose centre (x, y) this is true for are left out: a hole in the sheet. */
  hole?: (x: number, y: number) => boolean;
}): Promise<TexturedSurface> {
  const { size, cells, textureSize } = options;
  const height = options.height ?? (() => 0);
  const n = cells + 1;
  const positions = new Float32Array(n * n * 3);
  const uvs = new Float32Array(n * n * 2);
  for (let j = 0; j < n; j++)
    for (let i = 0; i < n; i++) {
      const k = j * n + i;
      const x = (i / cells) * size;
      const y = (j / cells) * size;
      positions.set([x, y, height(x, y)], k * 3);
      uvs.set([i / cells, j / cells], k * 2);
    }
  const quads: number[] = [];
  for (let j = 0; j < cells; j++)
    for (let i = 0; i < cells; i++) {
      if (options.hole?.(((i + 0.5) / cells) * size, ((j + 0.5) / cells) * size)) continue;
      const a = j * n + i;
      quads.push(a, a + 1, a + n + 1, a, a + n + 1, a + n);
    }
  const index = Uint32Array.from(quads);
  const data = new Uint8Array(textureSize * textureSize * 4);
  const rgb = [0, 0, 0];
  for (let y = 0; y < textureSize; y++)
    for (let x = 0; x < textureSize; x++) {
      options.paint((x + 0.5) / textureSize, (y + 0.5) / textureSize, rgb);
      const k = (y * textureSize + x) * 4;
      data[k] = Math.round(rgb[0] * 255);
      data[k + 1] = Math.round(rgb[1] * 255);
      data[k + 2] = Math.round(rgb[2] * 255);
      data[k + 3] = 255;
    }
  const model = await loadModel(
    { kind: 'bytes', name: 'sheet.glb', bytes: buildGlb([{ positions, index, uvs, name: 'sheet' }]) },
    nodeServices(),
  );
  const surface = BvhSurfaceQuery.fromModel(model);
  const image: UvImage = { width: textureSize, height: textureSize, data, name: 'sheet.png' };
  const uv = model.meshes[0].geometry.getAttribute('uv');
  const uvArray = uv.array as Float32Array;
  const appearance = meshAppearance(surface, [{ uvs: uvArray, image, colors: null }]);
  return { model, surface, appearance, diagonal: boundsDiagonal(model.bounds), image, uvs: uvArray };
}
