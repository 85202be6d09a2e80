import type { GLTFLoaderPlugin, GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { type ResourceScope, refusedResource } from '../../core/files/resourceUri';
import {
  checkGltf,
  dataUriBytes,
  type GltfContainer,
  type ImageBytes,
  imageHeadProblem,
  readGltfContainer,
} from '../../core/model/gltfPreflight';
import { IMAGE_HEAD_BYTES } from '../../core/model/imageHeader';

/** What loadModel knows of a glTF file's surroundings: where its URIs may lead, and the files opened with it. */
export interface GltfSurroundings {
  scope: ResourceScope;
  /** The opened file a URI names (a companion), or null. */
  companion(uri: string): Blob | null;
}

export interface CheckedGltf {
  container: GltfContainer;
  /** Image index → why its textures are left out (a warning, worded to follow "<file>: "). */
  droppedImages: Map<number, string>;
}

/**
 * Checks a glTF or GLB before GLTFLoader sees it (see core/model/gltfPreflight.ts; throws its
 * ModelFileProblem) and reads the first bytes of every image it can reach without fetching (in the file,
 * in a data: URI, in an opened companion file) to leave out undecodable and gigantic ones.
 */
export async function preflightGltf(
  bytes: ArrayBuffer,
  format: 'glb' | 'gltf',
  surroundings: GltfSurroundings,
): Promise<CheckedGltf> {
  const container = readGltfContainer(bytes, format);
  const checked = checkGltf(container, {
    refused: (uri) => refusedResource(uri, surroundings.scope),
    sizeOf: (uri) => surroundings.companion(uri)?.size ?? null,
  });
  const droppedImages = new Map(checked.refusedImages);
  for (const [index, where] of checked.imageBytes) {
    const head = await imageHead(where, container, checked.bufferUris, surroundings);
    if (!head) continue; // fetched from the model's server later: the decoder judges it
    const problem = imageHeadProblem(head);
    if (problem) droppedImages.set(index, `the texture ${imageLabel(container, index)} ${problem}`);
  }
  return { container, droppedImages };
}

async function imageHead(
  where: ImageBytes,
  container: GltfContainer,
  bufferUris: Map<number, string>,
  surroundings: GltfSurroundings,
): Promise<Uint8Array | null> {
  const fromFile = async (uri: string, from: number, length: number) => {
    if (uri.startsWith('data:')) return dataUriBytes(uri, from, length);
    const blob = surroundings.companion(uri);
    return blob ? new Uint8Array(await blob.slice(from, from + length).arrayBuffer()) : null;
  };
  if (where.kind === 'uri') return fromFile(where.uri, 0, IMAGE_HEAD_BYTES);
  const length = Math.min(where.byteLength, IMAGE_HEAD_BYTES);
  const uri = bufferUris.get(where.buffer);
  if (uri !== undefined) return fromFile(uri, where.byteOffset, length);
  return container.bin?.subarray(where.byteOffset, where.byteOffset + length) ?? null;
}

function imageLabel(container: GltfContainer, index: number): string {
  const image = (container.json.images as Record<string, unknown>[])[index];
  if (typeof image.uri === 'string' && !image.uri.startsWith('data:')) return `"${image.uri.slice(0, 200)}"`;
  if (typeof image.name === 'string' && image.name) return `"${image.name.slice(0, 200)}" (image ${index})`;
  return `image ${index}`;
}

/**
 * Takes the textures of left-out images off every material before GLTFLoader loads anything (and, for a
 * texture of an extension such as KHR_texture_basisu, before its own loader could fetch the image), and
 * points the other images' URIs at what `resolve` gives (an opened file's blob URL): the KTX2 loader reads
 * through a loading manager of its own, which would otherwise ask the app's server for the file's name.
 */
export class DropImagesPlugin implements GLTFLoaderPlugin {
  readonly name = 'D2V_drop_images';

  constructor(
    private readonly parser: GLTFParser,
    private readonly dropped: Map<number, string>,
    private readonly resolve: (uri: string) => string | null,
  ) {}

  beforeRoot(): null {
    const json = this.parser.json as Record<string, unknown>;
    for (const [i, image] of ((json.images ?? []) as { uri?: unknown }[]).entries()) {
      if (this.dropped.has(i) || typeof image.uri !== 'string' || image.uri.startsWith('data:')) continue;
      const resolved = this.resolve(image.uri);
      if (resolved) image.uri = resolved;
    }
    if (this.dropped.size === 0) return null;
    const textures = (json.textures ?? []) as Record<string, unknown>[];
    const droppedTextures = new Set<number>();
    for (const [t, texture] of textures.entries()) {
      const sources = [
        texture.source,
        ...Object.values((texture.extensions ?? {}) as Record<string, { source?: unknown }>).map((e) => e?.source),
      ];
      if (sources.some((s) => typeof s === 'number' && this.dropped.has(s))) droppedTextures.add(t);
    }
    for (const material of (json.materials ?? []) as Record<string, unknown>[]) dropRefs(material, droppedTextures);
    return null;
  }
}

function dropRefs(object: Record<string, unknown>, textures: Set<number>, depth = 0): void {
  if (depth > 8) return;
  for (const [key, value] of Object.entries(object)) {
    if (!value || typeof value !== 'object' || Array.isArray(value)) continue;
    const index = (value as { index?: unknown }).index;
    if (key.endsWith('Texture') && typeof index === 'number') {
      if (textures.has(index)) delete object[key];
    } else {
      dropRefs(value as Record<string, unknown>, textures, depth + 1);
    }
  }
}
