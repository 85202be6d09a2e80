import { randomBytes } from 'node:crypto';
import { readFile, realpath, rename, rm, stat, writeFile } from 'node:fs/promises';
import { basename, dirname, isAbsolute, join, relative, resolve, sep } from 'node:path';
import { classifyReference } from '../core/files/resourceUri';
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
 * A model file as a `loadModel` source. A .gltf's external buffers (.bin) are read from its folder (or below,
 * see {@link companionPath}) and given as companion files; images are not (the CLI skips textures unless
 * `nodeTextures.ts` reads them), nor an OBJ's MTL (colours only).
 */
export async function readModelSource(path: string): Promise<Extract<ModelSource, { kind: 'bytes' }>> {
  const bytes = await readBinary(path);
  const companions = new Map<string, Blob>();
  if (extensionOf(path) === '.gltf') {
    for (const uri of gltfBufferUris(bytes)) {
      if (uri.startsWith('data:')) continue; // GLTFLoader decodes data URIs itself
      const companion = await companionPath(path, uri, 'its buffer', { uriEncoded: true });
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
 * The file a model's companion reference names (a .gltf's buffer or image, an OBJ's MTL, an MTL's texture),
 * which must lie in the model's folder or below: absolute paths, `..` leading out of it (also through a
 * symbolic link) and URLs (http:, file:, …) are refused with a CliError naming the reference, so that a model
 * file cannot make the CLI read or fetch anything else. `what` names the referrer ("its buffer", "the
 * texture of material "Rock""). glTF URIs are percent-encoded (`uriEncoded`); OBJ and MTL paths are not.
 * Backslashes count as separators, as Windows exporters write them. The reference is relative to `from` (an
 * MTL's folder for its textures; default the model's folder).
 */
export async function companionPath(
  modelPath: string,
  reference: string,
  what: string,
  { uriEncoded, from }: { uriEncoded: boolean; from?: string },
): Promise<string> {
  const folder = dirname(resolve(modelPath));
  const refuse = (problem: string) =>
    new CliError(
      `${modelPath}: ${what} is "${reference}", ${problem}: only files in the model's folder (${folder}) and below are read`,
    );
  const kind = classifyReference(reference);
  if (kind.kind === 'absolute') throw refuse('an absolute path');
  if (kind.kind === 'scheme' || kind.kind === 'data')
    throw refuse(`a URL (${kind.kind === 'data' ? 'data' : kind.scheme}:)`);
  let relativePath = reference;
  if (uriEncoded) {
    try {
      relativePath = decodeURIComponent(reference.split(/[?#]/)[0]);
    } catch {
      throw new CliError(`${modelPath}: ${what} is "${reference}", which is not a valid URI (bad % escape)`);
    }
  }
  relativePath = relativePath.replace(/\\/g, '/');
  if (isAbsolute(relativePath)) throw refuse('an absolute path');
  const target = resolve(from ?? folder, relativePath);
  if (!isInside(folder, target)) throw refuse("outside the model's folder");
  // A link inside the folder may point out of it. A missing file is left for the reader to report.
  const [realFolder, realTarget] = await Promise.all([realpath(folder), realpath(target).catch(() => null)]);
  if (realTarget !== null && !isInside(realFolder, realTarget))
    throw refuse(`a link to ${realTarget}, outside the model's folder`);
  return target;
}

function isInside(folder: string, path: string): boolean {
  const r = relative(folder, path);
  return r !== '' && r !== '..' && !r.startsWith(`..${sep}`) && !isAbsolute(r);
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

/** The buffer URIs of a glTF JSON file (none when it does not parse: loadModel then says why). */
function gltfBufferUris(bytes: ArrayBuffer): string[] {
  try {
    const json = JSON.parse(new TextDecoder().decode(bytes)) as { buffers?: { uri?: unknown }[] };
    return (json.buffers ?? []).map((b) => b.uri).filter((uri): uri is string => typeof uri === 'string');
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
