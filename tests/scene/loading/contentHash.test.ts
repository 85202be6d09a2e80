import { createHash } from 'node:crypto';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { rockSlabContentHash, sha256Hex, sha256HexSync } from '../../../src/scene/loading/contentHash';

const nodeSha256 = (bytes: Uint8Array) => createHash('sha256').update(bytes).digest('hex');

/** Deterministic pseudo-random bytes. */
function bytesOfLength(n: number): Uint8Array<ArrayBuffer> {
  const out = new Uint8Array(n);
  let s = 12345;
  for (let i = 0; i < n; i++) {
    s = (s * 1103515245 + 12345) >>> 0;
    out[i] = s >>> 24;
  }
  return out;
}

describe('content hashes', () => {
  afterEach(() => {
    vi.unstubAllGlobals();
  });

  it('the plain-JavaScript SHA-256 matches Node for every padding case', () => {
    expect(sha256HexSync(new Uint8Array(0))).toBe('e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855');
    expect(sha256HexSync(new TextEncoder().encode('abc'))).toBe(
      'ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad',
    );
    // Around one block (55, 56 and 64 bytes change where the length goes) and a few blocks long.
    for (const n of [1, 55, 56, 57, 63, 64, 65, 119, 120, 128, 1000, 100_003]) {
      const bytes = bytesOfLength(n);
      expect(sha256HexSync(bytes), `${n} bytes`).toBe(nodeSha256(bytes));
    }
  });

  it('hashes with WebCrypto, and the same without it', async () => {
    const bytes = bytesOfLength(5000);
    expect(await sha256Hex(bytes.buffer)).toBe(nodeSha256(bytes));
    vi.stubGlobal('crypto', undefined);
    expect(globalThis.crypto).toBeUndefined();
    expect(await sha256Hex(bytes.buffer)).toBe(nodeSha256(bytes));
  });

  it('hashes the generated rock by version and canonical options', async () => {
    const a = await rockSlabContentHash({ seed: 3, cellSizeM: 0.1 });
    expect(await rockSlabContentHash({ cellSizeM: 0.1, seed: 3 })).toBe(a);
    expect(await rockSlabContentHash({ cellSizeM: 0.1, seed: 3, widthM: undefined })).toBe(a);
    expect(await rockSlabContentHash({ cellSizeM: 0.1, seed: 4 })).not.toBe(a);
    expect(a).toBe(
      nodeSha256(new TextEncoder().encode('draw2vector rock-slab generator 1\n{"cellSizeM":0.1,"seed":3}')),
    );
  });
});
