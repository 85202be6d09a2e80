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
    state.settings.customReferences = { task2: 'curve:abc' };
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
    expect(bad((o) => (o.version = STUDY_STATE_VERSION + 1))).toThrow('saved study: version must be 1');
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
