import {
  BufferGeometry,
  Color,
  type CompressedTexture,
  DataTexture,
  Float32BufferAttribute,
  Group,
  Line,
  LinearFilter,
  LinearMipmapLinearFilter,
  LineLoop,
  type Material,
  type Mesh,
  MeshBasicMaterial,
  MeshStandardMaterial,
  type Object3D,
  RepeatWrapping,
  RGBAFormat,
  Scene,
  SRGBColorSpace,
  type Texture,
  UnsignedByteType,
  type WebGLRenderer,
} from 'three';
import { GLTFExporter } from 'three/addons/exporters/GLTFExporter.js';
import type { CurveRecord } from '../../core/document/records';
import type { Georeference, ModelFrame } from '../../core/georef/modelFrame';
import {
  curveOrientation,
  meanKeyNormal,
  type OrientationJson,
  orientationAxesOf,
  orientationJson,
} from '../../core/orientation/curveOrientation';
import type { OrientationAxes } from '../../core/orientation/planeFit';
import { KEY_STRIDE } from '../../core/vectorize/types';
import type { LoadedModel } from '../loading/loadModel';
import { baseColourImage, materialsOf, type PaintReadback, paintOverBase } from './bakePaint';
import {
  type ExportScenePayload,
  PAYLOAD_TEXTURE_SLOTS,
  ScenePayloadUnsupportedError,
  sceneToPayload,
} from './exportScenePayload';
import { hasPaint, type UvImage } from './paintPixels';
import { decodeTexture, textureSize } from './textureDecode';

export interface GlbExportOptions {
  /** Bake the visible paint (as the model shows it) into each painted mesh's base-colour texture. */
  bake: boolean;
  /** Only the curves, in the model's frame: no model, no paint. */
  annotationsOnly: boolean;
  /** Up and north in model space for the curves' orientation. Default: `orientationAxesOf(model.frame)`. */
  orientationAxes?: OrientationAxes;
}

/** What the export needs of a layer. */
export interface GlbLayer {
  name: string;
  visible: boolean;
}

/** Version of the `draw2vector` extras below (fields are only added within a version; `orientation` was). */
export const GLB_EXTRAS_VERSION = 1;

/**
 * The extras of one exported curve node (`nodes[i].extras.draw2vector`; three's GLTFLoader puts them in the
 * line's `userData.draw2vector`). `keys` are in file space, as the scene's coordinates are.
 */
export interface CurveExtras {
  id: string;
  /** The layer's name, and its id. */
  layer: string;
  layerId: string;
  /** sRGB 0..1 (the line's material holds the same colour, linear, as glTF wants). */
  color: [number, number, number];
  closed: boolean;
  keys: [number, number, number][];
  /**
   * The best-fit plane of the curve's points in the model's up and north (`orientation/curveOrientation.ts`):
   * `{ dipDeg, dipDirectionDeg, planarity, linearity, strength }`, or `{ undefinedReason, planarity, linearity,
   * strength }` when the curve defines no plane.
   */
  orientation: OrientationJson;
}

/** The extras of the root node (`extras.draw2vector`, plus `extras.georeference` when there is one). */
export interface RootExtras {
  version: number;
  /** Added to model-space coordinates gives file space: the root node's translation. */
  offset: [number, number, number];
  up: ModelFrame['up'];
  model: string;
}

/**
 * The model and its curves as GLB (binary glTF 2.0), through three's GLTFExporter.
 *
 * Layout: scene → root node "draw2vector" whose translation is the model's `frame.offset` (so the file's
 * coordinates are the model file's own: model space + offset, float64 in the JSON) → "model" (a copy of the
 * model's nodes, unless `annotationsOnly`) and "curves" (one node per visible curve on a visible layer).
 *
 * - Model: copies of the app's nodes, meshes sharing its geometry (generated UV atlases included) and new
 *   materials (the app's are patched for painting): MeshStandardMaterial, or MeshBasicMaterial (unlit) where
 *   the model was unlit. Compressed (KTX2) textures are decoded on the GPU into PNG. With `bake`, each painted
 *   mesh's base colour becomes one texture: the displayed paint over its texture × colour (or its colour), at
 *   the larger of the texture's and the paint's resolution, with colour factor white.
 * - Curves: a LINE_STRIP per open curve, a LINE_LOOP per closed one (its repeated end point dropped), the
 *   dense on-surface points relative to the node's translation (the curve's centre, float64) so float32 keeps
 *   them exact; an unlit material of the curve's colour; {@link CurveExtras} in the node's extras (with the
 *   curve's dip and dip direction in the model's up and north).
 * - Georeference: `asset.extras.georeference` and the root node's `extras.georeference`, both
 *   `{ origin: [E, N, H], epsg }` (as the model loader reads it); {@link RootExtras} in `extras.draw2vector`.
 *
 * Never changes the app's objects. Reads the GPU for baking and for compressed textures (`paint.glRenderer`),
 * so the scene is built here; with `run` (the app's GLB worker) the exporter's work (geometry into the binary
 * buffer, image encoding) happens there, on a copy of the scene ({@link sceneToPayload}); without, here.
 */
export async function exportGlb(
  model: LoadedModel,
  paint: PaintReadback | null,
  curves: readonly CurveRecord[],
  layersById: ReadonlyMap<string, GlbLayer>,
  options: GlbExportOptions,
  run?: GlbWorkerRun,
): Promise<ArrayBuffer> {
  const { scene, georeference } = buildGlbScene(model, paint, curves, layersById, options);
  if (run) {
    let job: { payload: ExportScenePayload; transfer: Transferable[] } | null = null;
    try {
      job = await sceneToPayload(scene);
    } catch (error) {
      if (!(error instanceof ScenePayloadUnsupportedError)) throw error;
      // Rare content (skins, morph targets, physical materials…): the same file, written here.
      console.warn(`GLB export of ${model.name}: written on the main thread. ${error.message}`);
    }
    if (job) return run({ scene: job.payload, georeference }, job.transfer);
  }
  return writeGlb(scene, georeference, model.name);
}

/** The georeference as the GLB holds it (`asset.extras.georeference` and the root node's extras). */
export interface GlbGeoreference {
  origin: [number, number, number];
  epsg: number | null;
}

/** What the GLB worker receives: the export scene as a payload, and the georeference for the asset's extras. */
export interface GlbJob {
  scene: ExportScenePayload;
  georeference: GlbGeoreference | null;
}

/** Writes a {@link GlbJob} elsewhere (the app: in the GLB worker), giving the GLB's bytes. */
export type GlbWorkerRun = (job: GlbJob, transfer: Transferable[]) => Promise<ArrayBuffer>;

/**
 * The export scene {@link exportGlb} writes (new objects; the model's geometries are shared, never changed),
 * and the georeference for the asset's extras.
 */
export function buildGlbScene(
  model: LoadedModel,
  paint: PaintReadback | null,
  curves: readonly CurveRecord[],
  layersById: ReadonlyMap<string, GlbLayer>,
  options: GlbExportOptions,
): { scene: Scene; georeference: GlbGeoreference | null } {
  const frame = model.frame;
  const scene = new Scene();
  scene.name = model.name;
  const root = new Group();
  root.name = 'draw2vector';
  root.position.set(frame.offset[0], frame.offset[1], frame.offset[2]);
  const rootExtras: RootExtras = {
    version: GLB_EXTRAS_VERSION,
    offset: [frame.offset[0], frame.offset[1], frame.offset[2]],
    up: frame.up,
    model: model.name,
  };
  const georeference = frame.georeference ? georeferenceExtras(frame.georeference) : null;
  root.userData = georeference ? { draw2vector: rootExtras, georeference } : { draw2vector: rootExtras };
  scene.add(root);
  if (!options.annotationsOnly) root.add(copyModel(model, paint, options.bake));
  const axes = options.orientationAxes ?? orientationAxesOf(frame);
  const curveGroup = curveNodes(curves, layersById, frame, axes);
  // An empty node would only draw a validator notice.
  if (curveGroup.children.length > 0) root.add(curveGroup);
  return { scene, georeference };
}

/**
 * An export scene as GLB through three's GLTFExporter (binary, TRS, visible objects only), with the
 * georeference in `asset.extras`. Runs on the main thread or in a worker (images through OffscreenCanvas).
 * `name` names the model in the error.
 */
export async function writeGlb(scene: Scene, georeference: GlbGeoreference | null, name: string): Promise<ArrayBuffer> {
  const exporter = new GLTFExporter();
  if (georeference) {
    exporter.register((writer) => ({
      afterParse() {
        const json = (writer as unknown as { json?: { asset?: Record<string, unknown> } }).json;
        if (json?.asset) json.asset.extras = { georeference };
      },
    }));
  }
  const result = await exporter.parseAsync(scene, { binary: true, trs: true, onlyVisible: true });
  if (!(result instanceof ArrayBuffer)) throw new Error(`GLB export of ${name}: the exporter returned no binary`);
  return result;
}

function georeferenceExtras(g: Georeference): GlbGeoreference {
  return { origin: [g.origin[0], g.origin[1], g.origin[2]], epsg: g.epsg };
}

/**
 * Copies of the model's nodes (the root's children that hold its meshes; the app's own objects hung under the
 * root, such as the curve views, are left out), with export materials.
 */
function copyModel(model: LoadedModel, paint: PaintReadback | null, bake: boolean): Group {
  const group = new Group();
  group.name = 'model';
  const meshIndex = new Map<Object3D, number>(model.meshes.map((m, i) => [m, i]));
  const renderer = paint?.glRenderer ?? null;
  const decoded = new Map<Texture, Texture>();
  for (const child of model.root.children) {
    let holdsMesh = false;
    child.traverse((o) => {
      if (meshIndex.has(o)) holdsMesh = true;
    });
    if (!holdsMesh) continue;
    const copy = child.clone(true);
    const originals: Object3D[] = [];
    const copies: Object3D[] = [];
    child.traverse((o) => originals.push(o));
    copy.traverse((o) => copies.push(o));
    for (let k = 0; k < originals.length; k++) {
      const original = originals[k];
      const target = copies[k];
      if (!(original as Mesh).isMesh) continue;
      const mesh = original as Mesh;
      const index = meshIndex.get(mesh);
      const display = bake && paint && index !== undefined ? paint.readDisplay(index) : null;
      const painted = display && hasPaint(display.pixels) ? display : null;
      const materials = materialsOf(mesh).map((m) => {
        const plain = exportMaterial(m);
        if (painted) setBakedMap(plain, paintOverBase(painted, baseColourImage(m, painted.size, renderer)), m);
        decodeCompressedTextures(plain, renderer, decoded, mesh.name);
        return plain;
      });
      (target as Mesh).material = Array.isArray(mesh.material) ? materials : materials[0];
    }
    group.add(copy);
  }
  return group;
}

/** Texture slots of the materials the exporter writes (the payload carries the same). */
const TEXTURE_SLOTS = PAYLOAD_TEXTURE_SLOTS;

type AnyMaterial = Material & Partial<Record<(typeof TEXTURE_SLOTS)[number], Texture | null>> & { color?: Color };

/**
 * A material the exporter writes well, never the app's own instance: standard and unlit (basic) materials are
 * cloned (a clone drops the paint patch: onBeforeCompile is not copied), others (Phong, Lambert from OBJ/MTL)
 * become MeshStandardMaterial with their colour, maps, alpha and sidedness.
 */
function exportMaterial(material: Material): MeshStandardMaterial | MeshBasicMaterial {
  if ((material as MeshStandardMaterial).isMeshStandardMaterial || (material as MeshBasicMaterial).isMeshBasicMaterial)
    return material.clone() as MeshStandardMaterial | MeshBasicMaterial;
  const m = material as AnyMaterial & { emissive?: Color; vertexColors: boolean };
  const out = new MeshStandardMaterial({
    name: material.name,
    color: m.color ?? new Color(1, 1, 1),
    map: m.map ?? null,
    normalMap: m.normalMap ?? null,
    emissive: m.emissive ?? new Color(0, 0, 0),
    emissiveMap: m.emissiveMap ?? null,
    aoMap: m.aoMap ?? null,
    alphaMap: m.alphaMap ?? null,
    roughness: 0.9,
    metalness: 0,
    transparent: material.transparent,
    opacity: material.opacity,
    alphaTest: material.alphaTest,
    side: material.side,
    vertexColors: m.vertexColors,
  });
  return out;
}

/** Replaces a material's base colour by a baked image (UV layout, straight sRGB); the colour factor becomes white. */
function setBakedMap(material: MeshStandardMaterial | MeshBasicMaterial, image: UvImage, original: Material): void {
  // Rows from v = 0 with flipY false: the exporter writes row 0 at the image's top, where glTF puts v = 0.
  const texture = new DataTexture(image.pixels, image.width, image.height, RGBAFormat, UnsignedByteType);
  texture.colorSpace = SRGBColorSpace;
  texture.flipY = false;
  const originalMap = (original as AnyMaterial).map;
  texture.wrapS = originalMap?.wrapS ?? RepeatWrapping;
  texture.wrapT = originalMap?.wrapT ?? RepeatWrapping;
  texture.magFilter = LinearFilter;
  texture.minFilter = LinearMipmapLinearFilter;
  texture.name = `${original.name || 'material'} (painted)`;
  texture.needsUpdate = true;
  material.map = texture;
  material.color.setRGB(1, 1, 1);
}

/**
 * The exporter cannot read compressed texels: each compressed texture of the material is drawn on the GPU
 * into an RGBA texture of the same size and layout (same UV transform, wrapping and colour space).
 */
function decodeCompressedTextures(
  material: AnyMaterial,
  renderer: WebGLRenderer | null,
  decoded: Map<Texture, Texture>,
  where: string,
): void {
  for (const slot of TEXTURE_SLOTS) {
    const texture = material[slot];
    if (!texture || !(texture as CompressedTexture).isCompressedTexture) continue;
    let plain = decoded.get(texture);
    if (!plain) {
      const size = textureSize(texture);
      if (!renderer || !size) {
        // Not worth failing the export for: the model still goes out, without this texture.
        console.warn(
          `GLB export: mesh "${where}": its compressed ${slot} texture is left out (no renderer to decode it)`,
        );
        material[slot] = null;
        continue;
      }
      const pixels = decodeTexture(renderer, texture, size.width, size.height, {
        encodeSrgb: texture.colorSpace === SRGBColorSpace,
      });
      const data = new DataTexture(pixels, size.width, size.height, RGBAFormat, UnsignedByteType);
      data.colorSpace = texture.colorSpace;
      data.flipY = false;
      data.wrapS = texture.wrapS;
      data.wrapT = texture.wrapT;
      data.magFilter = LinearFilter;
      data.minFilter = LinearMipmapLinearFilter;
      data.offset.copy(texture.offset);
      data.repeat.copy(texture.repeat);
      data.rotation = texture.rotation;
      data.center.copy(texture.center);
      data.channel = texture.channel;
      data.name = texture.name;
      data.needsUpdate = true;
      decoded.set(texture, data);
      plain = data;
    }
    material[slot] = plain;
  }
}

/** One line node per visible curve on a visible layer. */
function curveNodes(
  curves: readonly CurveRecord[],
  layersById: ReadonlyMap<string, GlbLayer>,
  frame: ModelFrame,
  axes: OrientationAxes,
): Group {
  const group = new Group();
  group.name = 'curves';
  const materials = new Map<string, MeshBasicMaterial>();
  for (const curve of curves) {
    const layer = layersById.get(curve.layerId);
    if (!curve.visible || layer?.visible === false) continue;
    const [r, g, b] = curve.color;
    const colour = new Color().setRGB(r, g, b, SRGBColorSpace);
    const hex = colour.getHexString(SRGBColorSpace);
    let material = materials.get(hex);
    if (!material) {
      // Unlit: lines have no normals to light (three's GLTFLoader reads it back as a LineBasicMaterial).
      material = new MeshBasicMaterial({ color: colour, name: `curve #${hex}` });
      materials.set(hex, material);
    }
    const { centre, positions } = relativePoints(curve);
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new Float32BufferAttribute(positions, 3));
    const line = curve.closed ? new LineLoop(geometry, material) : new Line(geometry, material);
    line.name = curve.id;
    line.position.set(centre[0], centre[1], centre[2]);
    const keys: [number, number, number][] = [];
    for (let k = 0; k < curve.keys.length; k += KEY_STRIDE) {
      keys.push([
        curve.keys[k] + frame.offset[0],
        curve.keys[k + 1] + frame.offset[1],
        curve.keys[k + 2] + frame.offset[2],
      ]);
    }
    const extras: CurveExtras = {
      id: curve.id,
      layer: layer?.name ?? curve.layerId,
      layerId: curve.layerId,
      color: [r, g, b],
      closed: curve.closed,
      keys,
      orientation: orientationJson(curveOrientation(curve.points, axes, meanKeyNormal(curve.keys))),
    };
    line.userData = { draw2vector: extras };
    group.add(line);
  }
  return group;
}

/**
 * A curve's points relative to their bounding-box centre (float64), as float32: a closed curve's repeated end
 * point is dropped (LINE_LOOP closes it), and a single point is doubled (a line strip needs two).
 */
function relativePoints(curve: CurveRecord): { centre: [number, number, number]; positions: Float32Array } {
  const p = curve.points;
  let n = p.length / 3;
  if (curve.closed && n > 1 && p[0] === p[3 * n - 3] && p[1] === p[3 * n - 2] && p[2] === p[3 * n - 1]) n--;
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) {
    for (let c = 0; c < 3; c++) {
      min[c] = Math.min(min[c], p[3 * i + c]);
      max[c] = Math.max(max[c], p[3 * i + c]);
    }
  }
  const centre: [number, number, number] = [(min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2];
  const count = Math.max(n, 2);
  const positions = new Float32Array(count * 3);
  for (let i = 0; i < count; i++) {
    const from = Math.min(i, n - 1);
    for (let c = 0; c < 3; c++) positions[3 * i + c] = p[3 * from + c] - centre[c];
  }
  return { centre, positions };
}
