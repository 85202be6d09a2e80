import {
  type AnyPixelFormat,
  BufferAttribute,
  BufferGeometry,
  DataTexture,
  Group,
  type InterleavedBufferAttribute,
  Line,
  LineLoop,
  LineSegments,
  type MagnificationTextureFilter,
  type Material,
  Mesh,
  MeshBasicMaterial,
  MeshStandardMaterial,
  type MinificationTextureFilter,
  Object3D,
  Points,
  Scene,
  type Side,
  Texture,
  type TextureDataType,
  TextureSource,
  Vector3,
  type Wrapping,
} from 'three';

/**
 * The export scene of the GLB export as plain data that a worker can receive (structured clone, buffers
 * transferred), so GLTFExporter runs off the main thread. It carries exactly what that scene holds and what the
 * exporter reads of it: nodes (Object3D, Group, Mesh, Line, LineLoop, LineSegments, Points) with their
 * transforms and userData; geometries; standard and unlit materials; data and image textures. Attributes,
 * geometries, images, textures and materials that the scene shares are shared by index, as the exporter
 * writes each shared one once. Every array is a copy: transferring it never detaches the app's own buffers.
 */
export interface ExportScenePayload {
  scene: NodePayload;
  attributes: AttributePayload[];
  geometries: GeometryPayload[];
  images: ImagePayload[];
  textures: TexturePayload[];
  materials: MaterialPayload[];
}

/** The object types the payload carries (`Object3D.type`; subclasses such as SkinnedMesh are refused). */
export type NodeKind = 'Scene' | 'Object3D' | 'Group' | 'Mesh' | 'Line' | 'LineLoop' | 'LineSegments' | 'Points';

type Vec2 = [number, number];
type Vec3 = [number, number, number];

export interface NodePayload {
  kind: NodeKind;
  name: string;
  visible: boolean;
  /** Local transform (parent space), as the exporter writes it with `trs`. */
  position: Vec3;
  quaternion: [number, number, number, number];
  scale: Vec3;
  pivot: Vec3 | null;
  /** JSON copy of `userData` (the exporter writes it as JSON extras). */
  userData: Record<string, unknown>;
  /** Indices into `geometries` and `materials` (meshes, lines and points). */
  geometry?: number;
  material?: number | number[];
  children: NodePayload[];
}

/** A typed array the exporter writes (its constructor gives the accessor's component type). */
export type AttributeArray =
  | Float32Array
  | Float64Array
  | Int8Array
  | Int16Array
  | Int32Array
  | Uint8Array
  | Uint8ClampedArray
  | Uint16Array
  | Uint32Array;

export interface AttributePayload {
  /** A compact copy (interleaved attributes are de-interleaved). */
  array: AttributeArray;
  itemSize: number;
  normalized: boolean;
}

export interface GeometryPayload {
  /** Attribute name → index into `attributes`, in the geometry's order (the exporter keeps it). */
  attributes: [string, number][];
  index: number | null;
  groups: { start: number; count: number; materialIndex?: number }[];
  userData: Record<string, unknown>;
}

/** Pixels of a data texture (a copy), or an image texture's image as a transferable ImageBitmap (a copy). */
export type ImagePayload =
  | { kind: 'data'; data: AttributeArray; width: number; height: number }
  | { kind: 'bitmap'; bitmap: ImageBitmap };

export interface TexturePayload {
  /** Index into `images`. */
  image: number;
  /** A DataTexture (pixels) or a plain Texture (image). */
  data: boolean;
  name: string;
  userData: Record<string, unknown>;
  format: AnyPixelFormat;
  type: TextureDataType;
  colorSpace: string;
  flipY: boolean;
  wrapS: Wrapping;
  wrapT: Wrapping;
  magFilter: MagnificationTextureFilter;
  minFilter: MinificationTextureFilter;
  offset: Vec2;
  repeat: Vec2;
  rotation: number;
  center: Vec2;
  channel: number;
}

/** The texture slots the payload carries (all that GLTFExporter writes of these materials). */
export const PAYLOAD_TEXTURE_SLOTS = [
  'map',
  'normalMap',
  'emissiveMap',
  'aoMap',
  'roughnessMap',
  'metalnessMap',
  'alphaMap',
  'lightMap',
  'bumpMap',
] as const;
export type PayloadTextureSlot = (typeof PAYLOAD_TEXTURE_SLOTS)[number];

export interface MaterialPayload {
  kind: 'MeshStandardMaterial' | 'MeshBasicMaterial';
  name: string;
  userData: Record<string, unknown>;
  /** Working-space (linear) RGB, as `Color.toArray()`. */
  color: Vec3;
  opacity: number;
  transparent: boolean;
  alphaTest: number;
  side: Side;
  vertexColors: boolean;
  wireframe: boolean;
  aoMapIntensity: number;
  /** Standard materials only. */
  emissive?: Vec3;
  emissiveIntensity?: number;
  roughness?: number;
  metalness?: number;
  normalScale?: Vec2;
  bumpScale?: number;
  /** Slot → index into `textures`. */
  maps: Partial<Record<PayloadTextureSlot, number>>;
}

/** The scene holds something the payload cannot carry: export it on the main thread instead. */
export class ScenePayloadUnsupportedError extends Error {
  constructor(message: string) {
    super(`Export scene payload: ${message}`);
    this.name = 'ScenePayloadUnsupportedError';
  }
}

const NODE_KINDS = new Set<string>([
  'Scene',
  'Object3D',
  'Group',
  'Mesh',
  'Line',
  'LineLoop',
  'LineSegments',
  'Points',
]);

type SlottedMaterial = Material &
  Partial<Record<PayloadTextureSlot, Texture | null>> & {
    color: { toArray(): number[] };
    vertexColors: boolean;
    wireframe: boolean;
    aoMapIntensity: number;
  };

/**
 * The scene as a payload, and the buffers and bitmaps to transfer with it (all copies made here). Async:
 * image textures become ImageBitmaps (`createImageBitmap`). Throws {@link ScenePayloadUnsupportedError} for
 * objects, materials or textures it does not carry (skinned or instanced meshes, morph targets, cameras,
 * lights, physical materials, compressed textures), naming the object.
 */
export async function sceneToPayload(scene: Scene): Promise<{ payload: ExportScenePayload; transfer: Transferable[] }> {
  const payload: Omit<ExportScenePayload, 'scene'> = {
    attributes: [],
    geometries: [],
    images: [],
    textures: [],
    materials: [],
  };
  const transfer: Transferable[] = [];
  const attributeIndex = new Map<BufferAttribute | InterleavedBufferAttribute, number>();
  const geometryIndex = new Map<BufferGeometry, number>();
  const imageIndex = new Map<unknown, number>();
  const textureIndex = new Map<Texture, number>();
  const materialIndex = new Map<Material, number>();
  const bitmaps: Promise<void>[] = [];

  const attribute = (a: BufferAttribute | InterleavedBufferAttribute): number => {
    let index = attributeIndex.get(a);
    if (index !== undefined) return index;
    const array = compactCopy(a);
    transfer.push(array.buffer);
    index = payload.attributes.push({ array, itemSize: a.itemSize, normalized: a.normalized }) - 1;
    attributeIndex.set(a, index);
    return index;
  };

  const geometry = (g: BufferGeometry, where: string): number => {
    let index = geometryIndex.get(g);
    if (index !== undefined) return index;
    if (Object.keys(g.morphAttributes).length > 0)
      throw new ScenePayloadUnsupportedError(`"${where}" has morph targets`);
    index =
      payload.geometries.push({
        attributes: Object.entries(g.attributes).map(([name, a]) => [name, attribute(a)]),
        index: g.index ? attribute(g.index) : null,
        groups: g.groups.map((group) => ({ ...group })),
        userData: jsonCopy(g.userData),
      }) - 1;
    geometryIndex.set(g, index);
    return index;
  };

  const image = (t: Texture, where: string): number => {
    const source = t.image as { data?: ArrayLike<number>; width: number; height: number } | null;
    if (!source) throw new ScenePayloadUnsupportedError(`a texture of "${where}" has no image`);
    let index = imageIndex.get(source);
    if (index !== undefined) return index;
    if (source.data !== undefined) {
      const data = (source.data as AttributeArray).slice();
      transfer.push(data.buffer);
      index = payload.images.push({ kind: 'data', data, width: source.width, height: source.height }) - 1;
    } else {
      if (typeof createImageBitmap === 'undefined')
        throw new ScenePayloadUnsupportedError(`"${where}" has an image texture and there is no createImageBitmap`);
      const entry: { kind: 'bitmap'; bitmap: ImageBitmap } = { kind: 'bitmap', bitmap: null as unknown as ImageBitmap };
      index = payload.images.push(entry) - 1;
      // A copy: the app keeps its own bitmap (transferring it would empty the model's texture).
      bitmaps.push(
        createImageBitmap(source as ImageBitmapSource).then(
          (bitmap) => {
            entry.bitmap = bitmap;
            transfer.push(bitmap);
          },
          (error: unknown) => {
            throw new ScenePayloadUnsupportedError(
              `a texture image of "${where}" cannot be copied (${(error as Error)?.message ?? error})`,
            );
          },
        ),
      );
    }
    imageIndex.set(source, index);
    return index;
  };

  const texture = (t: Texture, where: string): number => {
    let index = textureIndex.get(t);
    if (index !== undefined) return index;
    if ((t as { isCompressedTexture?: boolean }).isCompressedTexture)
      throw new ScenePayloadUnsupportedError(`"${where}" has a compressed texture`);
    index =
      payload.textures.push({
        image: image(t, where),
        data: (t as DataTexture).isDataTexture === true,
        name: t.name,
        userData: jsonCopy(t.userData),
        format: t.format,
        type: t.type,
        colorSpace: t.colorSpace,
        flipY: t.flipY,
        wrapS: t.wrapS,
        wrapT: t.wrapT,
        magFilter: t.magFilter,
        minFilter: t.minFilter,
        offset: [t.offset.x, t.offset.y],
        repeat: [t.repeat.x, t.repeat.y],
        rotation: t.rotation,
        center: [t.center.x, t.center.y],
        channel: t.channel,
      }) - 1;
    textureIndex.set(t, index);
    return index;
  };

  const material = (m: Material, where: string): number => {
    let index = materialIndex.get(m);
    if (index !== undefined) return index;
    if (m.type !== 'MeshStandardMaterial' && m.type !== 'MeshBasicMaterial')
      throw new ScenePayloadUnsupportedError(`"${where}" has a ${m.type}`);
    const s = m as SlottedMaterial;
    const maps: MaterialPayload['maps'] = {};
    for (const slot of PAYLOAD_TEXTURE_SLOTS) {
      const t = s[slot];
      if (t) maps[slot] = texture(t, where);
    }
    const out: MaterialPayload = {
      kind: m.type,
      name: m.name,
      userData: jsonCopy(m.userData),
      color: s.color.toArray() as Vec3,
      opacity: m.opacity,
      transparent: m.transparent,
      alphaTest: m.alphaTest,
      side: m.side,
      vertexColors: s.vertexColors,
      wireframe: s.wireframe,
      aoMapIntensity: s.aoMapIntensity,
      maps,
    };
    if (m.type === 'MeshStandardMaterial') {
      const standard = m as MeshStandardMaterial;
      out.emissive = standard.emissive.toArray() as Vec3;
      out.emissiveIntensity = standard.emissiveIntensity;
      out.roughness = standard.roughness;
      out.metalness = standard.metalness;
      out.normalScale = [standard.normalScale.x, standard.normalScale.y];
      out.bumpScale = standard.bumpScale;
    }
    index = payload.materials.push(out) - 1;
    materialIndex.set(m, index);
    return index;
  };

  const node = (o: Object3D): NodePayload => {
    const where = o.name || o.type;
    if (!NODE_KINDS.has(o.type)) throw new ScenePayloadUnsupportedError(`"${where}" is a ${o.type}`);
    const out: NodePayload = {
      kind: o.type as NodeKind,
      name: o.name,
      visible: o.visible,
      position: o.position.toArray(),
      quaternion: o.quaternion.toArray() as NodePayload['quaternion'],
      scale: o.scale.toArray(),
      pivot: o.pivot ? o.pivot.toArray() : null,
      userData: jsonCopy(o.userData),
      children: [],
    };
    const drawable = o as Mesh;
    if (drawable.geometry) {
      if (drawable.morphTargetInfluences && drawable.morphTargetInfluences.length > 0)
        throw new ScenePayloadUnsupportedError(`"${where}" has morph targets`);
      out.geometry = geometry(drawable.geometry, where);
      const materials = drawable.material;
      out.material = Array.isArray(materials)
        ? materials.map((m) => material(m, where))
        : material(materials as Material, where);
    }
    out.children = o.children.map(node);
    return out;
  };

  try {
    const root = node(scene);
    await Promise.all(bitmaps);
    return { payload: { scene: root, ...payload }, transfer };
  } catch (error) {
    // The copies made so far are nobody's: free their memory now.
    await Promise.allSettled(bitmaps);
    for (const image of payload.images) if (image.kind === 'bitmap') image.bitmap?.close();
    throw error;
  }
}

/** The scene a payload describes (new three.js objects; the payload's arrays and bitmaps become theirs). */
export function payloadToScene(payload: ExportScenePayload): Scene {
  const at = <T>(list: readonly T[], index: number, field: string): T => {
    const item = list[index];
    if (item === undefined) throw new Error(`Export scene payload: ${field} ${index} does not exist`);
    return item;
  };
  const attributes = payload.attributes.map((a) => new BufferAttribute(a.array, a.itemSize, a.normalized));
  const geometries = payload.geometries.map((g) => {
    const geometry = new BufferGeometry();
    for (const [name, index] of g.attributes) geometry.setAttribute(name, at(attributes, index, 'attribute'));
    if (g.index !== null) geometry.setIndex(at(attributes, g.index, 'attribute'));
    for (const group of g.groups) geometry.addGroup(group.start, group.count, group.materialIndex);
    geometry.userData = g.userData;
    return geometry;
  });
  // One TextureSource per image: textures sharing an image share it (the exporter writes it once).
  const sources = payload.images.map(
    (image) =>
      new TextureSource(
        image.kind === 'data' ? { data: image.data, width: image.width, height: image.height } : image.bitmap,
      ),
  );
  const textures = payload.textures.map((t) => {
    const texture = t.data ? new DataTexture() : new Texture();
    texture.source = at(sources, t.image, 'image');
    texture.name = t.name;
    texture.userData = t.userData;
    texture.format = t.format;
    texture.type = t.type;
    texture.colorSpace = t.colorSpace;
    texture.flipY = t.flipY;
    texture.wrapS = t.wrapS;
    texture.wrapT = t.wrapT;
    texture.magFilter = t.magFilter;
    texture.minFilter = t.minFilter;
    texture.offset.fromArray(t.offset);
    texture.repeat.fromArray(t.repeat);
    texture.rotation = t.rotation;
    texture.center.fromArray(t.center);
    texture.channel = t.channel;
    texture.needsUpdate = true;
    return texture;
  });
  const materials = payload.materials.map((m) => {
    const material = m.kind === 'MeshStandardMaterial' ? new MeshStandardMaterial() : new MeshBasicMaterial();
    material.name = m.name;
    material.userData = m.userData;
    material.color.fromArray(m.color);
    material.opacity = m.opacity;
    material.transparent = m.transparent;
    material.alphaTest = m.alphaTest;
    material.side = m.side;
    material.vertexColors = m.vertexColors;
    material.wireframe = m.wireframe;
    material.aoMapIntensity = m.aoMapIntensity;
    if (material instanceof MeshStandardMaterial) {
      if (m.emissive) material.emissive.fromArray(m.emissive);
      if (m.emissiveIntensity !== undefined) material.emissiveIntensity = m.emissiveIntensity;
      if (m.roughness !== undefined) material.roughness = m.roughness;
      if (m.metalness !== undefined) material.metalness = m.metalness;
      if (m.normalScale) material.normalScale.fromArray(m.normalScale);
      if (m.bumpScale !== undefined) material.bumpScale = m.bumpScale;
    }
    const slots = material as unknown as Record<PayloadTextureSlot, Texture | null>;
    for (const slot of PAYLOAD_TEXTURE_SLOTS) {
      const index = m.maps[slot];
      if (index === undefined) continue;
      if (!(slot in material)) throw new Error(`Export scene payload: a ${m.kind} has no ${slot}`);
      slots[slot] = at(textures, index, 'texture');
    }
    return material;
  });

  const node = (p: NodePayload, isRoot: boolean): Object3D => {
    if (isRoot !== (p.kind === 'Scene'))
      throw new Error(`Export scene payload: node "${p.name}" is a ${p.kind} ${isRoot ? 'at the root' : 'inside'}`);
    let object: Object3D;
    if (p.kind === 'Scene') object = new Scene();
    else if (p.kind === 'Object3D') object = new Object3D();
    else if (p.kind === 'Group') object = new Group();
    else {
      if (p.geometry === undefined || p.material === undefined)
        throw new Error(`Export scene payload: ${p.kind} "${p.name}" has no geometry or material`);
      const geometry = at(geometries, p.geometry, 'geometry');
      const material = Array.isArray(p.material)
        ? p.material.map((i) => at(materials, i, 'material'))
        : at(materials, p.material, 'material');
      if (p.kind === 'Mesh') object = new Mesh(geometry, material);
      else if (p.kind === 'Line') object = new Line(geometry, material);
      else if (p.kind === 'LineLoop') object = new LineLoop(geometry, material);
      else if (p.kind === 'LineSegments') object = new LineSegments(geometry, material);
      else if (p.kind === 'Points') object = new Points(geometry, material);
      else throw new Error(`Export scene payload: node "${p.name}" has the unknown kind ${p.kind as string}`);
    }
    object.name = p.name;
    object.visible = p.visible;
    object.position.fromArray(p.position);
    object.quaternion.fromArray(p.quaternion);
    object.scale.fromArray(p.scale);
    object.pivot = p.pivot ? new Vector3().fromArray(p.pivot) : null;
    object.userData = p.userData;
    for (const child of p.children) object.add(node(child, false));
    return object;
  };
  return node(payload.scene, true) as Scene;
}

/** A compact copy of an attribute's values, in its array type (interleaved ones de-interleaved, raw values). */
function compactCopy(a: BufferAttribute | InterleavedBufferAttribute): AttributeArray {
  if (!(a as InterleavedBufferAttribute).isInterleavedBufferAttribute) return (a.array as AttributeArray).slice();
  const { data, offset, itemSize, count } = a as InterleavedBufferAttribute;
  const source = data.array as AttributeArray;
  const out = new (source.constructor as new (length: number) => AttributeArray)(count * itemSize);
  for (let i = 0; i < count; i++) {
    for (let c = 0; c < itemSize; c++) out[i * itemSize + c] = source[i * data.stride + offset + c];
  }
  return out;
}

/** What the exporter writes of userData: its JSON (nothing when it does not serialize, as the exporter skips it). */
function jsonCopy(userData: Record<string, unknown>): Record<string, unknown> {
  try {
    return JSON.parse(JSON.stringify(userData)) as Record<string, unknown>;
  } catch {
    return {};
  }
}
