import {
  Box3,
  BufferAttribute,
  type BufferGeometry,
  DataTexture,
  DoubleSide,
  Group,
  type InterleavedBufferAttribute,
  LinearMipmapLinearFilter,
  LoadingManager,
  type Material,
  Matrix4,
  Mesh,
  MeshStandardMaterial,
  type Object3D,
  RepeatWrapping,
  SRGBColorSpace,
} from 'three';
import type { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MTLLoader } from 'three/addons/loaders/MTLLoader.js';
import { MeshBVH } from 'three-mesh-bvh';
import { quoteUrl, refusedModelUrl } from '../../core/files/modelUrl';
import { quoteResource, type ResourceScope, refusedResource } from '../../core/files/resourceUri';
import { chooseOffset, type ModelFrame, plainFrame, type Vec3 } from '../../core/georef/modelFrame';
import { ModelFileProblem, RefusedResourceProblem } from '../../core/model/gltfPreflight';
import { type Bounds3, boundsDiagonal, type MeshInspection } from '../../core/model/inspectMesh';
import { detectModelFormat, extensionOf, isModelFile, type ModelFormat } from '../../core/model/modelFormat';
import { count, MAX_FILE_BYTES, MAX_TRIANGLES, MAX_VERTICES } from '../../core/model/parseLimits';
import type { GeneratedMesh, RockSlabOptions } from '../../core/model/rockSlab';
import { abortError, isAbortError, throwIfAborted } from '../../workers/abort';
import type { SurfaceJobMesh, SurfaceJobResult, SurfaceUVAtlas } from '../../workers/surfaceJob';
import { yieldToMain } from '../scheduling';
import { BufferViewsInTasksPlugin } from './bufferViewsInTasks';
import { rockSlabContentHash, sha256Hex } from './contentHash';
import { disposeModelTree } from './disposeModel';
import { downloadModel } from './downloadModel';
import { isZeroOffset } from './fileCoordinates';
import { readGltfGeoreference } from './gltfGeoreference';
import { DropImagesPlugin, preflightGltf } from './gltfPreflight';
import { geometryFromPayload } from './meshPayload';
import { errorText, formatBytes, ModelLoadError } from './modelLoadError';
import { diagnoseObj, type ParsedMeshFile } from './parseMeshFile';
import { keepPreparedMesh } from './preparedMeshes';
import { removeUndecodableTextures } from './quietTextures';

/** Where a model comes from. Companion files (MTL, textures, .bin) are matched by file name. */
export type ModelSource =
  | { kind: 'files'; files: File[] }
  | { kind: 'url'; url: string }
  | { kind: 'generated'; id: 'rock-slab'; options?: RockSlabOptions }
  | { kind: 'bytes'; name: string; bytes: ArrayBuffer; companions?: Map<string, Blob> };

/** A model accepted into the app: every mesh has a BVH and model-space bounds are known. */
export interface LoadedModel {
  name: string;
  /** The file name or URL the user gave, for messages. */
  sourceLabel: string;
  format: ModelFormat | 'generated';
  /**
   * Model space = this group's space: the file's own coordinates and units minus `frame.offset` (which is
   * zero unless the file's coordinates reach beyond 10⁵, as UTM ones do).
   */
  root: Group;
  meshes: Mesh[];
  triangleCount: number;
  vertexCount: number;
  degenerateTriangleCount: number;
  bounds: Bounds3;
  /** Metres when the format says so (glTF, the generated rock); null when the file does not say. */
  units: 'm' | null;
  /**
   * How model space maps to the file's coordinates (`offset`, file units) and to the world (`up` axis of
   * the file: 'y' for glTF and the generated rock, 'z' for OBJ and PLY scans; `georeference` from the glTF
   * file, or null). See core/georef/modelFrame.ts.
   */
  frame: ModelFrame;
  /**
   * SHA-256 of the main file's bytes, 64 lowercase hex digits (companion files such as MTL, textures and
   * .bin buffers are not included). For the generated rock: of its generator version and options
   * (see `rockSlabContentHash`).
   */
  contentHash: string;
  warnings: string[];
}

export type LoadStage = 'download' | 'parse' | 'surface';
export type LoadProgress = (stage: LoadStage, fraction: number) => void;

/**
 * The thread-hopping parts of loading, injected so Node tests run them inline and the app in workers. A
 * `signal` that aborts (a newer load superseded this one) rejects the job with an AbortError and frees its
 * worker for the next job.
 */
export interface ModelLoaderServices {
  createGLTFLoader(manager: LoadingManager): GLTFLoader;
  parseMeshFile(format: 'obj' | 'ply', bytes: ArrayBuffer, signal?: AbortSignal): Promise<ParsedMeshFile>;
  prepareSurfaces(
    meshes: SurfaceJobMesh[],
    onProgress: (fraction: number) => void,
    signal?: AbortSignal,
  ): Promise<{ meshes: SurfaceJobResult[]; bounds: Bounds3 | null }>;
  generateRockSlab(options: RockSlabOptions, signal?: AbortSignal): Promise<GeneratedMesh>;
  fetch?: typeof fetch;
  /**
   * Downloads a model's main file as {@link downloadModel} does (the app: in a worker, so that no chunk of a big
   * download is copied on the main thread). Absent, the download runs here, with `fetch`.
   */
  download?(
    url: string,
    pageHref: string,
    onProgress: (fraction: number) => void,
    signal?: AbortSignal,
  ): Promise<ArrayBuffer>;
  /**
   * True when the GLTFLoader plugins these services register read or skip every texture themselves (the
   * CLI's): loadModel then leaves a glTF's images to them instead of checking and dropping them.
   */
  readsTexturesItself?: boolean;
}

/** The loaders' limits (see core/model/parseLimits.ts) and their error, kept importable from here. */
export { formatBytes, MAX_FILE_BYTES, MAX_TRIANGLES, ModelLoadError };

/**
 * Reads, parses and checks a model. When `signal` aborts, the load stops at once where it waits (the
 * download, a worker job) or at the next stage, frees what it built, and rejects with an AbortError.
 */
export async function loadModel(
  source: ModelSource,
  services: ModelLoaderServices,
  onProgress: LoadProgress = () => {},
  signal?: AbortSignal,
): Promise<LoadedModel> {
  throwIfAborted(signal);
  if (source.kind === 'generated') return loadGenerated(source.options ?? {}, services, onProgress, signal);
  const input = await readSource(source, services, onProgress, signal);
  try {
    throwIfAborted(signal);
    return await loadBytes(input, services, onProgress, signal);
  } finally {
    input.dispose();
  }
}

interface ResolvedInput {
  label: string;
  name: string;
  bytes: ArrayBuffer;
  /** Base path for relative resources of URL loads ('' for files). */
  resourcePath: string;
  /** Where the model's URIs may lead (core/files/resourceUri.ts). */
  scope: ResourceScope;
  /** The opened companion file a URI names, or null (always null for URL loads). */
  companion(uri: string): Blob | null;
  /**
   * Maps a resource URI to a URL to read (blob URLs for companion files), or null when the model may not
   * read it: a model from disk never makes the app fetch anything, one from a URL only from its own server.
   */
  resolveResource(uri: string): string | null;
  dispose(): void;
}

async function readSource(
  source: Exclude<ModelSource, { kind: 'generated' }>,
  services: ModelLoaderServices,
  onProgress: LoadProgress,
  signal: AbortSignal | undefined,
): Promise<ResolvedInput> {
  if (source.kind === 'url') return fetchSource(source.url, services, onProgress, signal);
  const companions = new Map<string, Blob>();
  let main: { name: string; bytes: ArrayBuffer };
  if (source.kind === 'bytes') {
    main = { name: source.name, bytes: source.bytes };
    for (const [k, v] of source.companions ?? []) companions.set(baseName(k), v);
  } else {
    const file = pickMainFile(source.files);
    if (file.size > MAX_FILE_BYTES) {
      throw new ModelLoadError(
        file.name,
        `the file is ${formatBytes(file.size)}, more than the ${formatBytes(MAX_FILE_BYTES)} a browser tab can load`,
      );
    }
    for (const f of source.files) if (f !== file) companions.set(baseName(f.name), f);
    onProgress('download', 0);
    main = { name: file.name, bytes: await file.arrayBuffer() };
    onProgress('download', 1);
  }
  const urls = new Map<string, string>();
  return {
    label: main.name,
    name: main.name,
    bytes: main.bytes,
    resourcePath: '',
    scope: { kind: 'files', isCompanion: (uri) => companions.has(baseName(uri)) },
    companion: (uri) => companions.get(baseName(uri)) ?? null,
    resolveResource(uri: string) {
      const key = baseName(uri);
      const blob = companions.get(key);
      // data: and blob: URLs (GLTFLoader's own, for images inside the file) are read from memory.
      if (!blob) return /^(data|blob):/i.test(uri) ? uri : null;
      let url = urls.get(key);
      if (!url) {
        url = URL.createObjectURL(blob);
        urls.set(key, url);
      }
      return url;
    },
    dispose() {
      for (const url of urls.values()) URL.revokeObjectURL(url);
    },
  };
}

function pickMainFile(files: File[]): File {
  if (files.length === 0) throw new ModelLoadError('(no file)', 'no file was given');
  const models = files.filter((f) => isModelFile(f.name));
  if (models.length > 0) return models[0];
  if (files.length === 1) return files[0];
  throw new ModelLoadError(
    files.map((f) => f.name).join(', '),
    'none of these files is a model (.glb, .gltf, .obj or .ply)',
  );
}

async function fetchSource(
  url: string,
  services: ModelLoaderServices,
  onProgress: LoadProgress,
  signal: AbortSignal | undefined,
): Promise<ResolvedInput> {
  const page = globalThis.location?.href ?? 'http://localhost/';
  const refused = refusedModelUrl(url, page);
  if (refused) throw new ModelLoadError(quoteUrl(url), refused);
  onProgress('download', 0);
  const progress = (fraction: number) => onProgress('download', fraction);
  const bytes = services.download
    ? await services.download(url, page, progress, signal)
    : await downloadModel(url, { fetchImpl: services.fetch ?? fetch, pageHref: page, onProgress: progress, signal });
  onProgress('download', 1);
  const base = new URL(url, page);
  const name = decodeURIComponent(base.pathname.split('/').pop() || url);
  const scope: ResourceScope = { kind: 'url', modelUrl: base.href };
  return {
    label: url,
    name,
    bytes,
    resourcePath: base.href.slice(0, base.href.lastIndexOf('/') + 1),
    scope,
    companion: () => null,
    resolveResource: (uri) => (/^(data|blob):/i.test(uri) || !refusedResource(uri, scope) ? uri : null),
    dispose() {},
  };
}

async function loadBytes(
  input: ResolvedInput,
  services: ModelLoaderServices,
  onProgress: LoadProgress,
  signal: AbortSignal | undefined,
): Promise<LoadedModel> {
  const format = detectModelFormat(input.name, new Uint8Array(input.bytes, 0, Math.min(512, input.bytes.byteLength)));
  if (!format) {
    const ext = extensionOf(input.name);
    throw new ModelLoadError(
      input.label,
      `unknown format${ext ? ` "${ext}"` : ''}: Draw2Vector reads glTF (.glb, .gltf, with Draco, meshopt or KTX2), OBJ (with MTL) and PLY`,
    );
  }
  if (input.bytes.byteLength === 0) throw new ModelLoadError(input.label, 'the file is empty');
  // Hashing runs while the file is parsed (WebCrypto copies the bytes at once and works off this thread).
  const hashing = sha256Hex(input.bytes);
  hashing.catch(() => {}); // awaited below; a failed parse must not leave it unhandled
  onProgress('parse', 0);
  // That copy (~0.1 s for a big model) and the parse's own copies are two tasks, not one long one.
  await yieldToMain();
  throwIfAborted(signal);
  const warnings: string[] = [];
  let root: Group;
  let frame: ModelFrame;
  if (format === 'glb' || format === 'gltf') {
    const gltf = await parseGltf(input, format, services, warnings, signal);
    root = gltf.root;
    const { georeference, warnings: georefWarnings } = readGltfGeoreference(gltf.json, input.name);
    warnings.push(...georefWarnings);
    const withoutTexture = removeUndecodableTextures(root);
    if (withoutTexture > 0) {
      warnings.push(
        `${input.name}: the textures of ${withoutTexture} material(s) could not be decoded (corrupt or truncated images); shown without them.`,
      );
    }
    frame = { offset: recentreGltf(root), up: 'y', georeference };
  } else {
    const parsed = await parseMeshText(format, input, services, warnings, signal);
    root = parsed.root;
    frame = { offset: parsed.offset, up: 'z', georeference: null };
  }
  onProgress('parse', 1);
  const contentHash = await hashing.catch((error: unknown) => {
    disposeModelTree(root);
    throw error;
  });
  return acceptModel(
    root,
    {
      name: input.name,
      label: input.label,
      format,
      units: format === 'glb' || format === 'gltf' ? 'm' : null,
      frame,
      contentHash,
    },
    warnings,
    services,
    onProgress,
    (problem) => (format === 'obj' ? (diagnoseObj(input.bytes) ?? problem) : problem),
    signal,
  );
}

/**
 * glTF positions are float32 by specification, but node translations are float64: a file may place small
 * meshes at UTM coordinates through its nodes. Model space is kept near the origin all the same (the
 * paint engine and the GPU work in float32 model space): the scene is moved by minus the offset that
 * `chooseOffset` picks for its bounds, in float64, and the offset is returned for the model's frame.
 */
function recentreGltf(root: Group): Vec3 {
  root.updateMatrixWorld(true);
  // Bounds from each geometry's box (GLTFLoader takes it from the accessors' min/max) and the node matrices.
  const box = new Box3().setFromObject(root);
  if (box.isEmpty()) return [0, 0, 0];
  const offset = chooseOffset(box.min.toArray(), box.max.toArray());
  if (isZeroOffset(offset) || !offset.every(Number.isFinite)) return [0, 0, 0];
  for (const scene of root.children) {
    scene.position.x -= offset[0];
    scene.position.y -= offset[1];
    scene.position.z -= offset[2];
  }
  root.updateMatrixWorld(true);
  return offset;
}

async function parseGltf(
  input: ResolvedInput,
  format: 'glb' | 'gltf',
  services: ModelLoaderServices,
  warnings: string[],
  signal: AbortSignal | undefined,
): Promise<{ root: Group; json: unknown }> {
  // Counts, ranges, references, the node tree and URIs first: GLTFLoader trusts them all.
  const checked = await preflightGltf(input.bytes, format, input).catch((error: unknown) => {
    if (error instanceof RefusedResourceProblem) throw new ModelLoadError(input.label, error.message);
    if (error instanceof ModelFileProblem)
      throw new ModelLoadError(input.label, `could not be read as glTF: ${error.message}`);
    throw error;
  });
  throwIfAborted(signal);
  const manager = new LoadingManager();
  manager.setURLModifier(guardedUrls(input));
  const loader = services.createGLTFLoader(manager);
  if (!services.readsTexturesItself) {
    const opened = (uri: string) => (input.scope.kind === 'files' ? input.resolveResource(uri) : null);
    loader.register((parser) => new DropImagesPlugin(parser, checked.droppedImages, opened));
    for (const problem of checked.droppedImages.values())
      warnings.push(`${input.name}: ${problem}; the model is loaded without it.`);
  }
  // GLTFLoader's own parsing cannot be interrupted, but its requests (.bin buffers, textures) can.
  const abortRequests = () => manager.abort();
  signal?.addEventListener('abort', abortRequests, { once: true });
  try {
    // The JSON is parsed once, by the preflight; a GLB's views are copied straight out of the file's bytes.
    const bin = checked.container.bin;
    loader.register((parser) => new BufferViewsInTasksPlugin(parser, bin));
    const gltf = await loader.parseAsync(checked.container.json as unknown as ArrayBuffer, input.resourcePath);
    const root = gltf.scene ?? gltf.scenes[0];
    if (!root) throw new Error('the file has no scene');
    const group = new Group();
    group.name = root.name;
    group.add(root);
    return { root: group, json: gltf.parser.json };
  } catch (error) {
    if (signal?.aborted) throw abortError(signal);
    throw new ModelLoadError(
      input.label,
      `could not be read as glTF: the file is truncated or corrupt (${errorText(error)})`,
    );
  } finally {
    signal?.removeEventListener('abort', abortRequests);
  }
}

/**
 * The loading manager's URL modifier: every request three's loaders make for a model goes through it. The
 * checks refuse every URI a file names before; this guard also stops what a loader builds itself.
 */
function guardedUrls(input: ResolvedInput): (url: string) => string {
  return (url) => {
    const resolved = input.resolveResource(url);
    if (resolved === null) throw new Error(`refused to read ${quoteResource(url)}: not a file opened with the model`);
    return resolved;
  };
}

async function parseMeshText(
  format: 'obj' | 'ply',
  input: ResolvedInput,
  services: ModelLoaderServices,
  warnings: string[],
  signal: AbortSignal | undefined,
): Promise<{ root: Group; offset: Vec3 }> {
  let parsed: ParsedMeshFile;
  // The worker takes ownership of the bytes; keep a copy for the OBJ diagnosis on failure.
  const bytes = input.bytes.slice(0);
  try {
    parsed = await services.parseMeshFile(format, bytes, signal);
  } catch (error) {
    if (signal?.aborted || isAbortError(error)) throw abortError(signal);
    throw new ModelLoadError(
      input.label,
      `could not be read as ${format.toUpperCase()}: the file is truncated or corrupt (${errorText(error)})`,
    );
  }
  throwIfAborted(signal);
  for (const warning of parsed.warnings ?? []) warnings.push(`${input.name} ${warning}.`);
  if (parsed.problem) throw new ModelLoadError(input.label, parsed.problem);
  const materials = format === 'obj' ? await loadObjMaterials(parsed.mtllib, input, warnings, signal) : null;
  throwIfAborted(signal);
  const group = new Group();
  for (const payload of parsed.meshes) {
    const geometry = geometryFromPayload(payload);
    const material =
      payload.materialNames.length > 1
        ? payload.materialNames.map((n) => materials?.get(n) ?? defaultMaterial(geometry))
        : (materials?.get(payload.materialNames[0]) ?? defaultMaterial(geometry));
    const mesh = new Mesh(geometry, material);
    mesh.name = payload.name;
    group.add(mesh);
  }
  return { root: group, offset: parsed.offset };
}

async function loadObjMaterials(
  libraries: string[],
  input: ResolvedInput,
  warnings: string[],
  signal: AbortSignal | undefined,
): Promise<Map<string, Material> | null> {
  if (libraries.length === 0) return null;
  const out = new Map<string, Material>();
  const manager = new LoadingManager();
  manager.setURLModifier(guardedUrls(input));
  // An aborted MTL request fails like a missing one; the caller drops the load right after.
  signal?.addEventListener('abort', () => manager.abort(), { once: true });
  for (const lib of libraries) {
    const reference = input.resourcePath ? resolvedUrl(lib, input.resourcePath) : lib;
    const url = reference === null ? null : input.resolveResource(reference);
    if (url === null) {
      const reason = reference === null ? 'is not a valid address' : refusedResource(reference, input.scope);
      warnings.push(
        input.scope.kind === 'files' && !/^[a-z][a-z0-9+.-]*:/i.test(lib)
          ? `${input.name} refers to the material library "${lib}", which was not given: add it (and its textures) to the same selection to see the colours.`
          : `${input.name}: the material library ${quoteResource(lib)} ${reason}; default colours are used.`,
      );
      continue;
    }
    try {
      const loader = new MTLLoader(manager);
      const creator = await loader.loadAsync(url);
      dropUnreadableMaps(creator, lib, reference!, input, warnings);
      creator.setManager(manager);
      creator.preload();
      for (const name of Object.keys(creator.materialsInfo)) {
        const m = creator.create(name);
        m.side = DoubleSide;
        out.set(name, m);
      }
    } catch (error) {
      warnings.push(
        `${input.name}: the material library "${lib}" could not be read (${errorText(error)}); default colours are used.`,
      );
    }
  }
  return out;
}

/** The texture keys MTLLoader reads (lower-cased, as it stores them). */
const MTL_MAP_KEYS = ['map_kd', 'map_ks', 'map_ke', 'norm', 'map_bump', 'bump', 'disp', 'map_d'];

/**
 * Takes off an MTL's texture maps that the model may not read (not opened with it, a web address, …) before
 * MTLLoader asks for them, with a warning that names each: the materials keep their colours.
 */
function dropUnreadableMaps(
  creator: MTLLoader.MaterialCreator,
  lib: string,
  libUrl: string,
  input: ResolvedInput,
  warnings: string[],
): void {
  for (const [material, info] of Object.entries(creator.materialsInfo)) {
    const entries = info as unknown as Record<string, unknown>;
    for (const key of MTL_MAP_KEYS) {
      const value = entries[key];
      if (typeof value !== 'string') continue;
      const file = creator.getTextureParams(value, {}).url as string;
      const reference = input.scope.kind === 'url' ? resolvedUrl(file, libUrl) : file;
      const reason = reference === null ? 'is not a valid address' : refusedResource(reference, input.scope);
      if (!reason) continue;
      delete entries[key];
      warnings.push(
        `${input.name}: the material "${material}" of "${lib}" names the texture ${quoteResource(file)}, which ${reason}; it is shown without it.`,
      );
    }
  }
}

function resolvedUrl(reference: string, base: string): string | null {
  try {
    return new URL(reference, base).href;
  } catch {
    return null;
  }
}

function defaultMaterial(geometry: BufferGeometry): Material {
  const hasColors = Boolean(geometry.getAttribute('color'));
  return new MeshStandardMaterial({
    color: hasColors ? 0xffffff : 0xb8b0a4,
    vertexColors: hasColors,
    roughness: 0.85,
    metalness: 0,
    side: DoubleSide,
  });
}

async function loadGenerated(
  options: RockSlabOptions,
  services: ModelLoaderServices,
  onProgress: LoadProgress,
  signal: AbortSignal | undefined,
): Promise<LoadedModel> {
  onProgress('parse', 0);
  const hashing = rockSlabContentHash(options);
  const g = await services.generateRockSlab(options, signal);
  const geometry = geometryFromPayload({
    name: g.name,
    positions: g.positions,
    normals: g.normals,
    uvs: g.uvs,
    colors: null,
    colorSize: 3,
    index: g.index,
    groups: [],
    materialNames: [],
  });
  const material = new MeshStandardMaterial({ roughness: 0.92, metalness: 0 });
  if (g.texture) {
    const texture = new DataTexture(g.texture.data, g.texture.width, g.texture.height);
    texture.colorSpace = SRGBColorSpace;
    texture.wrapS = texture.wrapT = RepeatWrapping;
    texture.generateMipmaps = true;
    texture.minFilter = LinearMipmapLinearFilter;
    texture.anisotropy = 4;
    texture.needsUpdate = true;
    material.map = texture;
  }
  const mesh = new Mesh(geometry, material);
  mesh.name = 'rock-slab';
  const root = new Group();
  root.name = g.name;
  root.add(mesh);
  onProgress('parse', 1);
  return acceptModel(
    root,
    {
      name: g.name,
      label: 'rock-slab (generated)',
      format: 'generated',
      units: 'm',
      // The generator builds the slab standing on y = 0: Y-up, like glTF.
      frame: plainFrame('y'),
      contentHash: await hashing,
    },
    [],
    services,
    onProgress,
    (p) => p,
    signal,
  );
}

/** What the loader knows about a model before its surfaces are checked. */
type ModelFacts = Pick<LoadedModel, 'name' | 'format' | 'units' | 'frame' | 'contentHash'> & { label: string };

/**
 * Checks every mesh and builds its BVH in the surface worker, then turns the results into a
 * LoadedModel, or throws a ModelLoadError that says what is wrong with the file. A model refused or
 * superseded (`signal` aborted) is disposed here: its geometry, textures and images are freed at once.
 */
async function acceptModel(
  root: Group,
  facts: ModelFacts,
  warnings: string[],
  services: ModelLoaderServices,
  onProgress: LoadProgress,
  explain: (problem: string) => string,
  signal: AbortSignal | undefined,
): Promise<LoadedModel> {
  try {
    throwIfAborted(signal);
    const model = await checkModel(root, facts, warnings, services, onProgress, explain, signal);
    throwIfAborted(signal);
    return model;
  } catch (error) {
    disposeModelTree(root);
    throw error;
  }
}

async function checkModel(
  root: Group,
  facts: ModelFacts,
  warnings: string[],
  services: ModelLoaderServices,
  onProgress: LoadProgress,
  explain: (problem: string) => string,
  signal: AbortSignal | undefined,
): Promise<LoadedModel> {
  const { name, label } = facts;
  root.updateMatrixWorld(true);
  const meshes: Mesh[] = [];
  root.traverse((o: Object3D) => {
    if ((o as Mesh).isMesh && (o as Mesh).geometry.getAttribute('position')) meshes.push(o as Mesh);
  });
  if (meshes.length === 0)
    throw new ModelLoadError(label, 'the file holds no triangle meshes to draw on (only points, lines or nothing)');

  const rootInverse = new Matrix4().copy(root.matrixWorld).invert();
  const exclusive = exclusivelyOwnedBuffers(meshes);
  let vertexTotal = 0;
  let triangleEstimate = 0;
  // Counted before anything is copied for the worker: instances of one big mesh would each copy it.
  for (const { geometry } of meshes) {
    const position = geometry.getAttribute('position');
    vertexTotal += position.count;
    triangleEstimate += (geometry.index ? geometry.index.count : position.count) / 3;
  }
  if (triangleEstimate > MAX_TRIANGLES) {
    throw new ModelLoadError(
      label,
      `the model has ${count(Math.round(triangleEstimate))} triangles; at most ${count(MAX_TRIANGLES)} can be loaded (decimate it first)`,
    );
  }
  if (vertexTotal > MAX_VERTICES) {
    throw new ModelLoadError(
      label,
      `the model has ${count(vertexTotal)} vertices; at most ${count(MAX_VERTICES)} can be loaded (decimate it first)`,
    );
  }
  const jobs: SurfaceJobMesh[] = meshes.map((mesh) => {
    const geometry = mesh.geometry;
    return {
      positions: lendOrCopyPositions(geometry, exclusive),
      index: geometry.index ? lendOrCopyIndex(geometry.index, exclusive) : null,
      groups: geometry.groups.map((g) => ({ start: g.start, count: g.count, materialIndex: g.materialIndex ?? 0 })),
      matrix: new Matrix4().multiplyMatrices(rootInverse, mesh.matrixWorld).toArray(),
      needsUVs: !geometry.getAttribute('uv'),
      uvs: lendableUVs(geometry, exclusive),
    };
  });

  onProgress('surface', 0);
  const prepared = await services.prepareSurfaces(jobs, (f) => onProgress('surface', f), signal);

  const accepted: Mesh[] = [];
  let triangleCount = 0;
  let degenerate = 0;
  let emptyMeshes = 0;
  let atlasCharts = 0;
  let atlasMeshes = 0;
  let atlasSkipped: string | null = null;
  const atlased = new Set<BufferGeometry>();
  for (let i = 0; i < meshes.length; i++) {
    const result = prepared.meshes[i];
    const problem = describeProblem(result.inspection, meshes[i], meshes.length);
    if (problem) throw new ModelLoadError(label, explain(problem));
    if (!result.bvh) {
      emptyMeshes++;
      meshes[i].removeFromParent();
      continue;
    }
    const geometry = meshes[i].geometry;
    if (result.uvAtlas && atlased.has(geometry)) {
      // A geometry shared by several meshes: the same input gave the same atlas, already applied.
    } else if (result.uvAtlas) {
      atlased.add(geometry);
      const before = geometry.getAttribute('position').count;
      applyUVAtlas(geometry, result.positions, result.uvAtlas, result.bvh.index!);
      // Marked for the exports: generated atlases are laid top-down (as glTF), not as the file's format would.
      geometry.userData.generatedUVs = true;
      vertexTotal += geometry.getAttribute('position').count - before;
      atlasCharts += result.uvAtlas.chartCount;
      atlasMeshes++;
    } else {
      takeBackLentArrays(geometry, result);
      if (!geometry.index && result.bvh.index) geometry.setIndex(new BufferAttribute(result.bvh.index, 1));
    }
    if (result.uvAtlasSkipped) atlasSkipped = result.uvAtlasSkipped;
    geometry.boundsTree = MeshBVH.deserialize(result.bvh, geometry, { setIndex: true });
    keepPreparedMesh(geometry, result);
    if (!geometry.getAttribute('normal')) geometry.computeVertexNormals();
    geometry.computeBoundingBox();
    geometry.computeBoundingSphere();
    triangleCount += result.inspection.triangleCount;
    degenerate += result.inspection.degenerateTriangleCount;
    accepted.push(meshes[i]);
  }
  if (accepted.length === 0 || !prepared.bounds) {
    throw new ModelLoadError(
      label,
      `the file holds no usable triangles (${vertexTotal.toLocaleString('en-US')} vertices, 0 faces)`,
    );
  }
  if (emptyMeshes > 0) warnings.push(`${name}: ${emptyMeshes} mesh(es) without triangles were skipped.`);
  if (atlasMeshes > 0) {
    const where = atlasMeshes > 1 ? ` in ${atlasMeshes} meshes` : '';
    warnings.push(
      `${name} has no texture coordinates: generated a UV atlas (${atlasCharts.toLocaleString('en-US')} charts${where}) so it can be painted.`,
    );
  }
  if (atlasSkipped) {
    warnings.push(
      `${name} has no texture coordinates and no UV atlas could be made: ${atlasSkipped}. It cannot be painted.`,
    );
  }
  if (degenerate > 0) {
    warnings.push(
      `${name}: ${degenerate.toLocaleString('en-US')} degenerate (zero-area) triangles; the model is loaded, and those triangles cannot be drawn on.`,
    );
  }
  if (boundsDiagonal(prepared.bounds) === 0)
    throw new ModelLoadError(label, 'all vertices sit at one point: the model has no extent');
  if (degenerate === triangleCount) {
    throw new ModelLoadError(
      label,
      `all ${count(triangleCount)} triangles are degenerate (zero-area): there is no surface to draw on`,
    );
  }
  return {
    name,
    sourceLabel: label,
    format: facts.format,
    root,
    meshes: accepted,
    triangleCount,
    vertexCount: vertexTotal,
    degenerateTriangleCount: degenerate,
    bounds: prepared.bounds,
    units: facts.units,
    frame: facts.frame,
    contentHash: facts.contentHash,
    warnings,
  };
}

function describeProblem(i: MeshInspection, mesh: Mesh, meshCount: number): string | null {
  const where = meshCount > 1 ? ` in mesh "${mesh.name || mesh.uuid.slice(0, 8)}"` : '';
  if (i.nonFiniteVertexCount > 0) {
    return `${i.nonFiniteVertexCount.toLocaleString('en-US')} vertices${where} have non-finite (NaN or infinite) coordinates (the first is vertex ${i.firstNonFiniteVertex})`;
  }
  if (i.outOfRangeIndexCount > 0) {
    return `${i.outOfRangeIndexCount.toLocaleString('en-US')} triangle indices${where} are out of range (the first bad triangle is ${i.firstOutOfRangeTriangle}; the mesh has ${i.vertexCount} vertices)`;
  }
  return null;
}

/**
 * Arrays of big models are lent to the surface worker (transferred, then handed back) instead of
 * copied: each copy of a 1M-triangle model costs the main thread tens of milliseconds. Only a
 * typed array that alone fills its ArrayBuffer can be lent; the model is not on screen meanwhile.
 */
function exclusivelyOwnedBuffers(meshes: Mesh[]): Set<ArrayBufferLike> {
  const uses = new Map<ArrayBufferLike, number>();
  const count = (array: ArrayLike<number> & { buffer?: ArrayBufferLike }) => {
    if (array.buffer) uses.set(array.buffer, (uses.get(array.buffer) ?? 0) + 1);
  };
  for (const mesh of meshes) {
    const g = mesh.geometry;
    for (const a of Object.values(g.attributes))
      count((a as BufferAttribute).array ?? (a as unknown as { data: { array: Float32Array } }).data.array);
    if (g.index) count(g.index.array);
  }
  const out = new Set<ArrayBufferLike>();
  for (const [buffer, n] of uses) if (n === 1 && buffer instanceof ArrayBuffer) out.add(buffer);
  return out;
}

function isLendable(array: ArrayLike<number> & ArrayBufferView, exclusive: Set<ArrayBufferLike>): boolean {
  return exclusive.has(array.buffer) && array.byteOffset === 0 && array.byteLength === array.buffer.byteLength;
}

/** Float32 xyz positions for the worker: the attribute's own array when it can be lent, else a copy. */
function lendOrCopyPositions(geometry: BufferGeometry, exclusive: Set<ArrayBufferLike>): Float32Array {
  const a = geometry.getAttribute('position');
  if (a instanceof BufferAttribute && a.array instanceof Float32Array && a.itemSize === 3 && !a.normalized) {
    return isLendable(a.array, exclusive) ? a.array : a.array.slice(0, a.count * 3);
  }
  // Interleaved, quantized or normalized storage: read through three's accessors.
  const out = new Float32Array(a.count * 3);
  for (let i = 0; i < a.count; i++) {
    out[3 * i] = a.getX(i);
    out[3 * i + 1] = a.getY(i);
    out[3 * i + 2] = a.getZ(i);
  }
  return out;
}

/** Plain float UVs the worker may borrow for the paint engine's UV groups; null when they cannot be lent (never copied). */
function lendableUVs(geometry: BufferGeometry, exclusive: Set<ArrayBufferLike>): Float32Array | null {
  const a = geometry.getAttribute('uv');
  const plain = a instanceof BufferAttribute && a.array instanceof Float32Array && a.itemSize === 2 && !a.normalized;
  return plain && isLendable(a.array as Float32Array, exclusive) ? (a.array as Float32Array) : null;
}

function lendOrCopyIndex(index: BufferAttribute, exclusive: Set<ArrayBufferLike>): Uint32Array | Uint16Array {
  const array = index.array;
  if (array instanceof Uint32Array || array instanceof Uint16Array)
    return isLendable(array, exclusive) ? array : array.slice();
  return Uint32Array.from(array as ArrayLike<number>);
}

/**
 * Gives a mesh the UV atlas made in the surface worker: the vertices were split along chart
 * seams, so every vertex attribute is remapped through the atlas's vertex map (new → original),
 * the worker's positions and the BVH's index (new vertices, BVH order) replace the lent arrays.
 */
function applyUVAtlas(
  geometry: BufferGeometry,
  positions: Float32Array,
  atlas: SurfaceUVAtlas,
  index: Uint32Array | Uint16Array | Int32Array,
): void {
  const map = atlas.vertexMap;
  const originalCount = geometry.getAttribute('position').count;
  // Normals three would compute on the original mesh, not on split seams (which would show them).
  const hadNormals = Boolean(geometry.getAttribute('normal'));
  for (const [name, attribute] of Object.entries(geometry.attributes)) {
    if (name === 'position') continue;
    geometry.setAttribute(name, remapAttribute(attribute, map));
  }
  const morph = geometry.morphAttributes as Record<string, (BufferAttribute | InterleavedBufferAttribute)[]>;
  for (const [name, list] of Object.entries(morph)) morph[name] = list.map((a) => remapAttribute(a, map));
  geometry.setAttribute('position', new BufferAttribute(positions, 3));
  geometry.setAttribute('uv', new BufferAttribute(atlas.uvs, 2));
  geometry.setIndex(new BufferAttribute(index, 1));
  if (!hadNormals) geometry.setAttribute('normal', normalsAcrossSeams(positions, index, map, originalCount));
}

function remapAttribute(a: BufferAttribute | InterleavedBufferAttribute, map: Uint32Array): BufferAttribute {
  const size = a.itemSize;
  if (a instanceof BufferAttribute && !Array.isArray(a.array)) {
    const source = a.array;
    const out = new (source.constructor as new (n: number) => typeof source)(map.length * size);
    for (let v = 0; v < map.length; v++) {
      const from = map[v] * size;
      for (let k = 0; k < size; k++) out[v * size + k] = source[from + k];
    }
    return new BufferAttribute(out, size, a.normalized);
  }
  // Interleaved storage: read through the accessor, which also undoes normalization: plain floats.
  const out = new Float32Array(map.length * size);
  for (let v = 0; v < map.length; v++) for (let k = 0; k < size; k++) out[v * size + k] = a.getComponent(map[v], k);
  return new BufferAttribute(out, size, false);
}

/** Area-weighted vertex normals summed per original vertex, then shared by all its copies. */
function normalsAcrossSeams(
  positions: Float32Array,
  index: ArrayLike<number>,
  map: Uint32Array,
  originalCount: number,
): BufferAttribute {
  const sum = new Float32Array(3 * originalCount);
  for (let c = 0; c + 2 < index.length; c += 3) {
    const a = 3 * index[c];
    const b = 3 * index[c + 1];
    const d = 3 * index[c + 2];
    const e1x = positions[b] - positions[a];
    const e1y = positions[b + 1] - positions[a + 1];
    const e1z = positions[b + 2] - positions[a + 2];
    const e2x = positions[d] - positions[a];
    const e2y = positions[d + 1] - positions[a + 1];
    const e2z = positions[d + 2] - positions[a + 2];
    const nx = e1y * e2z - e1z * e2y;
    const ny = e1z * e2x - e1x * e2z;
    const nz = e1x * e2y - e1y * e2x;
    for (const corner of [index[c], index[c + 1], index[c + 2]]) {
      const o = 3 * map[corner];
      sum[o] += nx;
      sum[o + 1] += ny;
      sum[o + 2] += nz;
    }
  }
  const normals = new Float32Array(positions.length);
  for (let v = 0; v < map.length; v++) {
    const o = 3 * map[v];
    const l = Math.hypot(sum[o], sum[o + 1], sum[o + 2]) || 1;
    normals[3 * v] = sum[o] / l;
    normals[3 * v + 1] = sum[o + 1] / l;
    normals[3 * v + 2] = sum[o + 2] / l;
  }
  return new BufferAttribute(normals, 3);
}

/** Puts arrays lent to the worker back into the geometry (they come back as new views of the same memory). */
function takeBackLentArrays(geometry: BufferGeometry, result: SurfaceJobResult): void {
  const position = geometry.getAttribute('position');
  if (
    position instanceof BufferAttribute &&
    position.array.byteLength === 0 &&
    result.positions.length === position.count * 3
  ) {
    position.array = result.positions;
  }
  const index = geometry.index;
  if (index && index.array.byteLength === 0 && result.bvh?.index) index.array = result.bvh.index;
  const uv = geometry.getAttribute('uv');
  if (uv instanceof BufferAttribute && uv.array.byteLength === 0 && result.uvs?.length === uv.count * 2)
    uv.array = result.uvs;
}

function baseName(uri: string): string {
  const clean = uri.split(/[?#]/)[0].replace(/\\/g, '/');
  const last = clean.slice(clean.lastIndexOf('/') + 1);
  try {
    return decodeURIComponent(last).toLowerCase();
  } catch {
    return last.toLowerCase(); // a bad % escape: no companion has that name
  }
}
