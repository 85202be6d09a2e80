/**
 * A strokes CSV opened in the app: its points put onto the open model's surface. Freehand rows become strokes
 * (each point moved to its closest surface point, with that point's mesh, face, normal and UV), vector rows
 * curves (keys and dense points moved likewise). Points farther than 1 % of D from the surface are dropped.
 */

import { keyIndexOf } from '../core/curves/keyIndex';
import type { DocOp } from '../core/document/DrawingDocument';
import type { CurveId, LayerId, StrokeId } from '../core/document/ids';
import type { Rgb } from '../core/document/records';
import { S, SAMPLE_STRIDE } from '../core/document/samples';
import type { ImportedStroke } from '../core/export/documentCsv';
import { createSurfacePoint } from '../core/surface/SurfaceQuery';
import { KEY_STRIDE } from '../core/vectorize/types';
import { surfaceUvReader } from '../scene/surface/surfaceUv';
import type { ModelSession } from './DrawingController';

/** Points farther than this share of D from the surface are dropped. */
const IMPORT_TOLERANCE = 0.01;
/** Curve line width of imported curves, CSS pixels (the CSV has none). */
const IMPORTED_CURVE_WIDTH = 3;
const CURVE_COLOR: Rgb = [0.1, 0.85, 0.3];

export function importStrokeOps(
  s: ModelSession,
  imported: readonly ImportedStroke[],
  brush: { color: Rgb; radius: number },
  fileName: string,
): { ops: DocOp[]; strokes: number; curves: number; dropped: number } {
  const doc = s.doc;
  const maxDistance = IMPORT_TOLERANCE * s.diagonal;
  const uvAt = surfaceUvReader(s.model);
  const hit = createSurfacePoint();
  const uv: [number, number] = [Number.NaN, Number.NaN];
  const ops: DocOp[] = [];
  const layerIds = new Map<string, LayerId>(doc.getLayers().map((l) => [l.name, l.id]));
  const layerFor = (name: string | null): LayerId => {
    if (name === null || name.trim() === '') return doc.activeLayerId;
    let id = layerIds.get(name);
    if (!id) {
      id = doc.createId('layer');
      layerIds.set(name, id);
      ops.push({ type: 'addLayer', name, id });
    }
    return id;
  };
  let dropped = 0;
  let strokes = 0;
  let curves = 0;
  const now = Date.now();
  imported.forEach((item, index) => {
    const layerId = layerFor(item.layerName);
    let strokeId: StrokeId | null = null;
    const f = item.freehand;
    if (f) {
      const n = f.points.length / 3;
      const samples = new Float64Array(n * SAMPLE_STRIDE);
      let kept = 0;
      for (let i = 0; i < n; i++) {
        if (!s.surface.closestPoint(f.points[3 * i], f.points[3 * i + 1], f.points[3 * i + 2], maxDistance, hit)) {
          dropped++;
          continue;
        }
        const b = kept * SAMPLE_STRIDE;
        samples[b + S.px] = hit.x;
        samples[b + S.py] = hit.y;
        samples[b + S.pz] = hit.z;
        // The recorded normal faces the pointer; keep the surface's, turned the same way.
        const nx = f.normals ? f.normals[3 * i] : hit.nx;
        const ny = f.normals ? f.normals[3 * i + 1] : hit.ny;
        const nz = f.normals ? f.normals[3 * i + 2] : hit.nz;
        const sign = nx * hit.nx + ny * hit.ny + nz * hit.nz < 0 ? -1 : 1;
        samples[b + S.nx] = sign * hit.nx;
        samples[b + S.ny] = sign * hit.ny;
        samples[b + S.nz] = sign * hit.nz;
        uvAt(hit, uv);
        samples[b + S.u] = uv[0];
        samples[b + S.v] = uv[1];
        // Without a recorded ray, a ray straight down onto the surface along the normal.
        const o = f.rayOrigins;
        const d = f.rayDirections;
        samples[b + S.ox] = o ? o[3 * i] : hit.x + samples[b + S.nx] * s.diagonal * 0.1;
        samples[b + S.oy] = o ? o[3 * i + 1] : hit.y + samples[b + S.ny] * s.diagonal * 0.1;
        samples[b + S.oz] = o ? o[3 * i + 2] : hit.z + samples[b + S.nz] * s.diagonal * 0.1;
        samples[b + S.dx] = d ? d[3 * i] : -samples[b + S.nx];
        samples[b + S.dy] = d ? d[3 * i + 1] : -samples[b + S.ny];
        samples[b + S.dz] = d ? d[3 * i + 2] : -samples[b + S.nz];
        samples[b + S.t] = f.t ? f.t[i] : i * 16;
        samples[b + S.pressure] = f.pressure ? f.pressure[i] : 0.5;
        samples[b + S.mesh] = hit.mesh;
        samples[b + S.face] = hit.face;
        samples[b + S.filled] = 0;
        kept++;
      }
      if (kept > 0) {
        strokeId = doc.createId('stroke');
        ops.push({
          type: 'addStroke',
          stroke: {
            id: strokeId,
            layerId,
            color: item.color ?? brush.color,
            radius: item.radius ?? brush.radius,
            projection: 'spraycan',
            device: 'mouse',
            samples: samples.slice(0, kept * SAMPLE_STRIDE),
            createdAt: now + index,
          },
        });
        strokes++;
      }
    }
    const v = item.vector;
    if (v) {
      const keys: number[] = [];
      for (let k = 0; k < v.keys.length; k += 3) {
        if (!s.surface.closestPoint(v.keys[k], v.keys[k + 1], v.keys[k + 2], maxDistance, hit)) {
          dropped++;
          continue;
        }
        keys.push(hit.x, hit.y, hit.z, hit.nx, hit.ny, hit.nz, hit.mesh, hit.face);
      }
      const points: number[] = [];
      for (let i = 0; i < v.curve.length; i += 3) {
        if (!s.surface.closestPoint(v.curve[i], v.curve[i + 1], v.curve[i + 2], maxDistance, hit)) {
          dropped++;
          continue;
        }
        points.push(hit.x, hit.y, hit.z);
      }
      const keyCount = keys.length / KEY_STRIDE;
      const closed = v.closed && keyCount >= 3;
      if (keyCount > 0 && points.length > 0) {
        if (closed && !samePoint(points, 0, points.length - 3)) points.push(points[0], points[1], points[2]);
        const pointArray = Float64Array.from(points);
        ops.push({
          type: 'addCurve',
          curve: {
            id: doc.createId('curve') as CurveId,
            layerId,
            color: v.color ?? (f ? CURVE_COLOR : (item.color ?? CURVE_COLOR)),
            width: IMPORTED_CURVE_WIDTH,
            closed,
            smoothing: 'catmull-rom',
            keys: Float64Array.from(keys),
            points: pointArray,
            keyIndex: keyIndexOf(Float64Array.from(keys), pointArray, 0),
            sourceStrokeId: strokeId,
            createdAt: now + index,
          },
        });
        curves++;
      }
    }
  });
  if (ops.length === 0 && imported.length > 0 && dropped === 0)
    throw new Error(`${fileName}: the file holds no stroke or curve with points`);
  return { ops: strokes + curves > 0 ? ops : [], strokes, curves, dropped };
}

function samePoint(p: number[], a: number, b: number): boolean {
  return p[a] === p[b] && p[a + 1] === p[b + 1] && p[a + 2] === p[b + 2];
}
