/** The paper's quantitative metrics (data size, deviation, smoothness) on xyz stride-3 Float64Arrays. */
export { type DataSize, reductionPct, strokeDataSize } from './dataSize';
export { type CurveDeviation, curveDeviation, type DeviationStats, deviationStats } from './deviation';
export { curveToFreehandOnSurface, type FreehandSamples, freehandOnSurface } from './onSurfaceDeviation';
export { distancesToPolyline, PolylineDistanceIndex, pointSegmentDistanceSq } from './polylineDistance';
export {
  type AngleStats,
  angleStats,
  DEFAULT_RESAMPLE_STEP_FRACTION,
  resamplePolyline,
  turningAnglesDeg,
} from './smoothness';
export { type SampleStats, sampleStats } from './stats';
export {
  type AngleSummary,
  computeStrokeMetrics,
  type DeviationSummary,
  type MetricsSummary,
  type PolylineSmoothness,
  type StrokeMetrics,
  type StrokeMetricsInput,
  type StrokeMetricsOptions,
  summarizeMetrics,
} from './strokeMetrics';
