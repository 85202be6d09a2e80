import type { Material, Mesh, Object3D, Texture } from 'three';

/**
 * Frees what a model holds outside the JS heap: GPU buffers and textures (dispose), the decoded images
 * behind its textures (ImageBitmap.close, else they live until a GC), and the BVH. For the model a newer
 * one replaced, and for one loaded but superseded or refused before it was ever shown.
 */
export function disposeModelTree(root: Object3D): void {
  const materials = new Set<Material>();
  root.traverse((o) => {
    const mesh = o as Mesh;
    if (!mesh.isMesh) return;
    mesh.geometry.boundsTree = undefined;
    mesh.geometry.dispose();
    for (const m of Array.isArray(mesh.material) ? mesh.material : [mesh.material]) materials.add(m);
  });
  for (const m of materials) {
    for (const value of Object.values(m)) if ((value as Texture)?.isTexture) disposeTexture(value as Texture);
    m.dispose();
  }
}

function disposeTexture(texture: Texture): void {
  texture.dispose();
  const image: unknown = texture.image;
  // Clones share one image (GLTFLoader clones a texture used twice); close() is harmless twice.
  if (typeof ImageBitmap !== 'undefined' && image instanceof ImageBitmap) image.close();
}
