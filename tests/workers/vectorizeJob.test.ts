import { beforeAll, describe, expect, it } from 'vitest';
import { buildCurve } from '../../src/core/curves/buildCurve';
import { enclosedArea } from '../../src/core/curves/measure';
import { DEFAULT_FOLLOW } from '../../src/core/follow/followSettings';
import { generateRockSlab } from '../../src/core/model/rockSlab';
import { PlaneSurface } from '../../src/core/surface/analyticSurfaces';
import type { SurfaceQuery } from '../../src/core/surface/SurfaceQuery';
import { loadModel } from '../../src/scene/loading/loadModel';
import {
  BvhSurfaceQuery,
  type SerializedSurfaces,
  serializeSurfaces,
  surfaceEntriesOf,
} from '../../src/scene/surface/BvhSurfaceQuery';
import { looksForTransfer, modelLooks } from '../../src/scene/surface/meshLooks';
import type { WorkerReply, WorkerRequest, WorkerScope } from '../../src/workers/protocol';
import { VectorizeClient } from '../../src/workers/VectorizeClient';
import {
  SUPERSEDED,
  serveVectorizeJobs,
  type VectorizeRequest,
  type VectorizeResult,
  VectorizeService,
} from '../../src/workers/vectorizeJob';
import { rockKeys } from '../core/curves/fixtures';
import { texturedSheet } from '../helpers/followFixtures';
import { buildGlb } from '../helpers/glb';
import { nodeServices } from '../helpers/nodeServices';
import type { TestSurface } from '../helpers/surfaces';

const flat = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });
/** A unit square on the plane z = 0, closed by repeating its first point. */
const square = () => new Float64Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 0]);
/** A bow tie with unequal lobes: it crosses itself over its plane, so its area cannot be measured. */
const bowTie = () => new Float64Array([0, 0, 0, 3, 2, 0, 3, 0, 0, 0, 1, 0]);

/** A service whose "payload" is the surface itself (the worker's deserialization is tested below). */
function serviceOn(surface: SurfaceQuery, modelKey = 'm1'): VectorizeService<SurfaceQuery> {
  const service = new VectorizeService<SurfaceQuery>((payload) => payload);
  service.handle({ kind: 'surface', modelKey, payload: surface });
  return service;
}

function areaOf(service: VectorizeService<SurfaceQuery>, points: Float64Array, modelKey = 'm1') {
  const { result } = service.handle({ kind: 'area', modelKey, curveKey: 'c1', points });
  if (result.kind !== 'area') throw new Error(`expected an area result, got ${result.kind}`);
  return result;
}

/** A worker in this thread: the job loop on a fake scope, messages structured-cloned with their transfers. */
class InProcessWorker<Payload> {
  onmessage: ((event: MessageEvent) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  readonly received: VectorizeRequest<Payload>[] = [];
  private readonly scope: WorkerScope = {
    onmessage: null,
    postMessage: (message, transfer = []) => this.onmessage?.({ data: clone(message, transfer) } as MessageEvent),
  };

  constructor(service: VectorizeService<Payload>) {
    serveVectorizeJobs(this.scope, service);
  }

  postMessage(message: WorkerRequest<VectorizeRequest<Payload>>, transfer: Transferable[] = []): void {
    const data = clone(message, transfer);
    this.received.push(data.request);
    this.scope.onmessage?.({ data } as MessageEvent);
  }

  terminate(): void {}
}

function clone<T>(message: T, transfer: Transferable[]): T {
  return structuredClone(message, { transfer: transfer as Transferable[] & StructuredSerializeOptions['transfer'] });
}

describe('VectorizeService area requests', () => {
  let rock: TestSurface & { serialized: ReturnType<typeof serializeSurfaces> };
  beforeAll(async () => {
    const slab = generateRockSlab({ textureSize: 0, cellSizeM: 0.025 });
    const glb = buildGlb([{ positions: slab.positions, index: slab.index, translation: [0, 0, 0], name: 'rock' }]);
    const model = await loadModel({ kind: 'bytes', name: 'rock.glb', bytes: glb }, nodeServices());
    const surface = BvhSurfaceQuery.fromModel(model);
    const diagonal = Math.hypot(...model.bounds.max.map((v, i) => v - model.bounds.min[i]));
    const serialized = serializeSurfaces(surfaceEntriesOf(model));
    rock = { name: 'rock', surface, bounds: model.bounds, diagonal, triangleCount: model.triangleCount, serialized };
  }, 120_000);

  it('answers what enclosedArea gives, against the surface sent as the worker receives it', () => {
    const { payload, transfer } = rock.serialized;
    const service = new VectorizeService(BvhSurfaceQuery.fromSerialized);
    service.handle({ kind: 'surface', modelKey: 'rock', payload: clone(payload, transfer) });
    const keys = rockKeys(rock, 16, 31, true);
    const curve = buildCurve(keys, true, 'catmull-rom', rock.surface, rock.diagonal);
    const direct = enclosedArea(curve.points, rock.surface);
    expect(direct.error).toBeUndefined();
    const { result } = service.handle({ kind: 'area', modelKey: 'rock', curveKey: 'c', points: curve.points.slice() });
    expect(result).toMatchObject({ kind: 'area', curveKey: 'c' });
    if (result.kind !== 'area') return;
    expect(result.error).toBeUndefined();
    expect('error' in result).toBe(false);
    expect(result.area).toBeGreaterThan(0);
    // The same BVHs on both sides: the same area but for rounding.
    expect(Math.abs(result.area - direct.area)).toBeLessThan(1e-9 * direct.area);
  });

  it('answers exactly as enclosedArea on the same surface, errors included', () => {
    const service = serviceOn(flat);
    const ok = areaOf(service, square());
    expect(ok.area).toBe(enclosedArea(square(), flat).area);
    expect(ok.area).toBeCloseTo(1, 9);
    for (const points of [bowTie(), new Float64Array([0, 0, 0, 1, 0, 0, 2, 0, 0])]) {
      const direct = enclosedArea(points, flat);
      expect(direct.error).toMatch(/./);
      expect(areaOf(service, points)).toMatchObject({ area: 0, error: direct.error });
    }
    expect(areaOf(service, bowTie()).error).toBe('the loop crosses itself over its best-fit plane');
  });

  it('refuses a request for another model than the one it holds', () => {
    expect(() => areaOf(serviceOn(flat, 'm1'), square(), 'm2')).toThrow(/not loaded in the worker/);
  });
});

describe('the vectorize job loop', () => {
  it('runs only the newest queued area request of a curve; other curves and strokes are not affected', async () => {
    const replies: WorkerReply<VectorizeResult>[] = [];
    const scope: WorkerScope = { onmessage: null, postMessage: (message) => replies.push(message as never) };
    serveVectorizeJobs(scope, new VectorizeService<SurfaceQuery>((payload) => payload));
    const send = (jobId: number, request: VectorizeRequest<SurfaceQuery>) =>
      scope.onmessage?.({ data: { jobId, request } } as MessageEvent);
    send(1, { kind: 'surface', modelKey: 'm', payload: flat });
    send(2, { kind: 'area', modelKey: 'm', curveKey: 'A', points: square() });
    send(3, { kind: 'area', modelKey: 'm', curveKey: 'B', points: bowTie() });
    send(4, { kind: 'area', modelKey: 'm', curveKey: 'A', points: square() });
    // A stroke job keyed like the curve: a job of another kind, never superseded by it (it fails: wrong model).
    send(5, {
      kind: 'vectorize',
      modelKey: 'other',
      strokeKey: 'A',
      input: null as never,
      settings: {},
      modelDiagonal: 1,
    });
    send(6, { kind: 'area', modelKey: 'm', curveKey: 'A', points: square() });
    await expect.poll(() => replies.length).toBe(6);
    const byJob = new Map(replies.map((r) => [r.jobId, r]));
    expect(byJob.get(1)).toMatchObject({ kind: 'done', result: { kind: 'surface' } });
    expect(byJob.get(2)).toEqual({ jobId: 2, kind: 'error', message: SUPERSEDED });
    expect(byJob.get(4)).toEqual({ jobId: 4, kind: 'error', message: SUPERSEDED });
    expect(byJob.get(6)).toMatchObject({ kind: 'done', result: { kind: 'area', curveKey: 'A' } });
    expect(byJob.get(3)).toMatchObject({ kind: 'done', result: { kind: 'area', curveKey: 'B', area: 0 } });
    expect(byJob.get(5)).toMatchObject({ kind: 'error', message: expect.stringMatching(/not loaded/) });
  });
});

describe('VectorizeClient.measureArea', () => {
  // The surface crosses the (cloning) worker boundary by name: a class instance would lose its methods.
  function clientOn(surface: SurfaceQuery) {
    const worker = new InProcessWorker(new VectorizeService<string>(() => surface));
    const client = new VectorizeClient<string>(() => worker as unknown as Worker);
    void client.setSurface('m1', 'flat', []);
    return { client, worker };
  }

  it('measures a copy: the caller keeps its points', async () => {
    const { client, worker } = clientOn(flat);
    const points = square();
    const outcome = await client.measureArea('c1', points);
    expect(outcome?.area).toBeCloseTo(1, 9);
    expect(outcome?.error).toBeUndefined();
    expect(points.byteLength).toBe(square().byteLength);
    expect(points).toEqual(square());
    expect(worker.received.at(-1)).toMatchObject({ kind: 'area', modelKey: 'm1', curveKey: 'c1' });
  });

  it('reports the loop error as the area answer, not as a failure', async () => {
    const { client } = clientOn(flat);
    expect(await client.measureArea('c1', bowTie())).toMatchObject({
      area: 0,
      error: 'the loop crosses itself over its best-fit plane',
    });
  });

  it('resolves older requests for a curve null, and those sent before another model', async () => {
    const { client } = clientOn(flat);
    const older = client.measureArea('c1', square());
    const other = client.measureArea('c2', square());
    const newer = client.measureArea('c1', bowTie());
    expect(await older).toBeNull();
    expect((await other)?.area).toBeCloseTo(1, 9);
    expect((await newer)?.error).toMatch(/crosses itself/);
    const stale = client.measureArea('c1', square());
    void client.setSurface('m2', 'flat', []);
    expect(await stale).toBeNull();
    expect((await client.measureArea('c1', square()))?.area).toBeCloseTo(1, 9);
  });

  it('rejects when the worker cannot be created', async () => {
    const client = new VectorizeClient<string>(() => {
      throw new Error('no workers here');
    });
    await expect(client.measureArea('c1', square())).rejects.toThrow(/no workers here/);
  });
});

describe('VectorizeClient with Follow: the model look crosses to the worker', () => {
  it('follows a dark line on a textured sheet in the worker, from serialized surfaces and a transferred look', async () => {
    const lineY = (x: number) => 0.5 + 0.05 * Math.sin(x * 8);
    const sheet = await texturedSheet({
      size: 1,
      cells: 30,
      textureSize: 256,
      paint: (u, v, out) => out.fill(Math.abs(v - lineY(u)) < 0.008 ? 0.1 : 0.7),
    });
    const worker = new InProcessWorker(
      new VectorizeService<SerializedSurfaces>((payload) => BvhSurfaceQuery.fromSerialized(payload)),
    );
    const client = new VectorizeClient<SerializedSurfaces>(() => worker as unknown as Worker);
    const serialized = serializeSurfaces(surfaceEntriesOf(sheet.model));
    await client.setSurface('m1', serialized.payload, serialized.transfer);
    const images = [sheet.image];
    const { looks, transfer } = looksForTransfer(modelLooks(sheet.model, images));
    await client.setAppearance(looks, transfer);
    // The main thread keeps its own copy of the image (the transfer took a copy).
    expect(sheet.image.data.byteLength).toBe(256 * 256 * 4);
    const points: number[] = [];
    for (let x = 0.1; x <= 0.9; x += 0.005) points.push(x, lineY(x) + 0.015 * Math.sin(x * 11), 0);
    const input = { points: Float64Array.from(points), rayDirections: null, normals: null };
    const halfWidth = 0.03;
    const outcome = await client.vectorize('s1', input, {}, sheet.diagonal, { settings: DEFAULT_FOLLOW, halfWidth });
    expect(outcome?.follow?.followed).toBe(true);
    const curve = outcome!.curve.curve;
    let off = 0;
    for (let i = 0; i < curve.length; i += 3) off += Math.abs(curve[i + 1] - lineY(curve[i]));
    expect(off / (curve.length / 3)).toBeLessThan(1 / 256);
    // Without Follow, the same worker vectorizes as before (no outcome).
    const plain = await client.vectorize('s2', { ...input, points: Float64Array.from(points) }, {}, sheet.diagonal);
    expect(plain?.follow).toBeUndefined();
  });
});
