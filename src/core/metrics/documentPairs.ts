/**
 * Which strokes of a drawing the app measures, with which curve: one rule for the Analysis panel, the export's
 * metrics.json / metrics.csv and `draw2vector metrics` on the exported strokes CSV, so that all three give the
 * same strokes. The rule is the strokes CSV's (export/documentCsv.ts): of the records the export writes (never
 * eraser strokes; hidden ones only with "Include hidden"), a curve is measured against the stroke it was
 * vectorized from when that stroke is written too, the curve is the only written curve vectorized from it, and
 * both are on one layer (by name, as the CSV holds layers). The CSV shares their `stroke_id` exactly then; any
 * other curve gets its own id there, and the CLI finds no pair for it.
 *
 * Also the pairs themselves (file space, rounded as the CSV writes them), cached per immutable record pair.
 * Pure: no three.js, no DOM.
 */
import { formatNumber } from '../csv/numberFormat';
import { UNIT_DECIMALS } from '../csv/writeStrokesCsv';
import type { LayerId, StrokeId } from '../document/ids';
import type { CurveRecord, StrokeRecord } from '../document/records';
import { S, SAMPLE_STRIDE } from '../document/samples';
import type { Vec3 } from '../georef/modelFrame';
import { K, KEY_STRIDE } from '../vectorize/types';
import type { MetricsPair } from './report';

/** A stroke and the curve it is measured with (document records). */
export interface RecordPair {
  stroke: StrokeRecord;
  curve: CurveRecord;
}

/**
 * Why a written curve vectorized from a stroke is not measured: its stroke is not written (hidden, e.g. by
 * Bitmap after: hide, without "Include hidden"), the stroke has several written curves, or the two are on
 * different layers.
 */
export type UnpairedReason = 'stroke-hidden' | 'several-curves' | 'other-layer';

export interface MetricsPairing {
  /** In document order of the strokes (the CSV's and so the CLI's order). */
  pairs: RecordPair[];
  /** Written curves whose freehand stroke is in the drawing but that are not measured, and why. */
  unpaired: { curve: CurveRecord; reason: UnpairedReason }[];
}

/** What {@link metricsPairing} reads of a drawing document (DrawingDocument has it). */
export interface PairingDocument {
  getStrokes(): readonly StrokeRecord[];
  getCurves(): readonly CurveRecord[];
  getStroke(id: StrokeId): StrokeRecord | undefined;
  getLayer(id: LayerId): { name: string } | undefined;
  isShown(record: { visible: boolean; layerId: LayerId }): boolean;
}

/**
 * The pairs among records that are written (the caller chose them; eraser strokes are skipped here). A curve
 * whose stroke is not among `strokes` is unpaired as 'stroke-hidden'. `sameLayer` compares two layers (by
 * default their ids; the document's rule compares their names, as the CSV does).
 */
export function pairWrittenRecords(
  strokes: readonly StrokeRecord[],
  curves: readonly CurveRecord[],
  sameLayer: (a: LayerId, b: LayerId) => boolean = (a, b) => a === b,
): MetricsPairing {
  const written = new Map<string, StrokeRecord>();
  for (const s of strokes) if (!s.erase) written.set(s.id, s);
  const curvesPerStroke = new Map<string, number>();
  for (const c of curves)
    if (c.sourceStrokeId !== null)
      curvesPerStroke.set(c.sourceStrokeId, (curvesPerStroke.get(c.sourceStrokeId) ?? 0) + 1);
  const curveOf = new Map<string, CurveRecord>();
  const unpaired: MetricsPairing['unpaired'] = [];
  for (const curve of curves) {
    const source = curve.sourceStrokeId;
    if (source === null) continue;
    const stroke = written.get(source);
    if (!stroke) unpaired.push({ curve, reason: 'stroke-hidden' });
    else if (curvesPerStroke.get(source) !== 1) unpaired.push({ curve, reason: 'several-curves' });
    else if (!sameLayer(stroke.layerId, curve.layerId)) unpaired.push({ curve, reason: 'other-layer' });
    else curveOf.set(source, curve);
  }
  const pairs: RecordPair[] = [];
  for (const stroke of written.values()) {
    const curve = curveOf.get(stroke.id);
    if (curve) pairs.push({ stroke, curve });
  }
  return { pairs, unpaired };
}

/**
 * The app's rule: the pairs of what the strokes CSV writes of `doc` (hidden records only with `includeHidden`).
 * A curve whose stroke was removed (or is an eraser stroke) is not reported as unpaired: it has no stroke.
 */
export function metricsPairing(doc: PairingDocument, includeHidden: boolean): MetricsPairing {
  const written = (r: { visible: boolean; layerId: LayerId }) => includeHidden || doc.isShown(r);
  const layerName = (id: LayerId) => doc.getLayer(id)?.name ?? null;
  const { pairs, unpaired } = pairWrittenRecords(
    doc.getStrokes().filter((r) => !r.erase && written(r)),
    doc.getCurves().filter(written),
    (a, b) => a === b || layerName(a) === layerName(b),
  );
  return {
    pairs,
    unpaired: unpaired.filter(({ curve, reason }) => {
      if (reason !== 'stroke-hidden') return true;
      const stroke = doc.getStroke(curve.sourceStrokeId as StrokeId);
      return stroke !== undefined && !stroke.erase;
    }),
  };
}

/**
 * A stroke and its curve as a metrics pair: points and rays from the samples, the curve's keys and dense
 * points, all moved by `options.offset` and rounded to `options.decimals` as the strokes CSV writes them.
 */
export function metricsPairOfRecords(
  stroke: StrokeRecord,
  curve: CurveRecord,
  options: DocumentPairsOptions = {},
): MetricsPair {
  const offset = options.offset ?? [0, 0, 0];
  const decimals = options.decimals;
  const round = decimals === undefined ? (v: number) => v : (v: number) => Number(formatNumber(v, decimals));
  // Ray directions as the CSV writes unit vectors (6 decimals), when rounding like it.
  const roundUnit = decimals === undefined ? (v: number) => v : (v: number) => Number(formatNumber(v, UNIT_DECIMALS));
  const n = stroke.samples.length / SAMPLE_STRIDE;
  const freehand = new Float64Array(3 * n);
  const rayDirections = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const b = i * SAMPLE_STRIDE;
    for (let k = 0; k < 3; k++) {
      freehand[3 * i + k] = round(stroke.samples[b + S.px + k] + offset[k]);
      rayDirections[3 * i + k] = roundUnit(stroke.samples[b + S.dx + k]);
    }
  }
  // Key records keep their normal (rounded as the CSV writes it), mesh and face; only the positions move.
  const keys = curve.keys.slice();
  for (let b = 0; b < keys.length; b += KEY_STRIDE) {
    for (let k = 0; k < 3; k++) {
      keys[b + k] = round(keys[b + k] + offset[k]);
      keys[b + K.nx + k] = roundUnit(keys[b + K.nx + k]);
    }
  }
  const points = new Float64Array(curve.points.length);
  for (let i = 0; i < points.length; i += 3) {
    for (let k = 0; k < 3; k++) points[i + k] = round(curve.points[i + k] + offset[k]);
  }
  return { id: stroke.id, freehand, rayDirections, vector: { keys, curve: points, closed: curve.closed } };
}

/** The metrics pairs of record pairs, in their order (no cache: for a one-off such as an export). */
export function metricsPairsOf(pairs: readonly RecordPair[], options: DocumentPairsOptions = {}): MetricsPair[] {
  return pairs.map(({ stroke, curve }) => metricsPairOfRecords(stroke, curve, options));
}

/**
 * Metrics pairs kept per stroke record, for a panel that re-measures the drawing again and again: records are
 * immutable (a change replaces the record), so a stroke whose record, curve record and options are those of
 * the last call is not rounded again. Entries go with their records (a WeakMap).
 */
export class MetricsPairCache {
  private readonly byStroke = new WeakMap<
    StrokeRecord,
    { curve: CurveRecord; optionsKey: string; pair: MetricsPair }
  >();

  /** The pair of `stroke` with `curve` (the same object as last time when nothing changed: do not modify it). */
  pairOf(stroke: StrokeRecord, curve: CurveRecord, options: DocumentPairsOptions = {}): MetricsPair {
    const optionsKey = `${options.offset?.join(',') ?? ''}|${options.decimals ?? ''}`;
    const seen = this.byStroke.get(stroke);
    if (seen && seen.curve === curve && seen.optionsKey === optionsKey) return seen.pair;
    const pair = metricsPairOfRecords(stroke, curve, options);
    this.byStroke.set(stroke, { curve, optionsKey, pair });
    return pair;
  }

  pairsOf(pairs: readonly RecordPair[], options: DocumentPairsOptions = {}): MetricsPair[] {
    return pairs.map(({ stroke, curve }) => this.pairOf(stroke, curve, options));
  }
}

/** A copy of a pair with buffers of its own (a cached pair stays intact when the copy's buffers are transferred). */
export function copyMetricsPair(pair: MetricsPair): MetricsPair {
  return {
    id: pair.id,
    freehand: pair.freehand.slice(),
    rayDirections: pair.rayDirections?.slice() ?? null,
    vector: { keys: pair.vector.keys.slice(), curve: pair.vector.curve.slice(), closed: pair.vector.closed },
  };
}

/** Options of {@link metricsPairsOfDocument}. */
export interface DocumentPairsOptions {
  /** Added to model-space coordinates (the model frame's offset), to measure in file space as the CSV holds it. */
  offset?: Vec3;
  /**
   * Round coordinates to this many decimals as the strokes CSV writes them, so that the figures are those
   * `draw2vector metrics` computes from the exported CSV. Unset: full precision.
   */
  decimals?: number;
}

/**
 * Pairs each freehand stroke with its curve by the strokes CSV's rule (documentPairs.ts: the only curve
 * vectorized from it, on its layer), in the order of `strokes`. The caller passes the records the export
 * writes (visible, or hidden too); eraser strokes are skipped. Points and rays come from the samples. The app
 * chooses its records with `metricsPairing` (documentPairs.ts), which also compares layers by name.
 */
export function metricsPairsOfDocument(
  strokes: readonly StrokeRecord[],
  curves: readonly CurveRecord[],
  options: DocumentPairsOptions = {},
): MetricsPair[] {
  return metricsPairsOf(pairWrittenRecords(strokes, curves).pairs, options);
}
