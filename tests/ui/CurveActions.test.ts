import { describe, expect, it, vi } from 'vitest';
import { enclosedArea } from '../../src/core/curves/measure';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import type { CurveId, StrokeId } from '../../src/core/document/ids';
import { createIdFactory } from '../../src/core/document/ids';
import type { CurveRecord } from '../../src/core/document/records';
import { SAMPLE_STRIDE } from '../../src/core/document/samples';
import { plainFrame } from '../../src/core/georef/modelFrame';
import { History } from '../../src/core/history/History';
import { PlaneSurface } from '../../src/core/surface/analyticSurfaces';
import type { SurfaceQuery } from '../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE, type VectorCurve } from '../../src/core/vectorize/types';
import { yieldToMain } from '../../src/scene/scheduling';
import {
  type AreaMeasure,
  COMMIT_SLICE_OPS,
  CurveActions,
  type CurveSession,
  settleInTurn,
} from '../../src/ui/CurveActions';

const square = new Float64Array([0, 0, 0, 0.2, 0, 0, 0.2, 0.2, 0, 0, 0.2, 0, 0, 0, 0]);
const bowTie = new Float64Array([0, 0, 0, 3, 2, 0, 3, 0, 0, 0, 1, 0]);
const flat = () => new PlaneSurface({ point: [0, 0, 0], normal: [0, 0, 1] });

function closedCurve(points: Float64Array, id = 'curve-1'): CurveRecord {
  return Object.freeze({
    typeName: 'curve',
    id: id as CurveId,
    closed: true,
    points,
    keys: new Float64Array(0),
    color: [0, 1, 0],
    width: 1,
    smoothing: 'none',
  }) as unknown as CurveRecord;
}

/** A session of just what the measurements and the selection panel read; `selected` is the selected curve. */
function fakeSession(surface: SurfaceQuery, selected: () => CurveRecord | null, dragging = () => false): CurveSession {
  const doc = { getStrokes: () => [], getCurves: () => [], curveCount: 1 };
  const vector = {
    selectedCurve: selected,
    selection: null,
    selectedCurveIds: [],
    draftKeyCount: 0,
    isDragging: false,
  };
  Object.defineProperty(vector, 'isDragging', { get: dragging });
  return {
    doc,
    vector,
    surface,
    diagonal: 1,
    model: { units: 'm', frame: plainFrame('y') },
  } as unknown as CurveSession;
}

/** A worker stand-in: each request waits until the test answers it. */
function fakeWorker() {
  const requests: {
    id: CurveId;
    points: Float64Array;
    answer: (m: AreaMeasure | null) => void;
    fail: (e: Error) => void;
  }[] = [];
  const measureArea = (id: CurveId, points: Float64Array) =>
    new Promise<AreaMeasure | null>((answer, fail) => requests.push({ id, points, answer, fail }));
  return { requests, measureArea };
}

const settle = () => new Promise((resolve) => setTimeout(resolve, 0));

// The commit's yields, counted (still real yields: each resolves in a task of its own).
vi.mock('../../src/scene/scheduling', async (original) => {
  const actual = await original<typeof import('../../src/scene/scheduling')>();
  return { ...actual, yieldToMain: vi.fn(actual.yieldToMain) };
});

describe('CurveActions.measure', () => {
  it('without a worker, measures on the main thread once per record, but not during a drag', () => {
    let dragging = true;
    const curve = closedCurve(square);
    const session = fakeSession(
      flat(),
      () => curve,
      () => dragging,
    );
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 0, 0], width: 1 }),
      () => {},
    );
    expect(actions.measure(curve)).toMatchObject({ area: null, areaPending: 'after the drag' });
    expect(actions.panelState(session).selected?.area).toBe('measured after the drag');
    dragging = false;
    const measured = actions.measure(curve);
    expect(measured.area).toBe(enclosedArea(square, session.surface).area);
    expect(measured.area).toBeCloseTo(0.04, 9);
    expect(actions.panelState(session).selected?.area).toBe('0.0400 m²');
  });

  it('shows "measuring…" until the worker answers, then the value, refreshing the panel once', async () => {
    const worker = fakeWorker();
    const curve = closedCurve(square);
    const session = fakeSession(flat(), () => curve);
    let refreshes = 0;
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 0, 0], width: 1 }),
      () => refreshes++,
    );
    actions.measureArea = worker.measureArea;
    expect(actions.measure(curve)).toMatchObject({ area: null, areaPending: 'measuring' });
    expect(actions.panelState(session).selected?.area).toBe('measuring…');
    expect(worker.requests).toHaveLength(1);
    expect(worker.requests[0].id).toBe('curve-1');
    expect(worker.requests[0].points).toBe(square);
    worker.requests[0].answer({ area: 0.04 });
    await settle();
    expect(refreshes).toBe(1);
    expect(actions.measure(curve)).toEqual({ length: expect.closeTo(0.8, 9), area: 0.04, areaError: undefined });
    expect(actions.panelState(session).selected?.area).toBe('0.0400 m²');
    // An unchanged record is measured once.
    expect(worker.requests).toHaveLength(1);
  });

  it("shows the worker's error as not measurable", async () => {
    const worker = fakeWorker();
    const curve = closedCurve(bowTie);
    const session = fakeSession(flat(), () => curve);
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 0, 0], width: 1 }),
      () => {},
    );
    actions.measureArea = worker.measureArea;
    actions.measure(curve);
    const error = 'the loop crosses itself over its best-fit plane';
    worker.requests[0].answer({ area: 0, error });
    await settle();
    expect(actions.measure(curve)).toMatchObject({ area: 0, areaError: error });
    expect(actions.panelState(session).selected?.area).toBe(`not measurable (${error})`);
  });

  it('asks again for a record whose request was superseded, when it is shown again', async () => {
    const worker = fakeWorker();
    const before = closedCurve(square);
    const after = closedCurve(square.map((v) => v * 2));
    const session = fakeSession(flat(), () => before);
    let refreshes = 0;
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 0, 0], width: 1 }),
      () => refreshes++,
    );
    actions.measureArea = worker.measureArea;
    actions.measure(before);
    actions.measure(after);
    worker.requests[0].answer(null);
    worker.requests[1].answer({ area: 0.16 });
    await settle();
    expect(refreshes).toBe(1);
    expect(actions.measure(after).area).toBe(0.16);
    // Undo back to the first record: measured anew.
    expect(actions.measure(before).areaPending).toBe('measuring');
    expect(worker.requests).toHaveLength(3);
  });

  it('measures on the main thread when the worker fails', async () => {
    const worker = fakeWorker();
    const curve = closedCurve(square);
    const session = fakeSession(flat(), () => curve);
    let refreshes = 0;
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 0, 0], width: 1 }),
      () => refreshes++,
    );
    actions.measureArea = worker.measureArea;
    actions.measure(curve);
    worker.requests[0].fail(new Error('Vectorize worker crashed'));
    await settle();
    expect(refreshes).toBe(1);
    expect(actions.measure(curve).area).toBeCloseTo(0.04, 9);
    expect(worker.requests).toHaveLength(1);
  });

  it("never shows an old model's answer for the new model", async () => {
    const worker = fakeWorker();
    const curve = closedCurve(square);
    const first = fakeSession(flat(), () => curve);
    // The same document (its records) with the model loaded again: another surface.
    const second = fakeSession(flat(), () => curve);
    let session = first;
    let refreshes = 0;
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 0, 0], width: 1 }),
      () => refreshes++,
    );
    actions.measureArea = worker.measureArea;
    actions.measure(curve);
    session = second;
    expect(actions.measure(curve).areaPending).toBe('measuring');
    worker.requests[0].answer({ area: 123 });
    await settle();
    expect(refreshes).toBe(0);
    expect(actions.measure(curve).areaPending).toBe('measuring');
    worker.requests[1].answer({ area: 0.04 });
    await settle();
    expect(refreshes).toBe(1);
    expect(actions.measure(curve).area).toBe(0.04);
  });

  it('reports open curves with no area and asks nothing', () => {
    const worker = fakeWorker();
    const open = { ...closedCurve(square), closed: false } as CurveRecord;
    const actions = new CurveActions(
      () => fakeSession(flat(), () => open),
      () => ({ color: [0, 0, 0], width: 1 }),
      () => {},
    );
    actions.measureArea = worker.measureArea;
    expect(actions.measure(open)).toEqual({ length: expect.closeTo(0.8, 9), area: null });
    expect(worker.requests).toHaveLength(0);
  });
});

describe('settleInTurn', () => {
  it('runs at most `inFlight` jobs at once, settles each in order, and starts none once stopped', async () => {
    let running = 0;
    let most = 0;
    const started: number[] = [];
    const gates: (() => void)[] = [];
    let stop = false;
    const run = settleInTurn(
      [1, 2, 3, 4, 5, 6],
      2,
      (n) => {
        started.push(n);
        running++;
        most = Math.max(most, running);
        return new Promise<number>((resolve, reject) =>
          gates.push(() => {
            running--;
            if (n === 2) reject(new Error('two failed'));
            else resolve(n * 10);
          }),
        );
      },
      () => stop,
    );
    await settle();
    expect(started).toEqual([1, 2]);
    gates[0]();
    gates[1]();
    await settle();
    expect(started).toEqual([1, 2, 3, 4]);
    stop = true;
    gates[2]();
    gates[3]();
    const results = await run;
    expect(most).toBe(2);
    expect(started).toEqual([1, 2, 3, 4]);
    expect(results.map((r) => r.status)).toEqual([
      'fulfilled',
      'rejected',
      'fulfilled',
      'fulfilled',
      'rejected',
      'rejected',
    ]);
    expect(results[0]).toEqual({ status: 'fulfilled', value: 10 });
    expect((results[1] as PromiseRejectedResult).reason.message).toBe('two failed');
    expect((results[4] as PromiseRejectedResult).reason.message).toBe('cancelled');
  });
});

describe('CurveActions.vectorize with progress', () => {
  function setup(strokeCount: number) {
    let clock = 0;
    const doc = new DrawingDocument({ ids: createIdFactory('t'), now: () => ++clock });
    for (let i = 0; i < strokeCount; i++) {
      const samples = new Float64Array(SAMPLE_STRIDE * 2);
      samples[0] = i;
      samples[SAMPLE_STRIDE] = i + 0.5;
      doc.apply({
        type: 'addStroke',
        stroke: {
          id: doc.createId('stroke'),
          layerId: doc.activeLayerId,
          color: [1, 0, 0],
          radius: 0.01,
          projection: 'spraycan',
          device: 'mouse',
          samples,
        },
      });
    }
    const history = new History(doc);
    const session = { ...fakeSession(flat(), () => null), doc, history } as unknown as CurveSession;
    const actions = new CurveActions(
      () => session,
      () => ({ color: [0, 1, 0], width: 2 }),
      () => {},
      () => null,
      (kind, text) => notes.push(`${kind}: ${text}`),
    );
    const notes: string[] = [];
    const progress: (string | null)[] = [];
    let cancel: (() => void) | undefined;
    actions.showProgress = (fraction, label, onCancel) => {
      progress.push(fraction === null ? null : `${label} ${Math.round(fraction * 100)}%`);
      cancel = onCancel;
    };
    // The worker's answers wait for the test (a stand-in for the worker's queue).
    const pending: ((curve: VectorCurve) => void)[] = [];
    actions.vectorizeStroke = () => new Promise((resolve) => pending.push((curve) => resolve({ curve })));
    const curve = (x: number): VectorCurve =>
      ({
        keys: new Float64Array(KEY_STRIDE * 2).fill(x),
        curve: new Float64Array([x, 0, 0, x + 0.5, 0, 0]),
        closed: false,
      }) as unknown as VectorCurve;
    return { doc, history, actions, notes, progress, pending, curve, cancel: () => cancel?.() };
  }

  it('reports strokes done of all, and lands every curve in one step', async () => {
    const t = setup(3);
    const run = t.actions.vectorize();
    await settle();
    expect(t.progress).toEqual(['Vectorizing 0 of 3 strokes 0%']);
    for (let i = 0; i < 3; i++) {
      t.pending[i](t.curve(i));
      await settle();
    }
    const ids = await run;
    expect(ids).toHaveLength(3);
    expect(t.doc.getCurves()).toHaveLength(3);
    expect(t.progress).toEqual([
      'Vectorizing 0 of 3 strokes 0%',
      'Vectorizing 1 of 3 strokes 33%',
      'Vectorizing 2 of 3 strokes 67%',
      'Vectorizing 3 of 3 strokes 100%',
      null,
    ]);
  });

  it('Cancel sends no further job and changes nothing in the drawing', async () => {
    const t = setup(6);
    const run = t.actions.vectorize();
    await settle();
    // Four jobs in flight (the worker's queue), two waiting.
    expect(t.pending).toHaveLength(4);
    t.pending[0](t.curve(0));
    await settle();
    t.cancel();
    for (let i = 1; i < t.pending.length; i++) t.pending[i](t.curve(i));
    expect(await run).toEqual([]);
    expect(t.pending).toHaveLength(5);
    expect(t.doc.getCurves()).toHaveLength(0);
    expect(t.progress.at(-1)).toBeNull();
    expect(t.notes.at(-1)).toMatch(/^info: Vectorize cancelled: \d of 6 strokes were done, none was changed\.$/);
  });

  it('lands a big run a slice per task, as one undo step', async () => {
    const count = COMMIT_SLICE_OPS * 2 + 10;
    const t = setup(count);
    t.actions.vectorizeStroke = async (id) => ({ curve: t.curve(Number(t.doc.getStroke(id as StrokeId)!.samples[0])) });
    const steps = t.history.undoCount;
    // How many times the commit had ended its task when each change of the drawing came in.
    const yields = vi.mocked(yieldToMain);
    yields.mockClear();
    const yieldsAt: number[] = [];
    const committing: boolean[] = [];
    const unsubscribe = t.doc.subscribe(() => {
      yieldsAt.push(yields.mock.calls.length);
      committing.push(t.actions.committing);
    });
    try {
      expect(await t.actions.vectorize()).toHaveLength(count);
    } finally {
      unsubscribe();
    }
    expect(t.doc.getCurves()).toHaveLength(count);
    // Three slices, each after the commit yielded once more.
    expect(yieldsAt).toEqual([0, 1, 2]);
    // The drawing tools refuse new gestures while the slices land, and take them again after.
    expect(committing).toEqual([true, true, true]);
    expect(t.actions.committing).toBe(false);
    expect(t.history.undoCount).toBe(steps + 1);
    expect(t.history.undo()).toBe(true);
    expect(t.doc.getCurves()).toHaveLength(0);
  });

  it('one stroke shows no progress bar', async () => {
    const t = setup(1);
    const run = t.actions.vectorize();
    await settle();
    t.pending[0](t.curve(0));
    await run;
    expect(t.progress).toEqual([]);
    expect(t.doc.getCurves()).toHaveLength(1);
  });
});
