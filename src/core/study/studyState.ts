/**
 * The study's saved state (autosaved after every attempt and answer, restored after a reload or a crash): the
 * panel's settings, every attempt and every questionnaire, as versioned JSON. {@link parseStudyState} checks
 * everything and names the first bad field, so that a malformed copy is reported and kept aside, never half
 * loaded. Pure.
 */
import type { StageScore, StudyAttempt } from './attempt';
import { isRating, type QuestionnaireAnswers } from './questionnaire';
import { DEFAULT_COVERAGE_DELTA, DEFAULT_TRAINING_LIMIT_MS } from './scores';
import { STUDY_METHODS, STUDY_TASKS, type StudyMethod, type StudyTaskId } from './tasks';

export const STUDY_STATE_FORMAT = 'draw2vector-study';
/** 2: a custom reference holds a copy of its curve's points (1 held only the curve's id). */
export const STUDY_STATE_VERSION = 2;

/**
 * A drawn curve made a task's reference: a copy of its points, taken when it was made the reference, so that
 * editing or erasing the curve afterwards leaves the task's reference as it was.
 */
export interface CustomReference {
  curveId: string;
  /** The model it lies on (its content hash): on another model it is no reference. */
  modelHash: string;
  /** On-surface polyline, xyz stride 3, the first point not repeated when closed. */
  points: number[];
  closed: boolean;
}

export interface StudySettings {
  participant: string;
  task: StudyTaskId;
  method: StudyMethod;
  timeLimitMs: number;
  deltaPctD: number;
  faintOverlay: boolean;
  /** Curves of the drawing made a task's reference (copies of their points), per task. */
  customReferences: Partial<Record<StudyTaskId, CustomReference>>;
}

export interface StudyState {
  format: typeof STUDY_STATE_FORMAT;
  version: typeof STUDY_STATE_VERSION;
  settings: StudySettings;
  attempts: StudyAttempt[];
  answers: QuestionnaireAnswers[];
}

export function emptyStudyState(): StudyState {
  return {
    format: STUDY_STATE_FORMAT,
    version: STUDY_STATE_VERSION,
    settings: {
      participant: 'P01',
      task: 'training',
      method: 'freehand',
      timeLimitMs: DEFAULT_TRAINING_LIMIT_MS,
      deltaPctD: DEFAULT_COVERAGE_DELTA * 100,
      faintOverlay: false,
      customReferences: {},
    },
    attempts: [],
    answers: [],
  };
}

/** A saved study that does not follow the schema; the message names the field. */
export class StudyStateError extends Error {
  override name = 'StudyStateError';
}

type Json = Record<string, unknown>;

function fail(field: string, problem: string): never {
  throw new StudyStateError(`saved study: ${field} ${problem}`);
}

function object(value: unknown, field: string): Json {
  if (typeof value !== 'object' || value === null || Array.isArray(value)) fail(field, 'must be an object');
  return value as Json;
}

function string(o: Json, key: string, field: string): string {
  if (typeof o[key] !== 'string') fail(`${field}.${key}`, 'must be a string');
  return o[key] as string;
}

function nullableString(o: Json, key: string, field: string): string | null {
  return o[key] === null ? null : string(o, key, field);
}

function finite(o: Json, key: string, field: string, min = -Infinity): number {
  const v = o[key];
  if (typeof v !== 'number' || !Number.isFinite(v) || v < min)
    fail(`${field}.${key}`, `must be a finite number ≥ ${min}`);
  return v as number;
}

function nullableFinite(o: Json, key: string, field: string, min = -Infinity): number | null {
  return o[key] === null ? null : finite(o, key, field, min);
}

function bool(o: Json, key: string, field: string): boolean {
  if (typeof o[key] !== 'boolean') fail(`${field}.${key}`, 'must be true or false');
  return o[key] as boolean;
}

function oneOf<T extends string>(o: Json, key: string, field: string, values: readonly T[]): T {
  const v = o[key];
  if (!values.includes(v as T)) fail(`${field}.${key}`, `must be one of ${values.join(', ')}`);
  return v as T;
}

function stage(value: unknown, field: string): StageScore | null {
  if (value === null) return null;
  const o = object(value, field);
  return {
    meanPctD: finite(o, 'meanPctD', field, 0),
    maxPctD: finite(o, 'maxPctD', field, 0),
    coverage: finite(o, 'coverage', field, 0),
    smoothMeanDeg: finite(o, 'smoothMeanDeg', field, 0),
    smoothStdDeg: finite(o, 'smoothStdDeg', field, 0),
    pointCount: finite(o, 'pointCount', field, 0),
    bytes: finite(o, 'bytes', field, 0),
  };
}

function attempt(value: unknown, field: string): StudyAttempt {
  const o = object(value, field);
  return {
    participant: string(o, 'participant', field),
    task: oneOf(o, 'task', field, STUDY_TASKS),
    method: oneOf(o, 'method', field, STUDY_METHODS),
    attempt: finite(o, 'attempt', field, 1),
    strokeId: nullableString(o, 'strokeId', field),
    curveId: nullableString(o, 'curveId', field),
    startedAt: finite(o, 'startedAt', field),
    durationMs: finite(o, 'durationMs', field, 0),
    timeLimitMs: nullableFinite(o, 'timeLimitMs', field, 0),
    deltaPctD: finite(o, 'deltaPctD', field, 0),
    done: o.done === null ? null : bool(o, 'done', field),
    dotsReached: nullableFinite(o, 'dotsReached', field, 0),
    note: nullableString(o, 'note', field),
    referenceKind: oneOf(o, 'referenceKind', field, ['fault', 'outline', 'dots', 'curve'] as const),
    referencePoints: finite(o, 'referencePoints', field, 0),
    referenceClosed: bool(o, 'referenceClosed', field),
    freehand: stage(o.freehand, `${field}.freehand`),
    curve: stage(o.curve, `${field}.curve`),
  };
}

function answers(value: unknown, field: string): QuestionnaireAnswers {
  const o = object(value, field);
  const rating = (key: 'responsiveness' | 'editing' | 'detail') => {
    if (!isRating(o[key])) fail(`${field}.${key}`, 'must be a rating from 1 to 5 or null');
    return o[key] as number | null;
  };
  return {
    participant: string(o, 'participant', field),
    task: oneOf(o, 'task', field, STUDY_TASKS),
    responsiveness: rating('responsiveness'),
    editing: rating('editing'),
    detail: rating('detail'),
    note: string(o, 'note', field),
    answeredAt: finite(o, 'answeredAt', field),
  };
}

function customReference(value: unknown, field: string): CustomReference {
  const o = object(value, field);
  const points = o.points;
  if (!Array.isArray(points) || points.length < 6 || points.length % 3 !== 0)
    fail(`${field}.points`, 'must be at least two xyz points');
  for (const v of points as unknown[])
    if (typeof v !== 'number' || !Number.isFinite(v)) fail(`${field}.points`, 'must hold finite numbers');
  return {
    curveId: string(o, 'curveId', field),
    modelHash: string(o, 'modelHash', field),
    points: points as number[],
    closed: bool(o, 'closed', field),
  };
}

/**
 * Checks a saved study (parsed JSON) and returns it as typed state; throws a {@link StudyStateError}. A
 * version 1 study loads with its attempts and answers; its custom references named curves only, without
 * their points, so they are left out and `notes` (when given) says so.
 */
export function validateStudyState(value: unknown, notes?: string[]): StudyState {
  const o = object(value, 'the file');
  if (o.format !== STUDY_STATE_FORMAT) fail('format', `must be "${STUDY_STATE_FORMAT}"`);
  if (o.version !== STUDY_STATE_VERSION && o.version !== 1)
    fail('version', `must be ${STUDY_STATE_VERSION} (got ${JSON.stringify(o.version)}; a newer app wrote it?)`);
  const s = object(o.settings, 'settings');
  const refs = object(s.customReferences, 'settings.customReferences');
  const customReferences: Partial<Record<StudyTaskId, CustomReference>> = {};
  for (const [task, ref] of Object.entries(refs)) {
    if (!STUDY_TASKS.includes(task as StudyTaskId)) fail(`settings.customReferences.${task}`, 'is not a task');
    if (o.version === 1) {
      if (typeof ref !== 'string') fail(`settings.customReferences.${task}`, 'must be a curve id');
      notes?.push(`the reference curve of ${task} (saved by an older version, without its points) was not kept`);
      continue;
    }
    customReferences[task as StudyTaskId] = customReference(ref, `settings.customReferences.${task}`);
  }
  const settings: StudySettings = {
    participant: string(s, 'participant', 'settings'),
    task: oneOf(s, 'task', 'settings', STUDY_TASKS),
    method: oneOf(s, 'method', 'settings', STUDY_METHODS),
    timeLimitMs: finite(s, 'timeLimitMs', 'settings', 0),
    deltaPctD: finite(s, 'deltaPctD', 'settings', 0),
    faintOverlay: bool(s, 'faintOverlay', 'settings'),
    customReferences,
  };
  if (!Array.isArray(o.attempts)) fail('attempts', 'must be an array');
  if (!Array.isArray(o.answers)) fail('answers', 'must be an array');
  return {
    format: STUDY_STATE_FORMAT,
    version: STUDY_STATE_VERSION,
    settings,
    attempts: (o.attempts as unknown[]).map((a, i) => attempt(a, `attempts[${i}]`)),
    answers: (o.answers as unknown[]).map((a, i) => answers(a, `answers[${i}]`)),
  };
}

/** Reads saved text: JSON that is not, or does not follow the schema, throws a {@link StudyStateError}. */
export function parseStudyState(text: string, notes?: string[]): StudyState {
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (error) {
    throw new StudyStateError(`saved study: not JSON (${(error as Error).message})`);
  }
  return validateStudyState(json, notes);
}

export function serializeStudyState(state: StudyState): string {
  return JSON.stringify(state);
}
