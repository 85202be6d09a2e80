import { beforeAll, describe, expect, it } from 'vitest';
import { buildMetricsReport, type MetricsPair } from '../../src/core/metrics/report';
import { generateRockSlab } from '../../src/core/model/rockSlab';
import { orientationAxesOf } from '../../src/core/orientation/curveOrientation';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import {
  BvhSurfaceQuery,
  type SerializedSurfaces,
  serializeSurfaces,
  surfaceEntriesOf,
} from '../../src/scene/surface/BvhSurfaceQuery';
import type { WorkerRequest, WorkerScope } from '../../src/workers/protocol';
import { VectorizeClient } from '../../src/workers/VectorizeClient';
import {
  type MetricsJobOptions,
  serveVectorizeJobs,
  type VectorizeRequest,
  VectorizeService,
} from '../../src/workers/vectorizeJob';
import { buildGlb } from '../helpers/glb';
import { nodeServices } from '../helpers/nodeServices';

/**
 * The vectorize worker's metrics job: the report it answers is the one `buildMetricsReport` gives on the main
 * thread's surface (the panel's figures are the export's and the CLI's), a newer request replaces an older one,
 * and a stroke that cannot be measured rejects with its name.
 */

/** A worker in this thread: the job loop on a fake scope, messages structured-cloned with their transfers. */
class InProcessWorker {
  onmessage: ((event: MessageEvent) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  readonly received: VectorizeRequest<SerializedSurfaces>[] = [];
  private readonly scope: WorkerScope = {
    onmessage: null,
    postMessage: (message, transfer = []) => this.onmessage?.({ data: clone(message, transfer) } as MessageEvent),
  };

  constructor(service: VectorizeService<SerializedSurfaces>) {
    serveVectorizeJobs(this.scope, service);
  }

  postMessage(message: WorkerRequest<VectorizeRequest<SerializedSurfaces>>, transfer: Transferable[] = []): void {
    const data = clone(message, transfer);
    this.received.push(data.request);
    this.scope.onmessage?.({ data } as MessageEvent);
  }

  terminate(): void {}
}

function clone<T>(message: T, transfer: Transferable[]): T {
  return structuredClone(message, { transfer: transfer as Transferable[] & StructuredSerializeOptions['transfer'] });
}

/** A copy of the pairs (the client transfers their buffers). */
function copyPairs(pairs: MetricsPair[]): MetricsPair[] {
  return pairs.map((p) => ({
    id: p.id,
    freehand: p.freehand.slice(),
    rayDirections: p.rayDirections?.slice() ?? null,
    vector: { keys: p.vector.keys.slice(), curve: p.vector.curve.slice(), closed: p.vector.closed },
  }));
}

describe('the metrics job of the vectorize worker', () => {
  let model: LoadedModel;
  let surface: BvhSurfaceQuery;
  let pairs: MetricsPair[];
  let options: MetricsJobOptions;

  beforeAll(async () => {
    const slab = generateRockSlab({ textureSize: 0, cellSizeM: 0.025 });
    const glb = buildGlb([{ positions: slab.positions, index: slab.index, translation: [0, 0, 0], name: 'rock' }]);
    model = await loadModel({ kind: 'bytes', name: 'rock.glb', bytes: glb }, nodeServices());
    surface = BvhSurfaceQuery.fromModel(model);
    const { min, max } = model.bounds;
    const D = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
    // Two wavy hand-drawn-like strokes across the front face, each point the first hit of a ray from the front.
    const stroke = (id: string, y0: number, wobble: number): MetricsPair => {
      const n = 120;
      const points = new Float64Array(3 * n);
      const rays = new Float64Array(3 * n);
      const hit = createSurfacePoint();
      for (let i = 0; i < n; i++) {
        const t = i / (n - 1);
        const x = min[0] + (max[0] - min[0]) * (0.15 + 0.7 * t);
        const y = y0 + 0.1 * Math.sin(5 * t) + wobble * Math.sin(97 * t);
        if (!surface.raycast(x, y, max[2] + 1, 0, 0, -1, 10, hit)) throw new Error('the ray missed the rock');
        points.set([hit.x, hit.y, hit.z], 3 * i);
        rays.set([0, 0, -1], 3 * i);
      }
      const curve = vectorizeStroke({ points, rayDirections: rays, normals: null }, surface, {}, D);
      return { id, freehand: points, rayDirections: rays, vector: curve };
    };
    const cy = (min[1] + max[1]) / 2;
    pairs = [stroke('s1', cy - 0.2, 0.004), stroke('s2', cy + 0.25, 0.008)];
    options = {
      modelDiagonal: D,
      diagonalSource: 'model',
      modelName: 'rock.glb',
      units: model.units,
      surfaceOffset: model.frame.offset,
      orientationAxes: orientationAxesOf(model.frame),
    };
  }, 120_000);

  function clientOnRock() {
    const worker = new InProcessWorker(new VectorizeService(BvhSurfaceQuery.fromSerialized));
    const client = new VectorizeClient<SerializedSurfaces>(() => worker as unknown as Worker);
    const { payload, transfer } = serializeSurfaces(surfaceEntriesOf(model));
    void client.setSurface('rock', payload, transfer);
    return { client, worker };
  }

  it('answers the report buildMetricsReport gives on the same surface, on-surface deviation included', async () => {
    const direct = buildMetricsReport(pairs, { ...options, surface });
    expect(direct.strokes).toHaveLength(2);
    expect(direct.strokes[0].deviationOnSurface?.count).toBeGreaterThan(0);
    expect(direct.total.deviationOnSurface).toBeDefined();
    const { client, worker } = clientOnRock();
    const sent = copyPairs(pairs);
    const report = await client.metricsReport(sent, options);
    expect(worker.received.at(-1)).toMatchObject({ kind: 'metrics', modelKey: 'rock' });
    // The same BVHs on both sides of the worker boundary: the same figures, bit for bit.
    expect(report).toEqual(direct);
    // The copies' buffers went to the worker (transferred, not cloned).
    expect(sent[0].freehand.byteLength).toBe(0);
    expect(sent[1].vector.curve.byteLength).toBe(0);
  });

  it('resolves an older request null when a newer one replaced it', async () => {
    const { client } = clientOnRock();
    const older = client.metricsReport(copyPairs(pairs), options);
    const newer = client.metricsReport(copyPairs(pairs.slice(1)), options);
    expect(await older).toBeNull();
    const report = await newer;
    expect(report?.strokes.map((s) => s.strokeId)).toEqual(['s2']);
    expect(report).toEqual(buildMetricsReport(pairs.slice(1), { ...options, surface }));
  });

  it('rejects with the stroke named when a pair cannot be measured', async () => {
    const { client } = clientOnRock();
    const bad = copyPairs(pairs);
    bad[1].vector.curve = new Float64Array(0);
    await expect(client.metricsReport(bad, options)).rejects.toThrow(/stroke "s2": the metrics could not be computed/);
  });
});
