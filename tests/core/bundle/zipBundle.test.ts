import { Deflate, deflateSync, strToU8, unzipSync, zipSync } from 'fflate';
import { describe, expect, it } from 'vitest';
import {
  BundleError,
  crc32,
  DEFAULT_ZIP_LIMITS,
  entryNameProblem,
  readZip,
  writeZip,
  type ZipLimits,
} from '../../../src/core/bundle/zipBundle';

const MiB = 1024 * 1024;
const text = (bytes: Uint8Array | undefined) => new TextDecoder().decode(bytes);

/** Deterministic bytes that do not compress. */
function noise(length: number, seed = 1): Uint8Array {
  const out = new Uint8Array(length);
  let s = seed;
  for (let i = 0; i < length; i++) {
    s = (s * 1103515245 + 12345) >>> 0;
    out[i] = s >>> 24;
  }
  return out;
}

/** 200 MiB of zeros deflated (about 200 KiB), made once: the body of a ZIP bomb. */
let bombBody: Uint8Array | null = null;
function bomb200MiB(): Uint8Array {
  bombBody ??= deflatedZeros(200);
  return bombBody;
}

/** `megabytes` MiB of zeros deflated, without ever holding them. */
function deflatedZeros(megabytes: number): Uint8Array {
  const parts: Uint8Array[] = [];
  const deflate = new Deflate({ level: 1 }, (chunk) => parts.push(chunk));
  const zeros = new Uint8Array(MiB);
  for (let i = 0; i < megabytes; i++) deflate.push(zeros, i === megabytes - 1);
  return concat(parts);
}

function concat(parts: readonly Uint8Array[]): Uint8Array {
  const out = new Uint8Array(parts.reduce((a, p) => a + p.length, 0));
  let at = 0;
  for (const p of parts) {
    out.set(p, at);
    at += p.length;
  }
  return out;
}

/** One entry of a hand-made archive; what is not given is filled in honestly. */
interface RawEntry {
  name: string;
  /** The bytes stored in the archive (already deflated when method is 8). */
  data: Uint8Array;
  method?: number;
  /** Declared uncompressed size. @default data.length */
  size?: number;
  crc?: number;
  flags?: number;
  madeBy?: number;
  externalAttrs?: number;
  /** The name in the local header. @default name */
  localName?: string;
  /** Point the directory at another entry's local header (by index). */
  localHeaderOf?: number;
}

/**
 * A ZIP archive built byte by byte, so that headers can lie: local headers and data, the central directory
 * and its end record (`count` overrides the entry count it states).
 */
function rawZip(entries: readonly RawEntry[], options: { count?: number } = {}): Uint8Array {
  const local: Uint8Array[] = [];
  const central: Uint8Array[] = [];
  const offsets: number[] = [];
  let offset = 0;
  for (const e of entries) {
    const name = strToU8(e.name);
    const localName = strToU8(e.localName ?? e.name);
    const crc = e.crc ?? (e.method === 8 ? 0 : crc32(e.data));
    const size = e.size ?? e.data.length;
    const header = new Uint8Array(30 + localName.length);
    const h = new DataView(header.buffer);
    h.setUint32(0, 0x04034b50, true);
    h.setUint16(4, 20, true);
    h.setUint16(6, (e.flags ?? 0) | 0x800, true);
    h.setUint16(8, e.method ?? 0, true);
    h.setUint32(14, crc, true);
    h.setUint32(18, e.data.length, true);
    h.setUint32(22, size, true);
    h.setUint16(26, localName.length, true);
    header.set(localName, 30);
    offsets.push(offset);
    local.push(header, e.data);

    const record = new Uint8Array(46 + name.length);
    const c = new DataView(record.buffer);
    c.setUint32(0, 0x02014b50, true);
    c.setUint16(4, ((e.madeBy ?? 0) << 8) | 20, true);
    c.setUint16(6, 20, true);
    c.setUint16(8, (e.flags ?? 0) | 0x800, true);
    c.setUint16(10, e.method ?? 0, true);
    c.setUint32(16, crc, true);
    c.setUint32(20, e.data.length, true);
    c.setUint32(24, size, true);
    c.setUint16(28, name.length, true);
    c.setUint32(38, e.externalAttrs ?? 0, true);
    c.setUint32(42, e.localHeaderOf === undefined ? offset : offsets[e.localHeaderOf], true);
    record.set(name, 46);
    central.push(record);
    offset += header.length + e.data.length;
  }
  const directory = concat(central);
  const end = new Uint8Array(22);
  const d = new DataView(end.buffer);
  d.setUint32(0, 0x06054b50, true);
  d.setUint16(8, options.count ?? entries.length, true);
  d.setUint16(10, options.count ?? entries.length, true);
  d.setUint32(12, directory.length, true);
  d.setUint32(16, offset, true);
  return concat([...local, directory, end]);
}

/** The BundleError that reading `bytes` as drawing.zip throws (the test fails if it throws anything else). */
function refusal(bytes: Uint8Array, limits?: ZipLimits): BundleError {
  try {
    readZip(bytes, 'drawing.zip', limits);
  } catch (error) {
    expect(error).toBeInstanceOf(BundleError);
    expect((error as BundleError).fileName).toBe('drawing.zip');
    expect((error as Error).message.startsWith('drawing.zip: ')).toBe(true);
    return error as BundleError;
  }
  throw new Error('the archive was accepted');
}

/** The compression method of `name` in an archive, from its central directory record. */
function methodOf(zip: Uint8Array, name: string): number {
  const view = new DataView(zip.buffer, zip.byteOffset, zip.byteLength);
  const needle = strToU8(name);
  for (let at = 0; at + 46 < zip.length; at++) {
    if (view.getUint32(at, true) !== 0x02014b50 || view.getUint16(at + 28, true) !== needle.length) continue;
    if (zip.subarray(at + 46, at + 46 + needle.length).every((b, i) => b === needle[i])) {
      return view.getUint16(at + 10, true);
    }
  }
  throw new Error(`no entry ${name}`);
}

describe('writeZip and readZip', () => {
  it('round-trips text and binary entries, in order, storing PNG and GLB and deflating the rest', () => {
    const png = noise(3000, 7);
    const csv = 'stroke_id,stage,kind,point_index,x,y,z\n'.repeat(2000);
    const entries = [
      { name: 'outcrop_2026-12-18_strokes.csv', data: csv },
      { name: 'textures/layer 1 — Röck.png', data: png },
      { name: 'model.glb', data: noise(5000, 3) },
      { name: 'empty.txt', data: '' },
      { name: 'metrics.json', data: '{"schema":"draw2vector-metrics/1"}\n' },
    ];
    const progress: [number, number][] = [];
    const zip = writeZip(entries, (done, total) => progress.push([done, total]));
    const read = readZip(zip, 'drawing.zip');
    expect([...read.keys()]).toEqual(entries.map((e) => e.name));
    expect(text(read.get('outcrop_2026-12-18_strokes.csv'))).toBe(csv);
    expect(read.get('textures/layer 1 — Röck.png')).toEqual(png);
    expect(read.get('empty.txt')!.length).toBe(0);
    expect(methodOf(zip, 'textures/layer 1 — Röck.png')).toBe(0);
    expect(methodOf(zip, 'model.glb')).toBe(0);
    expect(methodOf(zip, 'outcrop_2026-12-18_strokes.csv')).toBe(8);
    // The CSV is deflated: the archive is much smaller than the input.
    expect(zip.length).toBeLessThan(png.length + 5000 + csv.length / 10);
    // Other readers agree.
    const other = unzipSync(zip);
    expect(text(other['metrics.json'])).toBe('{"schema":"draw2vector-metrics/1"}\n');
    const total = csv.length + 3000 + 5000 + 35;
    expect(progress.at(-1)).toEqual([total, total]);
    for (let i = 1; i < progress.length; i++) expect(progress[i][0]).toBeGreaterThan(progress[i - 1][0]);
  });

  it('reports progress within a large entry', () => {
    const progress: number[] = [];
    writeZip([{ name: 'big.bin', data: new Uint8Array(3 * MiB) }], (done) => progress.push(done));
    expect(progress).toEqual([MiB, 2 * MiB, 3 * MiB]);
  });

  it('reads archives written by another writer, directories left out', () => {
    const zip = zipSync({ 'a/': new Uint8Array(0), a: { 'b.txt': strToU8('hello') }, 'c.bin': noise(100) });
    expect(unzipSync(zip)['a/']).toBeDefined();
    const read = readZip(zip, 'other.zip');
    expect([...read.keys()].sort()).toEqual(['a/b.txt', 'c.bin']);
    expect(text(read.get('a/b.txt'))).toBe('hello');
  });

  it('refuses to write unsafe or duplicate names', () => {
    expect(() => writeZip([{ name: '../x.csv', data: '' }])).toThrow(BundleError);
    expect(() =>
      writeZip([
        { name: 'a.csv', data: '1' },
        { name: 'a.csv', data: '2' },
      ]),
    ).toThrow(/two entries are named "a\.csv"/);
  });
});

describe('readZip refuses hostile archives', () => {
  it('a ZIP bomb (200 MiB of zeros) before inflating it, from its stated sizes', () => {
    const body = bomb200MiB();
    expect(body.length).toBeLessThan(MiB);
    const bomb = rawZip([{ name: 'a.bin', data: body, method: 8, size: 200 * MiB }]);
    expect(refusal(bomb).message).toMatch(
      /^drawing\.zip: entry "a\.bin" expands more than 100× \(\d+ KiB to 200 MiB; refused as a possible ZIP bomb\)$/,
    );
  });

  it('an entry whose header understates its size, while inflating', () => {
    // 200 MiB of zeros declared as 1 MiB: the directory looks harmless (ratio ~5).
    const body = bomb200MiB();
    const lying = rawZip([{ name: 'a.bin', data: body, method: 8, size: MiB }]);
    expect(refusal(lying).message).toBe(
      'drawing.zip: entry "a.bin" expands beyond the 1 MiB its header states (refused as a possible ZIP bomb)',
    );
    // And one that states more than it holds.
    const short = rawZip([{ name: 'b.txt', data: deflateSync(strToU8('x'.repeat(1000))), method: 8, size: 2000 }]);
    expect(refusal(short).message).toMatch(/entry "b\.txt" is shorter than its header states \(1000 of 2000 bytes\)/);
  });

  it('more than the total uncompressed size', () => {
    const limits = { ...DEFAULT_ZIP_LIMITS, maxTotalBytes: 10_000 };
    const zip = rawZip([
      { name: 'a.bin', data: noise(6000, 1) },
      { name: 'b.bin', data: noise(6000, 2) },
    ]);
    expect(refusal(zip, limits).message).toMatch(/expands to more than 9\.8 KiB/);
    expect(readZip(zip, 'drawing.zip', { ...limits, maxTotalBytes: 12_000 }).size).toBe(2);
  });

  it('too many entries, from the count the end record states', () => {
    const many = rawZip(Array.from({ length: 1001 }, (_, i) => ({ name: `f${i}.txt`, data: new Uint8Array(0) })));
    expect(refusal(many).message).toBe('drawing.zip: the archive has 1001 entries; at most 1000 are accepted');
    const claimed = rawZip([{ name: 'a.txt', data: strToU8('a') }], { count: 60_000 });
    expect(refusal(claimed).message).toMatch(/has 60000 entries/);
    const ok = rawZip(Array.from({ length: 1000 }, (_, i) => ({ name: `f${i}.txt`, data: new Uint8Array(0) })));
    expect(readZip(ok, 'drawing.zip').size).toBe(1000);
  });

  it('names that leave the archive or are not plain relative paths', () => {
    const cases: [string, RegExp][] = [
      ['../evil.csv', /points outside the archive/],
      ['a/../../evil.csv', /points outside the archive/],
      ['a/..', /points outside the archive/],
      ['/etc/passwd', /absolute path/],
      ['C:/Windows/x.dll', /absolute path/],
      ['c:evil', /absolute path/],
      ['..\\evil.csv', /backslash/],
      ['a//b.csv', /empty or "\." path segment/],
      ['./a.csv', /empty or "\." path segment/],
      ['a\u0000.csv', /control character/],
      ['a\nb.csv', /control character/],
    ];
    for (const [name, problem] of cases) {
      const message = refusal(rawZip([{ name, data: strToU8('x') }])).message;
      expect(message, name).toMatch(problem);
      expect(message, name).toContain(`entry ${JSON.stringify(name)}`);
      expect(entryNameProblem(name), name).not.toBeNull();
    }
    for (const name of ['a.csv', 'a/b/c.png', 'dir/', 'a..b.csv', '...csv', 'Röck.glb']) {
      expect(entryNameProblem(name), name).toBeNull();
    }
  });

  it('duplicate names', () => {
    const zip = rawZip([
      { name: 'session.d2v.json', data: strToU8('{}') },
      { name: 'session.d2v.json', data: strToU8('{"evil":1}') },
    ]);
    expect(refusal(zip).message).toBe('drawing.zip: two entries are named "session.d2v.json"');
  });

  it('truncated files and garbage', () => {
    const zip = writeZip([
      { name: 'a.csv', data: 'x,y,z\n'.repeat(500) },
      { name: 'b.bin', data: noise(2000) },
    ]);
    for (let length = 0; length < zip.length; length += 97) {
      expect(refusal(zip.subarray(0, length)).message).toMatch(/^drawing\.zip: /);
    }
    expect(refusal(zip.subarray(0, zip.length - 1)).message).toMatch(/no end of central directory/);
    expect(refusal(zip.subarray(40)).message).toMatch(/truncated or corrupt/);
    expect(refusal(noise(10_000)).message).toMatch(/not a ZIP archive/);
    expect(refusal(strToU8('PK')).message).toMatch(/not a ZIP archive/);
    expect(refusal(new Uint8Array(0)).message).toMatch(/not a ZIP archive/);
  });

  it('corrupt data: a flipped byte in a deflated entry, a wrong CRC', () => {
    const zip = writeZip([{ name: 'a.csv', data: 'stroke,1,2,3\n'.repeat(1000) }]);
    // Flip a byte in the middle of the deflated data (after the 30-byte header and the name).
    const damaged = zip.slice();
    damaged[30 + 'a.csv'.length + 20] ^= 0xff;
    expect(refusal(damaged).message).toMatch(/entry "a\.csv" (is corrupt|fails its CRC-32 check|is shorter|expands)/);
    const wrongCrc = rawZip([{ name: 'a.txt', data: strToU8('hello'), crc: 1234 }]);
    expect(refusal(wrongCrc).message).toBe('drawing.zip: entry "a.txt" fails its CRC-32 check: the archive is corrupt');
  });

  it('encryption, other compression methods, symbolic links, lying local headers and shared data', () => {
    const data = strToU8('hello');
    expect(refusal(rawZip([{ name: 'a.txt', data, flags: 1 }])).message).toMatch(/entry "a\.txt" is encrypted/);
    expect(refusal(rawZip([{ name: 'a.txt', data, method: 12 }])).message).toMatch(/compression method 12/);
    const link = { name: 'a.txt', data: strToU8('/etc/passwd'), madeBy: 3, externalAttrs: (0o120777 << 16) >>> 0 };
    expect(refusal(rawZip([link])).message).toMatch(/entry "a\.txt" is a symbolic link/);
    expect(refusal(rawZip([{ name: 'a.txt', data, localName: 'b.exe' }])).message).toMatch(
      /entry "a\.txt" has a different name in its local header/,
    );
    expect(refusal(rawZip([{ name: 'a.txt', data, size: 6 }])).message).toMatch(/is stored, but its sizes differ/);
    // Two directory entries on one local header: the overlapping-files bomb.
    const shared = rawZip([
      { name: 'a.txt', data },
      { name: 'a.txt', localName: 'x', data: new Uint8Array(0), localHeaderOf: 0 },
    ]);
    expect(refusal(shared)).toBeInstanceOf(BundleError);
  });
});
