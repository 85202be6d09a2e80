import type { RockSlabOptions } from '../../core/model/rockSlab';

/**
 * Content hashes that identify a model across sessions: a session file or an autosave names its model by
 * this hash, so that "the same file" can be recognised whatever it is called or where it came from.
 */

/**
 * The SHA-256 of `bytes` as 64 lowercase hex digits. Uses WebCrypto (`crypto.subtle`: browsers on secure
 * origins and localhost, Node 20); where it is missing (a page served over plain http from another host)
 * falls back to {@link sha256HexSync}, which is slower but gives the same digest.
 */
export async function sha256Hex(bytes: ArrayBuffer | Uint8Array): Promise<string> {
  const subtle = globalThis.crypto?.subtle;
  if (subtle) {
    // digest() copies the bytes when called, so the caller may hand the buffer to a worker right after.
    return toHex(new Uint8Array(await subtle.digest('SHA-256', bytes as BufferSource)));
  }
  return sha256HexSync(bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes));
}

/** Version of the generated rock's hash input: bump it when the generator's output changes. */
export const ROCK_SLAB_HASH_VERSION = 'draw2vector rock-slab generator 1';

/**
 * The generated rock has no file: its hash is the SHA-256 of {@link ROCK_SLAB_HASH_VERSION}, a newline
 * and the options as JSON with sorted keys (unset options left out), so equal options give equal hashes.
 */
export function rockSlabContentHash(options: RockSlabOptions): Promise<string> {
  const entries = Object.entries(options)
    .filter(([, value]) => value !== undefined)
    .sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0));
  const text = `${ROCK_SLAB_HASH_VERSION}\n${JSON.stringify(Object.fromEntries(entries))}`;
  return sha256Hex(new TextEncoder().encode(text));
}

function toHex(bytes: Uint8Array): string {
  let out = '';
  for (const b of bytes) out += b.toString(16).padStart(2, '0');
  return out;
}

/** SHA-256 round constants (FIPS 180-4, section 4.2.2): cube roots of the first 64 primes. */
const K = new Uint32Array([
  0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5, 0xd807aa98,
  0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786,
  0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8,
  0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13,
  0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819,
  0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a,
  0x5b9cca4f, 0x682e6ff3, 0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
  0xc67178f2,
]);

/** SHA-256 in plain JavaScript, from FIPS 180-4; for where WebCrypto is unavailable. */
export function sha256HexSync(bytes: Uint8Array): string {
  const h = new Uint32Array([
    0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19,
  ]);
  const w = new Uint32Array(64);
  const block = new Uint8Array(64);
  const blockView = new DataView(block.buffer);
  const bitLength = bytes.length * 8;
  // Padding: a 1 bit, zeros, then the message length in bits as a 64-bit big-endian number.
  const paddedLength = Math.ceil((bytes.length + 9) / 64) * 64;
  for (let start = 0; start < paddedLength; start += 64) {
    if (start + 64 <= bytes.length) {
      block.set(bytes.subarray(start, start + 64));
    } else {
      block.fill(0);
      if (start < bytes.length) block.set(bytes.subarray(start));
      if (start <= bytes.length) block[bytes.length - start] = 0x80;
      if (start + 64 === paddedLength) {
        blockView.setUint32(56, Math.floor(bitLength / 2 ** 32));
        blockView.setUint32(60, bitLength >>> 0);
      }
    }
    for (let t = 0; t < 16; t++) w[t] = blockView.getUint32(4 * t);
    for (let t = 16; t < 64; t++) {
      const a = w[t - 15];
      const b = w[t - 2];
      const s0 = rotr(a, 7) ^ rotr(a, 18) ^ (a >>> 3);
      const s1 = rotr(b, 17) ^ rotr(b, 19) ^ (b >>> 10);
      w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    let [a, b, c, d, e, f, g, hh] = h;
    for (let t = 0; t < 64; t++) {
      const t1 = (hh + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + K[t] + w[t]) >>> 0;
      const t2 = ((rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c))) >>> 0;
      hh = g;
      g = f;
      f = e;
      e = (d + t1) >>> 0;
      d = c;
      c = b;
      b = a;
      a = (t1 + t2) >>> 0;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
    h[5] += f;
    h[6] += g;
    h[7] += hh;
  }
  const out = new Uint8Array(32);
  const outView = new DataView(out.buffer);
  for (let i = 0; i < 8; i++) outView.setUint32(4 * i, h[i]);
  return toHex(out);
}

function rotr(x: number, n: number): number {
  return (x >>> n) | (x << (32 - n));
}
