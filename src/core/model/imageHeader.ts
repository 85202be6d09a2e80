/**
 * What an image file's first bytes say: its kind and, when the header holds it, its declared size. Used to
 * refuse undecodable or gigantic textures before any decoder allocates their pixels. Pure: no DOM.
 */

export type ImageKind = 'png' | 'jpeg' | 'webp' | 'ktx2' | 'gif' | 'bmp' | 'avif';

export interface ImageHeader {
  kind: ImageKind;
  /** Null when the size is not in the bytes given (a JPEG's frame header beyond them, say). */
  width: number | null;
  height: number | null;
}

/** Bytes worth reading for {@link readImageHeader}: JPEG frame headers follow EXIF blocks of up to 64 KiB. */
export const IMAGE_HEAD_BYTES = 256 * 1024;

const KTX2_MAGIC = [0xab, 0x4b, 0x54, 0x58, 0x20, 0x32, 0x30, 0xbb, 0x0d, 0x0a, 0x1a, 0x0a];

/** The image's kind and declared size, or null when the bytes are no image format a browser or three decodes. */
export function readImageHeader(b: Uint8Array): ImageHeader | null {
  const view = new DataView(b.buffer, b.byteOffset, b.byteLength);
  const ascii = (from: number, to: number) => String.fromCharCode(...b.subarray(from, Math.min(to, b.length)));
  if (b.length >= 8 && b[0] === 0x89 && ascii(1, 4) === 'PNG') {
    if (b.length < 24 || ascii(12, 16) !== 'IHDR') return { kind: 'png', width: null, height: null };
    return { kind: 'png', width: view.getUint32(16), height: view.getUint32(20) };
  }
  if (b.length >= 3 && b[0] === 0xff && b[1] === 0xd8 && b[2] === 0xff) return { kind: 'jpeg', ...jpegSize(b) };
  if (b.length >= 12 && ascii(0, 4) === 'RIFF' && ascii(8, 12) === 'WEBP')
    return { kind: 'webp', ...webpSize(b, view) };
  if (b.length >= 12 && KTX2_MAGIC.every((v, i) => b[i] === v)) {
    if (b.length < 28) return { kind: 'ktx2', width: null, height: null };
    return { kind: 'ktx2', width: view.getUint32(20, true), height: Math.max(1, view.getUint32(24, true)) };
  }
  if (b.length >= 6 && (ascii(0, 6) === 'GIF87a' || ascii(0, 6) === 'GIF89a')) {
    if (b.length < 10) return { kind: 'gif', width: null, height: null };
    return { kind: 'gif', width: view.getUint16(6, true), height: view.getUint16(8, true) };
  }
  if (b.length >= 2 && ascii(0, 2) === 'BM') {
    if (b.length < 26) return { kind: 'bmp', width: null, height: null };
    return { kind: 'bmp', width: Math.abs(view.getInt32(18, true)), height: Math.abs(view.getInt32(22, true)) };
  }
  if (b.length >= 12 && ascii(4, 8) === 'ftyp' && /^avi[fs]$/.test(ascii(8, 12))) {
    return { kind: 'avif', width: null, height: null };
  }
  return null;
}

/** A JPEG's size from its first frame header (SOF0…SOF15 but DHT, JPG and DAC), walking the marker segments. */
function jpegSize(b: Uint8Array): { width: number | null; height: number | null } {
  let i = 2;
  while (i + 8 < b.length) {
    if (b[i] !== 0xff) break;
    const marker = b[i + 1];
    if (marker === 0xff) {
      i++; // fill byte
      continue;
    }
    if (marker === 0x01 || (marker >= 0xd0 && marker <= 0xd8)) {
      i += 2; // markers without a length
      continue;
    }
    if (marker >= 0xc0 && marker <= 0xcf && marker !== 0xc4 && marker !== 0xc8 && marker !== 0xcc) {
      return { height: (b[i + 5] << 8) | b[i + 6], width: (b[i + 7] << 8) | b[i + 8] };
    }
    i += 2 + ((b[i + 2] << 8) | b[i + 3]);
  }
  return { width: null, height: null };
}

/** A WebP's canvas size: VP8X (extended), VP8L (lossless) or VP8 (lossy) as its first chunk. */
function webpSize(b: Uint8Array, view: DataView): { width: number | null; height: number | null } {
  const chunk = String.fromCharCode(...b.subarray(12, 16));
  if (chunk === 'VP8X' && b.length >= 30) {
    const w = 1 + (b[24] | (b[25] << 8) | (b[26] << 16));
    const h = 1 + (b[27] | (b[28] << 8) | (b[29] << 16));
    return { width: w, height: h };
  }
  if (chunk === 'VP8L' && b.length >= 25) {
    const bits = view.getUint32(21, true);
    return { width: 1 + (bits & 0x3fff), height: 1 + ((bits >>> 14) & 0x3fff) };
  }
  if (chunk === 'VP8 ' && b.length >= 30) {
    return { width: view.getUint16(26, true) & 0x3fff, height: view.getUint16(28, true) & 0x3fff };
  }
  return { width: null, height: null };
}
