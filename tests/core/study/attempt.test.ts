import { describe, expect, it } from 'vitest';
import { attemptShortStatus, attemptStatus, dotsReference, scoreStudyAttempt } from '../../../src/core/study/attempt';
import type { StudyReference } from '../../../src/core/study/tasks';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';

const line = (x0: number, x1: number, y: number, n: number): Float64Array => {
  const out = new Float64Array(n * 3);
  for (let i = 0; i < n; i++) out.set([x0 + ((x1 - x0) * i) / (n - 1), y, 0], i * 3);
  return out;
};
const times = (n: number, dt: number) => Float64Array.from({ length: n }, (_, i) => i * dt);
const reference: StudyReference = { kind: 'fault', points: line(0, 1, 0, 2), closed: false, curveId: null };

describe('scoreStudyAttempt', () => {
  it('scores the stroke and its curve against the reference, with duration from the samples and data size', () => {
    const keys = new Float64Array(2 * KEY_STRIDE);
    keys.set([0, 0.01, 0], 0);
    keys.set([1, 0.01, 0], KEY_STRIDE);
    const a = scoreStudyAttempt({
      participant: 'P07',
      task: 'task1',
      method: 'freehand-vectorize',
      attempt: 3,
      reference,
      dots: null,
      modelDiagonal: 2,
      deltaPctD: 1,
      timeLimitMs: 20_000,
      startedAt: 1000,
      stroke: { id: 'stroke:a', points: line(0, 1, 0.01, 11), timesMs: times(11, 50) },
      curve: { id: 'curve:b', points: line(0, 1, 0.01, 21), keys, closed: false },
    });
    expect(a.durationMs).toBe(500);
    expect(a.freehand!.meanPctD).toBeCloseTo(0.5, 9); // 1 cm of D = 2 m
    expect(a.freehand!.coverage).toBeCloseTo(1, 9); // δ = 1 % D = 2 cm
    expect(a.curve!.maxPctD).toBeCloseTo(0.5, 9);
    expect(a.freehand!.pointCount).toBe(11);
    expect(a.curve!.pointCount).toBe(21);
    // 6 decimals for D = 2: the key rows are far fewer bytes than the freehand rows.
    expect(a.freehand!.bytes).toBeGreaterThan(a.curve!.bytes);
    expect(a.curve!.bytes).toBeGreaterThan(0);
    expect(a.done).toBeNull();
    expect(a.timeLimitMs).toBeNull();
    expect(attemptStatus(a)).toBe('Attempt 3: 0.5 s — curve deviation 0.50 % D (max 0.50), coverage 100 %');
    expect(attemptShortStatus(a)).toBe('3: 0.50 % D');
  });

  it('training: done within the limit, "repeat" over it, the missed dot named', () => {
    const dots = line(0, 0.9, 0, 10);
    const base = {
      participant: 'P01',
      task: 'training' as const,
      method: 'freehand' as const,
      attempt: 1,
      reference: dotsReference(dots),
      dots,
      modelDiagonal: 1,
      deltaPctD: 0.5,
      startedAt: 0,
      curve: null,
    };
    const through = { id: 's', points: line(0, 0.9, 0.001, 91), timesMs: times(91, 100) }; // 9 s
    expect(scoreStudyAttempt({ ...base, timeLimitMs: 20_000, stroke: through })).toMatchObject({
      done: true,
      dotsReached: 10,
      durationMs: 9000,
    });
    const slow = scoreStudyAttempt({ ...base, attempt: 2, timeLimitMs: 500, stroke: through });
    expect(slow.done).toBe(false);
    expect(attemptStatus(slow)).toBe('Attempt 2: 9.0 s — not done: it took 9.0 s, over the 0.5 s limit, repeat');
    expect(attemptShortStatus(slow)).toBe('2: 9.0 s repeat');
    expect(attemptShortStatus({ ...slow, done: true })).toBe('2: done 9.0 s');
    const short = scoreStudyAttempt({
      ...base,
      timeLimitMs: 20_000,
      stroke: { id: 's', points: line(0, 0.6, 0.001, 61), timesMs: times(61, 10) },
    });
    expect(short.dotsReached).toBe(7);
    expect(short.note).toBe('dot 8 of 10 was not reached in order');
  });

  it('a Tapline attempt: no freehand scores, the duration given', () => {
    const keys = new Float64Array(2 * KEY_STRIDE);
    const a = scoreStudyAttempt({
      participant: 'P01',
      task: 'task1',
      method: 'tapline',
      attempt: 1,
      reference,
      dots: null,
      modelDiagonal: 1,
      deltaPctD: 0.5,
      timeLimitMs: 20_000,
      startedAt: 0,
      stroke: null,
      curve: { id: 'curve:t', points: line(0, 0.5, 0, 6), keys, closed: false },
      durationMs: 4200,
    });
    expect(a.freehand).toBeNull();
    expect(a.durationMs).toBe(4200);
    // Covered up to 0.5 + δ (δ = 0.5 % of D = 1): 0.505 of the reference.
    expect(a.curve!.coverage).toBeCloseTo(0.505, 3);
  });
});
