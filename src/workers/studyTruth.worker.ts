/// <reference lib="webworker" />
/**
 * The study's built-in references for the generated rock (core/study/tasks.ts over its ground truth): tracing the
 * truth takes a few hundred milliseconds, so it runs here, once per model, off the main thread.
 */
import type { Bounds3 } from '../core/model/inspectMesh';
import type { RockSlabOptions } from '../core/model/rockSlab';
import { rockSlabTruthTraces } from '../core/model/rockSlabTruth';
import { rockStudyLayout, type StudyLayout } from '../core/study/tasks';
import { serveJobs } from './protocol';

/** Largest distance between reference points, metres: well under δ (0.5 % of the 2.36 m diagonal is 12 mm). */
const SPACING_M = 0.003;

export interface StudyTruthRequest {
  options: RockSlabOptions;
  bounds: Bounds3;
}

export type StudyTruthResult = StudyLayout | null;

serveJobs<StudyTruthRequest, StudyTruthResult>(self as unknown as DedicatedWorkerGlobalScope, ({ options, bounds }) => {
  const layout = rockStudyLayout(rockSlabTruthTraces(options, { spacingM: SPACING_M }), bounds, SPACING_M);
  const transfer = layout ? [layout.fault.points.buffer, layout.outline.points.buffer, layout.dots.buffer] : [];
  return { result: layout, transfer };
});
