import { classifyFile, SNIFF_BYTES, splitDrop } from '../core/files/classifyFile';

/** Sorts dropped or picked files into drawings to open and model files, by name and first bytes. */
export async function routeFiles(files: readonly File[]) {
  const roles = await Promise.all(
    files.map(async (f) => classifyFile(f.name, new Uint8Array(await f.slice(0, SNIFF_BYTES).arrayBuffer()))),
  );
  return splitDrop(files, roles);
}
