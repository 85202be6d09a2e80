import { describe, expect, it } from 'vitest';
import * as Y from 'yjs';
import { decodeRecordValue, encodeRecordValue, type RecordValue, recordsMap } from '../../../src/core/collab/yRecords';
import type { CurveRecord, DocRecord, LayerRecord, StrokeRecord } from '../../../src/core/document/records';
import { recordsEqual } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { createRandom } from '../../../src/core/math/random';
import { curveInput, makeSamples, strokeInput, testDocument } from '../document/fixtures';

/** A document with one of each record type (a stroke with NaN UVs and −0, a followed Catmull-Rom curve). */
function sampleRecords(): { layer: LayerRecord; stroke: StrokeRecord; curve: CurveRecord } {
  const doc = testDocument();
  const layer = doc.getLayers()[0];
  const samples = makeSamples(40, createRandom(7), true);
  samples[S.pz] = -0;
  samples[SAMPLE_STRIDE + S.px] = 1e-310; // subnormal
  doc.apply({ type: 'addStroke', stroke: strokeInput(layer.id, { samples, erase: true, visible: false }) });
  doc.apply({
    type: 'addCurve',
    curve: curveInput(layer.id, {
      smoothing: 'follow',
      follow: { measures: { darkness: 0.7, gradient: 0.3 }, corridor: 0.01 },
      spline: { catmullRomKind: 'chordal', samplesPerSpan: 3 },
      sourceStrokeId: doc.getStrokes()[0].id,
    }),
  });
  return { layer, stroke: doc.getStrokes()[0], curve: doc.getCurves()[0] };
}

const bytes = (a: Float64Array | Int32Array) => new Uint8Array(a.buffer, a.byteOffset, a.byteLength);

/** Sends values through a real Y update from one Y.Doc to another and returns the receiver's map and the update. */
function overTheWire(values: Record<string, unknown>): { map: Y.Map<RecordValue>; update: Uint8Array } {
  const a = new Y.Doc();
  const map = recordsMap(a);
  a.transact(() => {
    for (const [key, value] of Object.entries(values)) map.set(key, value as RecordValue);
  });
  const update = Y.encodeStateAsUpdate(a);
  const b = new Y.Doc();
  Y.applyUpdate(b, update);
  return { map: recordsMap(b), update };
}

function indexOfBytes(haystack: Uint8Array, needle: Uint8Array): number {
  outer: for (let i = 0; i + needle.length <= haystack.length; i++) {
    for (let j = 0; j < needle.length; j++) if (haystack[i + j] !== needle[j]) continue outer;
    return i;
  }
  return -1;
}

describe('yRecords codec', () => {
  it('round-trips every record type through a Yjs update, bit for bit', () => {
    const records: DocRecord[] = Object.values(sampleRecords());
    const { map } = overTheWire(Object.fromEntries(records.map((r) => [r.id, encodeRecordValue(r)])));
    for (const record of records) {
      const decoded = decodeRecordValue(record.id, map.get(record.id));
      if (!decoded.ok) throw new Error(decoded.reason);
      expect(recordsEqual(decoded.record, record)).toBe(true);
      expect(Object.isFrozen(decoded.record)).toBe(true);
      if (record.typeName === 'stroke' && decoded.record.typeName === 'stroke') {
        expect(bytes(decoded.record.samples)).toEqual(bytes(record.samples));
        expect(Object.is(decoded.record.samples[S.pz], -0)).toBe(true);
        expect(Number.isNaN(decoded.record.samples[S.u])).toBe(true);
        // An aligned copy of its own, not a view into the update.
        expect(decoded.record.samples.byteOffset).toBe(0);
        expect(decoded.record.samples.buffer.byteLength).toBe(record.samples.byteLength);
      }
      if (record.typeName === 'curve' && decoded.record.typeName === 'curve') {
        expect(bytes(decoded.record.keys)).toEqual(bytes(record.keys));
        expect(bytes(decoded.record.points)).toEqual(bytes(record.points));
        expect(decoded.record.keyIndex).toBeInstanceOf(Int32Array);
        expect(Array.from(decoded.record.keyIndex)).toEqual(Array.from(record.keyIndex));
        expect(decoded.record.follow).toEqual(record.follow);
        expect(decoded.record.spline).toEqual(record.spline);
      }
    }
  });

  it('sends sample arrays as binary: the update holds the raw float64 bytes, not numbers', () => {
    const { stroke } = sampleRecords();
    const { map, update } = overTheWire({ [stroke.id]: encodeRecordValue(stroke) });
    expect(map.get(stroke.id)?.samples).toBeInstanceOf(Uint8Array);
    expect(indexOfBytes(update, bytes(stroke.samples))).toBeGreaterThanOrEqual(0);
    // 40 × 19 doubles as numbers would take ≥ 1 byte of tag each on top; binary adds only the fields around them.
    expect(update.byteLength).toBeLessThan(stroke.samples.byteLength + 400);
  });

  it('refuses malformed values with a reason, never throwing', () => {
    const { layer, stroke, curve } = sampleRecords();
    const s = encodeRecordValue(stroke);
    const c = encodeRecordValue(curve);
    const l = encodeRecordValue(layer);
    const nanSamples = stroke.samples.slice();
    nanSamples[S.px] = Number.NaN;
    const badIndex = curve.keyIndex.slice();
    badIndex[1] = 10_000;
    const inherited = Object.create({ ...l }) as RecordValue; // what lib0 makes of a "__proto__" key
    const cases: [what: string, key: string, value: unknown, reason: RegExp][] = [
      ['a string', stroke.id, 'stroke', /must be an object/],
      ['an array', stroke.id, [1, 2], /must be an object/],
      ['binary', stroke.id, new Uint8Array(8), /must be an object/],
      ['an unknown typeName', 'script:x', { ...s, typeName: 'script', id: 'script:x' }, /typeName must be one of/],
      ['an id that is not its key', 'stroke:other', s, /id must be the key/],
      ['an id of the wrong kind', 'curve:x', { ...s, id: 'curve:x' }, /the id of a stroke/],
      ['samples as numbers', stroke.id, { ...s, samples: Array.from(stroke.samples) }, /samples must be the bytes/],
      ['samples of 7 bytes', stroke.id, { ...s, samples: new Uint8Array(7) }, /samples must be the bytes/],
      ['samples of 18 doubles', stroke.id, { ...s, samples: new Uint8Array(18 * 8) }, /SAMPLE_STRIDE/],
      ['no samples', stroke.id, { ...s, samples: new Uint8Array(0) }, /at least one sample/],
      ['a NaN position', stroke.id, { ...s, samples: bytes(nanSamples) }, /samples\[0\]\.px must be finite/],
      ['a radius of 0', stroke.id, { ...s, radius: 0 }, /radius/],
      ['a missing device', stroke.id, { ...s, device: undefined }, /device/],
      ['a keyIndex out of range', curve.id, { ...c, keyIndex: bytes(badIndex) }, /keyIndex\[1\]/],
      ['keyIndex of 6 bytes', curve.id, { ...c, keyIndex: new Uint8Array(6) }, /keyIndex must be the bytes/],
      ['bad follow settings', curve.id, { ...c, follow: { measures: {}, corridor: 0 } }, /follow/],
      ['an empty layer name', layer.id, { ...l, name: ' ' }, /name must be a non-empty string/],
      ['a fractional order', layer.id, { ...l, order: 1.5 }, /order must be an integer/],
      ['fields only on the prototype', layer.id, inherited, /typeName must be one of/],
    ];
    for (const [what, key, value, reason] of cases) {
      const decoded = decodeRecordValue(key, value);
      expect(decoded.ok, what).toBe(false);
      if (!decoded.ok) expect(decoded.reason, what).toMatch(reason);
    }
    // The same values as they arrive from the network are refused the same way.
    const { map } = overTheWire({ [stroke.id]: { ...s, samples: bytes(nanSamples) } });
    const decoded = decodeRecordValue(stroke.id, map.get(stroke.id));
    expect(decoded.ok).toBe(false);
  });

  it('drops fields a record does not have', () => {
    const { layer } = sampleRecords();
    const decoded = decodeRecordValue(layer.id, { ...encodeRecordValue(layer), onclick: 'alert(1)' });
    if (!decoded.ok) throw new Error(decoded.reason);
    expect(Object.keys(decoded.record).sort()).toEqual(['id', 'name', 'order', 'typeName', 'visible']);
  });
});
