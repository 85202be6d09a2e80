/**
 * ZIP archives for the export bundle (`Export all`) and for reading one back (`Open drawing…`). Writing is
 * fflate's; reading parses the central directory here so that every size, name and offset is checked before
 * a byte is inflated, and inflates each entry with fflate's streaming {@link Inflate} into a buffer of the
 * size the directory states, refusing the entry the moment it produces more: a header can lie.
 *
 * Refused (a {@link BundleError} naming the file and the problem): more than `maxEntries` entries, more than
 * `maxTotalBytes` uncompressed in all, an entry above `ratioFreeBytes` that expands more than `maxRatio`
 * times, names that are absolute, hold `..`, `.`, empty segments, backslashes or control characters,
 * duplicate names, overlapping entries, symbolic links, encryption, ZIP64, split archives, compression other
 * than stored and deflate, and truncated or corrupt data (bounds, local headers, CRC-32).
 *
 * Pure: no DOM, runs in Node and in workers.
 */
import { Inflate, Zip, ZipDeflate, ZipPassThrough } from 'fflate';

/** A refused or unreadable archive. The message starts with the file name: `drawing.zip: entry "a.bin" …`. */
export class BundleError extends Error {
  override name = 'BundleError';
  constructor(
    readonly fileName: string,
    readonly problem: string,
  ) {
    super(`${fileName}: ${problem}`);
  }
}

/** What {@link readZip} accepts. */
export interface ZipLimits {
  /** Most entries (directories included). */
  maxEntries: number;
  /** Most uncompressed bytes, all entries together. */
  maxTotalBytes: number;
  /** Largest uncompressed / compressed ratio of an entry larger than `ratioFreeBytes`. */
  maxRatio: number;
  /** Entries up to this many uncompressed bytes may have any ratio (a small CSV of zeros is fine). */
  ratioFreeBytes: number;
}

const MiB = 1024 * 1024;

/** Limits for a drawing bundle: far above any real export, far below what would exhaust a tab's memory. */
export const DEFAULT_ZIP_LIMITS: Readonly<ZipLimits> = Object.freeze({
  maxEntries: 1000,
  maxTotalBytes: 512 * MiB,
  maxRatio: 100,
  ratioFreeBytes: 1 * MiB,
});

/** One file of an archive: its path inside the archive ("/"-separated, relative) and its bytes or UTF-8 text. */
export interface ZipEntry {
  name: string;
  data: Uint8Array | string;
}

/** Called as the archive grows: input bytes compressed so far, of all input bytes. */
export type ZipProgress = (doneBytes: number, totalBytes: number) => void;

/** Extensions of formats that are compressed already; deflating them again costs time and saves nothing. */
const STORED_EXTENSIONS = new Set(['png', 'jpg', 'jpeg', 'webp', 'ktx2', 'glb', 'zip', 'gz']);

/** Input is fed to the compressor in slices of this size, so progress moves during a large entry. */
const WRITE_CHUNK = 1 * MiB;

/**
 * A ZIP archive of `entries`, in their order: deflate level 6, except PNG, JPEG, WebP, KTX2, GLB and ZIP
 * entries, which are stored (level 0). `mtime` (local time, 1980 or later) is every entry's date.
 * Throws a {@link BundleError} (file name "ZIP") for a name {@link readZip} would refuse or a duplicate name.
 */
export function writeZip(entries: readonly ZipEntry[], onProgress?: ZipProgress, mtime = new Date()): Uint8Array {
  const encoder = new TextEncoder();
  const seen = new Set<string>();
  const files = entries.map((entry) => {
    const problem = entryNameProblem(entry.name);
    if (problem) throw new BundleError('ZIP', problem);
    if (seen.has(entry.name)) throw new BundleError('ZIP', `two entries are named "${entry.name}"`);
    seen.add(entry.name);
    return { name: entry.name, bytes: typeof entry.data === 'string' ? encoder.encode(entry.data) : entry.data };
  });
  const totalBytes = files.reduce((a, f) => a + f.bytes.length, 0);

  const chunks: Uint8Array[] = [];
  let failure: Error | null = null;
  const zip = new Zip((error, chunk) => {
    if (error) failure = error;
    else chunks.push(chunk);
  });
  let doneBytes = 0;
  for (const { name, bytes } of files) {
    const ext = name.slice(name.lastIndexOf('.') + 1).toLowerCase();
    const file = STORED_EXTENSIONS.has(ext) ? new ZipPassThrough(name) : new ZipDeflate(name, { level: 6 });
    file.mtime = mtime;
    zip.add(file);
    if (bytes.length === 0) file.push(bytes, true);
    for (let at = 0; at < bytes.length; at += WRITE_CHUNK) {
      const end = Math.min(bytes.length, at + WRITE_CHUNK);
      file.push(bytes.subarray(at, end), end === bytes.length);
      doneBytes += end - at;
      onProgress?.(doneBytes, totalBytes);
    }
  }
  zip.end();
  if (failure) throw failure;
  return concat(chunks);
}

/** Size of the end-of-central-directory record without its comment. */
const EOCD_SIZE = 22;
const CENTRAL_HEADER_SIZE = 46;
const LOCAL_HEADER_SIZE = 30;
const SIG_EOCD = 0x06054b50;
const SIG_CENTRAL = 0x02014b50;
const SIG_LOCAL = 0x04034b50;
const FLAG_ENCRYPTED = 0x0001;
const FLAG_STRONG_ENCRYPTION = 0x0040;
const METHOD_STORED = 0;
const METHOD_DEFLATE = 8;
/**
 * Compressed input is fed to the inflater in slices this small, so that an entry whose header understates
 * its size is stopped after at most about a thousand times this (deflate's largest ratio) of output.
 */
const READ_CHUNK = 16 * 1024;

/** An entry as the central directory describes it. */
interface DirectoryEntry {
  name: string;
  rawName: Uint8Array;
  method: number;
  crc: number;
  compressedSize: number;
  size: number;
  localOffset: number;
  isDirectory: boolean;
}

/**
 * The files of the ZIP archive `bytes`, by name, in the archive's order (directory entries are checked and
 * left out). `fileName` is only for messages. Throws a {@link BundleError} for anything the module comment
 * lists, before inflating anything when the directory shows it, and while inflating when an entry turns
 * out larger than its header says.
 */
export function readZip(
  bytes: Uint8Array,
  fileName: string,
  limits: Readonly<ZipLimits> = DEFAULT_ZIP_LIMITS,
): Map<string, Uint8Array> {
  const fail: (problem: string) => never = (problem) => {
    throw new BundleError(fileName, problem);
  };
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const { entries: directory, directoryStart } = readDirectory(bytes, view, limits, fail);

  // Sizes and names, all of them, before any inflating.
  let total = 0;
  const names = new Set<string>();
  for (const entry of directory) {
    if (names.has(entry.name)) fail(`two entries are named "${entry.name}"`);
    names.add(entry.name);
    total += entry.size;
    if (total > limits.maxTotalBytes) {
      fail(`the archive expands to more than ${formatBytes(limits.maxTotalBytes)} (refused as a possible ZIP bomb)`);
    }
    if (entry.size > limits.ratioFreeBytes && entry.size > limits.maxRatio * entry.compressedSize) {
      fail(
        `entry "${entry.name}" expands more than ${limits.maxRatio}× (${formatBytes(entry.compressedSize)} to ` +
          `${formatBytes(entry.size)}; refused as a possible ZIP bomb)`,
      );
    }
    if (entry.method === METHOD_STORED && entry.size !== entry.compressedSize) {
      fail(`entry "${entry.name}" is stored, but its sizes differ (${entry.compressedSize} and ${entry.size} bytes)`);
    }
  }

  // Where each entry's data is, inside the file and before the directory, and no two sharing bytes.
  const spans = directory.map((entry) => ({ entry, ...dataSpan(bytes, view, entry, directoryStart, fail) }));
  const byOffset = [...spans].sort((a, b) => a.entry.localOffset - b.entry.localOffset);
  for (let i = 1; i < byOffset.length; i++) {
    if (byOffset[i].entry.localOffset < byOffset[i - 1].end) {
      fail(`entries "${byOffset[i - 1].entry.name}" and "${byOffset[i].entry.name}" overlap: the archive is corrupt`);
    }
  }

  const out = new Map<string, Uint8Array>();
  for (const { entry, start, end } of spans) {
    if (entry.isDirectory) continue;
    const data = bytes.subarray(start, end);
    const content = entry.method === METHOD_STORED ? data.slice() : inflateEntry(data, entry, fail);
    if (crc32(content) !== entry.crc) fail(`entry "${entry.name}" fails its CRC-32 check: the archive is corrupt`);
    out.set(entry.name, content);
  }
  return out;
}

/** The central directory's entries, each checked on its own (flags, method, name, ZIP64), and its offset. */
function readDirectory(
  bytes: Uint8Array,
  view: DataView,
  limits: Readonly<ZipLimits>,
  fail: (problem: string) => never,
): { entries: DirectoryEntry[]; directoryStart: number } {
  const eocd = findEndOfDirectory(view);
  if (eocd < 0) fail('not a ZIP archive (no end of central directory: not a ZIP file, or truncated)');
  const disk = view.getUint16(eocd + 4, true);
  const directoryDisk = view.getUint16(eocd + 6, true);
  const countOnDisk = view.getUint16(eocd + 8, true);
  const count = view.getUint16(eocd + 10, true);
  const size = view.getUint32(eocd + 12, true);
  const offset = view.getUint32(eocd + 16, true);
  if (count === 0xffff || size === 0xffffffff || offset === 0xffffffff) fail('ZIP64 archives are not supported');
  if (disk !== 0 || directoryDisk !== 0 || countOnDisk !== count) fail('split (multi-part) archives are not supported');
  if (count > limits.maxEntries) fail(`the archive has ${count} entries; at most ${limits.maxEntries} are accepted`);
  if (offset + size > eocd) fail('the central directory lies outside the file: the archive is truncated or corrupt');

  const decoder = new TextDecoder('utf-8', { fatal: true });
  const entries: DirectoryEntry[] = [];
  let at = offset;
  for (let i = 0; i < count; i++) {
    if (at + CENTRAL_HEADER_SIZE > offset + size || view.getUint32(at, true) !== SIG_CENTRAL) {
      fail(`central directory entry ${i + 1} is corrupt`);
    }
    const flags = view.getUint16(at + 8, true);
    const method = view.getUint16(at + 10, true);
    const crc = view.getUint32(at + 16, true);
    const compressedSize = view.getUint32(at + 20, true);
    const uncompressedSize = view.getUint32(at + 24, true);
    const nameLength = view.getUint16(at + 28, true);
    const extraLength = view.getUint16(at + 30, true);
    const commentLength = view.getUint16(at + 32, true);
    const madeBy = view.getUint16(at + 4, true) >> 8;
    const unixMode = view.getUint32(at + 38, true) >>> 16;
    const localOffset = view.getUint32(at + 42, true);
    const next = at + CENTRAL_HEADER_SIZE + nameLength + extraLength + commentLength;
    if (next > offset + size) fail(`central directory entry ${i + 1} is corrupt`);
    const rawName = bytes.subarray(at + CENTRAL_HEADER_SIZE, at + CENTRAL_HEADER_SIZE + nameLength);
    let name = '';
    try {
      name = decoder.decode(rawName);
    } catch {
      fail(`the name of entry ${i + 1} is not UTF-8 text`);
    }
    const problem = entryNameProblem(name);
    if (problem) fail(problem);
    const quoted = `entry "${name}"`;
    if (flags & (FLAG_ENCRYPTED | FLAG_STRONG_ENCRYPTION)) fail(`${quoted} is encrypted`);
    if (method !== METHOD_STORED && method !== METHOD_DEFLATE) {
      fail(`${quoted} uses compression method ${method}; only stored (0) and deflate (8) are read`);
    }
    if (compressedSize === 0xffffffff || uncompressedSize === 0xffffffff || localOffset === 0xffffffff) {
      fail(`${quoted} needs ZIP64, which is not supported`);
    }
    // Unix "made by" (3) with the file type bits of a symbolic link.
    if (madeBy === 3 && (unixMode & 0o170000) === 0o120000) fail(`${quoted} is a symbolic link`);
    const isDirectory = name.endsWith('/');
    if (isDirectory && uncompressedSize !== 0) fail(`${quoted} is a directory with data`);
    entries.push({
      name,
      rawName,
      method,
      crc,
      compressedSize,
      size: uncompressedSize,
      localOffset,
      isDirectory,
    });
    at = next;
  }
  return { entries, directoryStart: offset };
}

/** Offset of the end-of-central-directory record whose comment ends the file, or −1. */
function findEndOfDirectory(view: DataView): number {
  const last = view.byteLength - EOCD_SIZE;
  for (let at = last; at >= 0 && at >= last - 0xffff; at--) {
    if (view.getUint32(at, true) === SIG_EOCD && at + EOCD_SIZE + view.getUint16(at + 20, true) === view.byteLength) {
      return at;
    }
  }
  return -1;
}

/** Where an entry's compressed bytes are, from its local header, checked against the file and the directory. */
function dataSpan(
  bytes: Uint8Array,
  view: DataView,
  entry: DirectoryEntry,
  directoryStart: number,
  fail: (problem: string) => never,
): { start: number; end: number } {
  const at = entry.localOffset;
  const quoted = `entry "${entry.name}"`;
  if (at + LOCAL_HEADER_SIZE > directoryStart || view.getUint32(at, true) !== SIG_LOCAL) {
    fail(`${quoted} has no local header where the directory says: the archive is truncated or corrupt`);
  }
  const nameLength = view.getUint16(at + 26, true);
  const extraLength = view.getUint16(at + 28, true);
  const start = at + LOCAL_HEADER_SIZE + nameLength + extraLength;
  const end = start + entry.compressedSize;
  if (end > directoryStart) fail(`${quoted} runs past the end of its data: the archive is truncated or corrupt`);
  // A local name that differs from the directory's would let two readers see two different files.
  const localName = bytes.subarray(at + LOCAL_HEADER_SIZE, at + LOCAL_HEADER_SIZE + nameLength);
  if (!sameBytes(localName, entry.rawName)) fail(`${quoted} has a different name in its local header`);
  return { start, end };
}

/**
 * Inflates one entry into a buffer of its stated size, counting the output as it comes and stopping as soon
 * as it exceeds that size.
 */
function inflateEntry(data: Uint8Array, entry: DirectoryEntry, fail: (problem: string) => never): Uint8Array {
  const out = new Uint8Array(entry.size);
  let written = 0;
  const quoted = `entry "${entry.name}"`;
  const inflater = new Inflate((chunk) => {
    if (written + chunk.length > entry.size) {
      fail(
        `${quoted} expands beyond the ${formatBytes(entry.size)} its header states (refused as a possible ZIP bomb)`,
      );
    }
    out.set(chunk, written);
    written += chunk.length;
  });
  try {
    if (data.length === 0) inflater.push(data, true);
    for (let at = 0; at < data.length; at += READ_CHUNK) {
      const end = Math.min(data.length, at + READ_CHUNK);
      inflater.push(data.subarray(at, end), end === data.length);
    }
  } catch (error) {
    if (error instanceof BundleError) throw error;
    fail(`${quoted} is corrupt (${error instanceof Error ? error.message : String(error)})`);
  }
  if (written !== entry.size) {
    fail(`${quoted} is shorter than its header states (${written} of ${entry.size} bytes): the archive is corrupt`);
  }
  return out;
}

/**
 * Why `name` is not a safe entry name, or null: it must be a relative "/"-separated path of non-empty
 * segments other than "." and "..", without backslashes, drive letters or control characters (a trailing
 * "/" marks a directory).
 */
export function entryNameProblem(name: string): string | null {
  const quoted = JSON.stringify(name.length > 80 ? `${name.slice(0, 80)}…` : name);
  if (name === '') return 'an entry has an empty name';
  // biome-ignore lint/suspicious/noControlCharactersInRegex: control characters are what this refuses.
  if (/[\u0000-\u001f\u007f]/.test(name)) return `entry ${quoted} has a control character in its name`;
  if (name.includes('\\')) return `entry ${quoted} has a backslash in its name (paths use "/")`;
  if (name.startsWith('/') || /^[A-Za-z]:/.test(name)) return `entry ${quoted} has an absolute path`;
  const segments = (name.endsWith('/') ? name.slice(0, -1) : name).split('/');
  if (segments.includes('..')) return `entry ${quoted} points outside the archive ("..")`;
  if (segments.some((s) => s === '' || s === '.')) return `entry ${quoted} has an empty or "." path segment`;
  return null;
}

function sameBytes(a: Uint8Array, b: Uint8Array): boolean {
  if (a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

function concat(chunks: readonly Uint8Array[]): Uint8Array {
  const out = new Uint8Array(chunks.reduce((a, c) => a + c.length, 0));
  let at = 0;
  for (const c of chunks) {
    out.set(c, at);
    at += c.length;
  }
  return out;
}

/** "512 MiB", "1.5 KiB", "200 bytes". */
export function formatBytes(bytes: number): string {
  if (bytes < 1024) return `${bytes} bytes`;
  const units = ['KiB', 'MiB', 'GiB'];
  let value = bytes / 1024;
  let unit = 0;
  while (value >= 1024 && unit < units.length - 1) {
    value /= 1024;
    unit++;
  }
  return `${Number(value.toFixed(value < 10 ? 1 : 0))} ${units[unit]}`;
}

let crcTable: Uint32Array | null = null;

/** CRC-32 (IEEE 802.3, as ZIP uses it) of `data`. */
export function crc32(data: Uint8Array): number {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; n++) {
      let c = n;
      for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let crc = 0xffffffff;
  for (let i = 0; i < data.length; i++) crc = crcTable[(crc ^ data[i]) & 0xff] ^ (crc >>> 8);
  return (crc ^ 0xffffffff) >>> 0;
}
