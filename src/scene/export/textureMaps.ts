import type { Material } from 'three';
import type { LoadedModel } from '../loading/loadModel';
import { baseColourImage, materialsOf, type PaintReadback, paintOverBase, uvImageIsBottomUp } from './bakePaint';
import { sanitizeName, UniqueNames } from './exportNames';
import { hasPaint, paintToColour, type UvImage } from './paintPixels';
import { encodePngFast, type PngOptions } from './pngEncode';

/** One exported image file. */
export interface TextureMapFile {
  /** File name, sanitized and unique (ignoring case) within one export. */
  name: string;
  png: Uint8Array;
  /** The model mesh (index into `LoadedModel.meshes`) and layer it shows. */
  meshIndex: number;
  layerId: string;
  /** 'paint': the layer alone, transparent where unpainted; 'over-texture': over the mesh's base colour. */
  kind: 'paint' | 'over-texture';
}

/**
 * Each paint layer as PNG images in the model's UV layout, per paintable mesh: the layer alone (RGBA, straight
 * alpha, sRGB, transparent where unpainted, at the paint's resolution), and composited over the mesh's own
 * base colour (its texture × colour, or its colour when it has no texture; at the larger of the texture's
 * and the paint's resolution). Layers with no paint on a mesh give no files for it.
 *
 * Names: `<mesh>_<layer>.png` and `<mesh>_<layer>_over_texture.png` (a mesh with several materials gets one
 * `…_over_texture_<material>.png` per material), from the mesh's name (or `mesh<index>`) and the layer's
 * name, sanitized and unique.
 *
 * Orientation: a texel painted at UV (u, v) lands at the pixel the mesh's own texture shows at (u, v): for
 * glTF (three's `flipY` false) at column u × width, row v × height from the top; for textures loaded with
 * `flipY` true (OBJ/MTL) at row (1 − v) × height from the top. Meshes without a texture follow their
 * format: glTF, generated UV atlases and the generated rock top-down, OBJ/PLY UVs bottom-up.
 *
 * Reads the GPU (paint targets; base-colour textures, KTX2 included, are decoded by drawing them).
 */
export async function exportTextureMaps(
  paint: PaintReadback,
  model: LoadedModel,
  layers: readonly { id: string; name: string }[],
  encode: PngEncoder = encodeHere,
): Promise<TextureMapFile[]> {
  const files: TextureMapFile[] = [];
  const fileNames = new UniqueNames();
  const meshNames = new UniqueNames();
  const layerNames = new UniqueNames();
  const layerLabels = layers.map((l, i) => layerNames.claim(sanitizeName(l.name, `layer${i + 1}`)));
  for (let meshIndex = 0; meshIndex < model.meshes.length; meshIndex++) {
    const mesh = model.meshes[meshIndex];
    const meshLabel = meshNames.claim(sanitizeName(mesh.name, `mesh${meshIndex}`));
    if (paint.sizeOf(meshIndex) === 0) continue;
    const materials = distinctBaseMaterials(materialsOf(mesh));
    const bases = new Map<Material, UvImage>();
    for (let l = 0; l < layers.length; l++) {
      const layer = paint.readLayer(meshIndex, layers[l].id);
      if (!layer || !hasPaint(layer.pixels)) continue;
      const stem = `${meshLabel}_${layerLabels[l]}`;
      files.push({
        name: fileNames.claim(`${stem}.png`),
        png: await encode(layer.size, layer.size, paintToColour(layer.pixels), {
          bottomUp: uvImageIsBottomUp(model, mesh),
        }),
        meshIndex,
        layerId: layers[l].id,
        kind: 'paint',
      });
      for (let k = 0; k < materials.length; k++) {
        const material = materials[k];
        let base = bases.get(material);
        if (!base) {
          base = baseColourImage(material, layer.size, paint.glRenderer);
          bases.set(material, base);
        }
        const over = paintOverBase(layer, base);
        const suffix = materials.length > 1 ? `_${sanitizeName(material.name, `material${k}`)}` : '';
        files.push({
          name: fileNames.claim(`${stem}_over_texture${suffix}.png`),
          png: await encode(over.width, over.height, over.pixels, {
            bottomUp: uvImageIsBottomUp(model, mesh, material),
          }),
          meshIndex,
          layerId: layers[l].id,
          kind: 'over-texture',
        });
      }
      // Let the page breathe between images: a big model writes many.
      await new Promise((resolve) => setTimeout(resolve, 0));
    }
  }
  return files;
}

/**
 * Turns RGBA pixels into PNG bytes. The app passes one that runs in a worker (the pure encoder takes about a second
 * for a 2048² image); the default encodes here (opaque images through the browser's encoder where it exists).
 */
export type PngEncoder = (width: number, height: number, rgba: Uint8Array, options: PngOptions) => Promise<Uint8Array>;

const encodeHere: PngEncoder = (width, height, rgba, options) => encodePngFast(width, height, rgba, options);

/** The materials of a mesh that differ in base colour (same map and colour count once). */
function distinctBaseMaterials(materials: Material[]): Material[] {
  const seen = new Set<string>();
  return materials.filter((m) => {
    const c = m as Material & { map?: { uuid: string } | null; color?: { getHexString(): string } };
    const key = `${c.map?.uuid ?? ''}:${c.color?.getHexString() ?? ''}`;
    if (seen.has(key)) return false;
    seen.add(key);
    return true;
  });
}
