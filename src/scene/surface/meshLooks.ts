/**
 * A loaded model's look as plain arrays, for feature following (core/surface/meshAppearance.ts) on the main
 * thread, in the vectorize worker (transferred) and in the CLI: per mesh its UVs, vertex colours, base-colour
 * image (in UV layout, sRGB) and material colour factor.
 */
import { Color, DataTexture, type Material, type Mesh, type Texture, type WebGLRenderer } from 'three';
import type { MeshLook } from '../../core/surface/meshAppearance';
import type { UvImage } from '../../core/surface/UvImage';
import { decodeTexture, textureSize } from '../export/textureDecode';
import type { LoadedModel } from '../loading/loadModel';

/** Images are read at most this size (texels per side): 64 MB each at most, on a HoloLens too. */
export const MAX_LOOK_IMAGE = 4096;

interface BaseColoured extends Material {
  map?: Texture | null;
  color?: Color;
}

function materialOf(mesh: Mesh): BaseColoured {
  return (Array.isArray(mesh.material) ? mesh.material[0] : mesh.material) as BaseColoured;
}

/**
 * Whether one look describes the whole mesh: a mesh whose material groups use different textures or
 * colours (a scan exported with several atlases) has none here, as in the CLI, rather than a wrong one.
 */
function hasOneLook(mesh: Mesh): boolean {
  if (!Array.isArray(mesh.material)) return true;
  const first = mesh.material[0] as BaseColoured | undefined;
  return mesh.material.every((m) => {
    const b = m as BaseColoured;
    return b.map === first?.map && (b.color?.equals(first?.color ?? b.color) ?? true);
  });
}

/**
 * Each mesh's base-colour image in UV layout. Generated data textures (the rock) are used as they are;
 * other textures are drawn and read back on the GPU (`renderer`), which also applies their flipY, colour
 * space and UV transform; without a renderer they are skipped (null).
 */
export function modelImages(model: Pick<LoadedModel, 'meshes'>, renderer: WebGLRenderer | null): (UvImage | null)[] {
  const seen = new Map<Texture, UvImage | null>();
  return model.meshes.map((mesh) => {
    const map = materialOf(mesh).map;
    // Without UVs (or one look) the texture could not be read at a surface point: no read-back for it.
    if (!map || !mesh.geometry.getAttribute('uv') || !hasOneLook(mesh)) return null;
    const known = seen.get(map);
    if (known !== undefined) return known;
    const image = readImage(map, renderer);
    seen.set(map, image);
    return image;
  });
}

function readImage(map: Texture, renderer: WebGLRenderer | null): UvImage | null {
  const name = map.name || 'texture';
  const data = (map as DataTexture).image?.data;
  if (map instanceof DataTexture && data instanceof Uint8Array && !map.flipY && map.matrix.equals(IDENTITY)) {
    const { width, height } = map.image;
    if (data.length >= width * height * 4) return { width, height, data, name };
  }
  const size = textureSize(map);
  if (!renderer || !size) return null;
  const scale = Math.min(1, MAX_LOOK_IMAGE / Math.max(size.width, size.height));
  const width = Math.max(1, Math.round(size.width * scale));
  const height = Math.max(1, Math.round(size.height * scale));
  const pixels = decodeTexture(renderer, map, width, height, { encodeSrgb: true, applyTransform: true });
  return { width, height, data: pixels, name };
}

const IDENTITY = new DataTexture().matrix;

/** The looks of a model's meshes from their geometry and materials, with `images` (as {@link modelImages} gives). */
export function modelLooks(
  model: Pick<LoadedModel, 'meshes'>,
  images: readonly (UvImage | null)[],
): (MeshLook | null)[] {
  return model.meshes.map((mesh, i) => {
    const g = mesh.geometry;
    const uvAttribute = g.getAttribute('uv');
    const colorAttribute = g.getAttribute('color');
    if (!hasOneLook(mesh)) return null;
    const image = images[i] ?? null;
    const uvs = image && uvAttribute ? floatsOf(uvAttribute, 2) : null;
    // three keeps vertex colours linear (its loaders convert sRGB files); the cost reads sRGB like the image.
    const colors = !uvs && colorAttribute ? srgbFloatsOf(colorAttribute) : null;
    if (!uvs && !colors) return null;
    const material = materialOf(mesh);
    // The material's colour is linear in three; the cost reads sRGB like the image.
    const factor = material.color ? srgbOf(material.color) : undefined;
    return { uvs, image: uvs ? image : null, colors, colorSize: colorAttribute?.itemSize === 4 ? 4 : 3, factor };
  });
}

function srgbOf(color: Color): [number, number, number] {
  const c = color.clone().convertLinearToSRGB();
  return [c.r, c.g, c.b];
}

/** An attribute's first `width` components per vertex as plain floats (normalized, interleaved read right). */
function floatsOf(
  attribute: { count: number; itemSize: number; getComponent(i: number, k: number): number },
  width: number,
): Float32Array {
  const out = new Float32Array(attribute.count * width);
  for (let i = 0; i < attribute.count; i++)
    for (let k = 0; k < width && k < attribute.itemSize; k++) out[i * width + k] = attribute.getComponent(i, k);
  return out;
}

/** A colour attribute's RGB(A) as floats, RGB turned from linear to sRGB (alpha kept). */
function srgbFloatsOf(attribute: { count: number; itemSize: number; getComponent(i: number, k: number): number }) {
  const out = floatsOf(attribute, attribute.itemSize);
  const c = new Color();
  const size = attribute.itemSize;
  for (let i = 0; i < attribute.count; i++) {
    c.setRGB(out[i * size], out[i * size + 1], out[i * size + 2]).convertLinearToSRGB();
    out[i * size] = c.r;
    out[i * size + 1] = c.g;
    out[i * size + 2] = c.b;
  }
  return out;
}

/** The buffers of looks to transfer to a worker (copies: the images may be shared with the main thread). */
export function looksForTransfer(looks: readonly (MeshLook | null)[]): {
  looks: (MeshLook | null)[];
  transfer: ArrayBuffer[];
} {
  const transfer: ArrayBuffer[] = [];
  const images = new Map<UvImage, UvImage>();
  const copied = looks.map((look) => {
    if (!look) return null;
    let image: UvImage | null = null;
    if (look.image) {
      image = images.get(look.image) ?? null;
      if (!image) {
        image = { ...look.image, data: look.image.data.slice() };
        images.set(look.image, image);
        transfer.push(image.data.buffer as ArrayBuffer);
      }
    }
    const uvs = look.uvs ? look.uvs.slice() : null;
    const colors = look.colors ? look.colors.slice() : null;
    for (const a of [uvs, colors]) if (a) transfer.push(a.buffer as ArrayBuffer);
    return { ...look, uvs, colors, image };
  });
  return { looks: copied, transfer };
}
