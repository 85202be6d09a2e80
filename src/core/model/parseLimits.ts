/**
 * The model loaders' limits. Each is checked against what a file *declares* (its size, a PLY header's
 * element counts, a glTF accessor's count, an image header's width and height) before anything is allocated
 * for it, so that a hostile or broken file is refused with a message instead of exhausting the tab's memory
 * (a HoloLens 2 has about 2 GiB for a page) or hanging it. The README's "Bad input" lists them.
 */

/** Browsers cap one ArrayBuffer at about 2 GiB; refuse earlier with a message instead of crashing. */
export const MAX_FILE_BYTES = 1.5 * 1024 ** 3;

/** Beyond this the BVH and GPU buffers exceed what a HoloLens 2 or a typical tab can hold. */
export const MAX_TRIANGLES = 30_000_000;

/** A triangle soup of the largest model has three vertices per triangle. */
export const MAX_VERTICES = 3 * MAX_TRIANGLES;

/** Elements of one glTF accessor: the index list of the largest model. */
export const MAX_ACCESSOR_COUNT = 3 * MAX_TRIANGLES;

/**
 * What a glTF file may make the loader allocate beyond its own bytes, all accessors together: accessors
 * without a buffer view (zero-filled) or with sparse values (a copy), and meshopt-compressed buffer views
 * (decoded into new memory). Their sizes come from declared counts, which cost the file nothing to write.
 */
export const MAX_ALLOCATED_BYTES = 1024 ** 3;

/** The widest texture a WebGL 2 GPU takes (HoloLens 2 and desktop GPUs alike). */
export const MAX_IMAGE_EDGE = 16384;

/** 128 Mpixels: 512 MiB decoded as RGBA8, a quarter of what a HoloLens 2 page may use. */
export const MAX_IMAGE_PIXELS = 128 * 1024 * 1024;

/** glTF scenes: real files have one or a few; GLTFLoader builds every one of them. */
export const MAX_GLTF_SCENES = 1_000;

/** glTF nodes: each becomes an Object3D (about 1 KB); tiled scans have thousands. */
export const MAX_GLTF_NODES = 200_000;

/** glTF mesh primitives: each becomes a mesh with its own BVH and paint targets. */
export const MAX_GLTF_PRIMITIVES = 100_000;

/** `n` with thousands separators, for limit messages. */
export function count(n: number): string {
  return n.toLocaleString('en-US');
}
