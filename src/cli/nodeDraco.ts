import type { DataType, DecoderModule } from 'draco3dgltf';
import draco3d from 'draco3dgltf';
import { BufferAttribute, BufferGeometry } from 'three';

/**
 * Draco decoding for GLTFLoader in Node. three's DRACOLoader runs the decoder in browser Workers it builds
 * from a fetched script, which Node has not; this stands in for it with Google's `draco3dgltf` package (the
 * Draco build for glTF's KHR_draco_mesh_compression, with its .wasm in node_modules), decoding in-process.
 * GLTFLoader only calls `preload()` and `decodeDracoFile()`; the decoding follows DRACOLoader's worker.
 */
export class NodeDracoDecoder {
  private module: Promise<DecoderModule> | null = null;

  /** Starts compiling the decoder; GLTFLoader calls it when a file uses the extension. */
  preload(): this {
    this.load();
    return this;
  }

  /** DRACOLoader's signature: attribute unique ids and typed-array names per three attribute name. */
  decodeDracoFile(
    buffer: ArrayBuffer,
    callback: (geometry: BufferGeometry) => void,
    attributeIDs: Record<string, number>,
    attributeTypes: Record<string, string>,
    _vertexColorSpace?: string,
    onError: (error: unknown) => void = () => {},
  ): Promise<void> {
    return this.decode(buffer, attributeIDs, attributeTypes).then(callback, onError);
  }

  dispose(): void {}

  /** Decodes one Draco mesh whose attributes are named by glTF's unique ids. */
  async decode(
    buffer: ArrayBuffer,
    attributeIDs: Record<string, number>,
    attributeTypes: Record<string, string>,
  ): Promise<BufferGeometry> {
    const draco = await this.load();
    const decoder = new draco.Decoder();
    const input = new draco.DecoderBuffer();
    const mesh = new draco.Mesh();
    try {
      const bytes = new Int8Array(buffer);
      input.Init(bytes, bytes.byteLength);
      if (decoder.GetEncodedGeometryType(input) !== draco.TRIANGULAR_MESH) {
        throw new Error('the Draco data is not a triangle mesh (point clouds cannot be drawn on)');
      }
      const status = decoder.DecodeBufferToMesh(input, mesh);
      if (!status.ok() || mesh.ptr === 0) throw new Error(`Draco decoding failed: ${status.error_msg()}`);

      const geometry = new BufferGeometry();
      for (const [name, id] of Object.entries(attributeIDs)) {
        const Type = TYPED_ARRAYS[attributeTypes[name]];
        if (!Type) throw new Error(`Draco attribute "${name}" has an unsupported type ${attributeTypes[name]}`);
        const attribute = decoder.GetAttributeByUniqueId(mesh, id);
        const itemSize = attribute.num_components();
        const count = mesh.num_points();
        const byteLength = count * itemSize * Type.BYTES_PER_ELEMENT;
        const ptr = draco._malloc(byteLength);
        try {
          decoder.GetAttributeDataArrayForAllPoints(mesh, attribute, dataType(draco, Type), byteLength, ptr);
          const array = new Type(draco.HEAPF32.buffer as ArrayBuffer, ptr, byteLength / Type.BYTES_PER_ELEMENT).slice();
          geometry.setAttribute(name, new BufferAttribute(array, itemSize));
        } finally {
          draco._free(ptr);
        }
      }

      const indexCount = mesh.num_faces() * 3;
      const ptr = draco._malloc(indexCount * 4);
      try {
        decoder.GetTrianglesUInt32Array(mesh, indexCount * 4, ptr);
        geometry.setIndex(new BufferAttribute(new Uint32Array(draco.HEAPF32.buffer, ptr, indexCount).slice(), 1));
      } finally {
        draco._free(ptr);
      }
      return geometry;
    } finally {
      draco.destroy(mesh);
      draco.destroy(input);
      draco.destroy(decoder);
    }
  }

  private load(): Promise<DecoderModule> {
    this.module ??= draco3d.createDecoderModule({});
    return this.module;
  }
}

type TypedArrayConstructor =
  | Float32ArrayConstructor
  | Int8ArrayConstructor
  | Int16ArrayConstructor
  | Int32ArrayConstructor
  | Uint8ArrayConstructor
  | Uint16ArrayConstructor
  | Uint32ArrayConstructor;

const TYPED_ARRAYS: Record<string, TypedArrayConstructor> = {
  Float32Array,
  Int8Array,
  Int16Array,
  Int32Array,
  Uint8Array,
  Uint16Array,
  Uint32Array,
};

function dataType(draco: DecoderModule, Type: TypedArrayConstructor): DataType {
  switch (Type) {
    case Int8Array:
      return draco.DT_INT8;
    case Int16Array:
      return draco.DT_INT16;
    case Int32Array:
      return draco.DT_INT32;
    case Uint8Array:
      return draco.DT_UINT8;
    case Uint16Array:
      return draco.DT_UINT16;
    case Uint32Array:
      return draco.DT_UINT32;
    default:
      return draco.DT_FLOAT32;
  }
}
