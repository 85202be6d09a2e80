import type { CurveId, LayerId, StrokeId } from '../../../src/core/document/ids';
import type { CurveRecord, DocumentSnapshot, LayerRecord, Rgb, StrokeRecord } from '../../../src/core/document/records';
import { validateSnapshot } from '../../../src/core/document/records';
import { S, SAMPLE_STRIDE } from '../../../src/core/document/samples';
import { K, KEY_STRIDE } from '../../../src/core/vectorize/types';

export type Xyz = [number, number, number];

export const layer = (id: string, name: string, order: number, visible = true): LayerRecord => ({
  typeName: 'layer',
  id: id as LayerId,
  name,
  visible,
  order,
});

/**
 * Samples along `points` (model space), every field distinct so that a swapped column shows: normal +z,
 * uv from the index (NaN when `withUv` is false), ray from 1 above the point straight down, t 16 ms apart,
 * pressure rising.
 */
export function samplesAlong(points: Xyz[], withUv = true): Float64Array {
  const out = new Float64Array(points.length * SAMPLE_STRIDE);
  points.forEach(([x, y, z], i) => {
    const b = i * SAMPLE_STRIDE;
    out[b + S.px] = x;
    out[b + S.py] = y;
    out[b + S.pz] = z;
    out[b + S.nx] = 0.6;
    out[b + S.ny] = 0;
    out[b + S.nz] = 0.8;
    out[b + S.u] = withUv ? 0.1 + 0.01 * i : Number.NaN;
    out[b + S.v] = withUv ? 0.9 - 0.02 * i : Number.NaN;
    out[b + S.ox] = x + 0.25;
    out[b + S.oy] = y - 0.5;
    out[b + S.oz] = z + 1;
    out[b + S.dx] = 0;
    out[b + S.dy] = 0;
    out[b + S.dz] = -1;
    out[b + S.t] = 16.125 * i;
    out[b + S.pressure] = Math.min(1, 0.25 + 0.125 * i);
    out[b + S.mesh] = 0;
    out[b + S.face] = 7 + i;
    out[b + S.filled] = 0;
  });
  return out;
}

export function stroke(
  id: string,
  layerId: string,
  points: Xyz[],
  more: Partial<Pick<StrokeRecord, 'color' | 'radius' | 'erase' | 'visible'>> & { withUv?: boolean } = {},
): StrokeRecord {
  return {
    typeName: 'stroke',
    id: id as StrokeId,
    layerId: layerId as LayerId,
    color: more.color ?? [1, 0.5, 0],
    radius: more.radius ?? 0.0125,
    projection: 'spraycan',
    device: 'mouse',
    samples: samplesAlong(points, more.withUv ?? true),
    createdAt: 1_700_000_000_000,
    erase: more.erase ?? false,
    visible: more.visible ?? true,
  };
}

/** A curve through `keys` whose dense points are the keys with midpoints between them. */
export function curve(
  id: string,
  layerId: string,
  keys: Xyz[],
  more: Partial<Pick<CurveRecord, 'color' | 'visible' | 'closed'>> & { sourceStrokeId?: string } = {},
): CurveRecord {
  const keyData = new Float64Array(keys.length * KEY_STRIDE);
  keys.forEach(([x, y, z], i) => {
    const b = i * KEY_STRIDE;
    keyData[b + K.x] = x;
    keyData[b + K.y] = y;
    keyData[b + K.z] = z;
    keyData[b + K.nx] = 0;
    keyData[b + K.ny] = 1;
    keyData[b + K.nz] = 0;
    keyData[b + K.mesh] = 0;
    keyData[b + K.face] = i;
  });
  const closed = more.closed ?? false;
  const loop = closed ? [...keys, keys[0]] : keys;
  const points: number[] = [];
  const keyIndex: number[] = [];
  loop.forEach((k, i) => {
    if (i < keys.length) keyIndex.push(points.length / 3);
    points.push(...k);
    const next = loop[i + 1];
    if (next) points.push((k[0] + next[0]) / 2, (k[1] + next[1]) / 2, (k[2] + next[2]) / 2);
  });
  return {
    typeName: 'curve',
    id: id as CurveId,
    layerId: layerId as LayerId,
    color: more.color ?? [1, 0.5, 0],
    width: 3,
    visible: more.visible ?? true,
    closed,
    smoothing: 'catmull-rom',
    follow: null,
    spline: null,
    keys: keyData,
    points: Float64Array.from(points),
    keyIndex: Int32Array.from(keyIndex),
    sourceStrokeId: (more.sourceStrokeId ?? null) as StrokeId | null,
    createdAt: 1_700_000_000_001,
  };
}

export const ORANGE: Rgb = [1, 0.5, 0];
export const TEAL: Rgb = [0, 0.5, 0.5];

/**
 * A document with every export rule in it:
 * - `stroke:a` (Layer 1) and its only curve `curve:a` (same colour and layer): one shared id;
 * - `stroke:b`, no UVs (NaN), with two curves `curve:b1`, `curve:b2`: each curve its own id;
 * - `stroke:c` and its only curve `curve:c`, recoloured (teal): one shared id, the vector rows in the curve's colour;
 * - `stroke:d` and its only curve `curve:d`, moved to "Layer 3": each its own id (one layer per id);
 * - `stroke:erase`, an eraser stroke: never written;
 * - `stroke:hidden` (hidden) and its visible curve `curve:h`: shared only when hidden strokes are written;
 * - `stroke:onhidden` on the hidden layer "Notes, \"old\"": only with hidden ones;
 * - `curve:drawn`, drawn in vector mode (no source), closed, on the hidden layer;
 * - `curve:hidden`, a hidden curve.
 */
export function ruleDocument(): DocumentSnapshot {
  const p = (x: number): Xyz => [x, 0.5 * x, 0.25 - 0.1 * x];
  const line = (from: number, n: number) => Array.from({ length: n }, (_, i) => p(from + 0.1 * i));
  const snapshot: DocumentSnapshot = {
    records: [
      layer('layer:1', 'Layer 1', 0),
      layer('layer:2', 'Notes, "old"', 1, false),
      layer('layer:3', 'Layer 3', 2),
      stroke('stroke:a', 'layer:1', line(0, 6), { radius: 0.0125 }),
      stroke('stroke:b', 'layer:1', line(1, 4), { withUv: false, color: TEAL, radius: 0.5 }),
      stroke('stroke:c', 'layer:1', line(2, 3)),
      stroke('stroke:d', 'layer:1', line(8, 3)),
      stroke('stroke:erase', 'layer:1', line(3, 3), { erase: true }),
      stroke('stroke:hidden', 'layer:1', line(4, 3), { visible: false }),
      stroke('stroke:onhidden', 'layer:2', line(5, 3)),
      curve('curve:a', 'layer:1', [p(0), p(0.5)], { sourceStrokeId: 'stroke:a' }),
      curve('curve:b1', 'layer:1', [p(1), p(1.1)], { sourceStrokeId: 'stroke:b', color: TEAL }),
      curve('curve:b2', 'layer:1', [p(1.2), p(1.3)], { sourceStrokeId: 'stroke:b', color: TEAL }),
      curve('curve:c', 'layer:1', [p(2), p(2.2)], { sourceStrokeId: 'stroke:c', color: TEAL }),
      curve('curve:d', 'layer:3', [p(8), p(8.2)], { sourceStrokeId: 'stroke:d' }),
      curve('curve:h', 'layer:1', [p(4), p(4.2)], { sourceStrokeId: 'stroke:hidden' }),
      curve('curve:drawn', 'layer:2', [p(6), p(6.5), [6, 3.5, -1]], { closed: true }),
      curve('curve:hidden', 'layer:1', [p(7), p(7.5)], { visible: false }),
    ],
  };
  validateSnapshot(snapshot, 'ruleDocument');
  return snapshot;
}

/** Sample field `field` of every sample of a stroke record. */
export function sampleField(record: StrokeRecord, field: number): number[] {
  const out: number[] = [];
  for (let b = 0; b < record.samples.length; b += SAMPLE_STRIDE) out.push(record.samples[b + field]);
  return out;
}
