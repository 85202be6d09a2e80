/**
 * User settings of the vectorizer, in human units. Lengths are fractions of the model's bounding-box
 * diagonal D, so one setting suits a 15 cm bunny and a 300 m terrain alike; `toInternalOptions` turns them
 * into model units once.
 */
export type Smoothing = 'catmull-rom' | 'chaikin' | 'none';
export const SMOOTHINGS: readonly Smoothing[] = ['catmull-rom', 'chaikin', 'none'];
/**
 * How a stored curve's points follow from its keys: a vectorizer smoothing, or `follow`: each span the
 * least-cost path along the visible feature between its two keys (core/follow/), cost settings on the curve.
 */
export type CurveSmoothing = Smoothing | 'follow';
export const CURVE_SMOOTHINGS: readonly CurveSmoothing[] = [...SMOOTHINGS, 'follow'];

/** Catmull-Rom parameterization: α = 0.5 centripetal (no cusps or self-intersections), 0 uniform, 1 chordal. */
export type CatmullRomKind = 'centripetal' | 'uniform' | 'chordal';
export const CATMULL_ROM_KINDS: readonly CatmullRomKind[] = ['centripetal', 'uniform', 'chordal'];

export interface VectorizeSettings {
  /** Largest allowed distance of the curve from the freehand stroke, as a fraction of D. @default 0.0028 */
  tolerance: number;
  /** Path walking: consecutive segments whose directions differ by less than this merge. @default 12 */
  pathWalkAngleDeg: number;
  /** @default 'catmull-rom' */
  smoothing: Smoothing;
  /** @default 'centripetal' */
  catmullRomKind: CatmullRomKind;
  /** Points inserted per span between two keys by the smoothing (Catmull-Rom), as in the paper. @default 1 */
  samplesPerSpan: number;
  /** Chaikin corner-cutting rounds. @default 3 */
  chaikinIterations: number;
  /** A stroke whose ends are closer than this (fraction of D) and that is long enough is closed. @default 0.02 */
  closeDistance: number;
}

export const DEFAULT_SETTINGS: Readonly<VectorizeSettings> = Object.freeze({
  tolerance: 0.0028,
  pathWalkAngleDeg: 12,
  smoothing: 'catmull-rom',
  catmullRomKind: 'centripetal',
  samplesPerSpan: 1,
  chaikinIterations: 3,
  closeDistance: 0.02,
});
