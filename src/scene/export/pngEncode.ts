import { zlibSync } from 'fflate';

/**
 * PNG writing (https://www.w3.org/TR/png-3/): 8-bit RGBA, no interlace, one zlib IDAT. {@link encodePng} is pure
 * (fflate's deflate), so it runs in Node, workers and the page alike, and it writes exactly the bytes it is
 * given: a canvas would premultiply alpha and round the colour of faint paint away. {@link encodePngFast} uses
 * the browser's encoder for opaque images where it can.
 */

export interface PngOptions {
  /**
   * Rows of `rgba` from the bottom up (render-target readback order: row 0 is v = 0): the PNG is written
   * top row first, so these are flipped. Default false: row 0 of `rgba` is the PNG's top row.
   */
  bottomUp?: boolean;
  /** Deflate level 0..9; default 6. */
  level?: 0 | 1 | 2 | 3 | 4 | 5 | 6 | 7 | 8 | 9;
}

const SIGNATURE = [137, 80, 78, 71, 13, 10, 26, 10];

/** Encodes `width × height` RGBA8 pixels (row-major, 4 bytes a pixel) as PNG bytes. */
export function encodePng(width: number, height: number, rgba: Uint8Array, options: PngOptions = {}): Uint8Array {
  if (!Number.isInteger(width) || !Number.isInteger(height) || width <= 0 || height <= 0)
    throw new Error(`PNG: width and height must be positive integers (got ${width} × ${height})`);
  if (rgba.length !== width * height * 4)
    throw new Error(`PNG: pixels must hold width × height × 4 = ${width * height * 4} bytes (got ${rgba.length})`);
  const stride = width * 4;
  const filtered = new Uint8Array(height * (stride + 1));
  const scratch = new Uint8Array(stride);
  for (let y = 0; y < height; y++) {
    const row = sourceRow(y, height, options.bottomUp === true);
    const previous = y > 0 ? sourceRow(y - 1, height, options.bottomUp === true) : -1;
    filterRow(rgba, row * stride, previous < 0 ? -1 : previous * stride, stride, filtered, y * (stride + 1), scratch);
  }
  const ihdr = new Uint8Array(13);
  const view = new DataView(ihdr.buffer);
  view.setUint32(0, width);
  view.setUint32(4, height);
  // Bit depth 8, colour type 6 (RGBA), deflate, adaptive filtering, no interlace.
  ihdr.set([8, 6, 0, 0, 0], 8);
  const parts = [
    new Uint8Array(SIGNATURE),
    chunk('IHDR', ihdr),
    chunk('IDAT', zlibSync(filtered, { level: options.level ?? 6 })),
    chunk('IEND', new Uint8Array(0)),
  ];
  const out = new Uint8Array(parts.reduce((n, p) => n + p.length, 0));
  let o = 0;
  for (const p of parts) {
    out.set(p, o);
    o += p.length;
  }
  return out;
}

function sourceRow(y: number, height: number, bottomUp: boolean): number {
  return bottomUp ? height - 1 - y : y;
}

/** Bytes between the residuals sampled to pick a row's filter (a full pass per candidate costs too much). */
const SAMPLE_STEP = 7;

/**
 * Writes one row with the filter byte that gives the smallest sum of absolute (signed) residuals, the
 * heuristic the PNG specification suggests, estimated on every {@link SAMPLE_STEP}th byte. Filters: 0 none,
 * 1 sub, 2 up, 4 Paeth (3, average, rarely wins).
 */
function filterRow(
  src: Uint8Array,
  at: number,
  above: number,
  stride: number,
  out: Uint8Array,
  to: number,
  scratch: Uint8Array,
): void {
  const row = src.subarray(at, at + stride);
  const up = above >= 0 ? src.subarray(above, above + stride) : null;
  let best = 0;
  let bestCost = Infinity;
  for (const filter of up ? [0, 1, 2, 4] : [0, 1]) {
    let cost = 0;
    for (let i = 0; i < stride; i += SAMPLE_STEP) {
      const a = i >= 4 ? row[i - 4] : 0;
      const b = up ? up[i] : 0;
      const predicted =
        filter === 0 ? 0 : filter === 1 ? a : filter === 2 ? b : paeth(a, b, up && i >= 4 ? up[i - 4] : 0);
      const r = (row[i] - predicted) & 255;
      cost += r < 128 ? r : 256 - r;
    }
    if (cost < bestCost) {
      bestCost = cost;
      best = filter;
    }
  }
  out[to] = best;
  writeFiltered(best, row, up, scratch);
  out.set(scratch, to + 1);
}

/** Writes a row filtered with `filter` into `out`; returns the sum of |residual| (residuals read as signed bytes). */
function writeFiltered(filter: number, row: Uint8Array, up: Uint8Array | null, out: Uint8Array): number {
  const n = row.length;
  let cost = 0;
  let r = 0;
  if (filter === 0) {
    for (let i = 0; i < n; i++) {
      r = row[i];
      out[i] = r;
      cost += r < 128 ? r : 256 - r;
    }
  } else if (filter === 1) {
    for (let i = 0; i < n; i++) {
      r = (row[i] - (i >= 4 ? row[i - 4] : 0)) & 255;
      out[i] = r;
      cost += r < 128 ? r : 256 - r;
    }
  } else if (filter === 2 && up) {
    for (let i = 0; i < n; i++) {
      r = (row[i] - up[i]) & 255;
      out[i] = r;
      cost += r < 128 ? r : 256 - r;
    }
  } else if (up) {
    for (let i = 0; i < n; i++) {
      const a = i >= 4 ? row[i - 4] : 0;
      const b = up[i];
      const c = i >= 4 ? up[i - 4] : 0;
      r = (row[i] - paeth(a, b, c)) & 255;
      out[i] = r;
      cost += r < 128 ? r : 256 - r;
    }
  }
  return cost;
}

function paeth(a: number, b: number, c: number): number {
  const p = a + b - c;
  const pa = Math.abs(p - a);
  const pb = Math.abs(p - b);
  const pc = Math.abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

function chunk(type: string, data: Uint8Array): Uint8Array {
  const out = new Uint8Array(12 + data.length);
  const view = new DataView(out.buffer);
  view.setUint32(0, data.length);
  for (let i = 0; i < 4; i++) out[4 + i] = type.charCodeAt(i);
  out.set(data, 8);
  view.setUint32(8 + data.length, crc32(out, 4, 8 + data.length));
  return out;
}

let crcTable: Uint32Array | null = null;

function crc32(bytes: Uint8Array, from: number, to: number): number {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; n++) {
      let c = n;
      for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let c = 0xffffffff;
  for (let i = from; i < to; i++) c = crcTable[(c ^ bytes[i]) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

/**
 * {@link encodePng}, through the browser's native encoder (OffscreenCanvas.convertToBlob) when there is one
 * and the image is opaque: much faster for big textures. Images with transparency always take the pure path,
 * because a canvas stores premultiplied alpha and would round the colour of faint paint.
 */
export async function encodePngFast(
  width: number,
  height: number,
  rgba: Uint8Array,
  options: PngOptions = {},
): Promise<Uint8Array> {
  if (typeof OffscreenCanvas === 'undefined' || !isOpaque(rgba)) return encodePng(width, height, rgba, options);
  const canvas = new OffscreenCanvas(width, height);
  const context = canvas.getContext('2d');
  if (!context) return encodePng(width, height, rgba, options);
  const data = new ImageData(width, height);
  if (options.bottomUp) {
    const stride = width * 4;
    for (let y = 0; y < height; y++)
      data.data.set(rgba.subarray((height - 1 - y) * stride, (height - y) * stride), y * stride);
  } else {
    data.data.set(rgba);
  }
  context.putImageData(data, 0, 0);
  const blob = await canvas.convertToBlob({ type: 'image/png' });
  return new Uint8Array(await blob.arrayBuffer());
}

function isOpaque(rgba: Uint8Array): boolean {
  for (let i = 3; i < rgba.length; i += 4) if (rgba[i] !== 255) return false;
  return true;
}
