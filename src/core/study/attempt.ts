/**
 * One study attempt, scored: who drew it, in which task and with which method, how long it took (from the
 * stroke's own sample timestamps), and the scores of its freehand stroke and of its curve against the task's
 * reference (scores.ts) with their data size (dataSize.ts, the paper's first metric). Pure.
 */
import { coordinateDecimals } from '../csv/numberFormat';
import { strokeDataSize } from '../metrics/dataSize';
import { scoreAttempt, trainingResult } from './scores';
import type { ReferenceKind, StudyMethod, StudyReference, StudyTaskId } from './tasks';

/** The scores of one stage (the freehand stroke, or its curve) against the reference. */
export interface StageScore {
  meanPctD: number;
  maxPctD: number;
  /** 0..1 of the reference's length within δ. */
  coverage: number;
  smoothMeanDeg: number;
  smoothStdDeg: number;
  pointCount: number;
  /** Minimal CSV rows (dataSize.ts): the freehand rows, or the curve's key rows (the curve as stored). */
  bytes: number;
}

export interface StudyAttempt {
  participant: string;
  task: StudyTaskId;
  method: StudyMethod;
  /** 1, 2, … within the participant's task. */
  attempt: number;
  strokeId: string | null;
  curveId: string | null;
  /** When the stroke (or Tapline curve) was made, ms since the Unix epoch. */
  startedAt: number;
  /**
   * From the stroke's first to its last sample (its own timestamps). A Tapline curve has none: from the task's
   * start (or the previous attempt) to the curve's commit.
   */
  durationMs: number;
  /** The training's time limit; null for tasks 1 and 2. */
  timeLimitMs: number | null;
  deltaPctD: number;
  /** Training: joined dots 1–10 in order within the limit; null for tasks 1 and 2. */
  done: boolean | null;
  dotsReached: number | null;
  /** Why the training is not done, or why a stage has no score; null otherwise. */
  note: string | null;
  referenceKind: ReferenceKind;
  referencePoints: number;
  referenceClosed: boolean;
  freehand: StageScore | null;
  curve: StageScore | null;
}

/** What an attempt is scored from. */
export interface AttemptInput {
  participant: string;
  task: StudyTaskId;
  method: StudyMethod;
  attempt: number;
  reference: StudyReference;
  /** Training dots (xyz stride 3); required for the training task. */
  dots: Float64Array | null;
  modelDiagonal: number;
  /** δ as a percentage of D. */
  deltaPctD: number;
  timeLimitMs: number;
  startedAt: number;
  /** The freehand stroke: its points (xyz stride 3) and each point's time, ms; null for a Tapline attempt. */
  stroke: { id: string; points: Float64Array; timesMs: Float64Array } | null;
  /** The curve: its dense points, its keys (stride KEY_STRIDE) and whether closed; null when none was made. */
  curve: { id: string; points: Float64Array; keys: Float64Array; closed: boolean } | null;
  /** Tapline: the duration measured by the caller (no sample timestamps). */
  durationMs?: number;
}

/** Scores an attempt. Throws a RangeError on a model without size or an empty reference. */
export function scoreStudyAttempt(input: AttemptInput): StudyAttempt {
  const D = input.modelDiagonal;
  const deltaFraction = input.deltaPctD / 100;
  const ref = input.reference;
  const decimals = coordinateDecimals(D);
  const options = { delta: deltaFraction, referenceClosed: ref.closed };
  const id = input.stroke?.id ?? input.curve?.id ?? 'attempt';
  let freehand: StageScore | null = null;
  let curve: StageScore | null = null;
  const notes: string[] = [];
  const stroke = input.stroke;
  const c = input.curve;
  const none = new Float64Array(0);
  const size = strokeDataSize(id, stroke?.points ?? none, c?.keys ?? none, c?.points ?? none, decimals);
  if (stroke && stroke.points.length >= 3)
    freehand = stageOf(scoreAttempt(stroke.points, ref.points, D, options), size.freehandBytes);
  if (c && c.points.length >= 3) {
    const s = scoreAttempt(c.points, ref.points, D, { ...options, attemptClosed: c.closed });
    curve = stageOf(s, size.keyBytes);
  } else if (input.method !== 'freehand') notes.push('no curve was made');
  let durationMs = input.durationMs ?? 0;
  let done: boolean | null = null;
  let dotsReached: number | null = null;
  if (stroke && stroke.timesMs.length > 0) {
    const n = stroke.timesMs.length;
    durationMs = stroke.timesMs[n - 1] - stroke.timesMs[0];
  }
  if (input.task === 'training') {
    if (!input.dots) throw new RangeError('scoreStudyAttempt: the training task needs its dots');
    const dotCount = input.dots.length / 3;
    if (stroke && stroke.points.length >= 3) {
      const result = trainingResult(stroke.points, stroke.timesMs, input.dots, deltaFraction * D, input.timeLimitMs);
      done = result.done;
      dotsReached = result.reached;
      if (result.reason) notes.unshift(result.reason);
    } else {
      done = false;
      dotsReached = 0;
      notes.unshift(`dot 1 of ${dotCount} was not reached in order`);
    }
  }
  return {
    participant: input.participant,
    task: input.task,
    method: input.method,
    attempt: input.attempt,
    strokeId: stroke?.id ?? null,
    curveId: c?.id ?? null,
    startedAt: input.startedAt,
    durationMs,
    timeLimitMs: input.task === 'training' ? input.timeLimitMs : null,
    deltaPctD: input.deltaPctD,
    done,
    dotsReached,
    note: notes.length ? notes.join('; ') : null,
    referenceKind: ref.kind,
    referencePoints: ref.points.length / 3,
    referenceClosed: ref.closed,
    freehand,
    curve,
  };
}

function stageOf(s: ReturnType<typeof scoreAttempt>, bytes: number): StageScore {
  return {
    meanPctD: s.meanPctD,
    maxPctD: s.maxPctD,
    coverage: s.coverage,
    smoothMeanDeg: s.smoothness.meanDeg,
    smoothStdDeg: s.smoothness.stdDeg,
    pointCount: s.pointCount,
    bytes,
  };
}

/** The reference a training attempt is scored against: the polyline through its dots, in order. */
export function dotsReference(dots: Float64Array): StudyReference {
  return { kind: 'dots', points: dots, closed: false, curveId: null };
}

/**
 * The status line after an attempt: "Attempt 2: 14.3 s — not done: dot 7 of 10 was not reached in order,
 * repeat" / "Done in 12.1 s" for training; the key scores for the tasks.
 */
export function attemptStatus(a: StudyAttempt): string {
  const seconds = `${(a.durationMs / 1000).toFixed(1)} s`;
  if (a.task === 'training') {
    if (a.done) return `Attempt ${a.attempt}: done in ${seconds}`;
    return `Attempt ${a.attempt}: ${seconds} — not done: ${a.note ?? 'repeat'}, repeat`;
  }
  const best = a.curve ?? a.freehand;
  const what = a.curve ? 'curve' : 'stroke';
  if (!best) return `Attempt ${a.attempt}: ${seconds} — nothing to score${a.note ? ` (${a.note})` : ''}`;
  return `Attempt ${a.attempt}: ${seconds} — ${what} deviation ${best.meanPctD.toFixed(2)} % D (max ${best.maxPctD.toFixed(2)}), coverage ${(100 * best.coverage).toFixed(0)} %`;
}

/**
 * The status for the XR panel's narrow label: "2: 14.3 s repeat" / "3: done 12.1 s" for training, "1: 0.84 % D"
 * (the curve's mean deviation, else the stroke's) for the tasks. The full line is {@link attemptStatus}.
 */
export function attemptShortStatus(a: StudyAttempt): string {
  const seconds = `${(a.durationMs / 1000).toFixed(1)} s`;
  if (a.task === 'training') return a.done ? `${a.attempt}: done ${seconds}` : `${a.attempt}: ${seconds} repeat`;
  const best = a.curve ?? a.freehand;
  return best ? `${a.attempt}: ${best.meanPctD.toFixed(2)} % D` : `${a.attempt}: no score`;
}
