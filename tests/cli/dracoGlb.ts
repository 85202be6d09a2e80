import draco3d from 'draco3dgltf';
import type { IndexedMesh } from '../helpers/meshes';

/**
 * A GLB whose one mesh is Draco-compressed (KHR_draco_mesh_compression), encoded with draco3dgltf's own
 * encoder, optionally with a PNG base-colour texture: a small stand-in for the Draco scans.
 */
export async function buildDracoGlb(mesh: IndexedMesh, texturePng?: Uint8Array): Promise<ArrayBuffer> {
  const module = await draco3d.createEncoderModule({});
  const builder = new module.MeshBuilder();
  const dracoMesh = new module.Mesh();
  const encoder = new module.Encoder();
  const out = new module.DracoInt8Array();
  let draco: Uint8Array;
  let positionId: number;
  try {
    builder.AddFacesToMesh(dracoMesh, mesh.index.length / 3, mesh.index);
    positionId = builder.AddFloatAttribute(dracoMesh, module.POSITION, mesh.positions.length / 3, 3, mesh.positions);
    encoder.SetAttributeQuantization(module.POSITION, 16);
    const length = encoder.EncodeMeshToDracoBuffer(dracoMesh, out);
    if (length <= 0) throw new Error('Draco encoding failed');
    draco = new Uint8Array(length);
    for (let i = 0; i < length; i++) draco[i] = out.GetValue(i) & 0xff;
  } finally {
    module.destroy(out);
    module.destroy(encoder);
    module.destroy(dracoMesh);
    module.destroy(builder);
  }

  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  mesh.positions.forEach((v, i) => {
    min[i % 3] = Math.min(min[i % 3], v);
    max[i % 3] = Math.max(max[i % 3], v);
  });
  const chunks = [draco, ...(texturePng ? [texturePng] : [])];
  const bufferViews: { buffer: number; byteOffset: number; byteLength: number }[] = [];
  let byteLength = 0;
  for (const chunk of chunks) {
    bufferViews.push({ buffer: 0, byteOffset: byteLength, byteLength: chunk.length });
    byteLength += chunk.length + ((4 - (chunk.length % 4)) % 4);
  }
  const primitive: Record<string, unknown> = {
    attributes: { POSITION: 0 },
    indices: 1,
    mode: 4,
    extensions: { KHR_draco_mesh_compression: { bufferView: 0, attributes: { POSITION: positionId } } },
  };
  if (texturePng) primitive.material = 0;
  const json = {
    asset: { version: '2.0', generator: 'draw2vector CLI test' },
    extensionsUsed: ['KHR_draco_mesh_compression'],
    extensionsRequired: ['KHR_draco_mesh_compression'],
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0 }],
    meshes: [{ name: 'draco', primitives: [primitive] }],
    accessors: [
      { componentType: 5126, count: mesh.positions.length / 3, type: 'VEC3', min, max },
      { componentType: 5125, count: mesh.index.length, type: 'SCALAR' },
    ],
    bufferViews,
    buffers: [{ byteLength }],
    ...(texturePng
      ? {
          images: [{ bufferView: 1, mimeType: 'image/png' }],
          textures: [{ source: 0 }],
          materials: [{ pbrMetallicRoughness: { baseColorTexture: { index: 0 }, metallicFactor: 0 } }],
        }
      : {}),
  };
  const bin = new Uint8Array(byteLength);
  for (let i = 0; i < chunks.length; i++) bin.set(chunks[i], bufferViews[i].byteOffset);
  return packGlb(json, bin);
}

/** The GLB container: header, JSON chunk (space-padded), BIN chunk. */
function packGlb(json: unknown, bin: Uint8Array): ArrayBuffer {
  const text = new TextEncoder().encode(JSON.stringify(json));
  const jsonLength = text.length + ((4 - (text.length % 4)) % 4);
  const total = 12 + 8 + jsonLength + 8 + bin.length;
  const out = new ArrayBuffer(total);
  const view = new DataView(out);
  const bytes = new Uint8Array(out);
  view.setUint32(0, 0x46546c67, true); // 'glTF'
  view.setUint32(4, 2, true);
  view.setUint32(8, total, true);
  view.setUint32(12, jsonLength, true);
  view.setUint32(16, 0x4e4f534a, true); // 'JSON'
  bytes.set(text, 20);
  bytes.fill(0x20, 20 + text.length, 20 + jsonLength);
  view.setUint32(20 + jsonLength, bin.length, true);
  view.setUint32(24 + jsonLength, 0x004e4942, true); // 'BIN\0'
  bytes.set(bin, 28 + jsonLength);
  return out;
}
