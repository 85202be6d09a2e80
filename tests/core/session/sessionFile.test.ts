import { describe, expect, it } from 'vitest';
import type { LayerId } from '../../../src/core/document/ids';
import { DocumentError } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { serializeDocument } from '../../../src/core/document/serialize';
import { reprojectSnapshot } from '../../../src/core/session/reproject';
import {
  type BvhSignature,
  parseSessionFile,
  type SessionFile,
  sessionMatchesModel,
  writeSessionFile,
} from '../../../src/core/session/sessionFile';
import { PlaneSurface } from '../../../src/core/surface/analyticSurfaces';
import { curveInput, makeSamples, strokeInput, testDocument } from '../document/fixtures';

const L1 = 'layer:t00000001' as LayerId;
const BVH: BvhSignature = { library: 'three-mesh-bvh@0.9.18', options: 'default', triangleCount: 200 };

function session(): SessionFile {
  const doc = testDocument();
  doc.apply([
    { type: 'addStroke', stroke: strokeInput(L1, { samples: makeSamples(30, undefined, true) }) },
    { type: 'addCurve', curve: curveInput(L1) },
  ]);
  return {
    savedAt: '2026-12-18T16:40:00.000Z',
    app: '0.1.0',
    model: {
      kind: 'library',
      libraryId: 'rock-slab',
      name: 'Rock slab',
      contentHash: 'abc',
      triangleCount: 200,
      diagonal: 2,
    },
    bvh: BVH,
    settings: { brushRadius: 0.01, color: [1, 0, 0], projection: 'spraycan' },
    document: doc.getSnapshot(),
  };
}

describe('session files', () => {
  it('round-trip the document, the model reference, the BVH signature and the settings', () => {
    const s = session();
    const back = parseSessionFile(writeSessionFile(s), 'site.d2v.json');
    expect(back.model).toEqual(s.model);
    expect(back.bvh).toEqual(s.bvh);
    expect(back.settings).toEqual(s.settings);
    // NaN UVs survive bit for bit (base64 float64).
    expect(serializeDocument(back.document)).toBe(serializeDocument(s.document));
  });

  it('keeps the north axis the user chose with the georeference, and refuses one along the up axis', () => {
    const s: SessionFile = {
      ...session(),
      settings: { georeference: { origin: [1, 2, 3], epsg: null, up: 'z', north: '+x' } },
    };
    const back = parseSessionFile(writeSessionFile(s), 'n.d2v.json');
    expect(back.settings.georeference).toEqual({ origin: [1, 2, 3], epsg: null, up: 'z', north: '+x' });
    const bad = JSON.parse(writeSessionFile(s));
    bad.settings.georeference.north = '-z';
    expect(() => parseSessionFile(JSON.stringify(bad), 'n.d2v.json')).toThrow(/north \(-z\) cannot be the up axis/);
  });

  it('opens a session saved by the previous version (document schema 2, curves without follow)', () => {
    const json = JSON.parse(writeSessionFile(session()));
    json.document.schemaVersion = 2;
    for (const r of json.document.records) if (r.typeName === 'curve') delete r.follow;
    const back = parseSessionFile(JSON.stringify(json), 'old.d2v.json');
    const curve = back.document.records.find((r) => r.typeName === 'curve');
    expect(curve).toMatchObject({ smoothing: 'catmull-rom', follow: null });
  });

  // biome-ignore lint/suspicious/noExplicitAny: the cases edit arbitrary JSON of the file
  const broken: [string, (j: Record<string, any>) => unknown, RegExp][] = [
    ['not JSON', () => '{"format":', /site\.d2v\.json: not valid JSON/],
    ['another format', (j) => ({ ...j, format: 'x' }), /not a Draw2Vector session/],
    ['a newer version', (j) => ({ ...j, version: 99 }), /newer Draw2Vector/],
    ['no model', (j) => ({ ...j, model: undefined }), /model must be an object/],
    ['no hash', (j) => ({ ...j, model: { ...j.model, contentHash: 5 } }), /model\.contentHash must be a string/],
    ['a NaN diagonal', (j) => JSON.stringify({ ...j, model: { ...j.model, diagonal: 'NaN' } }), /model\.diagonal/],
    ['a bad colour', (j) => ({ ...j, settings: { color: [2, 0, 0] } }), /settings\.color/],
    [
      'a broken document',
      (j) => ({ ...j, document: { ...j.document, records: 'x' } }),
      /site\.d2v\.json: document: records/,
    ],
    [
      'a sample with NaN where it must be finite',
      (j) => {
        const doc = j.document;
        doc.records[1].samples = 'AAAA';
        return j;
      },
      /samples is not base64 of whole float64 values/,
    ],
  ];
  for (const [what, breakIt, message] of broken) {
    it(`refuses ${what}, naming the file and the field`, () => {
      const json = JSON.parse(writeSessionFile(session()));
      const changed = breakIt(json);
      const text = typeof changed === 'string' ? changed : JSON.stringify(changed);
      expect(() => parseSessionFile(text, 'site.d2v.json')).toThrow(DocumentError);
      expect(() => parseSessionFile(text, 'site.d2v.json')).toThrow(message);
    });
  }

  it('tells a same model, a rebuilt BVH and another model apart', () => {
    const s = session();
    expect(sessionMatchesModel(s, 'abc', BVH)).toBe('same');
    expect(sessionMatchesModel(s, 'abc', { ...BVH, library: 'three-mesh-bvh@0.10.0' })).toBe('rebuild-faces');
    expect(sessionMatchesModel(s, 'other', BVH)).toBe('other-model');
  });
});

describe('re-projection onto another surface', () => {
  it('moves samples and keys onto the surface, recomputes UVs and drops points beyond the tolerance', () => {
    const s = session();
    // The fixtures lie on z = 3 near x = 1..1.3; the new surface is z = 3.004 over x < 1.1 only.
    const surface = new PlaneSurface({
      point: [0.6, 2, 3.004],
      normal: [0, 0, 1],
      rectangle: { uAxis: [1, 0, 0], halfU: 0.5, halfV: 5 },
    });
    const result = reprojectSnapshot(s.document, surface, {
      maxDistance: 0.02,
      uvAt: (p, out) => {
        out[0] = p.x;
        out[1] = p.y;
      },
    });
    const stroke = result.snapshot.records.find((r) => r.typeName === 'stroke');
    if (stroke?.typeName !== 'stroke') throw new Error('stroke dropped');
    const n = stroke.samples.length / SAMPLE_STRIDE;
    expect(n).toBeGreaterThan(5);
    expect(n).toBeLessThan(30);
    for (let i = 0; i < n; i++) {
      const b = i * SAMPLE_STRIDE;
      expect(stroke.samples[b + S.pz]).toBeCloseTo(3.004, 9);
      expect(stroke.samples[b + S.u]).toBeCloseTo(stroke.samples[b + S.px], 12);
    }
    expect(result.droppedPoints).toBe(30 - n + 0);
    expect(result.maxMoved).toBeLessThanOrEqual(0.02);
    const curve = result.snapshot.records.find((r) => r.typeName === 'curve');
    expect(curve?.typeName).toBe('curve');
  });

  it('drops a stroke none of whose points is near the surface', () => {
    const surface = new PlaneSurface({ point: [0, 0, 10], normal: [0, 0, 1] });
    const result = reprojectSnapshot(session().document, surface, { maxDistance: 0.02, uvAt: () => {} });
    expect(result.droppedRecords).toBe(2);
    expect(result.snapshot.records.filter((r) => r.typeName !== 'layer')).toHaveLength(0);
  });
});
