/**
 * A long session at a size CI can afford (issue 15, item 4): 500 hand-model strokes and 100,000 points on the
 * default rock (96 k triangles, with UVs), generated as the long-session bench generates its 5,000 strokes. The
 * real code runs in Node: the document model, the undo history, the session file's writer and reader, the
 * autosave (against a spec-conformant IndexedDB), and Vectorize of every stroke through the vectorize worker's
 * job code on the serialized surface the worker receives. Behaviour only: no timings.
 */
import 'fake-indexeddb/auto';
import { createHash } from 'node:crypto';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import {
  countStrokePoints,
  generateLongSessionDocument,
  longSessionFile,
  meanSamplesPerStroke,
} from '../../src/core/corpus/longSession';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import type { DocumentSnapshot, StrokeRecord } from '../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../src/core/document/samples';
import { History } from '../../src/core/history/History';
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import { generateRockSlab } from '../../src/core/model/rockSlab';
import { parseSessionFile, sessionMatchesModel, writeSessionFile } from '../../src/core/session/sessionFile';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { strokeInputFromSamples } from '../../src/core/vectorize/strokeInput';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import {
  BvhSurfaceQuery,
  type SerializedSurfaces,
  serializeSurfaces,
  surfaceEntriesOf,
} from '../../src/scene/surface/BvhSurfaceQuery';
import { bvhSignatureOf } from '../../src/scene/surface/bvhSignature';
import { surfaceUvReader } from '../../src/scene/surface/surfaceUv';
import { Autosave, type AutosaveTarget } from '../../src/storage/Autosave';
import { AutosaveStore, DB_NAME } from '../../src/storage/AutosaveStore';
import { CurveActions, type CurveSession } from '../../src/ui/CurveActions';
import { VectorizeService } from '../../src/workers/vectorizeJob';
import { buildGlb } from '../helpers/glb';
import { nodeServices } from '../helpers/nodeServices';

const STROKES = 500;
const POINTS = 100_000;
const SEED = 20_261_215;

let model: LoadedModel;
let surface: BvhSurfaceQuery;
let diagonal: number;
let snapshot: DocumentSnapshot;

/**
 * The identity of a document's content: SHA-256 over its records in snapshot order, every field (typed arrays bit
 * for bit, NaN UVs included) and the active layer. As a hash of its saved JSON, without base64-encoding 15 MB.
 */
function documentHash(doc: DrawingDocument | DocumentSnapshot): string {
  const snapshot = doc instanceof DrawingDocument ? doc.getSnapshot() : doc;
  const hash = createHash('sha256').update(String(snapshot.activeLayerId));
  for (const record of snapshot.records) {
    const fields: Record<string, unknown> = {};
    for (const [name, value] of Object.entries(record).sort(([a], [b]) => (a < b ? -1 : 1))) {
      if (ArrayBuffer.isView(value)) hash.update(`${name}:`).update(value as Uint8Array);
      else fields[name] = value;
    }
    hash.update(JSON.stringify(fields));
  }
  return hash.digest('hex');
}

function strokesOf(s: DocumentSnapshot): StrokeRecord[] {
  return s.records.filter((r): r is StrokeRecord => r.typeName === 'stroke');
}

/** An empty document whose one layer is the snapshot's first: strokes of the long session can be added to it. */
function emptyDocumentLike(s: DocumentSnapshot): DrawingDocument {
  const layers = s.records.filter((r) => r.typeName === 'layer');
  return new DrawingDocument({ snapshot: { records: layers, activeLayerId: s.activeLayerId } });
}

beforeAll(async () => {
  const rock = generateRockSlab({ textureSize: 0 });
  const glb = buildGlb([{ positions: rock.positions, index: rock.index, normals: rock.normals, uvs: rock.uvs }]);
  model = await loadModel({ kind: 'bytes', name: 'rock-slab.glb', bytes: glb }, nodeServices());
  surface = BvhSurfaceQuery.fromModel(model);
  diagonal = boundsDiagonal(model.bounds);
  snapshot = generateLongSessionDocument({
    seed: SEED,
    surface,
    bounds: model.bounds,
    modelDiagonal: diagonal,
    strokeCount: STROKES,
    targetPoints: POINTS,
    uvAt: surfaceUvReader(model),
  });
}, 60_000);

afterAll(async () => {
  await new Promise<void>((resolve) => {
    const r = indexedDB.deleteDatabase(DB_NAME);
    r.onsuccess = r.onerror = r.onblocked = () => resolve();
  });
});

describe('the long-session generator', () => {
  it('draws the asked strokes and about the asked points, as the app records them, on three layers', () => {
    const { strokes, points } = countStrokePoints(snapshot);
    expect(strokes).toBe(STROKES);
    expect(Math.abs(points - POINTS) / POINTS).toBeLessThan(0.02);
    expect(snapshot.records.filter((r) => r.typeName === 'layer')).toHaveLength(3);
    expect(new Set(strokesOf(snapshot).map((s) => s.layerId)).size).toBe(3);
    // Every sample lies on its own face, has the UV of that face, a unit normal facing the ray, a ray that hits it.
    const at = createSurfacePoint();
    const uv: [number, number] = [0, 0];
    const uvAt = surfaceUvReader(model);
    let checked = 0;
    for (const stroke of strokesOf(snapshot).filter((_, i) => i % 25 === 0)) {
      const a = stroke.samples;
      for (let o = 0; o < a.length; o += 7 * SAMPLE_STRIDE) {
        const p = [a[o + S.px], a[o + S.py], a[o + S.pz]];
        expect(surface.closestPoint(p[0], p[1], p[2], 1e-6 * diagonal, at)).toBe(true);
        expect(at.face).toBe(a[o + S.face]);
        uvAt(at, uv);
        expect([a[o + S.u], a[o + S.v]]).toEqual(uv);
        expect(Math.hypot(a[o + S.nx], a[o + S.ny], a[o + S.nz])).toBeCloseTo(1, 9);
        expect(a[o + S.nx] * a[o + S.dx] + a[o + S.ny] * a[o + S.dy] + a[o + S.nz] * a[o + S.dz]).toBeLessThan(0);
        const back = Math.hypot(a[o + S.ox] - p[0], a[o + S.oy] - p[1], a[o + S.oz] - p[2]);
        expect(back).toBeCloseTo(0.5 * diagonal, 9);
        checked++;
      }
    }
    expect(checked).toBeGreaterThan(100);
  });

  it('is deterministic for a seed, and the hand model predicts its mean stroke length', () => {
    const options = { seed: SEED, surface, bounds: model.bounds, modelDiagonal: diagonal, strokeCount: 12 };
    const a = generateLongSessionDocument({ ...options, targetPoints: 2400, uvAt: surfaceUvReader(model) });
    const b = generateLongSessionDocument({ ...options, targetPoints: 2400, uvAt: surfaceUvReader(model) });
    expect(documentHash(a)).toBe(documentHash(b));
    expect(meanSamplesPerStroke()).toBeGreaterThan(100);
    expect(meanSamplesPerStroke(2)).toBeLessThan(meanSamplesPerStroke(1));
  });
});

describe('a long session through the document and the undo history', () => {
  it('adds every stroke as one step; undo all gives the empty document back, redo all the full one', () => {
    const doc = emptyDocumentLike(snapshot);
    const history = new History(doc);
    const emptyHash = documentHash(doc);
    for (const stroke of strokesOf(snapshot)) doc.apply({ type: 'addStroke', stroke });
    const fullHash = documentHash(doc);
    expect(fullHash).toBe(documentHash(snapshot));
    expect(history.undoCount).toBe(STROKES);
    let undone = 0;
    while (history.undo()) undone++;
    expect(undone).toBe(STROKES);
    expect(documentHash(doc)).toBe(emptyHash);
    let redone = 0;
    while (history.redo()) redone++;
    expect(redone).toBe(STROKES);
    expect(documentHash(doc)).toBe(fullHash);
  });

  it('removes every stroke in one step and undoes it exactly; a loaded session starts a fresh history', () => {
    const doc = new DrawingDocument();
    const history = new History(doc);
    doc.load(snapshot);
    expect(history.undoCount).toBe(0);
    const loaded = documentHash(doc);
    for (const layer of doc.getLayers()) doc.apply({ type: 'clearLayer', layerId: layer.id });
    expect(doc.strokeCount).toBe(0);
    // The history alone keeps the samples now, and says so.
    const bytes = countStrokePoints(snapshot).points * SAMPLE_STRIDE * 8;
    expect(history.heldBytes).toBeGreaterThanOrEqual(bytes);
    while (history.undo());
    expect(documentHash(doc)).toBe(loaded);
  });
});

describe('a long session saved and reopened', () => {
  it('round-trips through the session file, on the same model', () => {
    const text = writeSessionFile(
      longSessionFile(snapshot, {
        model: {
          kind: 'file',
          name: model.name,
          contentHash: model.contentHash,
          triangleCount: model.triangleCount,
          diagonal,
        },
        bvh: bvhSignatureOf(model),
        app: 'test',
      }),
    );
    const read = parseSessionFile(text, 'long.d2v.json');
    expect(sessionMatchesModel(read, model.contentHash, bvhSignatureOf(model))).toBe('same');
    expect(documentHash(read.document)).toBe(documentHash(snapshot));
    expect(countStrokePoints(read.document)).toEqual(countStrokePoints(snapshot));
  });

  it('is autosaved whole when loaded, and restored into an empty page', async () => {
    const target = (doc: DrawingDocument): AutosaveTarget => ({
      key: `file:${model.contentHash}`,
      doc,
      model: {
        kind: 'file',
        name: model.name,
        contentHash: model.contentHash,
        triangleCount: model.triangleCount,
        diagonal,
      },
      bvh: bvhSignatureOf(model),
      settings: () => ({}),
    });
    const quiet = { onFailure: () => {}, onRecovered: () => {}, onState: () => {} };
    const store = await AutosaveStore.open();
    const autosave = new Autosave(store, quiet);
    const doc = new DrawingDocument();
    await autosave.attach(target(doc));
    doc.load(snapshot);
    await autosave.flush();
    expect(autosave.state).toMatchObject({ savedRevision: autosave.state.revision, pending: 0, lastError: null });
    expect(autosave.state.lastWrite?.whole).toBe(true);
    // One more stroke after the load is written as a change of its own.
    const extra = strokesOf(snapshot)[0];
    doc.apply({
      type: 'addStroke',
      stroke: { ...extra, id: doc.createId('stroke'), createdAt: extra.createdAt + 1e9 },
    });
    await autosave.flush();
    expect(autosave.state.lastWrite?.whole).toBe(false);
    autosave.detach();
    store.close();

    const reopened = await AutosaveStore.open();
    const restoring = new Autosave(reopened, quiet);
    const fresh = new DrawingDocument();
    const { restored } = await restoring.attach(target(fresh));
    expect(restored).not.toBeNull();
    expect(documentHash(fresh)).toBe(documentHash(doc));
    expect(fresh.strokeCount).toBe(STROKES + 1);
    restoring.detach();
    reopened.close();
  });
});

describe('Vectorize of a long session', () => {
  it('vectorizes every stroke through the worker job code, in one undo step that undoes exactly', async () => {
    const doc = new DrawingDocument();
    const history = new History(doc);
    doc.load(snapshot);
    const before = documentHash(doc);
    // What the vectorize worker holds: the model's BVHs as they cross to it.
    const { payload } = serializeSurfaces(surfaceEntriesOf(model));
    const service = new VectorizeService<SerializedSurfaces>((p) => BvhSurfaceQuery.fromSerialized(p));
    service.handle({ kind: 'surface', modelKey: 'rock', payload: structuredClone(payload) });
    let jobs = 0;
    const session = { doc, surface, diagonal, model: { units: 'm', frame: model.frame } } as unknown as CurveSession;
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0.1, 0.85, 0.3], width: 3 }),
      () => {},
    );
    actions.vectorizeStroke = async (id) => {
      const stroke = doc.getStroke(id)!;
      jobs++;
      const { result } = service.handle({
        kind: 'vectorize',
        modelKey: 'rock',
        strokeKey: id,
        input: strokeInputFromSamples(stroke.samples),
        settings: {},
        modelDiagonal: diagonal,
      });
      if (result.kind !== 'curve') throw new Error(`expected a curve, got ${result.kind}`);
      return { curve: result.curve };
    };
    const ids = await actions.vectorize();
    expect(jobs).toBe(STROKES);
    expect(ids).toHaveLength(STROKES);
    expect(history.undoCount).toBe(1);
    const curves = doc.getCurves();
    expect(new Set(curves.map((c) => c.sourceStrokeId))).toEqual(new Set(doc.getStrokes().map((s) => s.id)));
    const at = createSurfacePoint();
    for (const curve of curves.filter((_, i) => i % 20 === 0)) {
      expect(curve.points.length).toBeGreaterThanOrEqual(6);
      const p = curve.points;
      for (let i = 0; i < p.length; i += 3 * 11) {
        expect(surface.closestPoint(p[i], p[i + 1], p[i + 2], Infinity, at)).toBe(true);
        expect(Math.hypot(at.x - p[i], at.y - p[i + 1], at.z - p[i + 2])).toBeLessThan(1e-6 * diagonal);
      }
    }
    // A second Vectorize finds nothing left to do.
    expect(await actions.vectorize()).toEqual([]);
    const after = documentHash(doc);
    expect(history.undo()).toBe(true);
    expect(documentHash(doc)).toBe(before);
    expect(history.redo()).toBe(true);
    expect(documentHash(doc)).toBe(after);
  });
});
