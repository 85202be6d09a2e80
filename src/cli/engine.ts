/**
 * The app's vectorizer, surface adapter and metrics, as the CLI uses them: one place that ties the CLI to
 * their modules, so that their signatures are checked here.
 */
export {
  computeStrokeMetrics,
  curveToFreehandOnSurface,
  type DeviationStats,
  type MetricsSummary,
  reductionPct,
  type StrokeMetrics,
  strokeDataSize,
  summarizeMetrics,
} from '../core/metrics';
export { vectorizeStroke } from '../core/vectorize/vectorizeStroke';
export { BvhSurfaceQuery } from '../scene/surface/BvhSurfaceQuery';
