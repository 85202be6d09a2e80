/**
 * Which reader a model file needs, from its name and its first bytes. The name decides when it
 * has a known extension (so a corrupt .glb is reported as a corrupt GLB, not as "unknown"); the
 * content is sniffed otherwise, because URLs often have no extension.
 */
export type ModelFormat = 'glb' | 'gltf' | 'obj' | 'ply';

export const SUPPORTED_EXTENSIONS: readonly string[] = ['.glb', '.gltf', '.obj', '.ply'];

/** Extensions that may accompany a main model file (materials, textures, external buffers). */
const COMPANION_EXTENSIONS = ['.mtl', '.bin', '.png', '.jpg', '.jpeg', '.webp', '.ktx2', '.bmp', '.tga', '.gif'];

export function extensionOf(fileName: string): string {
  const clean = fileName.split(/[?#]/)[0];
  const slash = clean.lastIndexOf('/');
  const base = clean.slice(slash + 1);
  const dot = base.lastIndexOf('.');
  return dot > 0 ? base.slice(dot).toLowerCase() : '';
}

export function isCompanionFile(fileName: string): boolean {
  return COMPANION_EXTENSIONS.includes(extensionOf(fileName));
}

export function isModelFile(fileName: string): boolean {
  return SUPPORTED_EXTENSIONS.includes(extensionOf(fileName));
}

export function detectModelFormat(fileName: string, head: Uint8Array): ModelFormat | null {
  const ext = extensionOf(fileName);
  if (ext === '.glb') return 'glb';
  if (ext === '.gltf') return 'gltf';
  if (ext === '.obj') return 'obj';
  if (ext === '.ply') return 'ply';
  return sniff(head);
}

function sniff(head: Uint8Array): ModelFormat | null {
  const text = asciiPrefix(head, 512);
  if (text.startsWith('glTF')) return 'glb';
  if (text.startsWith('ply')) return 'ply';
  const trimmed = text.trimStart();
  if (trimmed.startsWith('{') && trimmed.includes('"asset"')) return 'gltf';
  if (/^(#.*\n|\s*\n)*\s*(v|vn|vt|o|g|mtllib|usemtl|s)\s/m.test(text) && /^v\s/m.test(text)) return 'obj';
  return null;
}

function asciiPrefix(bytes: Uint8Array, max: number): string {
  let s = '';
  const n = Math.min(bytes.length, max);
  for (let i = 0; i < n; i++) s += String.fromCharCode(bytes[i]);
  return s;
}
