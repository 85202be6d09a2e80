/**
 * Types for the npm package `xatlas-web` 0.1.0 (an Emscripten/embind build of xatlas, no types of
 * its own). Only what src/workers/xatlasRuntime.ts uses; offsets are byte addresses in the heap.
 */
declare module 'xatlas-web' {
  export interface XatlasMeshBuffers {
    meshId: number;
    /** The input index buffer. This build declares it as UInt16: write Uint16 values here. */
    indexOffset: number;
    positionOffset: number;
    normalOffset: number;
    uvOffset: number;
  }

  export interface XatlasOutputBuffers {
    newVertexCount: number;
    newIndexCount: number;
    /** Uint32 output indices, same triangle order and count as the input. */
    indexOffset: number;
    /** Uint32 per output vertex: the input vertex it comes from ("xref"). */
    originalIndexOffset: number;
    /** Float32 u, v per output vertex, normalized by the atlas width and height separately. */
    uvOffset: number;
  }

  export interface XatlasModule {
    HEAPU8: Uint8Array;
    HEAPU16: Uint16Array;
    HEAPU32: Uint32Array;
    HEAPF32: Float32Array;
    createAtlas(): void;
    createMesh(vertexCount: number, indexCount: number, normals: boolean, uvs: boolean): XatlasMeshBuffers;
    /** 0 on success, else an xatlas AddMeshError. */
    addMesh(): number;
    generateAtlas(): void;
    getMeshData(meshId: number): XatlasOutputBuffers;
    destroyAtlas(): void;
  }

  export interface XatlasModuleArg {
    instantiateWasm?(
      imports: WebAssembly.Imports,
      receiveInstance: (instance: WebAssembly.Instance) => void,
    ): WebAssembly.Exports | Record<string, never>;
    print?(text: string): void;
    printErr?(text: string): void;
  }

  const createXatlasModule: (moduleArg?: XatlasModuleArg) => XatlasModule;
  export default createXatlasModule;
}
