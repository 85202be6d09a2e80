/// <reference lib="webworker" />
/**
 * The study's built-in references for the generated rock (core/study/tasks.ts over its ground truth): tracing the
 * truth takes a few hundred milliseconds, so it runs here, once per model, off the main thread.
 */
import type { Bounds3 } from '../core/model/inspectMesh';
import type { RockSlabOptions } from '../core/model/rockSlab';
import { rockSlabTruthTraces } from '../core/model/rockSlabTruth';
import { rockStudyLayout, type StudyLayout } from '../core/study/tasks';

/** Largest distance between reference points, metres: well under δ (0.5 % of the 2.36 m diagonal is 12 mm). */
const SPACING_M = 0.003;

export interface StudyTruthRequest {
  /** Echoed in the answer: the controller ignores answers to requests it no longer waits for. */
  id: number;
  options: RockSlabOptions;
  bounds: Bounds3;
}

export type StudyTruthResponse = { id: number; layout: StudyLayout | null } | { id: number; error: string };

const scope = self as unknown as DedicatedWorkerGlobalScope;
scope.onmessage = (event: MessageEvent<StudyTruthRequest>) => {
  const id = event.data.id;
  try {
    const { options, bounds } = event.data;
    const layout = rockStudyLayout(rockSlabTruthTraces(options, { spacingM: SPACING_M }), bounds, SPACING_M);
    const transfer = layout ? [layout.fault.points.buffer, layout.outline.points.buffer, layout.dots.buffer] : [];
    scope.postMessage({ id, layout } satisfies StudyTruthResponse, transfer as ArrayBuffer[]);
  } catch (error) {
    scope.postMessage({ id, error: (error as Error)?.message ?? String(error) } satisfies StudyTruthResponse);
  }
};
