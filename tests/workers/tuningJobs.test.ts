import { describe, expect, it } from 'vitest';
import { coordinateDecimals } from '../../src/core/csv/numberFormat';
import { curveToFreehandOnSurface, strokeDataSize } from '../../src/core/metrics';
import { PlaneSurface } from '../../src/core/surface/analyticSurfaces';
import type { SurfaceQuery } from '../../src/core/surface/SurfaceQuery';
import { tradeoffTolerances } from '../../src/core/vectorize/tuningSettings';
import type { StrokeInput } from '../../src/core/vectorize/types';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import type { WorkerReply, WorkerScope } from '../../src/workers/protocol';
import {
  SUPERSEDED,
  serveVectorizeJobs,
  type VectorizeRequest,
  type VectorizeResult,
  VectorizeService,
} from '../../src/workers/vectorizeJob';

const flat = new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });
/** The plane's square of side 2: D = 2√2. */
const D = 2 * Math.SQRT2;

/** A hand-drawn-like wave on z = 0: two periods over 1.6 units, with a deterministic tremor. */
function wave(n = 400, shift = 0): StrokeInput {
  const points = new Float64Array(n * 3);
  const rays = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) {
    const t = i / (n - 1);
    points[i * 3] = -0.8 + 1.6 * t;
    points[i * 3 + 1] = shift + 0.15 * Math.sin(4 * Math.PI * t) + 0.002 * Math.sin(i * 1.7);
    rays[i * 3 + 2] = -1;
  }
  return { points, rayDirections: rays, normals: null };
}

function serviceOn(surface: SurfaceQuery): VectorizeService<SurfaceQuery> {
  const service = new VectorizeService<SurfaceQuery>((payload) => payload);
  service.handle({ kind: 'surface', modelKey: 'm', payload: surface });
  return service;
}

describe('the tradeoff job', () => {
  const tolerances = tradeoffTolerances();
  const decimals = coordinateDecimals(D);
  const strokes = [
    { strokeKey: 'm/a', id: 'stroke:a', input: wave() },
    { strokeKey: 'm/b', id: 'stroke:b', input: wave(300, 0.4) },
  ];
  const run = () => {
    const { result } = serviceOn(flat).handle({
      kind: 'tradeoff',
      modelKey: 'm',
      strokes,
      settings: { smoothing: 'catmull-rom' },
      tolerances,
      modelDiagonal: D,
      decimals,
    });
    if (result.kind !== 'tradeoff') throw new Error(`expected a trade-off, got ${result.kind}`);
    return result.points;
  };

  it('answers one point per tolerance: fewer keys and a smaller file as the tolerance grows', () => {
    const points = run();
    expect(points.map((p) => p.tolerance)).toEqual(tolerances);
    expect(points[points.length - 1].keyCount).toBeLessThan(points[0].keyCount);
    expect(points[points.length - 1].reductionPct).toBeGreaterThan(points[0].reductionPct);
    for (const p of points) {
      expect(p.reductionPct).toBeGreaterThan(0);
      expect(p.reductionPct).toBeLessThan(100);
      expect(p.maxPctD).toBeGreaterThanOrEqual(p.meanPctD);
    }
    // A wide tolerance strays farther from the strokes than a tight one.
    expect(points[points.length - 1].maxPctD).toBeGreaterThan(points[0].maxPctD);
  });

  it('gives the same points one tolerance per job, as the app asks for them (other jobs run in between)', () => {
    const service = serviceOn(flat);
    const one = (tolerance: number) => {
      const { result } = service.handle({
        kind: 'tradeoff',
        modelKey: 'm',
        strokes,
        settings: { smoothing: 'catmull-rom' },
        tolerances: [tolerance],
        modelDiagonal: D,
        decimals,
      });
      if (result.kind !== 'tradeoff') throw new Error(`expected a trade-off, got ${result.kind}`);
      return result.points;
    };
    const split = tolerances.flatMap(one);
    expect(split).toHaveLength(tolerances.length);
    expect(split).toEqual(run());
  });

  it('gives the figures of the metrics functions, tolerance by tolerance', () => {
    const points = run();
    const i = 4;
    const tolerance = tolerances[i];
    let freehandBytes = 0;
    let keyBytes = 0;
    let sum = 0;
    let count = 0;
    let max = 0;
    for (const s of strokes) {
      const curve = vectorizeStroke(s.input, flat, { tolerance }, D);
      const size = strokeDataSize(s.id, s.input.points, curve.keys, curve.curve, decimals);
      freehandBytes += size.freehandBytes;
      keyBytes += size.keyBytes;
      const dev = curveToFreehandOnSurface(curve.curve, s.input, flat, curve.closed, D);
      sum += dev.mean * dev.count;
      count += dev.count;
      max = Math.max(max, dev.max);
    }
    expect(points[i].reductionPct).toBeCloseTo((1 - keyBytes / freehandBytes) * 100, 10);
    expect(points[i].meanPctD).toBeCloseTo(((sum / count) * 100) / D, 10);
    expect(points[i].maxPctD).toBeCloseTo((max * 100) / D, 10);
  });
});

describe('the deviation job', () => {
  it('gives each curve vertex’s distance to the stroke on the surface, as the metrics measure it', () => {
    const input = wave();
    const curve = vectorizeStroke(input, flat, {}, D);
    const service = serviceOn(flat);
    const request = {
      kind: 'deviation' as const,
      modelKey: 'm',
      curveKey: 'c',
      strokeKey: 's',
      freehand: input,
      curve: curve.curve,
      closed: curve.closed,
      modelDiagonal: D,
    };
    const { result, transfer } = service.handle(request);
    if (result.kind !== 'deviation') throw new Error(`expected distances, got ${result.kind}`);
    expect(result.distances).toHaveLength(curve.curve.length / 3);
    expect(transfer).toEqual([result.distances.buffer]);
    const stats = curveToFreehandOnSurface(curve.curve, input, flat, curve.closed, D);
    expect(Math.max(...result.distances)).toBeCloseTo(stats.max, 12);
    // Again, from the cached laid stroke: the same answer.
    const again = service.handle(request).result;
    expect(again.kind === 'deviation' && [...again.distances]).toEqual([...result.distances]);
  });

  it('refuses another model than the one it holds', () => {
    expect(() =>
      serviceOn(flat).handle({
        kind: 'deviation',
        modelKey: 'other',
        curveKey: 'c',
        strokeKey: 's',
        freehand: wave(),
        curve: new Float64Array(6),
        closed: false,
        modelDiagonal: D,
      }),
    ).toThrow(/not loaded/);
  });
});

describe('the job loop with tuning jobs', () => {
  it('runs only the newest queued trade-off, and the newest deviation job per curve', async () => {
    const replies: WorkerReply<VectorizeResult>[] = [];
    const scope: WorkerScope = { onmessage: null, postMessage: (message) => replies.push(message as never) };
    serveVectorizeJobs(scope, new VectorizeService<SurfaceQuery>((payload) => payload));
    const send = (jobId: number, request: VectorizeRequest<SurfaceQuery>) =>
      scope.onmessage?.({ data: { jobId, request } } as MessageEvent);
    const tradeoff = (): VectorizeRequest<SurfaceQuery> => ({
      kind: 'tradeoff',
      modelKey: 'm',
      strokes: [{ strokeKey: 'm/a', id: 'a', input: wave(120) }],
      settings: {},
      tolerances: [0.002, 0.01],
      modelDiagonal: D,
      decimals: 4,
    });
    const deviation = (curveKey: string): VectorizeRequest<SurfaceQuery> => ({
      kind: 'deviation',
      modelKey: 'm',
      curveKey,
      strokeKey: 'm/a',
      freehand: wave(120),
      curve: new Float64Array([0, 0, 0, 0.1, 0, 0]),
      closed: false,
      modelDiagonal: D,
    });
    send(1, { kind: 'surface', modelKey: 'm', payload: flat });
    send(2, tradeoff());
    send(3, deviation('A'));
    send(4, deviation('B'));
    send(5, tradeoff());
    send(6, deviation('A'));
    await expect.poll(() => replies.length).toBe(6);
    const byJob = new Map(replies.map((r) => [r.jobId, r]));
    expect(byJob.get(2)).toEqual({ jobId: 2, kind: 'error', message: SUPERSEDED });
    expect(byJob.get(3)).toEqual({ jobId: 3, kind: 'error', message: SUPERSEDED });
    expect(byJob.get(4)).toMatchObject({ kind: 'done', result: { kind: 'deviation', curveKey: 'B' } });
    expect(byJob.get(5)).toMatchObject({ kind: 'done', result: { kind: 'tradeoff' } });
    expect(byJob.get(6)).toMatchObject({ kind: 'done', result: { kind: 'deviation', curveKey: 'A' } });
  });
});
