/**
 * Checks a glTF file before GLTFLoader builds anything from it: the GLB container, the JSON, every index
 * that one part gives into another, byte ranges against the buffers they lie in, declared counts against
 * {@link parseLimits}, the node hierarchy (a cycle would make GLTFLoader wait for itself forever) and the
 * URIs the file names (see core/files/resourceUri.ts). GLTFLoader trusts all of these: a count of 2³¹ or a
 * range beyond the buffer fails deep inside it with a RangeError, or allocates what the file declares.
 * Images are not refused here but listed, so the loader can check their headers (see imageHeader.ts).
 *
 * Written from the glTF 2.0 specification. Pure: no three.js, no DOM.
 */
import { quoteResource } from '../files/resourceUri';
import { readImageHeader } from './imageHeader';
import {
  count,
  MAX_ACCESSOR_COUNT,
  MAX_ALLOCATED_BYTES,
  MAX_GLTF_NODES,
  MAX_GLTF_PRIMITIVES,
  MAX_GLTF_SCENES,
  MAX_IMAGE_EDGE,
  MAX_IMAGE_PIXELS,
  MAX_TRIANGLES,
} from './parseLimits';

/** A problem with a model file, worded to follow "<file name>: " (glTF ones: "<file>: could not be read as glTF: "). */
export class ModelFileProblem extends Error {
  constructor(problem: string) {
    super(problem);
    this.name = 'ModelFileProblem';
  }
}

/** A URI the file may not make the app read: the file itself is fine. */
export class RefusedResourceProblem extends ModelFileProblem {}

const truncated = (detail: string) => new ModelFileProblem(`the file is truncated or corrupt (${detail})`);

type Json = Record<string, unknown>;

export interface GltfContainer {
  json: Json;
  /** The GLB's BIN chunk, or null (a .gltf, or a GLB without one). */
  bin: Uint8Array | null;
  binary: boolean;
}

const GLB_MAGIC = 0x46546c67; // 'glTF'
const CHUNK_JSON = 0x4e4f534a;
const CHUNK_BIN = 0x004e4942;

/** The JSON and BIN chunk of a GLB, or the JSON of a .gltf; throws a {@link ModelFileProblem}. */
export function readGltfContainer(bytes: ArrayBuffer, format: 'glb' | 'gltf'): GltfContainer {
  const view = new DataView(bytes);
  const u8 = new Uint8Array(bytes);
  if (bytes.byteLength >= 4 && view.getUint32(0, true) === GLB_MAGIC) return readGlb(view, u8);
  if (bytes.byteLength < 12 && format === 'glb' && startsLikeGlb(u8)) {
    throw truncated(`it is ${bytes.byteLength} bytes long, too short for a GLB header of 12 bytes`);
  }
  const first = u8.findIndex((b) => b !== 0x20 && b !== 0x09 && b !== 0x0a && b !== 0x0d && b !== 0xef);
  if (format === 'glb' && u8[first] !== 0x7b /* { */) {
    const head = [...u8.subarray(0, 4)].map((b) => b.toString(16).padStart(2, '0')).join(' ');
    throw new ModelFileProblem(`it is not a GLB file: it starts with the bytes ${head}, not "glTF"`);
  }
  return { json: parseJson(new TextDecoder().decode(u8)), bin: null, binary: false };
}

function startsLikeGlb(u8: Uint8Array): boolean {
  const magic = [0x67, 0x6c, 0x54, 0x46];
  return u8.length > 0 && u8.every((b, i) => i >= 4 || b === magic[i]);
}

function readGlb(view: DataView, u8: Uint8Array): GltfContainer {
  const size = view.byteLength;
  if (size < 12) throw truncated(`it is ${size} bytes long, too short for a GLB header of 12 bytes`);
  const version = view.getUint32(4, true);
  if (version !== 2) throw new ModelFileProblem(`it is a GLB of version ${version}: only version 2 (glTF 2.0) is read`);
  const length = view.getUint32(8, true);
  if (length > size)
    throw truncated(`its header says it is ${count(length)} bytes long, but the file has ${count(size)}`);
  let offset = 12;
  let json: Json | null = null;
  let bin: Uint8Array | null = null;
  while (offset < length) {
    const name = json === null ? 'JSON chunk' : 'chunk';
    if (offset + 8 > length) throw truncated(`it ends inside the header of its ${name}, at byte ${count(offset)}`);
    const chunkLength = view.getUint32(offset, true);
    const type = view.getUint32(offset + 4, true);
    const label =
      type === CHUNK_JSON ? 'JSON chunk' : type === CHUNK_BIN ? 'BIN chunk' : `chunk of type 0x${type.toString(16)}`;
    if (offset + 8 + chunkLength > length) {
      throw truncated(
        `its ${label} declares ${count(chunkLength)} bytes, but only ${count(length - offset - 8)} follow`,
      );
    }
    const data = u8.subarray(offset + 8, offset + 8 + chunkLength);
    if (json === null) {
      if (type !== CHUNK_JSON) throw truncated(`its first chunk is a ${label}, not the JSON chunk a GLB begins with`);
      json = parseJson(new TextDecoder().decode(data));
    } else if (type === CHUNK_BIN && bin === null) {
      bin = data;
    }
    offset += 8 + chunkLength;
  }
  if (json === null) throw truncated('it ends after its header, without a JSON chunk');
  return { json, bin, binary: true };
}

function parseJson(text: string): Json {
  let json: unknown;
  try {
    json = JSON.parse(text.charCodeAt(0) === 0xfeff ? text.slice(1) : text);
  } catch (error) {
    throw new ModelFileProblem(`its JSON is malformed (${error instanceof Error ? error.message : String(error)})`);
  }
  if (!json || typeof json !== 'object' || Array.isArray(json)) throw new ModelFileProblem('its JSON is not an object');
  return json as Json;
}

/** How the loader will find the bytes a URI names. */
export interface GltfResources {
  /** Why the file may not read `uri` (see resourceUri.ts), or null. */
  refused(uri: string): string | null;
  /** The byte size of the file `uri` names, when it is known before reading it (an opened companion file). */
  sizeOf(uri: string): number | null;
}

/** Where an image's bytes are, for a header check. */
export type ImageBytes =
  | { kind: 'buffer'; buffer: number; byteOffset: number; byteLength: number }
  | { kind: 'uri'; uri: string };

export interface GltfPreflight {
  /** Image index → why it is not loaded (its URI is refused, its buffer view is missing). */
  refusedImages: Map<number, string>;
  /** Image index → where its bytes are (images not refused). */
  imageBytes: Map<number, ImageBytes>;
  /** Buffer index → its URI (buffers with one), for reading image bytes. */
  bufferUris: Map<number, string>;
  /** Triangles the file declares (its scenes' meshes, indices or vertex counts), for the limit. */
  triangleCount: number;
}

const COMPONENT_BYTES: Record<number, number> = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const TYPE_COMPONENTS: Record<string, number> = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };

/** Checks the parsed file; throws a {@link ModelFileProblem} that names the part at fault. */
export function checkGltf(container: GltfContainer, resources: GltfResources): GltfPreflight {
  const { json } = container;
  const asset = json.asset as Json | undefined;
  if (!asset || typeof asset !== 'object' || typeof asset.version !== 'string') {
    throw new ModelFileProblem('it has no "asset" with a version: it is not a glTF 2.0 file');
  }
  if (!/^2\./.test(asset.version)) {
    throw new ModelFileProblem(
      `it is glTF ${JSON.stringify(asset.version).slice(0, 40)}: only glTF 2.0 files are read`,
    );
  }
  const list = (key: string): Json[] => {
    const value = json[key];
    if (value === undefined) return [];
    if (!Array.isArray(value)) throw new ModelFileProblem(`its "${key}" is not a list`);
    for (const [i, item] of value.entries()) {
      if (!item || typeof item !== 'object') throw new ModelFileProblem(`its ${key}[${i}] is not an object`);
    }
    return value as Json[];
  };
  const buffers = list('buffers');
  const views = list('bufferViews');
  const accessors = list('accessors');
  const meshes = list('meshes');
  const nodes = list('nodes');
  const scenes = list('scenes');
  const images = list('images');
  const textures = list('textures');
  const materials = list('materials');
  const samplers = list('samplers');
  const skins = list('skins');
  const cameras = list('cameras');
  const animations = list('animations');
  if (scenes.length > MAX_GLTF_SCENES)
    throw new ModelFileProblem(`it has ${count(scenes.length)} scenes; at most ${count(MAX_GLTF_SCENES)} are read`);
  if (nodes.length > MAX_GLTF_NODES)
    throw new ModelFileProblem(`it has ${count(nodes.length)} nodes; at most ${count(MAX_GLTF_NODES)} are read`);

  /** An index of `kind` given by `what`, which must be in range. */
  const ref = (what: string, value: unknown, kind: string, of: unknown[], required = true): number | null => {
    if (value === undefined && !required) return null;
    if (!Number.isInteger(value) || (value as number) < 0) {
      throw new ModelFileProblem(
        `${what} has an invalid ${kind} index (${String(JSON.stringify(value)).slice(0, 40)})`,
      );
    }
    if ((value as number) >= of.length) {
      const has = of.length === 0 ? 'none' : `only ${count(of.length)}`;
      throw new ModelFileProblem(`${what} refers to ${kind} ${value}, but the file has ${has}`);
    }
    return value as number;
  };
  const size = (what: string, field: string, value: unknown, fallback?: number): number => {
    if (value === undefined && fallback !== undefined) return fallback;
    if (!Number.isSafeInteger(value) || (value as number) < 0) {
      throw new ModelFileProblem(`${what} has an invalid ${field} (${String(JSON.stringify(value)).slice(0, 40)})`);
    }
    return value as number;
  };

  // Buffers: the bytes each really has, where that is known before loading.
  const bufferUris = new Map<number, string>();
  const bufferLengths = buffers.map((b, i) => {
    const what = `buffer ${i}`;
    const declared = size(what, 'byteLength', b.byteLength);
    const meshoptFallback = (b.extensions as Json | undefined)?.EXT_meshopt_compression as Json | undefined;
    if (b.uri === undefined) {
      if (meshoptFallback?.fallback === true) return declared; // never read: its views are decoded
      if (!container.binary)
        throw new ModelFileProblem(`${what} has no uri: its data is missing (only a GLB carries a buffer inside)`);
      if (i !== 0) throw new ModelFileProblem(`${what} has no uri (only buffer 0 can be the GLB's BIN chunk)`);
      if (!container.bin)
        throw new ModelFileProblem(`${what} is the GLB's BIN chunk, but the file has none: its data is missing`);
      if (container.bin.byteLength < declared) {
        throw truncated(
          `${what} declares ${count(declared)} bytes, but the GLB's BIN chunk has ${count(container.bin.byteLength)}`,
        );
      }
      return declared;
    }
    if (typeof b.uri !== 'string') throw new ModelFileProblem(`${what} has a uri that is not text`);
    const refused = resources.refused(b.uri);
    if (refused) throw new RefusedResourceProblem(`its buffer ${quoteResource(b.uri)} ${refused}`);
    bufferUris.set(i, b.uri);
    const actual = b.uri.startsWith('data:') ? dataUriByteLength(b.uri) : resources.sizeOf(b.uri);
    if (actual !== null && actual < declared) {
      throw new ModelFileProblem(
        `its buffer ${quoteResource(b.uri.startsWith('data:') ? `${b.uri.slice(0, 40)}…` : b.uri)} declares ${count(declared)} bytes, but holds ${count(actual)}: it is truncated`,
      );
    }
    return declared;
  });

  let allocated = 0;
  const viewLengths = views.map((v, i) => {
    const what = `buffer view ${i}`;
    const buffer = ref(what, v.buffer, 'buffer', buffers)!;
    const offset = size(what, 'byteOffset', v.byteOffset, 0);
    const length = size(what, 'byteLength', v.byteLength);
    if (offset + length > bufferLengths[buffer]) {
      throw new ModelFileProblem(
        `${what} (bytes ${count(offset)} to ${count(offset + length)}) reaches beyond buffer ${buffer}, which has ${count(bufferLengths[buffer])} bytes`,
      );
    }
    const meshopt = (v.extensions as Json | undefined)?.EXT_meshopt_compression as Json | undefined;
    if (meshopt) {
      const source = ref(`${what} (meshopt)`, meshopt.buffer, 'buffer', buffers)!;
      const end = size(what, 'byteOffset', meshopt.byteOffset, 0) + size(what, 'byteLength', meshopt.byteLength);
      if (end > bufferLengths[source]) {
        throw new ModelFileProblem(
          `${what}'s compressed data reaches beyond buffer ${source}, which has ${count(bufferLengths[source])} bytes`,
        );
      }
      allocated += size(what, 'count', meshopt.count) * size(what, 'byteStride', meshopt.byteStride);
    }
    return length;
  });

  // Accessors referenced only by Draco primitives are decoded by Draco, never read from a view.
  const dracoOnly = new Set<number>();
  const readAccessors = new Set<number>();
  let primitiveCount = 0;
  const meshTriangles = meshes.map((mesh, m) => {
    const primitives = mesh.primitives;
    if (!Array.isArray(primitives)) throw new ModelFileProblem(`mesh ${m} has no list of primitives`);
    primitiveCount += primitives.length;
    if (primitiveCount > MAX_GLTF_PRIMITIVES) {
      throw new ModelFileProblem(
        `it has more than ${count(MAX_GLTF_PRIMITIVES)} mesh primitives, the most that are read`,
      );
    }
    let triangles = 0;
    for (const [p, primitive] of (primitives as Json[]).entries()) {
      const what = `mesh ${m} primitive ${p}`;
      const attributes = primitive?.attributes as Record<string, unknown> | undefined;
      if (!attributes || typeof attributes !== 'object') throw new ModelFileProblem(`${what} has no attributes`);
      const draco = (primitive.extensions as Json | undefined)?.KHR_draco_mesh_compression as Json | undefined;
      if (draco) ref(`${what} (Draco)`, draco.bufferView, 'buffer view', views);
      const dracoAttributes = (draco?.attributes ?? {}) as Record<string, unknown>;
      const use = (name: string, value: unknown) => {
        const a = ref(`${what}'s ${name}`, value, 'accessor', accessors)!;
        if (draco && (name === 'indices' || name in dracoAttributes)) dracoOnly.add(a);
        else readAccessors.add(a);
        return a;
      };
      for (const [name, value] of Object.entries(attributes)) use(name, value);
      const indices = primitive.indices === undefined ? null : use('indices', primitive.indices);
      ref(what, primitive.material, 'material', materials, false);
      const mode = primitive.mode ?? 4;
      const position = attributes.POSITION === undefined ? null : (attributes.POSITION as number);
      const vertices = Number(accessors[indices ?? position ?? -1]?.count ?? 0);
      if (mode === 4) triangles += Math.floor(vertices / 3);
      else if (mode === 5 || mode === 6) triangles += Math.max(0, vertices - 2);
    }
    return triangles;
  });
  for (const a of readAccessors) dracoOnly.delete(a);

  for (const [i, a] of accessors.entries()) {
    const what = `accessor ${i}`;
    const n = size(what, 'count', a.count);
    if (n > MAX_ACCESSOR_COUNT) {
      throw new ModelFileProblem(
        `${what} declares ${count(n)} elements; at most ${count(MAX_ACCESSOR_COUNT)} are read`,
      );
    }
    const componentBytes = COMPONENT_BYTES[a.componentType as number];
    const components = TYPE_COMPONENTS[a.type as string];
    if (!componentBytes)
      throw new ModelFileProblem(`${what} has an invalid componentType (${String(a.componentType)})`);
    if (!components) throw new ModelFileProblem(`${what} has an invalid type (${String(a.type).slice(0, 20)})`);
    const elementBytes = matrixElementBytes(a.type as string, componentBytes) ?? components * componentBytes;
    if (dracoOnly.has(i)) continue;
    const sparse = a.sparse as Json | undefined;
    if (a.bufferView === undefined || sparse) allocated += n * elementBytes;
    if (a.bufferView !== undefined) {
      const v = ref(what, a.bufferView, 'buffer view', views)!;
      const offset = size(what, 'byteOffset', a.byteOffset, 0);
      const stride = size(`buffer view ${v}`, 'byteStride', views[v].byteStride, elementBytes);
      const need = n === 0 ? 0 : offset + stride * (n - 1) + elementBytes;
      if (need > viewLengths[v]) {
        throw new ModelFileProblem(
          `${what} needs ${count(need)} bytes of buffer view ${v}, which has ${count(viewLengths[v])}: its count or offset is wrong`,
        );
      }
    }
    if (sparse) {
      const sparseCount = size(`${what} (sparse)`, 'count', sparse.count);
      if (sparseCount > n)
        throw new ModelFileProblem(`${what} has ${count(sparseCount)} sparse values but only ${count(n)} elements`);
      for (const part of ['indices', 'values'] as const) {
        const def = sparse[part] as Json | undefined;
        const v = ref(`${what}'s sparse ${part}`, def?.bufferView, 'buffer view', views)!;
        const bytes = part === 'values' ? elementBytes : (COMPONENT_BYTES[def?.componentType as number] ?? 4);
        const need = size(what, 'byteOffset', def?.byteOffset, 0) + sparseCount * bytes;
        if (need > viewLengths[v]) {
          throw new ModelFileProblem(
            `${what}'s sparse ${part} need ${count(need)} bytes of buffer view ${v}, which has ${count(viewLengths[v])}`,
          );
        }
      }
    }
  }
  if (allocated > MAX_ALLOCATED_BYTES) {
    throw new ModelFileProblem(
      `its accessors and compressed data would take ${count(allocated)} bytes beyond the file's own, more than the ${count(MAX_ALLOCATED_BYTES)} allowed`,
    );
  }

  for (const [i, skin] of skins.entries()) {
    if (!Array.isArray(skin.joints)) throw new ModelFileProblem(`skin ${i} has no list of joints`);
    for (const j of skin.joints) ref(`skin ${i}`, j, 'node', nodes);
    ref(`skin ${i}`, skin.inverseBindMatrices, 'accessor', accessors, false);
  }
  for (const [i, animation] of animations.entries()) {
    for (const sampler of (animation.samplers ?? []) as Json[]) {
      ref(`animation ${i}`, sampler?.input, 'accessor', accessors);
      ref(`animation ${i}`, sampler?.output, 'accessor', accessors);
    }
    for (const channel of (animation.channels ?? []) as Json[]) {
      ref(`animation ${i}`, channel?.sampler, 'sampler', (animation.samplers ?? []) as unknown[]);
      ref(`animation ${i}`, (channel?.target as Json | undefined)?.node, 'node', nodes, false);
    }
  }

  for (const [i, node] of nodes.entries()) {
    const what = `node ${i}`;
    ref(what, node.mesh, 'mesh', meshes, false);
    ref(what, node.skin, 'skin', skins, false);
    ref(what, node.camera, 'camera', cameras, false);
    if (node.children !== undefined && !Array.isArray(node.children))
      throw new ModelFileProblem(`${what} has children that are not a list`);
    for (const child of (node.children ?? []) as unknown[]) ref(what, child, 'child node', nodes);
  }
  rejectCycles(nodes);

  if (scenes.length === 0) throw new ModelFileProblem('it holds no scene: the file has nothing to show');
  ref('the file', json.scene, 'scene', scenes, false);
  // Triangles as GLTFLoader will build them: every scene's nodes, each once (it caches nodes).
  const seen = new Uint8Array(nodes.length);
  const stack: number[] = [];
  for (const [s, scene] of scenes.entries()) {
    if (scene.nodes !== undefined && !Array.isArray(scene.nodes))
      throw new ModelFileProblem(`scene ${s} has nodes that are not a list`);
    for (const n of (scene.nodes ?? []) as unknown[]) stack.push(ref(`scene ${s}`, n, 'node', nodes)!);
  }
  let triangleCount = 0;
  while (stack.length > 0) {
    const n = stack.pop()!;
    if (seen[n]) continue;
    seen[n] = 1;
    const node = nodes[n];
    if (node.mesh !== undefined) triangleCount += meshTriangles[node.mesh as number];
    for (const child of (node.children ?? []) as number[]) stack.push(child);
  }
  if (triangleCount > MAX_TRIANGLES) {
    throw new ModelFileProblem(
      `it declares ${count(triangleCount)} triangles; at most ${count(MAX_TRIANGLES)} can be loaded (decimate it first)`,
    );
  }

  for (const [i, sampler] of textures.entries()) ref(`texture ${i}`, sampler.sampler, 'sampler', samplers, false);
  for (const [i, texture] of textures.entries()) {
    ref(`texture ${i}`, texture.source, 'image', images, false);
    for (const [name, ext] of Object.entries((texture.extensions ?? {}) as Record<string, Json | undefined>)) {
      if (ext && typeof ext === 'object' && 'source' in ext) ref(`texture ${i} (${name})`, ext.source, 'image', images);
    }
  }
  for (const [i, material] of materials.entries()) checkTextureRefs(`material ${i}`, material, textures.length);

  const refusedImages = new Map<number, string>();
  const imageBytes = new Map<number, ImageBytes>();
  for (const [i, image] of images.entries()) {
    if (image.bufferView !== undefined) {
      const v = ref(`image ${i}`, image.bufferView, 'buffer view', views)!;
      const view = views[v];
      imageBytes.set(i, {
        kind: 'buffer',
        buffer: view.buffer as number,
        byteOffset: (view.byteOffset as number | undefined) ?? 0,
        byteLength: view.byteLength as number,
      });
    } else if (typeof image.uri === 'string') {
      const refused = resources.refused(image.uri);
      if (refused) refusedImages.set(i, `the texture ${quoteResource(image.uri)} ${refused}`);
      else imageBytes.set(i, { kind: 'uri', uri: image.uri });
    } else {
      refusedImages.set(i, `image ${i} has neither a uri nor a buffer view`);
    }
  }
  return { refusedImages, imageBytes, bufferUris, triangleCount };
}

/** Column-padded matrix sizes (glTF aligns each column of a matrix to 4 bytes). */
function matrixElementBytes(type: string, componentBytes: number): number | null {
  if (type === 'MAT2' && componentBytes === 1) return 8;
  if (type === 'MAT3' && componentBytes === 1) return 12;
  if (type === 'MAT3' && componentBytes === 2) return 24;
  return null;
}

/** Every `…Texture: { index }` of a material (its pbr block and extensions too) must name a texture. */
function checkTextureRefs(what: string, object: Json, textureCount: number, depth = 0): void {
  if (depth > 8) return;
  for (const [key, value] of Object.entries(object)) {
    if (!value || typeof value !== 'object' || Array.isArray(value)) continue;
    const index = (value as Json).index;
    if (key.endsWith('Texture') && index !== undefined) {
      if (!Number.isInteger(index) || (index as number) < 0 || (index as number) >= textureCount) {
        throw new ModelFileProblem(
          `${what}'s ${key} refers to texture ${String(index)}, but the file has ${textureCount === 0 ? 'none' : `only ${count(textureCount)}`}`,
        );
      }
    } else {
      checkTextureRefs(what, value as Json, textureCount, depth + 1);
    }
  }
}

/** The node hierarchy must be a forest: a node that is its own ancestor would make the loader wait on itself. */
function rejectCycles(nodes: Json[]): void {
  // 0 unvisited, 1 on the current path, 2 done. Iterative, so deep hierarchies cannot overflow the stack.
  const state = new Uint8Array(nodes.length);
  const parent = new Int32Array(nodes.length).fill(-1);
  for (let root = 0; root < nodes.length; root++) {
    if (state[root]) continue;
    const stack: [number, number][] = [[root, 0]];
    state[root] = 1;
    while (stack.length > 0) {
      const top = stack[stack.length - 1];
      const children = (nodes[top[0]].children ?? []) as number[];
      if (top[1] >= children.length) {
        state[top[0]] = 2;
        stack.pop();
        continue;
      }
      const child = children[top[1]++];
      if (state[child] === 1) {
        const path = [child];
        for (let n = top[0]; n !== child && n !== -1; n = parent[n]) path.push(n);
        path.push(child);
        const cycle = path.reverse().join(' → ');
        throw new ModelFileProblem(
          child === top[0]
            ? `node ${child} is its own child: the node hierarchy must be a tree`
            : `node ${child} is its own ancestor (${cycle}): the node hierarchy must be a tree`,
        );
      }
      if (state[child] === 0) {
        state[child] = 1;
        parent[child] = top[0];
        stack.push([child, 0]);
      }
    }
  }
}

/** The decoded size of a base64 `data:` URI, or null for a percent-encoded one (not worth decoding to count). */
export function dataUriByteLength(uri: string): number | null {
  const comma = uri.indexOf(',');
  if (comma < 0 || !/;base64$/i.test(uri.slice(0, comma))) return null;
  let n = uri.length - comma - 1;
  while (n > 0 && uri[comma + n] === '=') n--;
  return Math.floor((n * 3) / 4);
}

/** Bytes `from` to `from + length` of a base64 `data:` URI, decoding only those (null when not base64). */
export function dataUriBytes(uri: string, from = 0, length = Number.POSITIVE_INFINITY): Uint8Array | null {
  const comma = uri.indexOf(',');
  if (comma < 0 || !/;base64$/i.test(uri.slice(0, comma))) return null;
  const start = comma + 1 + 4 * Math.floor(from / 3);
  const total = dataUriByteLength(uri) ?? 0;
  const end = Math.min(uri.length, comma + 1 + 4 * Math.ceil(Math.min(total, from + length) / 3));
  let text: string;
  try {
    text = atob(uri.slice(start, end));
  } catch {
    return new Uint8Array(0);
  }
  const skip = from % 3;
  const out = new Uint8Array(Math.max(0, Math.min(text.length - skip, length)));
  for (let i = 0; i < out.length; i++) out[i] = text.charCodeAt(i + skip);
  return out;
}

/** Why an image whose first bytes are `head` is not loaded (not an image, too big), or null. */
export function imageHeadProblem(head: Uint8Array): string | null {
  const header = readImageHeader(head);
  if (!header) return 'is not an image: its bytes are none of PNG, JPEG, WebP, KTX2, GIF, BMP or AVIF';
  const { kind, width, height } = header;
  if (width === null || height === null) {
    return kind === 'jpeg' ? null : `is a ${kind.toUpperCase()} image whose header is cut off: it cannot be decoded`;
  }
  if (width === 0 || height === 0)
    return `is a ${kind.toUpperCase()} image of ${width} × ${height} pixels: it is empty`;
  if (width > MAX_IMAGE_EDGE || height > MAX_IMAGE_EDGE || width * height > MAX_IMAGE_PIXELS) {
    return `declares ${count(width)} × ${count(height)} pixels, more than a texture may have (at most ${count(MAX_IMAGE_EDGE)} on a side and ${count(MAX_IMAGE_PIXELS / 1024 / 1024)} Mpixels)`;
  }
  return null;
}
