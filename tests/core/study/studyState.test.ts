import { describe, expect, it } from 'vitest';
import {
  emptyStudyState,
  parseStudyState,
  STUDY_STATE_VERSION,
  StudyStateError,
  serializeStudyState,
} from '../../../src/core/study/studyState';
import { sampleAttempt } from './fixtures';

describe('the saved study state', () => {
  it('round-trips through JSON', () => {
    const state = emptyStudyState();
    state.settings.participant = 'P03';
    state.settings.customReferences = {
      task2: { curveId: 'curve:abc', modelHash: 'ab12', points: [0, 1, 2, 3, 4, 5.5], closed: true },
    };
    state.attempts.push(sampleAttempt());
    state.answers.push({
      participant: 'P03',
      task: 'task2',
      responsiveness: 4,
      editing: 5,
      detail: null,
      note: '',
      answeredAt: 5,
    });
    expect(parseStudyState(serializeStudyState(state))).toEqual(state);
  });

  it('reads a version 1 study: attempts and answers kept, its id-only custom references left out and said so', () => {
    const v1 = { ...emptyStudyState(), version: 1, attempts: [sampleAttempt()] };
    (v1.settings as unknown as { customReferences: unknown }).customReferences = { task1: 'curve:old' };
    const notes: string[] = [];
    const state = parseStudyState(JSON.stringify(v1), notes);
    expect(state.version).toBe(STUDY_STATE_VERSION);
    expect(state.attempts).toEqual([sampleAttempt()]);
    expect(state.settings.customReferences).toEqual({});
    expect(notes).toEqual([expect.stringContaining('reference curve of task1')]);
  });

  it('refuses a custom reference without its points', () => {
    const state = emptyStudyState();
    const json = JSON.parse(serializeStudyState(state));
    json.settings.customReferences = { task1: { curveId: 'curve:a', modelHash: 'h', points: [0, 1], closed: false } };
    expect(() => parseStudyState(JSON.stringify(json))).toThrow('settings.customReferences.task1.points');
    json.settings.customReferences = {
      task1: { curveId: 'curve:a', modelHash: 'h', points: [0, 1, 2, 3, 4, null], closed: false },
    };
    expect(() => parseStudyState(JSON.stringify(json))).toThrow('finite numbers');
  });

  it('defaults: 20 s limit and δ = 0.5 % D, as in the paper and the issue', () => {
    const s = emptyStudyState().settings;
    expect(s.timeLimitMs).toBe(20_000);
    expect(s.deltaPctD).toBe(0.5);
  });

  it('refuses malformed state, naming the field', () => {
    const good = JSON.parse(serializeStudyState({ ...emptyStudyState(), attempts: [sampleAttempt()] }));
    // biome-ignore lint/suspicious/noExplicitAny: the test breaks saved JSON field by field
    const bad = (mutate: (o: any) => void) => {
      const o = structuredClone(good);
      mutate(o);
      return () => parseStudyState(JSON.stringify(o));
    };
    expect(() => parseStudyState('{not json')).toThrow(StudyStateError);
    expect(bad((o) => (o.version = STUDY_STATE_VERSION + 1))).toThrow('saved study: version must be 2');
    expect(bad((o) => (o.format = 'other'))).toThrow('format');
    expect(bad((o) => (o.attempts[0].method = 'crayon'))).toThrow('attempts[0].method must be one of');
    expect(bad((o) => (o.attempts[0].freehand.coverage = 'x'))).toThrow('attempts[0].freehand.coverage');
    expect(bad((o) => (o.settings.timeLimitMs = -1))).toThrow('settings.timeLimitMs');
    expect(
      bad(
        (o) =>
          (o.answers = [
            {
              participant: 'a',
              task: 'task1',
              responsiveness: 6,
              editing: null,
              detail: null,
              note: '',
              answeredAt: 0,
            },
          ]),
      ),
    ).toThrow('answers[0].responsiveness');
  });
});
