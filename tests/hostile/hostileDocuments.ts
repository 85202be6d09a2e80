/**
 * Seeded drawing files for the hostile-document corpus: valid drawings written by the app's own writers
 * (strokes CSV, session file, bundle ZIP), to mutate and to round-trip, and the byte-level helpers the
 * hand-written cases use (raw ZIP records that no honest writer would produce).
 */
import { writeZip } from '../../src/core/bundle/zipBundle';
import { type DocOp, DrawingDocument } from '../../src/core/document/DrawingDocument';
import { createIdFactory, type LayerId } from '../../src/core/document/ids';
import type { DocumentSnapshot, Rgb } from '../../src/core/document/records';
import { S, SampleBuffer } from '../../src/core/document/samples';
import { exportDocumentCsv } from '../../src/core/export/documentCsv';
import type { ModelFrame } from '../../src/core/georef/modelFrame';
import { createRandom, type Random } from '../../src/core/math/random';
import { type SessionFile, writeSessionFile } from '../../src/core/session/sessionFile';
import { makeCurveGeometry } from '../core/document/fixtures';

export const FRAME: ModelFrame = { offset: [0, 0, 0], up: 'y', georeference: null };
export const DIAGONAL = 2;

/** Layer names a drawing may carry: markup, formulas, quotes, commas and line breaks must all stay literal text. */
export const HOSTILE_NAMES = [
  'Layer 1',
  '<script>window.__pwned=2</script>',
  '<img src=x onerror=window.__pwned=3>',
  '=HYPERLINK("http://evil.example","x")',
  "+cmd|' /C calc'!A0",
  'faults, "north" wall',
  'line\nbreak',
  '__proto__',
  'constructor',
  'Höhle 洞窟 🪨',
];

/** A drawing of 1–3 layers, 1–4 strokes and 0–2 curves, all decided by `seed`. */
export function drawingOf(seed: number): DocumentSnapshot {
  const random = createRandom(seed);
  const int = (lo: number, hi: number) => lo + Math.floor(random() * (hi - lo + 1));
  let now = 1_765_000_000_000;
  const doc = new DrawingDocument({ ids: createIdFactory(`h${seed}-`), now: () => ++now });
  const layers: LayerId[] = [doc.activeLayerId];
  const ops: DocOp[] = [];
  for (let i = 1, n = int(1, 3); i < n; i++) {
    const id = doc.createId('layer');
    ops.push({ type: 'addLayer', id, name: HOSTILE_NAMES[int(0, HOSTILE_NAMES.length - 1)] });
    layers.push(id);
  }
  const color = (): Rgb => [random(), random(), random()];
  for (let i = 0, n = int(1, 4); i < n; i++) {
    ops.push({
      type: 'addStroke',
      stroke: {
        layerId: layers[int(0, layers.length - 1)],
        color: color(),
        radius: 0.001 + random() * 0.05,
        projection: random() < 0.5 ? 'spraycan' : 'mimicry',
        device: 'mouse',
        samples: samplesOf(int(1, 20), random, random() < 0.3),
      },
    });
  }
  for (let i = 0, n = int(0, 2); i < n; i++) {
    const keyCount = int(1, 6);
    ops.push({
      type: 'addCurve',
      curve: {
        layerId: layers[int(0, layers.length - 1)],
        color: color(),
        width: 1 + random() * 10,
        closed: keyCount >= 3 && random() < 0.3,
        smoothing: 'catmull-rom',
        ...makeCurveGeometry(keyCount, random),
      },
    });
  }
  doc.apply(ops);
  return doc.getSnapshot();
}

/** A random but valid freehand path near (1, 2, 3); `noUv`: NaN texture coordinates (a mesh without UVs). */
function samplesOf(count: number, random: Random, noUv: boolean): Float64Array {
  const buffer = new SampleBuffer(count);
  for (let i = 0; i < count; i++) {
    const b = buffer.appendSlot();
    const d = buffer.raw;
    d[b + S.px] = 1 + i * 0.01 + random() * 1e-3;
    d[b + S.py] = 2 + random() * 1e-3;
    d[b + S.pz] = 3 + random() * 1e-3;
    d[b + S.nz] = 1;
    d[b + S.u] = noUv ? Number.NaN : random();
    d[b + S.v] = noUv ? Number.NaN : random();
    d[b + S.ox] = d[b + S.px];
    d[b + S.oy] = d[b + S.py];
    d[b + S.oz] = 10;
    d[b + S.dz] = -1;
    d[b + S.t] = i * 16;
    d[b + S.pressure] = random();
    d[b + S.face] = Math.floor(random() * 1000);
  }
  return buffer.toArray();
}

export function sessionOf(document: DocumentSnapshot): SessionFile {
  return {
    savedAt: '2026-12-18T16:40:00.000Z',
    app: '0.1.0',
    model: {
      kind: 'library',
      libraryId: 'rock-slab',
      name: 'Rock slab',
      contentHash: 'ab'.repeat(32),
      triangleCount: 1000,
      diagonal: DIAGONAL,
    },
    bvh: { library: 'three-mesh-bvh@0.9.18', options: 'default', triangleCount: 1000 },
    settings: { brushRadius: 0.01, color: [1, 0, 0], projection: 'spraycan' },
    document,
  };
}

/** The strokes CSV _Export CSV_ writes for the drawing. */
export function csvOf(document: DocumentSnapshot): string {
  return exportDocumentCsv(document, { includeHidden: true, frame: FRAME, modelDiagonal: DIAGONAL });
}

/** A bundle as _Export all_ lays it out (the CSV, the session file, a metrics report), at a fixed date. */
export function bundleOf(document: DocumentSnapshot): Uint8Array {
  return writeZip(
    [
      { name: 'rock_2026-12-18_strokes.csv', data: csvOf(document) },
      { name: 'metrics.json', data: '{"schema":"draw2vector-metrics/1"}' },
      { name: 'rock_2026-12-18.d2v.json', data: writeSessionFile(sessionOf(document)) },
    ],
    undefined,
    new Date(2026, 11, 18),
  );
}

/**
 * A ZIP whose central directory says whatever `entries` say — names, sizes, the method — over the given data,
 * written record by record (no CRC or size checks: this is how hostile archives are made).
 */
export function rawZip(
  entries: { name: string; data: Uint8Array; method?: number; size?: number; crc?: number }[],
  options: { declaredCount?: number } = {},
): Uint8Array {
  const encoder = new TextEncoder();
  const locals: Uint8Array[] = [];
  const centrals: Uint8Array[] = [];
  let offset = 0;
  for (const e of entries) {
    const name = encoder.encode(e.name);
    const size = e.size ?? e.data.length;
    const local = new Uint8Array(30 + name.length + e.data.length);
    const lv = new DataView(local.buffer);
    lv.setUint32(0, 0x04034b50, true);
    lv.setUint16(4, 20, true);
    lv.setUint16(8, e.method ?? 0, true);
    lv.setUint32(14, e.crc ?? 0, true);
    lv.setUint32(18, e.data.length, true);
    lv.setUint32(22, size, true);
    lv.setUint16(26, name.length, true);
    local.set(name, 30);
    local.set(e.data, 30 + name.length);
    const central = new Uint8Array(46 + name.length);
    const cv = new DataView(central.buffer);
    cv.setUint32(0, 0x02014b50, true);
    cv.setUint16(4, 20, true);
    cv.setUint16(6, 20, true);
    cv.setUint16(10, e.method ?? 0, true);
    cv.setUint32(16, e.crc ?? 0, true);
    cv.setUint32(20, e.data.length, true);
    cv.setUint32(24, size, true);
    cv.setUint16(28, name.length, true);
    cv.setUint32(42, offset, true);
    central.set(name, 46);
    locals.push(local);
    centrals.push(central);
    offset += local.length;
  }
  const directorySize = centrals.reduce((a, c) => a + c.length, 0);
  const end = new Uint8Array(22);
  const ev = new DataView(end.buffer);
  ev.setUint32(0, 0x06054b50, true);
  const count = options.declaredCount ?? entries.length;
  ev.setUint16(8, count, true);
  ev.setUint16(10, count, true);
  ev.setUint32(12, directorySize, true);
  ev.setUint32(16, offset, true);
  const out = new Uint8Array(offset + directorySize + 22);
  let at = 0;
  for (const part of [...locals, ...centrals, end]) {
    out.set(part, at);
    at += part.length;
  }
  return out;
}
