/** Editable on-surface curves: laying keys onto the surface, key edits, the vector eraser, measurements. */
export { type BuildCurveOptions, type BuiltCurve, buildCurve, rebuildAround } from './buildCurve';
export {
  insertKey,
  keyCount,
  type NearestKey,
  type NearestOnCurve,
  nearestKey,
  nearestOnCurve,
  removeKey,
  replaceKey,
  spanOfSegment,
  writeKey,
} from './editKeys';
export {
  type CurvePiece,
  type ErasableCurve,
  eraseFromCurve,
  MIN_PIECE_FRACTION,
} from './eraseCurve';
export { curveLength, type EnclosedArea, type EnclosedAreaOptions, enclosedArea, selfIntersects } from './measure';
