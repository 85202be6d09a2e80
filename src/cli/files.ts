import { randomBytes } from 'node:crypto';
import { readFile, rename, rm, stat, writeFile } from 'node:fs/promises';
import { basename, dirname, join, resolve } from 'node:path';
import { extensionOf } from '../core/model/modelFormat';
import type { ModelSource } from '../scene/loading/loadModel';
import { CliError } from './errors';

/** A text file's contents (UTF-8), or a CliError naming the file. */
export async function readTextFile(path: string): Promise<string> {
  try {
    return await readFile(path, 'utf8');
  } catch (error) {
    throw new CliError(`${path}: ${fsProblem(error, 'read')}`);
  }
}

/**
 * A model file as a `loadModel` source. A .gltf's external buffers (.bin) are read from its folder and
 * given as companion files; images are not (the CLI skips textures), nor an OBJ's MTL (colours only).
 */
export async function readModelSource(path: string): Promise<Extract<ModelSource, { kind: 'bytes' }>> {
  const bytes = await readBinary(path);
  const companions = new Map<string, Blob>();
  if (extensionOf(path) === '.gltf') {
    for (const uri of gltfBufferUris(bytes)) {
      const companion = resolve(dirname(path), decodeURIComponent(uri));
      try {
        companions.set(basename(companion), new Blob([await readFile(companion)]));
      } catch (error) {
        throw new CliError(
          `${path}: its buffer "${uri}" could not be read (${companion}: ${fsProblem(error, 'read')})`,
        );
      }
    }
  }
  return { kind: 'bytes', name: basename(path), bytes, companions };
}

/**
 * Writes `text` to `path` through a temporary file in the same folder and a rename, so that a failure
 * leaves no half-written file and an existing file is replaced only by a complete one.
 */
export async function writeFileAtomic(path: string, text: string): Promise<void> {
  const temporary = join(dirname(path), `.${basename(path)}.${process.pid}.${randomBytes(4).toString('hex')}.tmp`);
  try {
    if ((await stat(path).catch(() => null))?.isDirectory()) throw new CliError(`${path}: is a folder, not a file`);
    await writeFile(temporary, text, { flag: 'wx' });
    await rename(temporary, path);
  } catch (error) {
    await rm(temporary, { force: true });
    if (error instanceof CliError) throw error;
    throw new CliError(`${path}: ${fsProblem(error, 'write')}`);
  }
}

async function readBinary(path: string): Promise<ArrayBuffer> {
  try {
    const buffer = await readFile(path);
    // A Buffer may be a view into a shared pool: hand the loader an ArrayBuffer of its own.
    return buffer.buffer.slice(buffer.byteOffset, buffer.byteOffset + buffer.byteLength) as ArrayBuffer;
  } catch (error) {
    throw new CliError(`${path}: ${fsProblem(error, 'read')}`);
  }
}

/** The relative buffer URIs of a glTF JSON file (none when it does not parse: loadModel then says why). */
function gltfBufferUris(bytes: ArrayBuffer): string[] {
  try {
    const json = JSON.parse(new TextDecoder().decode(bytes)) as { buffers?: { uri?: unknown }[] };
    return (json.buffers ?? [])
      .map((b) => b.uri)
      .filter((uri): uri is string => typeof uri === 'string' && !/^[a-z][a-z0-9+.-]*:/i.test(uri));
  } catch {
    return [];
  }
}

/** What went wrong with a file, in words, from a Node fs error. */
export function fsProblem(error: unknown, action: 'read' | 'write'): string {
  const code = (error as { code?: string }).code;
  switch (code) {
    case 'ENOENT':
      return action === 'read'
        ? 'no such file'
        : `cannot be written: the folder ${dirname(String((error as { path?: string }).path ?? ''))} does not exist`;
    case 'EISDIR':
      return 'is a folder, not a file';
    case 'EACCES':
    case 'EPERM':
      return `permission denied (cannot ${action} it)`;
    case 'ENOSPC':
      return 'cannot be written: the disk is full';
    default:
      return `cannot be ${action === 'read' ? 'read' : 'written'} (${error instanceof Error ? error.message : String(error)})`;
  }
}
