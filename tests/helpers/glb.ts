/**
 * A minimal glTF 2.0 writer for test fixtures and benchmark models: one buffer, float32
 * positions (optional normals and UVs), uint32 indices, one node per mesh with an optional
 * translation. Written from the spec (https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html).
 */
export interface FixtureMesh {
  positions: Float32Array;
  index?: Uint32Array;
  normals?: Float32Array;
  uvs?: Float32Array;
  translation?: [number, number, number];
  name?: string;
  /** A base-colour texture: PNG/JPEG bytes, or KTX2 (then written with KHR_texture_basisu). */
  texture?: { mimeType: 'image/png' | 'image/jpeg' | 'image/ktx2'; bytes: Uint8Array };
}

export function buildGltf(meshes: FixtureMesh[]): { json: Record<string, unknown>; bin: Uint8Array } {
  const chunks: Uint8Array[] = [];
  let byteLength = 0;
  const bufferViews: Record<string, unknown>[] = [];
  const accessors: Record<string, unknown>[] = [];
  const addView = (array: Float32Array | Uint32Array | Uint8Array, target?: number) => {
    const bytes = new Uint8Array(array.buffer, array.byteOffset, array.byteLength);
    bufferViews.push({ buffer: 0, byteOffset: byteLength, byteLength: bytes.length, ...(target ? { target } : {}) });
    chunks.push(bytes);
    byteLength += bytes.length;
    const pad = (4 - (byteLength % 4)) % 4;
    if (pad) {
      chunks.push(new Uint8Array(pad));
      byteLength += pad;
    }
    return bufferViews.length - 1;
  };
  const addAccessor = (array: Float32Array | Uint32Array, type: string, size: number, withBounds: boolean) => {
    const view = addView(array, array instanceof Uint32Array ? 34963 : 34962);
    const accessor: Record<string, unknown> = {
      bufferView: view,
      componentType: array instanceof Uint32Array ? 5125 : 5126,
      count: array.length / size,
      type,
    };
    if (withBounds) {
      const min = [Infinity, Infinity, Infinity];
      const max = [-Infinity, -Infinity, -Infinity];
      for (let i = 0; i < array.length; i++) {
        min[i % 3] = Math.min(min[i % 3], array[i]);
        max[i % 3] = Math.max(max[i % 3], array[i]);
      }
      accessor.min = min;
      accessor.max = max;
    }
    accessors.push(accessor);
    return accessors.length - 1;
  };
  const images: Record<string, unknown>[] = [];
  const textures: Record<string, unknown>[] = [];
  const materials: Record<string, unknown>[] = [];
  let usesBasisu = false;
  const gltfMeshes = meshes.map((m, i) => {
    const attributes: Record<string, number> = { POSITION: addAccessor(m.positions, 'VEC3', 3, true) };
    if (m.normals) attributes.NORMAL = addAccessor(m.normals, 'VEC3', 3, false);
    if (m.uvs) attributes.TEXCOORD_0 = addAccessor(m.uvs, 'VEC2', 2, false);
    const primitive: Record<string, unknown> = { attributes, mode: 4 };
    if (m.index) primitive.indices = addAccessor(m.index, 'SCALAR', 1, false);
    if (m.texture) {
      images.push({ bufferView: addView(m.texture.bytes), mimeType: m.texture.mimeType });
      const isKtx2 = m.texture.mimeType === 'image/ktx2';
      usesBasisu ||= isKtx2;
      textures.push(
        isKtx2 ? { extensions: { KHR_texture_basisu: { source: images.length - 1 } } } : { source: images.length - 1 },
      );
      materials.push({ pbrMetallicRoughness: { baseColorTexture: { index: textures.length - 1 }, metallicFactor: 0 } });
      primitive.material = materials.length - 1;
    }
    return { name: m.name ?? `mesh${i}`, primitives: [primitive] };
  });
  const nodes = meshes.map((m, i) => (m.translation ? { mesh: i, translation: m.translation } : { mesh: i }));
  const json = {
    asset: { version: '2.0', generator: 'draw2vector test fixture' },
    scene: 0,
    scenes: [{ nodes: nodes.map((_, i) => i) }],
    nodes,
    meshes: gltfMeshes,
    accessors,
    bufferViews,
    buffers: [{ byteLength }],
    ...(images.length ? { images, textures, materials } : {}),
    ...(usesBasisu ? { extensionsUsed: ['KHR_texture_basisu'], extensionsRequired: ['KHR_texture_basisu'] } : {}),
  };
  const bin = new Uint8Array(byteLength);
  let offset = 0;
  for (const c of chunks) {
    bin.set(c, offset);
    offset += c.length;
  }
  return { json, bin };
}

/** Packs glTF JSON and its binary buffer into a GLB container. */
export function buildGlb(meshes: FixtureMesh[]): ArrayBuffer {
  const { json, bin } = buildGltf(meshes);
  const jsonBytes = new TextEncoder().encode(JSON.stringify(json));
  const jsonPadded = jsonBytes.length + ((4 - (jsonBytes.length % 4)) % 4);
  const total = 12 + 8 + jsonPadded + 8 + bin.length;
  const out = new ArrayBuffer(total);
  const view = new DataView(out);
  const bytes = new Uint8Array(out);
  view.setUint32(0, 0x46546c67, true); // 'glTF'
  view.setUint32(4, 2, true);
  view.setUint32(8, total, true);
  view.setUint32(12, jsonPadded, true);
  view.setUint32(16, 0x4e4f534a, true); // 'JSON'
  bytes.set(jsonBytes, 20);
  bytes.fill(0x20, 20 + jsonBytes.length, 20 + jsonPadded);
  view.setUint32(20 + jsonPadded, bin.length, true);
  view.setUint32(24 + jsonPadded, 0x004e4942, true); // 'BIN\0'
  bytes.set(bin, 28 + jsonPadded);
  return out;
}
