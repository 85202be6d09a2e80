import { describe, expect, it } from 'vitest';
import { base64ToFloat64, decodeBase64, encodeBase64, float64ToBase64 } from '../../../src/core/document/base64';
import { DrawingDocument } from '../../../src/core/document/DrawingDocument';
import type { LayerId } from '../../../src/core/document/ids';
import { DocumentError } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import {
  DOCUMENT_FORMAT,
  parseDocument,
  SCHEMA_VERSION,
  serializeDocument,
} from '../../../src/core/document/serialize';
import { createRandom } from '../../../src/core/math/random';
import { makeSamples, strokeInput, T0, testDocument } from './fixtures';

const L1 = 'layer:t00000001' as LayerId;

/** Two layers (one hidden), three strokes, one of them without UVs (NaN u/v), active layer 2. */
function sampleDocument(): DrawingDocument {
  const doc = testDocument();
  const ink = doc.createId('layer');
  doc.apply([
    { type: 'addLayer', name: 'Ink "quoted" ✓', id: ink },
    { type: 'setLayerVisible', id: L1, visible: false },
    { type: 'addStroke', stroke: strokeInput(L1, { color: [0.1, 0.2, 0.3], radius: 0.0125 }) },
    {
      type: 'addStroke',
      stroke: strokeInput(ink, {
        samples: makeSamples(40, createRandom(7), true),
        device: 'xr-hand',
        projection: 'mimicry',
      }),
    },
    {
      type: 'addStroke',
      stroke: strokeInput(ink, { samples: makeSamples(1, createRandom(8)), createdAt: T0 + 100.5 }),
    },
  ]);
  doc.setActiveLayer(ink);
  return doc;
}

/** The saved JSON of {@link sampleDocument} as an object, to break one field at a time. */
function savedJson(): { records: Record<string, unknown>[] } & Record<string, unknown> {
  return JSON.parse(serializeDocument(sampleDocument()));
}

function expectParseError(json: unknown, message: RegExp): void {
  const text = typeof json === 'string' ? json : JSON.stringify(json);
  expect(() => parseDocument(text)).toThrow(DocumentError);
  expect(() => parseDocument(text)).toThrow(message);
}

describe('serializeDocument / parseDocument', () => {
  it('round-trips the document exactly, NaN texture coordinates included', () => {
    const doc = sampleDocument();
    const text = serializeDocument(doc);
    const snapshot = parseDocument(text);
    expect(snapshot).toEqual(doc.getSnapshot());
    const stroke = snapshot.records.find((r) => r.typeName === 'stroke' && r.device === 'xr-hand');
    expect(stroke?.typeName === 'stroke' && Number.isNaN(stroke.samples[S.u])).toBe(true);
    expect(serializeDocument(snapshot)).toBe(text);
    const loaded = new DrawingDocument({ snapshot });
    expect(loaded.getSnapshot()).toEqual(doc.getSnapshot());
    expect(loaded.activeLayerId).toBe(doc.activeLayerId);
  });

  it('writes the documented layout', () => {
    const json = savedJson();
    expect(json.format).toBe(DOCUMENT_FORMAT);
    expect(json.schemaVersion).toBe(SCHEMA_VERSION);
    expect(json.records[0]).toEqual({ typeName: 'layer', id: L1, name: 'Layer 1', visible: false, order: 0 });
    expect(json.records[2]).toEqual({
      typeName: 'stroke',
      id: 'stroke:t00000003',
      layerId: L1,
      color: [0.1, 0.2, 0.3],
      radius: 0.0125,
      projection: 'spraycan',
      device: 'mouse',
      samples: float64ToBase64(makeSamples(3)),
      createdAt: 1_765_000_000_001,
      erase: false,
      visible: true,
    });
  });

  it('parses what it wrote into a document that a default document can load', () => {
    const doc = new DrawingDocument();
    doc.load(parseDocument(serializeDocument(sampleDocument())));
    expect(doc.getStrokes()).toHaveLength(3);
    expect(doc.getLayers().map((l) => l.name)).toEqual(['Layer 1', 'Ink "quoted" ✓']);
  });

  const broken: [string, (json: ReturnType<typeof savedJson>) => unknown, RegExp][] = [
    ['text that is not JSON', () => '{"format": ', /parseDocument: not valid JSON \(/],
    ['a JSON array', () => [], /parseDocument: expected a JSON object \(got an array of 0\)/],
    [
      'another format',
      (j) => ({ ...j, format: 'tldraw' }),
      /format must be "draw2vector-document" \(got "tldraw"\): not a Draw2Vector document/,
    ],
    [
      'a missing schemaVersion',
      (j) => ({ ...j, schemaVersion: undefined }),
      /schemaVersion must be a positive integer \(got nothing\)/,
    ],
    [
      'a string schemaVersion',
      (j) => ({ ...j, schemaVersion: '1' }),
      /schemaVersion must be a positive integer \(got "1"\)/,
    ],
    [
      'a newer schemaVersion',
      (j) => ({ ...j, schemaVersion: SCHEMA_VERSION + 1 }),
      new RegExp(
        `schemaVersion ${SCHEMA_VERSION + 1} was written by a newer Draw2Vector; this version reads up to ${SCHEMA_VERSION}`,
      ),
    ],
    [
      'missing records',
      (j) => ({ ...j, records: undefined }),
      /parseDocument: records must be an array \(got nothing\)/,
    ],
    ['no layer', (j) => ({ ...j, records: [], activeLayerId: undefined }), /a document needs at least one layer/],
    [
      'a record that is not an object',
      (j) => ({ ...j, records: [...j.records, 3] }),
      /records\[5\] must be an object \(got 3\)/,
    ],
    [
      'an unknown record type',
      (j) => ({ ...j, records: [...j.records, { typeName: 'polygon', id: 'polygon:1' }] }),
      /records\[5\]: typeName must be one of layer, stroke, curve \(got "polygon"\)/,
    ],
    [
      'a missing id',
      (j) => edit(j, 0, { id: undefined }),
      /records\[0\]: id must be a layer id \("layer:…"\) \(got nothing\)/,
    ],
    ['a stroke id on a layer', (j) => edit(j, 0, { id: 'stroke:x' }), /records\[0\]: id must be a layer id/],
    [
      'a repeated id',
      (j) => edit(j, 3, { id: 'stroke:t00000003' }),
      /records\[3\]: id is used by an earlier record \(got "stroke:t00000003"\)/,
    ],
    ['a numeric layer name', (j) => edit(j, 1, { name: 7 }), /records\[1\]: name must be a non-empty string \(got 7\)/],
    [
      'a missing visibility',
      (j) => edit(j, 0, { visible: undefined }),
      /records\[0\]: visible must be true or false \(got nothing\)/,
    ],
    ['a fractional order', (j) => edit(j, 1, { order: 0.5 }), /records\[1\]: order must be an integer \(got 0.5\)/],
    [
      'repeated orders',
      (j) => edit(j, 1, { order: 0 }),
      /layer orders must be 0..1 with no gaps or repeats \(got 0, 0\)/,
    ],
    [
      'a stroke on a missing layer',
      (j) => edit(j, 2, { layerId: 'layer:nope' }),
      /records\[2\]: layerId names no layer of this document \(got "layer:nope"\)/,
    ],
    [
      'a null radius (NaN when saved)',
      (j) => edit(j, 2, { radius: null }),
      /records\[2\]: radius must be a finite number > 0 \(model units\) \(got null\)/,
    ],
    ['a string radius', (j) => edit(j, 2, { radius: '0.01' }), /records\[2\]: radius must be .*\(got "0.01"\)/],
    [
      'a two-channel colour',
      (j) => edit(j, 2, { color: [1, 0] }),
      /records\[2\]: color must be \[r, g, b\] \(got an array of 2\)/,
    ],
    [
      'a colour channel of 255',
      (j) => edit(j, 2, { color: [255, 0, 0] }),
      /records\[2\]: color\[0\] must be a number in 0..1 \(got 255\)/,
    ],
    ['an unknown device', (j) => edit(j, 3, { device: 'wand' }), /records\[3\]: device must be one of/],
    [
      'a missing createdAt',
      (j) => edit(j, 4, { createdAt: undefined }),
      /records\[4\]: createdAt must be a finite number \(ms\) \(got nothing\)/,
    ],
    [
      'samples as a number array',
      (j) => edit(j, 2, { samples: [1, 2, 3] }),
      /records\[2\]: samples must be a base64 string \(got an array of 3\)/,
    ],
    [
      'samples that are not base64',
      (j) => edit(j, 2, { samples: 'not base64!' }),
      /records\[2\]: samples is not base64 of whole float64 values/,
    ],
    [
      'samples cut mid-value',
      (j) => edit(j, 2, { samples: encodeBase64(new Uint8Array(12)) }),
      /records\[2\]: samples is not base64 of whole float64 values/,
    ],
    [
      'samples cut mid-sample',
      (j) => edit(j, 2, { samples: float64ToBase64(new Float64Array(SAMPLE_STRIDE + 2)) }),
      /records\[2\]: samples length must be a multiple of SAMPLE_STRIDE \(19\) \(got 21\)/,
    ],
    [
      'a NaN position in the samples',
      (j) => edit(j, 3, { samples: withNaN(S.px, 5) }),
      /records\[3\]: samples\[5\]\.px must be finite \(got NaN\)/,
    ],
    [
      'an infinite normal in the samples',
      (j) => edit(j, 3, { samples: withValue(S.ny, 0, Number.POSITIVE_INFINITY) }),
      /records\[3\]: samples\[0\]\.ny must be finite \(got Infinity\)/,
    ],
    [
      'an active layer that does not exist',
      (j) => ({ ...j, activeLayerId: 'layer:nope' }),
      /parseDocument: activeLayerId names no layer of this document \(got "layer:nope"\)/,
    ],
    [
      'a numeric active layer',
      (j) => ({ ...j, activeLayerId: 3 }),
      /parseDocument: activeLayerId must be a string \(got 3\)/,
    ],
  ];

  it.each(broken)('refuses %s, naming the problem', (_, breakIt, message) => {
    expectParseError(breakIt(savedJson()), message);
  });

  it('accepts a file without an active layer (the top layer becomes active)', () => {
    const snapshot = parseDocument(JSON.stringify({ ...savedJson(), activeLayerId: undefined }));
    expect(new DrawingDocument({ snapshot }).activeLayerId).toBe('layer:t00000002');
  });

  it('refuses to load a broken file into a document, leaving it unchanged', () => {
    const doc = sampleDocument();
    const before = serializeDocument(doc);
    const text = JSON.stringify(edit(savedJson(), 3, { samples: withNaN(S.t, 0) }));
    expect(() => doc.load(parseDocument(text))).toThrow(/samples\[0\]\.t must be finite/);
    expect(serializeDocument(doc)).toBe(before);
  });
});

describe('base64 codec', () => {
  it('matches Node Buffer on random bytes of every length mod 3', () => {
    const random = createRandom(3);
    for (let n = 0; n < 64; n++) {
      const bytes = Uint8Array.from({ length: n * 7 }, () => Math.floor(random() * 256));
      const text = encodeBase64(bytes);
      expect(text).toBe(Buffer.from(bytes).toString('base64'));
      expect(decodeBase64(text)).toEqual(bytes);
    }
    const big = Uint8Array.from({ length: 100_003 }, (_, i) => (i * 31) & 255);
    expect(encodeBase64(big)).toBe(Buffer.from(big).toString('base64'));
  });

  it.each(['A', 'AB=', 'A===', '====', 'AB=C', 'AB C', 'ABC\n', 'ABCé', 'AB-_'])('refuses %j', (text) => {
    expect(decodeBase64(text)).toBeUndefined();
  });

  it('stores float64 little-endian, bit for bit', () => {
    const values = new Float64Array([1, -0, Number.NaN, 5e6 + 1e-9, Number.MIN_VALUE, -Number.MAX_VALUE]);
    const bytes = Buffer.from(float64ToBase64(values), 'base64');
    expect(bytes.readDoubleLE(8 * 3)).toBe(5e6 + 1e-9);
    expect(base64ToFloat64(float64ToBase64(values))).toEqual(values);
    expect(Object.is(base64ToFloat64(float64ToBase64(values))![1], -0)).toBe(true);
  });
});

function edit(json: ReturnType<typeof savedJson>, index: number, fields: Record<string, unknown>) {
  const records = json.records.map((r, i) => (i === index ? { ...r, ...fields } : r));
  return { ...json, records };
}

function withValue(field: number, sample: number, value: number): string {
  const samples = makeSamples(40, createRandom(7), true);
  samples[sample * SAMPLE_STRIDE + field] = value;
  return float64ToBase64(samples);
}

function withNaN(field: number, sample: number): string {
  return withValue(field, sample, Number.NaN);
}
