import { readFile } from 'node:fs/promises';
import { dirname, resolve } from 'node:path';
import { decode as decodeJpeg } from 'jpeg-js';
import { PNG } from 'pngjs';
import { DataTexture, type Material, Matrix3, type Mesh, type Texture } from 'three';
import type { GLTFLoaderPlugin, GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { detectModelFormat } from '../core/model/modelFormat';
import type { UvImage } from '../core/surface/UvImage';
import { formatBytes, type LoadedModel, type ModelSource } from '../scene/loading/loadModel';
import { CliError, errorText } from './errors';
import { companionPath, fsProblem } from './files';
import { dropTextureRefs } from './nodeServices';

/**
 * The base-colour image of each mesh of a model loaded in Node, as plain RGBA8 pixels in the mesh's UV layout
 * ({@link UvImage}), for the feature-following vectorizer. Decoded with pngjs and jpeg-js (Node has no image
 * decoder); PNG and JPEG only.
 *
 * - glTF/GLB: {@link NodeTextures.gltfPlugin} takes the place of the CLI's SkipTexturesPlugin. It keeps each
 *   material's base-colour texture only (normal, occlusion… maps are never read), decodes its image (from a
 *   bufferView, a data: URI or a file beside the model) and hands GLTFLoader a DataTexture, so GLTFLoader itself
 *   ties textures to materials and materials to meshes, as in the app. Rows stay as stored: glTF puts v = 0 at
 *   the image's first row (three's flipY = false).
 * - OBJ: the MTL libraries are read from the model's folder, given to the loader without their texture lines
 *   (for the material names and colours) and their `map_Kd` images decoded per mesh material. Rows are
 *   reversed: OBJ's v = 0 is the image's bottom row (three's TextureLoader, flipY = true).
 * - The generated rock: its DataTexture as it is (rows from v = 0).
 *
 * What cannot be read is not fatal: the mesh gets null and an {@link ImageProblem} says why (KTX2, WebP,
 * a UV transform, a missing or corrupt file, a size limit), so that a caller can fall back or fail. A reference
 * that would read outside the model's folder is fatal (CliError, see `companionPath`).
 */

/** Largest texture edge decoded, in texels. */
export const MAX_TEXTURE_EDGE = 16384;
/** Default budget of decoded texture memory for one model (RGBA8 bytes, all its images together). */
export const DEFAULT_TEXTURE_BUDGET_BYTES = 1024 ** 3;

/** Why some meshes have no image although their material names a texture. */
export interface ImageProblem {
  /** Indices into `model.meshes` of the meshes left without an image by it. */
  meshes: number[];
  /** The texture as the file names it (image name or URI, the MTL's file name), or "" when none is named. */
  texture: string;
  /** The material, or "" when the problem is not about one. */
  material: string;
  /** One line naming the model, the texture, the material and the problem, e.g. `rock.glb: texture "albedo.ktx2"
   * of material "Rock" is KTX2 (KHR_texture_basisu): not supported (only PNG and JPEG textures are read)`. */
  message: string;
}

export interface MeshImages {
  /** One entry per `model.meshes[i]`: its base-colour image, or null (no texture, or a problem). */
  images: (UvImage | null)[];
  problems: ImageProblem[];
}

export interface NodeTextureOptions {
  /** Decoded bytes allowed for all textures of the model together. @default DEFAULT_TEXTURE_BUDGET_BYTES */
  budgetBytes?: number;
}

type BytesSource = Extract<ModelSource, { kind: 'bytes' }>;
interface Decoded {
  width: number;
  height: number;
  /** RGBA8, top row first, as stored in the file. */
  data: Uint8Array;
}
type Outcome<T> = { value: T } | { problem: string };

/**
 * Reads the textures of one model file. Use: `prepare` the source (OBJ: material libraries), load it with
 * `createNodeServices({ gltfTextures: textures.gltfPlugin })`, then `imagesOf` the loaded model. If the load
 * fails, `fatal` holds the refusal GLTFLoader's error wraps.
 */
export class NodeTextures {
  /** A companion reference that was refused (outside the model's folder): throw it instead of the load error. */
  fatal: CliError | null = null;
  private readonly budget: number;
  private used = 0;
  /** Decoding runs one image at a time, in request order, so the budget is spent the same way every run. */
  private queue: Promise<unknown> = Promise.resolve();
  private readonly decoded = new Map<string, Promise<Outcome<Decoded>>>();
  private gltf: GltfBaseColourPlugin | null = null;
  private obj: ObjMaterials | null = null;

  constructor(
    /** The model file as given on the command line: messages start with it, companions are read beside it. */
    readonly modelPath: string,
    options: NodeTextureOptions = {},
  ) {
    this.budget = options.budgetBytes ?? DEFAULT_TEXTURE_BUDGET_BYTES;
  }

  /** For an OBJ: reads its material libraries and adds them, without texture lines, to the source's companions. */
  async prepare(source: BytesSource): Promise<void> {
    const head = new Uint8Array(source.bytes, 0, Math.min(512, source.bytes.byteLength));
    if (detectModelFormat(source.name, head) !== 'obj') return;
    this.obj = await readObjMaterials(this.modelPath, source.bytes);
    source.companions ??= new Map();
    for (const library of this.obj.libraries) source.companions.set(library.reference, new Blob([library.stripped]));
  }

  /** The GLTFLoader plugin (register it instead of SkipTexturesPlugin). One per load. */
  readonly gltfPlugin = (parser: GLTFParser): GLTFLoaderPlugin => {
    this.gltf = new GltfBaseColourPlugin(parser, this);
    return this.gltf;
  };

  /** Each mesh's image, after the load. */
  async imagesOf(model: LoadedModel): Promise<MeshImages> {
    const problems = new ProblemList(this.modelPath);
    let images: (UvImage | null)[];
    if (model.format === 'obj') images = await this.objImages(model, problems);
    else if (model.format === 'ply') images = model.meshes.map(() => null);
    else images = model.meshes.map((mesh, i) => this.mapImage(model, mesh, i, problems));
    return { images, problems: problems.list() };
  }

  /** glTF and the generated rock: the material's `map`, as the loader (and this file's plugin) built it. */
  private mapImage(model: LoadedModel, mesh: Mesh, meshIndex: number, problems: ProblemList): UvImage | null {
    const material = mesh.material as Material & { map?: Texture | null };
    const gltf = model.format === 'generated' ? null : this.gltf;
    const materialIndex = gltf?.parser.associations.get(material)?.materials;
    const textureIndex = materialIndex === undefined ? undefined : gltf?.baseColourOf.get(materialIndex);
    const texture = gltf && textureIndex !== undefined ? gltf.textureLabel(textureIndex) : (material.map?.name ?? '');
    const materialName = gltf && materialIndex !== undefined ? gltf.materialLabel(materialIndex) : material.name;
    const fail = (problem: string) => {
      problems.add(meshIndex, texture, materialName, problem);
      return null;
    };
    const map = material.map;
    if (!map) {
      const problem = textureIndex === undefined ? undefined : gltf?.problems.get(textureIndex);
      return problem ? fail(problem) : null;
    }
    if (!mesh.geometry.getAttribute('uv'))
      return fail(`is on mesh "${meshName(mesh, meshIndex)}", which has no texture coordinates`);
    const image = uvImageOfMap(
      map,
      model.format === 'generated' ? `${model.sourceLabel} texture` : `${this.modelPath}: ${texture}`,
    );
    return 'problem' in image ? fail(image.problem) : image.value;
  }

  private async objImages(model: LoadedModel, problems: ProblemList): Promise<(UvImage | null)[]> {
    const obj = this.obj;
    const images: (UvImage | null)[] = [];
    const flipped = new Map<string, Promise<Outcome<UvImage>>>();
    for (let i = 0; i < model.meshes.length; i++) {
      const mesh = model.meshes[i];
      const names = (Array.isArray(mesh.material) ? mesh.material : [mesh.material]).map((m) => m.name);
      const maps = names.map((name) => obj?.maps.get(name) ?? null);
      const textured = maps.filter((m) => m !== null);
      if (textured.length === 0) {
        for (const p of obj?.problems ?? [])
          problems.add(i, p.library, '', p.problem, `material library "${p.library}"`);
        images.push(null);
        continue;
      }
      const first = textured[0];
      if (textured.length < maps.length || textured.some((m) => m.path !== first.path)) {
        const files = [...new Set(textured.map((m) => `"${m.reference}"`))].join(', ');
        problems.add(
          i,
          first.reference,
          first.material,
          `is one of the textures of mesh "${meshName(mesh, i)}" (its ${names.length} materials use ${files}${textured.length < maps.length ? ' and no texture' : ''}): only one texture per mesh is read`,
        );
        images.push(null);
        continue;
      }
      const transformed = textured.find((m) => m.transform);
      if (transformed) {
        problems.add(
          i,
          first.reference,
          transformed.material,
          `has a UV transform (${transformed.transform}): not supported`,
        );
        images.push(null);
        continue;
      }
      if (!mesh.geometry.getAttribute('uv')) {
        problems.add(
          i,
          first.reference,
          first.material,
          `is on mesh "${meshName(mesh, i)}", which has no texture coordinates`,
        );
        images.push(null);
        continue;
      }
      let image = flipped.get(first.path);
      if (!image) {
        const name = `${this.modelPath}: ${first.reference}`;
        image = this.decode(`file:${first.path}`, () => readCompanionFile(first.path)).then((d) =>
          'problem' in d ? d : { value: bottomUpToUvImage(d.value, name) },
        );
        flipped.set(first.path, image);
      }
      const outcome = await image;
      if ('problem' in outcome) problems.add(i, first.reference, first.material, outcome.problem);
      images.push('problem' in outcome ? null : outcome.value);
    }
    return images;
  }

  /** Reads and decodes an image once per key, within the size limits and the budget. */
  decode(key: string, read: () => Promise<Outcome<Uint8Array>>): Promise<Outcome<Decoded>> {
    let pending = this.decoded.get(key);
    if (!pending) {
      pending = this.queue.then(async (): Promise<Outcome<Decoded>> => {
        let bytes: Outcome<Uint8Array>;
        try {
          bytes = await read();
        } catch (error) {
          return { problem: `could not be read (${errorText(error)})` };
        }
        return 'problem' in bytes ? bytes : this.decodeWithinBudget(bytes.value);
      });
      this.queue = pending.catch(() => {});
      this.decoded.set(key, pending);
    }
    return pending;
  }

  private decodeWithinBudget(bytes: Uint8Array): Outcome<Decoded> {
    const kind = sniffImage(bytes);
    if (kind !== 'png' && kind !== 'jpeg') {
      return {
        problem: `is ${kind === null ? 'not a PNG or JPEG image' : `${kind}: not supported`} (only PNG and JPEG textures are read)`,
      };
    }
    const size = kind === 'png' ? pngSize(bytes) : jpegSize(bytes);
    if (!size) return { problem: `could not be decoded as ${kind.toUpperCase()} (no image size in its header)` };
    const { width, height } = size;
    if (width > MAX_TEXTURE_EDGE || height > MAX_TEXTURE_EDGE) {
      return {
        problem: `is ${width} × ${height} texels, more than the ${MAX_TEXTURE_EDGE} × ${MAX_TEXTURE_EDGE} that are read`,
      };
    }
    const need = width * height * 4;
    if (this.used + need > this.budget) {
      return {
        problem: `would take ${formatBytes(need)} decoded (${width} × ${height}), beyond the ${formatBytes(this.budget)} allowed for the model's textures (${formatBytes(this.used)} already used)`,
      };
    }
    let decoded: Decoded;
    try {
      decoded = kind === 'png' ? decodePngBytes(bytes) : decodeJpegBytes(bytes);
    } catch (error) {
      return { problem: `could not be decoded as ${kind.toUpperCase()} (${errorText(error)})` };
    }
    if (decoded.width !== width || decoded.height !== height || decoded.data.length !== need) {
      return {
        problem: `could not be decoded as ${kind.toUpperCase()} (its header and its pixels disagree on its size)`,
      };
    }
    this.used += need;
    return { value: decoded };
  }
}

/** Collects problems, one per (texture, material, problem), with the meshes each leaves without an image. */
class ProblemList {
  private readonly byKey = new Map<string, ImageProblem>();

  constructor(private readonly modelPath: string) {}

  /** `subject` says what `problem` is about; by default the texture (of the material). */
  add(mesh: number, texture: string, material: string, problem: string, subject?: string): void {
    const key = JSON.stringify([texture, material, problem]);
    let entry = this.byKey.get(key);
    if (!entry) {
      const what =
        subject ??
        (texture ? `texture "${texture}"${material ? ` of material "${material}"` : ''}` : `material "${material}"`);
      entry = { meshes: [], texture, material, message: `${this.modelPath}: ${what} ${problem}` };
      this.byKey.set(key, entry);
    }
    if (!entry.meshes.includes(mesh)) entry.meshes.push(mesh);
  }

  list(): ImageProblem[] {
    return [...this.byKey.values()];
  }
}

// ————— glTF —————

/** Texture extensions whose images Node cannot decode here, with how to name them. */
const UNSUPPORTED_TEXTURE_EXTENSIONS: readonly [string, string][] = [
  ['KHR_texture_basisu', 'KTX2 (KHR_texture_basisu)'],
  ['EXT_texture_webp', 'WebP (EXT_texture_webp)'],
  ['EXT_texture_avif', 'AVIF (EXT_texture_avif)'],
];

interface GltfImageDef {
  uri?: string;
  bufferView?: number;
  mimeType?: string;
  name?: string;
}
interface GltfTextureDef {
  source?: number;
  name?: string;
  extensions?: Record<string, { source?: number } | undefined>;
}
interface GltfJson {
  materials?: Record<string, unknown>[];
  textures?: GltfTextureDef[];
  images?: GltfImageDef[];
}

/**
 * Keeps only each material's base-colour texture and decodes its image itself. beforeRoot runs before
 * GLTFLoader reads anything: unreadable textures (KTX2, WebP, AVIF without a PNG/JPEG fallback) are taken off
 * their materials there, with their problem, and file URIs are checked (a refusal fails the load at once).
 */
class GltfBaseColourPlugin implements GLTFLoaderPlugin {
  readonly name = 'D2V_base_colour_textures';
  /** Material index → the texture index its base colour named in the file. */
  readonly baseColourOf = new Map<number, number>();
  /** Texture index → why it gave no texture. */
  readonly problems = new Map<number, string>();
  /** Texture index → the image to decode for it, and the file of that image when it has one. */
  private readonly sources = new Map<number, { image: number; path: string | null }>();
  /** Texture index → its image in the file, whichever extension names it (they are deleted in beforeRoot). */
  private readonly imageOf = new Map<number, number>();
  private json!: GltfJson;

  constructor(
    readonly parser: GLTFParser,
    private readonly textures: NodeTextures,
  ) {}

  async beforeRoot(): Promise<void> {
    this.json = this.parser.json as GltfJson;
    const json = this.json;
    for (const [t, def] of (json.textures ?? []).entries()) {
      const image =
        def.source ??
        UNSUPPORTED_TEXTURE_EXTENSIONS.map(([k]) => def.extensions?.[k]?.source).find((s) => s !== undefined);
      if (typeof image === 'number') this.imageOf.set(t, image);
    }
    try {
      for (const [m, material] of (json.materials ?? []).entries()) {
        const pbr = material.pbrMetallicRoughness as { baseColorTexture?: { index?: unknown } } | undefined;
        const ref = pbr?.baseColorTexture;
        if (pbr) delete pbr.baseColorTexture;
        dropTextureRefs(material);
        if (!pbr || !ref || typeof ref.index !== 'number') continue;
        const t = ref.index;
        this.baseColourOf.set(m, t);
        if (!this.sources.has(t) && !this.problems.has(t)) await this.chooseSource(t, m);
        if (this.sources.has(t)) pbr.baseColorTexture = ref;
      }
    } catch (error) {
      if (error instanceof CliError) this.textures.fatal = error;
      throw error;
    }
    // GLTFLoader's own KTX2/WebP/AVIF plugins run before this one and must not see these textures.
    for (const texture of json.textures ?? []) {
      for (const [key] of UNSUPPORTED_TEXTURE_EXTENSIONS) delete texture.extensions?.[key];
    }
  }

  loadTexture(textureIndex: number): Promise<Texture> | null {
    const source = this.sources.get(textureIndex);
    if (!source) return null;
    const image = this.json.images![source.image];
    const read = (): Promise<Outcome<Uint8Array>> => {
      if (image.bufferView !== undefined) {
        return this.parser
          .getDependency('bufferView', image.bufferView)
          .then((buffer: ArrayBuffer) => ({ value: new Uint8Array(buffer) }));
      }
      if (source.path) return readCompanionFile(source.path);
      return Promise.resolve(dataUriBytes(image.uri ?? ''));
    };
    return this.textures.decode(`image:${source.image}`, read).then((decoded) => {
      if ('problem' in decoded) {
        this.problems.set(textureIndex, decoded.problem);
        return null;
      }
      const { width, height, data } = decoded.value;
      const texture = new DataTexture(data, width, height);
      // As GLTFLoader's own textures: rows as stored (v = 0 first), named as the file names them.
      texture.flipY = false;
      texture.name =
        this.json.textures![textureIndex].name ||
        image.name ||
        (image.uri?.startsWith('data:') ? '' : (image.uri ?? ''));
      texture.needsUpdate = true;
      this.parser.associations.set(texture, { textures: textureIndex });
      return texture;
    }) as Promise<Texture>;
  }

  /** How the file names texture `t`: its image's name or URI, else the texture's name, else its index. */
  textureLabel(t: number): string {
    const def = this.json.textures?.[t];
    const imageIndex = this.imageOf.get(t);
    const image = imageIndex === undefined ? undefined : this.json.images?.[imageIndex];
    if (image?.name) return image.name;
    if (image?.uri && !image.uri.startsWith('data:')) return image.uri;
    if (def?.name) return def.name;
    if (image) return `image ${imageIndex} (${image.bufferView !== undefined ? 'embedded' : 'data URI'})`;
    return `texture ${t}`;
  }

  materialLabel(m: number): string {
    const name = this.json.materials?.[m]?.name;
    return typeof name === 'string' && name ? name : `material ${m}`;
  }

  /** The PNG or JPEG image of texture `t` (checking its file URI), or its problem. */
  private async chooseSource(t: number, m: number): Promise<void> {
    const def = this.json.textures?.[t];
    const refuse = (problem: string) => this.problems.set(t, problem);
    if (!def) return void refuse(`is missing (the file has no texture ${t})`);
    if (def.source !== undefined) {
      const image = this.json.images?.[def.source];
      if (!image) return void refuse(`is missing its image (the file has no image ${def.source})`);
      const unsupported = unsupportedImageKind(image);
      if (unsupported) return void refuse(`is ${unsupported}: not supported (only PNG and JPEG textures are read)`);
      let path: string | null = null;
      if (image.bufferView === undefined) {
        if (typeof image.uri !== 'string') return void refuse('has neither a URI nor a bufferView');
        if (!image.uri.startsWith('data:')) {
          path = await companionPath(
            this.textures.modelPath,
            image.uri,
            `the texture of material "${this.materialLabel(m)}"`,
            { uriEncoded: true },
          );
        }
      }
      this.sources.set(t, { image: def.source, path });
      return;
    }
    const extension = UNSUPPORTED_TEXTURE_EXTENSIONS.find(([key]) => def.extensions?.[key]);
    refuse(extension ? `is ${extension[1]}: not supported (only PNG and JPEG textures are read)` : 'has no image');
  }
}

/** "KTX2 (image/ktx2)" and the like when a glTF image declares a format other than PNG and JPEG. */
function unsupportedImageKind(image: GltfImageDef): string | null {
  const mime = image.mimeType?.toLowerCase();
  const named: Record<string, string> = { 'image/ktx2': 'KTX2', 'image/webp': 'WebP', 'image/avif': 'AVIF' };
  if (mime && named[mime]) return `${named[mime]} (${mime})`;
  const extension = /\.(ktx2|webp|avif|basis|dds)$/i.exec((image.uri ?? '').split(/[?#]/)[0])?.[1]?.toLowerCase();
  return extension && !image.uri?.startsWith('data:')
    ? `${extension.toUpperCase().replace('WEBP', 'WebP')} (.${extension})`
    : null;
}

/** The bytes of a data: URI (base64 or percent-encoded). */
function dataUriBytes(uri: string): Outcome<Uint8Array> {
  const match = /^data:([^,]*?)(;base64)?,(.*)$/s.exec(uri);
  if (!match) return { problem: 'has a malformed data: URI' };
  try {
    const bytes = match[2] ? Buffer.from(match[3], 'base64') : percentDecoded(match[3]);
    return { value: new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength) };
  } catch (error) {
    return { problem: `has a malformed data: URI (${errorText(error)})` };
  }
}

// ————— OBJ —————

interface ObjTextureMap {
  material: string;
  /** The file as the MTL names it. */
  reference: string;
  path: string;
  /** The `-s`/`-o` options when they are not identity, e.g. "-s 2 2 1". */
  transform: string | null;
}

interface ObjMaterials {
  libraries: { reference: string; stripped: string }[];
  /** Material name → its map_Kd (the last library defining the name wins, as in MTLLoader). */
  maps: Map<string, ObjTextureMap>;
  /** Libraries that could not be read (then every mesh may lack its texture). */
  problems: { library: string; problem: string }[];
}

/** Keys of MTL lines that make MTLLoader load a texture (which Node cannot): the loader gets the MTL without them. */
const MTL_TEXTURE_KEY = /^(map_[a-z]+|bump|norm|disp|decal|refl)$/;

async function readObjMaterials(modelPath: string, bytes: ArrayBuffer): Promise<ObjMaterials> {
  const out: ObjMaterials = { libraries: [], maps: new Map(), problems: [] };
  for (const reference of objMaterialLibraries(bytes)) {
    const path = await companionPath(modelPath, reference, 'its material library', { uriEncoded: false });
    let text: string;
    try {
      text = await readFile(path, 'utf8');
    } catch (error) {
      out.problems.push({ library: reference, problem: `could not be read (${path}: ${fsProblem(error, 'read')})` });
      continue;
    }
    const { materials, maps, stripped } = parseMtl(text);
    out.libraries.push({ reference, stripped });
    for (const material of materials) out.maps.delete(material);
    for (const [material, value] of maps) {
      const { file, transform } = textureOptions(value);
      const texturePath = await companionPath(modelPath, file, `the texture of material "${material}"`, {
        uriEncoded: false,
        from: dirname(path),
      });
      out.maps.set(material, { material, reference: file, path: texturePath, transform });
    }
  }
  return out;
}

/**
 * The `mtllib` names of an OBJ file, found as OBJLoader finds them (a line that starts, after blanks, with
 * "mtllib ", the rest trimmed) without decoding the whole file to text.
 */
export function objMaterialLibraries(bytes: ArrayBuffer): string[] {
  const buffer = Buffer.from(bytes);
  const found: string[] = [];
  for (let at = buffer.indexOf('mtllib '); at >= 0; at = buffer.indexOf('mtllib ', at + 7)) {
    let k = at - 1;
    while (k >= 0 && (buffer[k] === 0x20 || buffer[k] === 0x09 || buffer[k] === 0x0d)) k--;
    if (k >= 0 && buffer[k] !== 0x0a) continue;
    let end = buffer.indexOf(0x0a, at);
    if (end < 0) end = buffer.length;
    const name = buffer.toString('utf8', at + 7, end).trim();
    if (name && !found.includes(name)) found.push(name);
  }
  return found;
}

/**
 * The materials of an MTL file and the `map_Kd` value of each, read as MTLLoader reads it (key up to the first space,
 * case-insensitive; a repeated `newmtl` starts the material afresh; the last `map_Kd` wins), and the file
 * without its texture lines.
 */
export function parseMtl(text: string): { materials: Set<string>; maps: Map<string, string>; stripped: string } {
  const materials = new Set<string>();
  const maps = new Map<string, string>();
  const kept: string[] = [];
  let material: string | null = null;
  for (const line of text.split('\n')) {
    const trimmed = line.trim();
    const space = trimmed.indexOf(' ');
    const key = (space >= 0 ? trimmed.slice(0, space) : trimmed).toLowerCase();
    const value = space >= 0 ? trimmed.slice(space + 1).trim() : '';
    if (trimmed.startsWith('#') || !MTL_TEXTURE_KEY.test(key)) kept.push(line);
    if (trimmed === '' || trimmed.startsWith('#')) continue;
    if (key === 'newmtl') {
      material = value;
      materials.add(value);
      maps.delete(value);
    } else if (key === 'map_kd' && material !== null && value) maps.set(material, value);
  }
  return { materials, maps, stripped: kept.join('\n') };
}

/** MTL texture options and how many arguments each takes (`-o`, `-s`, `-t`: one to three numbers). */
const MTL_OPTION_ARGUMENTS: Record<string, number> = {
  '-blendu': 1,
  '-blendv': 1,
  '-boost': 1,
  '-cc': 1,
  '-clamp': 1,
  '-imfchan': 1,
  '-texres': 1,
  '-bm': 1,
  '-type': 1,
  '-mm': 2,
  '-o': 3,
  '-s': 3,
  '-t': 3,
};

/**
 * A `map_Kd` value's file name (what follows its options; it may hold spaces) and, when `-o` or `-s` move the
 * texture (MTLLoader applies them as offset and repeat), those options as written.
 */
export function textureOptions(value: string): { file: string; transform: string | null } {
  const items = value.split(/\s+/);
  const moved: string[] = [];
  let i = 0;
  // The last item is always the file (or part of it), never an option's argument.
  while (i < items.length - 1 && Object.hasOwn(MTL_OPTION_ARGUMENTS, items[i].toLowerCase())) {
    const option = items[i].toLowerCase();
    const upToThreeNumbers = option === '-o' || option === '-s' || option === '-t';
    let n = 0;
    while (
      n < MTL_OPTION_ARGUMENTS[option] &&
      i + 1 + n < items.length - 1 &&
      (!upToThreeNumbers || Number.isFinite(Number(items[i + 1 + n])))
    )
      n++;
    const identity = option === '-s' ? 1 : 0;
    const uv = items.slice(i + 1, i + 1 + Math.min(n, 2)).map(Number);
    if ((option === '-o' || option === '-s') && uv.some((a) => a !== identity)) {
      moved.push(items.slice(i, i + 1 + n).join(' '));
    }
    i += 1 + n;
  }
  return { file: items.slice(i).join(' '), transform: moved.length > 0 ? moved.join(' ') : null };
}

/** The bytes of a percent-encoded data: URI payload (each %XX one byte, other characters as Latin-1). */
function percentDecoded(text: string): Buffer {
  const out = Buffer.alloc(text.length);
  let n = 0;
  for (let i = 0; i < text.length; i++) {
    if (text[i] === '%' && /^[0-9a-f]{2}$/i.test(text.slice(i + 1, i + 3))) {
      out[n++] = Number.parseInt(text.slice(i + 1, i + 3), 16);
      i += 2;
    } else out[n++] = text.charCodeAt(i) & 0xff;
  }
  return out.subarray(0, n);
}

// ————— pixels —————

/** A texture the loader built, in the UV layout (rows from v = 0), or why it cannot be. */
function uvImageOfMap(texture: Texture, name: string): Outcome<UvImage> {
  const image = texture.image as { data?: unknown; width?: number; height?: number } | null;
  const data = image?.data;
  const width = image?.width ?? 0;
  const height = image?.height ?? 0;
  if (
    !(data instanceof Uint8Array || data instanceof Uint8ClampedArray) ||
    data.length !== width * height * 4 ||
    width === 0
  ) {
    return { problem: 'is not an RGBA8 image the CLI can read' };
  }
  if (texture.channel !== 0)
    return { problem: `is read through texture coordinates TEXCOORD_${texture.channel}: only TEXCOORD_0 is supported` };
  if (texture.matrixAutoUpdate) texture.updateMatrix();
  if (!texture.matrix.equals(IDENTITY_3)) {
    return {
      problem: `has a UV transform (KHR_texture_transform: offset ${texture.offset.x}, ${texture.offset.y}, scale ${texture.repeat.x}, ${texture.repeat.y}, rotation ${texture.rotation}): not supported`,
    };
  }
  return { value: { width, height, data: texture.flipY ? flipRows(data, width, height) : data, name } };
}

const IDENTITY_3 = new Matrix3();

function bottomUpToUvImage(decoded: Decoded, name: string): UvImage {
  return {
    width: decoded.width,
    height: decoded.height,
    data: flipRows(decoded.data, decoded.width, decoded.height),
    name,
  };
}

/** The image upside down (a copy): top-row-first storage to rows from v = 0 for bottom-up UVs, and back. */
function flipRows(data: Uint8Array | Uint8ClampedArray, width: number, height: number): Uint8Array {
  const out = new Uint8Array(data.length);
  const row = width * 4;
  for (let y = 0; y < height; y++) out.set(data.subarray(y * row, (y + 1) * row), (height - 1 - y) * row);
  return out;
}

type ImageKind = 'png' | 'jpeg' | 'WebP' | 'KTX2' | 'AVIF' | 'GIF' | 'BMP';

/** The format of image bytes by their signature. */
export function sniffImage(b: Uint8Array): ImageKind | null {
  const ascii = (from: number, to: number) => String.fromCharCode(...b.subarray(from, to));
  if (b.length >= 8 && b[0] === 0x89 && ascii(1, 4) === 'PNG' && b[4] === 0x0d && b[5] === 0x0a) return 'png';
  if (b.length >= 3 && b[0] === 0xff && b[1] === 0xd8 && b[2] === 0xff) return 'jpeg';
  if (b.length >= 12 && ascii(0, 4) === 'RIFF' && ascii(8, 12) === 'WEBP') return 'WebP';
  if (b.length >= 12 && b[0] === 0xab && ascii(1, 7) === 'KTX 20' && b[7] === 0xbb) return 'KTX2';
  if (b.length >= 12 && ascii(4, 8) === 'ftyp' && /^avi[fs]$/.test(ascii(8, 12))) return 'AVIF';
  if (b.length >= 4 && ascii(0, 4) === 'GIF8') return 'GIF';
  if (b.length >= 2 && ascii(0, 2) === 'BM') return 'BMP';
  return null;
}

function pngSize(b: Uint8Array): { width: number; height: number } | null {
  if (b.length < 24 || String.fromCharCode(...b.subarray(12, 16)) !== 'IHDR') return null;
  const view = new DataView(b.buffer, b.byteOffset, b.byteLength);
  return { width: view.getUint32(16), height: view.getUint32(20) };
}

/** A JPEG's size from its first frame header (SOF0…SOF15 but DHT, JPG and DAC), walking the marker segments. */
function jpegSize(b: Uint8Array): { width: number; height: number } | null {
  let i = 2;
  while (i + 8 < b.length) {
    if (b[i] !== 0xff) return null;
    const marker = b[i + 1];
    if (marker === 0xff) {
      i++; // fill byte
      continue;
    }
    if (marker === 0x01 || (marker >= 0xd0 && marker <= 0xd8)) {
      i += 2; // markers without a length
      continue;
    }
    if (marker >= 0xc0 && marker <= 0xcf && marker !== 0xc4 && marker !== 0xc8 && marker !== 0xcc) {
      return { height: (b[i + 5] << 8) | b[i + 6], width: (b[i + 7] << 8) | b[i + 8] };
    }
    i += 2 + ((b[i + 2] << 8) | b[i + 3]);
  }
  return null;
}

function decodePngBytes(bytes: Uint8Array): Decoded {
  // pngjs gives RGBA8 whatever the colour type (16-bit channels rescaled, palettes and grey expanded).
  const png = PNG.sync.read(Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength));
  return {
    width: png.width,
    height: png.height,
    data: new Uint8Array(png.data.buffer, png.data.byteOffset, png.data.length),
  };
}

function decodeJpegBytes(bytes: Uint8Array): Decoded {
  const jpeg = decodeJpeg(bytes, {
    useTArray: true,
    formatAsRGBA: true,
    // The edge and budget checks above bound the image; these are jpeg-js's own guards, set above them.
    maxResolutionInMP: (MAX_TEXTURE_EDGE * MAX_TEXTURE_EDGE) / 1e6 + 1,
    maxMemoryUsageInMB: 8192,
  });
  return { width: jpeg.width, height: jpeg.height, data: jpeg.data };
}

async function readCompanionFile(path: string): Promise<Outcome<Uint8Array>> {
  try {
    const buffer = await readFile(path);
    return { value: new Uint8Array(buffer.buffer, buffer.byteOffset, buffer.byteLength) };
  } catch (error) {
    return { problem: `could not be read (${resolve(path)}: ${fsProblem(error, 'read')})` };
  }
}

function meshName(mesh: Mesh, index: number): string {
  return mesh.name || `mesh ${index}`;
}
