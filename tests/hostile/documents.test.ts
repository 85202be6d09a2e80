/**
 * The document half of the hostile-input corpus: strokes CSV, session files and bundle ZIPs, through the
 * readers _Open drawing…_ uses (`parseStrokesCsv` + `csvStrokesToImport`, `parseSessionFile`,
 * `readBundleSession`). Named hand-written cases, then seeded fuzzing (fast-check, fixed seeds): mutations and
 * truncations of valid files the app's own writers made either read as a valid drawing or are refused with the
 * reader's own error naming the file — never a TypeError or RangeError, never a hang — and valid files round-trip.
 */
import fc from 'fast-check';
import { afterEach, describe, expect, it } from 'vitest';
import { readBundleSession } from '../../src/core/bundle/bundleSession';
import { BundleError, writeZip } from '../../src/core/bundle/zipBundle';
import { CsvFormatError } from '../../src/core/csv/CsvFormatError';
import { coordinateDecimals } from '../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import { writeStrokesCsv } from '../../src/core/csv/writeStrokesCsv';
import { float64ToBase64 } from '../../src/core/document/base64';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { DocumentError } from '../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../src/core/document/samples';
import { serializeDocument } from '../../src/core/document/serialize';
import { csvStrokesToImport } from '../../src/core/export/documentCsv';
import { MAX_CSV_COLUMNS, MAX_CSV_ROWS, MAX_CSV_TEXT_CELL } from '../../src/core/files/drawingLimits';
import { parseSessionFile, writeSessionFile } from '../../src/core/session/sessionFile';
import { bundleOf, csvOf, DIAGONAL, drawingOf, FRAME, HOSTILE_NAMES, rawZip, sessionOf } from './hostileDocuments';

const encoder = new TextEncoder();
/** What `File.text()` does with bytes that are not UTF-8: replacement characters, no error. */
const asText = (bytes: Uint8Array) => new TextDecoder().decode(bytes);

/** _Open drawing…_ on a strokes CSV, up to the surface: parse, then the points in model space. */
function openCsv(text: string, fileName: string) {
  const parsed = parseStrokesCsv(text, fileName);
  return { parsed, imported: csvStrokesToImport(parsed, FRAME) };
}

/** _Open drawing…_ on a session file: the validated session, and the document it loads into. */
function openSession(text: string, fileName: string) {
  const session = parseSessionFile(text, fileName);
  new DrawingDocument({ snapshot: session.document });
  return session;
}

/** _Open drawing…_ on a bundle: its session file, named as the app names it in messages. */
function openBundle(bytes: Uint8Array, fileName: string) {
  const inner = readBundleSession(bytes, fileName);
  return openSession(inner.text, `${fileName}: ${inner.name}`);
}

type ReaderError = typeof CsvFormatError | typeof DocumentError | typeof BundleError;

/**
 * Runs a reader: 'read' when it returns, 'refused' when it throws one of `allowed` whose message starts with
 * `fileName`; anything else (a TypeError, a RangeError, a message without the file) fails the test.
 */
function outcome(read: () => unknown, allowed: readonly ReaderError[], fileName: string): 'read' | 'refused' {
  try {
    read();
    return 'read';
  } catch (error) {
    if (!allowed.some((type) => error instanceof type)) {
      throw new Error(`leaked ${(error as Error)?.name}: ${(error as Error)?.message}`, { cause: error });
    }
    const message = (error as Error).message;
    if (!message.startsWith(`${fileName}:`)) throw new Error(`the message does not name ${fileName}: ${message}`);
    return 'refused';
  }
}

const refusal = (read: () => unknown): string => {
  try {
    read();
  } catch (error) {
    return `${(error as Error).name}: ${(error as Error).message}`;
  }
  throw new Error('was read, not refused');
};

afterEach(() => {
  // No hostile key may have reached Object.prototype.
  expect(({} as Record<string, unknown>).polluted).toBeUndefined();
  expect(Object.getPrototypeOf({})).toBe(Object.prototype);
});

const HEADER = 'stroke_id,stage,kind,point_index,x,y,z';
const csv = (...rows: string[]) => `${[HEADER, ...rows].join('\n')}\n`;
const goodRow = 's,freehand,,0,1,2,3';

describe('hostile strokes CSV files are refused naming the file, row and column', () => {
  const cases: [what: string, text: () => string, message: RegExp][] = [
    ['an empty file', () => '', /^CsvFormatError: e\.csv: the file is empty$/],
    ['a byte order mark and blank lines only', () => '\ufeff\n\r\n  \n', /e\.csv: the file is empty/],
    [
      'a byte order mark and binary garbage',
      () => `\ufeff${asText(Uint8Array.from({ length: 512 }, (_, i) => (i * 151 + 17) & 255))}`,
      /e\.csv: row \d+: (required columns .* are missing from the header|the header's column \d+ has no name)/,
    ],
    ['a header of another format', () => 'id,lon,lat\n1,2,3\n', /e\.csv: row 1: required columns .* missing/],
    ['NaN coordinates', () => csv('s,freehand,,0,NaN,2,3'), /e\.csv: row 2, column "x": "NaN" is not a finite number/],
    [
      'infinite coordinates',
      () => csv('s,freehand,,0,1,-Infinity,3'),
      /row 2, column "y": "-Infinity" is not a finite/,
    ],
    ['a coordinate beyond float64', () => csv('s,freehand,,0,1,2,1e309'), /column "z": "1e309" is out of range/],
    ['a finite but absurd 1e308', () => csv('s,freehand,,0,1e308,2,3'), /column "x": 1e308 is out of range \(beyond/],
    [
      'a million-column header',
      () => `${HEADER},${Array.from({ length: 1_000_000 }, (_, i) => `c${i}`).join(',')}\n${goodRow}\n`,
      new RegExp(`row 1: the header has 1,000,007 columns; at most ${MAX_CSV_COLUMNS} are read`),
    ],
    [
      'a million-field data line',
      () => csv(`${goodRow}${',9'.repeat(1_000_000)}`),
      /row 2: 1000007 fields, but the header \(row 1\) has 7 columns/,
    ],
    ['an unterminated quote', () => csv(goodRow, '"s,freehand,,1,1,2,3'), /row 3: a quoted field is not closed/],
    ['a 2^31 point index', () => csv('s,freehand,,2147483648,1,2,3'), /stroke "s" freehand starts at point 2147483648/],
    [
      'a point index beyond 2^53',
      () => csv('s,freehand,,9007199254740993,1,2,3'),
      /"point_index": 9007199254740993 is too large/,
    ],
    [
      'a layer name of 5000 characters',
      () => `${HEADER},layer\n${goodRow},${'L'.repeat(5000)}\n`,
      new RegExp(`row 2, column "layer": is longer than ${MAX_CSV_TEXT_CELL} characters`),
    ],
    [
      `more than ${MAX_CSV_ROWS.toLocaleString('en-US')} rows`,
      () => `${csv(goodRow)}${'\n'.repeat(MAX_CSV_ROWS)}`,
      /e\.csv: row 4000001: the file has more than 4,000,000 rows/,
    ],
  ];
  for (const [what, text, message] of cases) {
    it(what, () => {
      expect(refusal(() => openCsv(text(), 'e.csv'))).toMatch(message);
    });
  }

  it('many unknown columns make one warning, not one per column', () => {
    const names = Array.from({ length: 200 }, (_, i) => `extra${i}`);
    const { parsed } = openCsv(`${HEADER},${names.join(',')}\n${goodRow}${','.repeat(200)}\n`, 'wide.csv');
    expect(parsed.warnings).toEqual([
      'wide.csv: 200 columns ("extra0", "extra1", "extra2", "extra3", "extra4", …) are not part of the strokes CSV format and are ignored',
    ]);
  });

  it('formula-like, markup and prototype-named cells are read as the literal text they are', () => {
    const cells = ['=HYPERLINK("http://evil.example","x")', "+cmd|' /C calc'!A0", '@SUM(1)', '-1+1'];
    const markup = HOSTILE_NAMES.slice(1, 3);
    const ids = [...cells, ...markup, '__proto__', 'constructor'];
    const quoted = (t: string) => `"${t.replace(/"/g, '""')}"`;
    const rows = ids.map((id) => `${quoted(id)},freehand,,0,1,2,3,${quoted(id)}`);
    const { parsed, imported } = openCsv(`${HEADER},layer\n${rows.join('\n')}\n`, 'formulas.csv');
    expect([...parsed.strokes.keys()]).toEqual(ids);
    expect(imported.map((s) => s.layerName)).toEqual(ids);
    expect(Object.getPrototypeOf(parsed.strokes.get('__proto__'))).toBe(Object.prototype);
  });
});

/** A session file's JSON, loosely typed: the fields the cases break. */
interface SessionJson {
  version: unknown;
  model: Record<string, unknown>;
  settings: Record<string, unknown>;
  document: { schemaVersion: unknown; records: Record<string, unknown>[] | unknown };
}

/** A valid session file's JSON, to break one field of. */
const validSession = () => JSON.parse(writeSessionFile(sessionOf(drawingOf(7)))) as SessionJson;
const recordOf = (j: SessionJson, typeName: string) =>
  (j.document.records as Record<string, unknown>[]).find((r) => r.typeName === typeName)!;

describe('hostile session files are refused naming the file and the field', () => {
  const samplesWith = (field: number, value: number) => {
    const samples = new Float64Array(SAMPLE_STRIDE * 2);
    samples[S.nz] = samples[SAMPLE_STRIDE + S.nz] = 1;
    samples[field] = value;
    return float64ToBase64(samples);
  };
  const firstStroke = (j: SessionJson) => recordOf(j, 'stroke');
  const edited = (edit: (j: SessionJson) => void) => () => {
    const j = validSession();
    edit(j);
    return JSON.stringify(j);
  };
  const cases: [what: string, text: () => string, message: RegExp][] = [
    ['an empty file', () => '', /^DocumentError: s\.d2v\.json: not valid JSON/],
    ['a byte order mark and garbage', () => '\ufeff\u0000\u0001PK\u0003\u0004garbage', /s\.d2v\.json: not valid JSON/],
    [
      '100,000 nested arrays',
      () => `${'['.repeat(100_000)}${']'.repeat(100_000)}`,
      /s\.d2v\.json: the file must be an object/,
    ],
    [
      '100,000 nested objects as the document',
      // Spliced in as text: JSON.stringify itself cannot write that deep.
      () =>
        JSON.stringify(validSession()).replace(
          /"document":.*\}$/,
          `"document":${'{"a":'.repeat(100_000)}1${'}'.repeat(100_000)}}`,
        ),
      /s\.d2v\.json: document: format must be "draw2vector-document"/,
    ],
    [
      'a future session version',
      edited((j) => {
        j.version = 2;
      }),
      /version 2 was written by a newer Draw2Vector/,
    ],
    [
      'a future document schema',
      edited((j) => {
        j.document.schemaVersion = 99;
      }),
      /document: schemaVersion 99 was written by a newer Draw2Vector/,
    ],
    [
      'NaN in the JSON',
      () => writeSessionFile(sessionOf(drawingOf(7))).replace('"diagonal":2', '"diagonal":NaN'),
      /not valid JSON/,
    ],
    [
      'a 1e999 brush radius (Infinity once parsed)',
      () => JSON.stringify(validSession()).replace('"brushRadius":0.01', '"brushRadius":1e999'),
      /settings\.brushRadius must be a finite number > 0 \(got Infinity\)/,
    ],
    [
      'a sample at 1e308',
      edited((j) => {
        firstStroke(j).samples = samplesWith(S.px, 1e308);
      }),
      /s\.d2v\.json: document: records\[\d+\]\.samples\[0\]\.px is 1e\+308, beyond ±1000000000000/,
    ],
    [
      'an infinite sample',
      edited((j) => {
        firstStroke(j).samples = samplesWith(S.oy, Number.NEGATIVE_INFINITY);
      }),
      /records\[\d+\]: samples\[0\]\.oy must be finite \(got -Infinity\)/,
    ],
    [
      'a key index of 2^31',
      edited((j) => {
        (recordOf(j, 'curve').keyIndex as number[])[0] = 2 ** 31;
      }),
      /keyIndex must be an array of point indices/,
    ],
    [
      'a 10,000-character model name',
      edited((j) => {
        j.model.name = 'x'.repeat(10_000);
      }),
      /model\.name must be a string/,
    ],
    [
      'records that are not an array',
      edited((j) => {
        j.document.records = { length: 2 ** 31 };
      }),
      /records must be an array/,
    ],
  ];
  for (const [what, text, message] of cases) {
    it(what, () => {
      expect(refusal(() => openSession(text(), 's.d2v.json'))).toMatch(message);
    });
  }

  it('__proto__ and constructor keys anywhere pollute nothing and add nothing', () => {
    const hostile = '{"polluted":true,"isAdmin":true}';
    const text = writeSessionFile(sessionOf(drawingOf(7)))
      .replace('{"format":', `{"__proto__":${hostile},"constructor":{"prototype":${hostile}},"format":`)
      .replace('"model":{', `"model":{"__proto__":${hostile},`)
      .replace('"settings":{', `"settings":{"__proto__":${hostile},"constructor":${hostile},`)
      .replace('"records":[{', `"records":[{"__proto__":${hostile},`);
    const session = openSession(text, 'proto.d2v.json');
    for (const part of [session, session.model, session.settings, session.document.records[0]]) {
      expect(Object.getPrototypeOf(part)).toBe(Object.prototype);
      expect((part as Record<string, unknown>).polluted).toBeUndefined();
    }
  });

  it('markup in names is kept as the literal text it is', () => {
    const j = validSession();
    recordOf(j, 'layer').name = HOSTILE_NAMES[1];
    j.model.name = HOSTILE_NAMES[2];
    const session = openSession(JSON.stringify(j), 'markup.d2v.json');
    expect(session.model.name).toBe('<img src=x onerror=window.__pwned=3>');
    expect(session.document.records.find((r) => r.typeName === 'layer')).toMatchObject({ name: HOSTILE_NAMES[1] });
  });
});

describe('hostile bundle ZIPs are refused before anything is inflated', () => {
  const session = () => encoder.encode(writeSessionFile(sessionOf(drawingOf(3))));
  /** Deflate data that inflates to nothing sensible: reaching the inflater would give "is corrupt", not a limit. */
  const noise = Uint8Array.from({ length: 1024 }, (_, i) => (i * 197 + 11) & 255);
  const cases: [what: string, bytes: () => Uint8Array, message: RegExp][] = [
    ['an empty file', () => new Uint8Array(0), /^BundleError: b\.zip: not a ZIP archive/],
    ['a byte order mark and garbage', () => encoder.encode('\ufeffPK garbage'.repeat(50)), /b\.zip: not a ZIP archive/],
    [
      'a path-traversal entry ../../x',
      () => rawZip([{ name: '../../x.d2v.json', data: session() }]),
      /entry "\.\.\/\.\.\/x\.d2v\.json" points outside the archive/,
    ],
    ['an absolute entry name', () => rawZip([{ name: '/etc/x.d2v.json', data: session() }]), /has an absolute path/],
    [
      'a ZIP bomb: 1 KiB declaring 400 MiB',
      () => rawZip([{ name: 'bomb.d2v.json', data: noise, method: 8, size: 400 * 1024 ** 2 }]),
      /entry "bomb\.d2v\.json" expands more than 100× \(1 KiB to 400 MiB; refused as a possible ZIP bomb\)/,
    ],
    [
      'a ZIP bomb: 1 KiB declaring 2^31 bytes',
      () => rawZip([{ name: 'bomb.d2v.json', data: noise, method: 8, size: 2 ** 31 }]),
      /b\.zip: the archive expands to more than 512 MiB \(refused as a possible ZIP bomb\)/,
    ],
    [
      'entries that together declare more than 512 MiB',
      () =>
        rawZip(
          // 2.1 MiB each declaring 200 MiB: under the 100:1 ratio, over the total.
          Array.from({ length: 3 }, (_, i) => ({
            name: `part${i}.bin`,
            data: new Uint8Array(2.1 * 1024 ** 2),
            method: 8,
            size: 200 * 1024 ** 2,
          })),
        ),
      /^BundleError: b\.zip: the archive expands to more than 512 MiB/,
    ],
    [
      'a declared 65,535 entries (ZIP64)',
      () => rawZip([{ name: 'a.d2v.json', data: session() }], { declaredCount: 0xffff }),
      /ZIP64 archives are not supported/,
    ],
    [
      'a declared 2,000 entries',
      () => rawZip([{ name: 'a.d2v.json', data: session() }], { declaredCount: 2000 }),
      /the archive has 2000 entries; at most 1000/,
    ],
    [
      'a bundle cut in half',
      () => bundleOf(drawingOf(3)).subarray(0, 900),
      /not a ZIP archive \(no end of central directory/,
    ],
    [
      'duplicate entries',
      () =>
        rawZip([
          { name: 'a.d2v.json', data: session() },
          { name: 'a.d2v.json', data: encoder.encode('{}') },
        ]),
      /two entries are named "a\.d2v\.json"/,
    ],
    [
      'no session inside',
      () => writeZip([{ name: 'notes.txt', data: 'hello' }]),
      /b\.zip: holds no session file \(\.d2v\.json\)/,
    ],
    [
      'a session that is not UTF-8',
      () => writeZip([{ name: 'a.d2v.json', data: Uint8Array.of(0x7b, 0xff, 0xfe, 0x7d) }]),
      /b\.zip: entry "a\.d2v\.json" is not UTF-8 text/,
    ],
    [
      'a session inside that nests 100,000 arrays',
      () => writeZip([{ name: 'a.d2v.json', data: `${'['.repeat(100_000)}${']'.repeat(100_000)}` }]),
      /^DocumentError: b\.zip: a\.d2v\.json: the file must be an object/,
    ],
  ];
  for (const [what, bytes, message] of cases) {
    it(what, () => {
      expect(refusal(() => openBundle(bytes(), 'b.zip'))).toMatch(message);
    });
  }
});

/** Byte edits of a file: set, insert or delete at a position (taken modulo the length), then cut. */
const mutations = fc.record({
  edits: fc.array(
    fc.record({ op: fc.constantFrom('set', 'insert', 'delete'), at: fc.nat(), byte: fc.integer({ min: 0, max: 255 }) }),
    { maxLength: 6 },
  ),
  cut: fc.option(fc.double({ min: 0, max: 1, noNaN: true }), { freq: 3 }),
});

function mutate(source: Uint8Array, m: { edits: { op: string; at: number; byte: number }[]; cut: number | null }) {
  const bytes = [...source];
  for (const e of m.edits) {
    const at = bytes.length === 0 ? 0 : e.at % bytes.length;
    if (e.op === 'set' && bytes.length > 0) bytes[at] = e.byte;
    else if (e.op === 'insert') bytes.splice(at, 0, e.byte);
    else bytes.splice(at, 1);
  }
  return Uint8Array.from(m.cut === null ? bytes : bytes.slice(0, Math.floor(m.cut * bytes.length)));
}

const drawingSeed = fc.integer({ min: 1, max: 40 });

describe('fuzzing: mutated files are read as valid drawings or refused, never crash', () => {
  it('strokes CSV', () => {
    const counts = { read: 0, refused: 0 };
    fc.assert(
      fc.property(drawingSeed, mutations, (seed, m) => {
        const text = asText(mutate(encoder.encode(csvOf(drawingOf(seed))), m));
        counts[outcome(() => openCsv(text, 'fuzz.csv'), [CsvFormatError], 'fuzz.csv')]++;
      }),
      { seed: 42, numRuns: 400 },
    );
    // Both outcomes happen: the fuzzing reaches past the first check.
    expect(counts.read).toBeGreaterThan(20);
    expect(counts.refused).toBeGreaterThan(20);
  });

  it('session files, byte by byte', () => {
    const counts = { read: 0, refused: 0 };
    fc.assert(
      fc.property(drawingSeed, mutations, (seed, m) => {
        const text = asText(mutate(encoder.encode(writeSessionFile(sessionOf(drawingOf(seed)))), m));
        counts[outcome(() => openSession(text, 'fuzz.d2v.json'), [DocumentError], 'fuzz.d2v.json')]++;
      }),
      { seed: 42, numRuns: 300 },
    );
    expect(counts.read).toBeGreaterThan(10);
    expect(counts.refused).toBeGreaterThan(10);
  });

  it('session files, value by value (any JSON, absurd numbers, markup and prototype keys at any place)', () => {
    const hostileValue = fc.oneof(
      fc.jsonValue({ maxDepth: 3 }),
      fc.constantFrom(0, -1, 2 ** 31, 2 ** 53 + 1, 1e308, -1e308, 5e-324, '', '<script>x</script>', 'layer:', null),
      fc.constantFrom({ __proto__: null, polluted: true }, JSON.parse('{"__proto__":{"polluted":true}}')),
    );
    const counts = { read: 0, refused: 0 };
    fc.assert(
      fc.property(drawingSeed, fc.nat(), hostileValue, fc.boolean(), (seed, pick, value, remove) => {
        const json = JSON.parse(writeSessionFile(sessionOf(drawingOf(seed))));
        const places = placesOf(json);
        const [parent, key] = places[pick % places.length];
        if (remove) delete (parent as Record<string, unknown>)[key];
        else (parent as Record<string, unknown>)[key] = value;
        const text = JSON.stringify(json);
        counts[outcome(() => openSession(text, 'fuzz.d2v.json'), [DocumentError], 'fuzz.d2v.json')]++;
      }),
      { seed: 42, numRuns: 400 },
    );
    expect(counts.read).toBeGreaterThan(10);
    expect(counts.refused).toBeGreaterThan(100);
  });

  it('bundle ZIPs', () => {
    const counts = { read: 0, refused: 0 };
    fc.assert(
      fc.property(drawingSeed, mutations, (seed, m) => {
        const bytes = mutate(bundleOf(drawingOf(seed)), m);
        counts[outcome(() => openBundle(bytes, 'fuzz.zip'), [BundleError, DocumentError], 'fuzz.zip')]++;
      }),
      { seed: 42, numRuns: 300 },
    );
    expect(counts.read).toBeGreaterThan(10);
    expect(counts.refused).toBeGreaterThan(10);
  });
});

describe('fuzzing: valid drawings round-trip', () => {
  it('through the session file, the strokes CSV and the bundle', () => {
    fc.assert(
      fc.property(fc.integer({ min: 1, max: 100_000 }), (seed) => {
        const document = drawingOf(seed);
        const session = openSession(writeSessionFile(sessionOf(document)), 'rt.d2v.json');
        expect(serializeDocument(session.document)).toBe(serializeDocument(document));
        // The CSV holds what the writer wrote: writing what was read gives the same bytes.
        const text = csvOf(document);
        const { parsed } = openCsv(text, 'rt.csv');
        const decimals = coordinateDecimals(DIAGONAL);
        expect(writeStrokesCsv(parsed.strokes, { decimals, columns: parsed.optionalColumns })).toBe(text);
        const fromBundle = openBundle(bundleOf(document), 'rt.zip');
        expect(serializeDocument(fromBundle.document)).toBe(serializeDocument(document));
      }),
      { seed: 42, numRuns: 60 },
    );
  });
});

/** Every [parent, key] of a JSON value (object keys and array indices), the root's children first. */
function placesOf(root: unknown): [object, string][] {
  const out: [object, string][] = [];
  const visit = (value: unknown) => {
    if (typeof value !== 'object' || value === null) return;
    for (const key of Object.keys(value)) {
      out.push([value, key]);
      visit((value as Record<string, unknown>)[key]);
    }
  };
  visit(root);
  return out;
}
