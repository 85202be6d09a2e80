import { describe, expect, it } from 'vitest';
import { PhaseTimes, phasesWithin } from '../../../src/core/perf/phaseTimes';

/** A clock the test moves by hand. */
function manualClock() {
  const clock = { t: 0, now: () => clock.t };
  return clock;
}

describe('PhaseTimes', () => {
  it('keeps count, total and the longest phase with its start', () => {
    const clock = manualClock();
    const times = new PhaseTimes({ now: clock.now });
    for (const [at, ms] of [
      [0, 5],
      [100, 30],
      [200, 12],
    ]) {
      clock.t = at;
      const started = times.start('render');
      clock.t = at + ms;
      expect(times.end('render', started)).toBe(ms);
    }
    const render = times.snapshot().phases.find((p) => p.name === 'render')!;
    expect(render).toEqual({ name: 'render', count: 3, totalMs: 47, longestMs: 30, longestAt: 100 });
    expect(times.snapshot().phases.find((p) => p.name === 'frame')!.count).toBe(0);
  });

  it('rings only phases of at least its threshold, oldest first, the oldest dropped when full', () => {
    const clock = manualClock();
    const times = new PhaseTimes({ now: clock.now, ringMinMs: 10, ringSize: 3 });
    const phase = (name: 'render' | 'replaySlice', at: number, ms: number) => {
      clock.t = at;
      const started = times.start(name);
      clock.t = at + ms;
      times.end(name, started);
    };
    phase('render', 0, 9); // under the threshold: counted, not ringed
    phase('render', 10, 10);
    phase('replaySlice', 30, 20);
    phase('render', 60, 11);
    phase('replaySlice', 80, 40);
    const snap = times.snapshot();
    expect(snap.recent).toEqual([
      { name: 'replaySlice', start: 30, ms: 20 },
      { name: 'render', start: 60, ms: 11 },
      { name: 'replaySlice', start: 80, ms: 40 },
    ]);
    expect(snap.phases.find((p) => p.name === 'render')!.count).toBe(3);
    times.reset();
    expect(times.snapshot().recent).toEqual([]);
    expect(times.snapshot().phases.every((p) => p.count === 0 && p.longestMs === 0)).toBe(true);
  });

  it('times a phase that throws', () => {
    const clock = manualClock();
    const times = new PhaseTimes({ now: clock.now, ringMinMs: 0 });
    expect(() =>
      times.time('documentLoad', () => {
        clock.t = 7;
        throw new Error('bad document');
      }),
    ).toThrow('bad document');
    expect(times.snapshot().recent).toEqual([{ name: 'documentLoad', start: 0, ms: 7 }]);
  });
});

describe('PhaseTimes heap', () => {
  it('notes the heap change across a coarse phase (negative: a collection ran inside it), not across a frame', () => {
    const clock = manualClock();
    let heap = 500e6;
    const times = new PhaseTimes({ now: clock.now, ringMinMs: 0, heapBytes: () => heap });
    const slice = times.start('replaySlice');
    const render = times.start('render');
    heap = 200e6; // collected during the slice
    clock.t = 540;
    times.end('render', render);
    times.end('replaySlice', slice);
    const [first, second] = times.snapshot().recent;
    expect(first).toEqual({ name: 'render', start: 0, ms: 540 });
    expect(second).toEqual({ name: 'replaySlice', start: 0, ms: 540, heapDelta: -300e6 });
  });

  it('notes nothing where the page cannot read its heap', () => {
    const times = new PhaseTimes({ now: () => 0, ringMinMs: 0, heapBytes: () => null });
    times.end('documentLoad', times.start('documentLoad'));
    expect(times.snapshot().recent).toEqual([{ name: 'documentLoad', start: 0, ms: 0 }]);
  });
});

describe('phasesWithin', () => {
  it('lists the phases overlapping a task and the time no phase covers, nested phases counted once', () => {
    const entries = [
      { name: 'frame' as const, start: 100, ms: 60 },
      { name: 'render' as const, start: 110, ms: 40 }, // inside the frame
      { name: 'replaySlice' as const, start: 170, ms: 50 }, // runs past the task's end
      { name: 'documentLoad' as const, start: 0, ms: 20 }, // before the task
    ];
    const { inside, uncoveredMs } = phasesWithin(entries, 90, 110); // [90, 200]
    expect(inside.map((e) => e.name)).toEqual(['frame', 'render', 'replaySlice']);
    // Covered: 100–160 (frame, render within it) and 170–200 (the slice, clipped): 90 of 110 ms.
    expect(uncoveredMs).toBeCloseTo(20);
  });

  it('reports a task no phase touched as uncovered whole', () => {
    expect(phasesWithin([{ name: 'render', start: 0, ms: 10 }], 50, 500)).toEqual({ inside: [], uncoveredMs: 500 });
  });
});
