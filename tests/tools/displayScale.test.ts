/**
 * Lengths at the ends of the display scales the app produces: Mars's XR placement (0.005 world units per
 * model unit) and 2×. Brush, eraser and pick lengths are model units in the document; the pointer, the pen
 * tip and the projector's queries are in world units. Each test draws the same gesture in model space at
 * both scales (the camera and the pen move with the placement) and expects the same model-space result.
 */
import { PlaneGeometry, type Vector3 } from 'three';
import { beforeAll, describe, expect, it } from 'vitest';
import { buildCurve } from '../../src/core/curves/buildCurve';
import { nearestOnCurve } from '../../src/core/curves/editKeys';
import { curveLength } from '../../src/core/curves/measure';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { type CurveId, createIdFactory } from '../../src/core/document/ids';
import { S, SAMPLE_STRIDE } from '../../src/core/document/samples';
import { History } from '../../src/core/history/History';
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE, writeKey } from '../../src/core/vectorize/types';
import { PointerSample } from '../../src/input/pointer';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import { SurfaceHit } from '../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../src/scene/projection/SurfaceProjector';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { curveEraseOps } from '../../src/tools/curveEraser';
import { EraserCurvePreview } from '../../src/tools/eraserPreview';
import { type BrushSettings, FreehandTool } from '../../src/tools/FreehandTool';
import { pickToleranceAt, VectorTool } from '../../src/tools/VectorTool';
import { nodeServices } from '../helpers/nodeServices';
import { MARS_SCALE, type Placement, placeAt } from '../helpers/placement';
import { bvhMesh, rootOf } from '../scene/projection/helpers';

const SCALES = [MARS_SCALE, 2];

/** A 2 × 2 plane z = 0 (model space), 40 × 40 cells: closed-form answers. */
function planeModel(): Pick<LoadedModel, 'root' | 'meshes'> {
  const mesh = bvhMesh(new PlaneGeometry(2, 2, 40, 40));
  return { root: rootOf(mesh), meshes: [mesh] };
}

/** Runs `body` with the model shown at `scale`; the model is put back afterwards. */
function atScale<T>(model: Pick<LoadedModel, 'root'>, scale: number, body: (placement: Placement) => T): T {
  const placement = placeAt(model.root, scale);
  try {
    return body(placement);
  } finally {
    placement.restore();
  }
}

/** Aims the sample's world ray from a model-space eye through a model-space target, under the placement. */
function aim(sample: PointerSample, placement: Placement, eye: number[], target: number[]): void {
  const origin = placement.toWorld(eye[0], eye[1], eye[2]);
  sample.ray.origin.copy(origin);
  sample.ray.direction
    .copy(placement.toWorld(target[0], target[1], target[2]))
    .sub(origin)
    .normalize();
}

function samplePoint(samples: Float64Array, i: number): [number, number, number] {
  const o = i * SAMPLE_STRIDE;
  return [samples[o + S.px], samples[o + S.py], samples[o + S.pz]];
}

function links(samples: Float64Array): number[] {
  const out: number[] = [];
  for (let i = 1; i < samples.length / SAMPLE_STRIDE; i++) {
    const [ax, ay, az] = samplePoint(samples, i - 1);
    const [bx, by, bz] = samplePoint(samples, i);
    out.push(Math.hypot(bx - ax, by - ay, bz - az));
  }
  return out;
}

function freehand(doc: DrawingDocument, projector: SurfaceProjector, brush: Partial<BrushSettings>) {
  const settings: BrushSettings = { color: [1, 0, 0], radius: 0.01, projection: 'spraycan', ...brush };
  return new FreehandTool(
    doc,
    projector,
    null,
    null,
    () => settings,
    () => {},
  );
}

function send(
  tool: { handle(sample: PointerSample): void },
  sample: PointerSample,
  phase: PointerSample['phase'],
): void {
  sample.phase = phase;
  sample.pressed = phase === 'down' || phase === 'move';
  sample.timeMs += 16.7;
  tool.handle(sample);
}

describe.each(SCALES)('at display scale %s', (scale) => {
  let rock: LoadedModel;
  beforeAll(async () => {
    rock = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.03, textureSize: 0 } },
      nodeServices(),
    );
  });

  it('mimicry follows the pen tip’s world motion, converted to model units, and fills gaps at half the brush', () => {
    const model = planeModel();
    atScale(model, scale, (placement) => {
      const doc = new DrawingDocument({ ids: createIdFactory('m') });
      const tool = freehand(doc, new SurfaceProjector(model.meshes, model.root), { radius: 0.02 });
      const normal = placement.directionToWorld(0, 0, 1);
      const along = placement.directionToWorld(1, 0, 0);
      const sample = new PointerSample();
      sample.device = 'xr-hand';
      // The pen tip hovers 2 cm (world) over model point (−0.5, 0, 0); the hand's ray points down at it.
      const pen: Vector3 = placement.toWorld(-0.5, 0, 0).addScaledVector(normal, 0.02);
      sample.penTip = pen;
      const pointRay = () => sample.ray.set(pen.clone().addScaledVector(normal, 0.1), normal.clone().negate());
      pointRay();
      send(tool, sample, 'down');
      // 20 frames of 0.05 model units each (0.25 mm of hand motion at Mars's scale), the hand also bobbing
      // 3 mm towards and away from the surface, which mimicry leaves out.
      for (let i = 1; i <= 20; i++) {
        pen.addScaledVector(along, 0.05 * scale).addScaledVector(normal, i % 2 ? 0.003 : -0.003);
        pointRay();
        send(tool, sample, 'move');
      }
      send(tool, sample, 'up');
      const [stroke] = doc.getStrokes();
      expect(stroke.projection).toBe('mimicry');
      const s = stroke.samples;
      const frameSamples = [];
      for (let i = 0; i < s.length / SAMPLE_STRIDE; i++)
        if (s[i * SAMPLE_STRIDE + S.filled] === 0) frameSamples.push(i);
      expect(frameSamples).toHaveLength(21);
      frameSamples.forEach((index, frame) => {
        const [x, y, z] = samplePoint(s, index);
        // Within the float32 rounding of the plane's vertices (mimicry follows on from the previous sample).
        expect(Math.hypot(x - (-0.5 + 0.05 * frame), y, z), `frame ${frame}`).toBeLessThan(1e-7);
      });
      // Gaps of 0.05 under a 0.02 brush: filled, every link at most half the radius (and not much less).
      const all = links(s);
      expect(Math.max(...all)).toBeLessThanOrEqual(0.01 * (1 + 1e-9));
      expect(Math.min(...all)).toBeGreaterThan(0.008);
    });
  });

  it('a fast stroke on the rock gets gap-filled samples at half the model-space radius', () => {
    atScale(rock, scale, (placement) => {
      const doc = new DrawingDocument({ ids: createIdFactory('g') });
      const tool = freehand(doc, new SurfaceProjector(rock.meshes, rock.root), { radius: 0.008 });
      const sample = new PointerSample();
      const eye = [0, 0.6, 3];
      const path = [
        [-0.8, 0.3],
        [0, 0.9],
        [0.8, 0.3],
      ];
      path.forEach(([x, y], i) => {
        aim(sample, placement, eye, [x, y, 0.23]);
        send(tool, sample, i === 0 ? 'down' : 'move');
      });
      send(tool, sample, 'up');
      const s = doc.getStrokes()[0].samples;
      const all = links(s);
      expect(s.length / SAMPLE_STRIDE).toBeGreaterThan(300);
      expect(Math.max(...all)).toBeLessThanOrEqual(0.004 * 1.001);
      expect(Math.max(...all)).toBeGreaterThan(0.003);
    });
  });

  it('the eraser cuts a curve at its model-space radius, and its live preview shows the same cut', () => {
    const model = planeModel();
    const surface = BvhSurfaceQuery.fromModel(model);
    atScale(model, scale, (placement) => {
      const doc = new DrawingDocument({ ids: createIdFactory('e') });
      // A straight curve along x from −0.8 to 0.8, keys taken from the surface.
      const keys = new Float64Array(2 * KEY_STRIDE);
      const p = createSurfacePoint();
      [-0.8, 0.8].forEach((x, k) => {
        expect(surface.closestPoint(x, 0, 0, Infinity, p)).toBe(true);
        writeKey(keys, k, p);
      });
      const built = buildCurve(keys, false, 'none', surface, Math.SQRT2 * 2);
      doc.apply({
        type: 'addCurve',
        curve: {
          layerId: doc.activeLayerId,
          color: [0, 1, 0],
          width: 3,
          closed: false,
          smoothing: 'none',
          keys,
          points: built.points,
          keyIndex: built.keyIndex,
        },
      });
      const radius = 0.1;
      const eraser = freehand(doc, new SurfaceProjector(model.meshes, model.root), { radius, erase: true });
      eraser.finishOps = (samples, r) => curveEraseOps(doc, samples, r, surface);
      let shown: ReadonlyMap<CurveId, readonly Float64Array[]> | null = null;
      const preview = new EraserCurvePreview(doc, { setErasePreview: (kept) => (shown = kept && new Map(kept)) });
      // Across the curve at x = 0, from y = −0.5 to 0.5, in three fast samples (gap filling joins them).
      const sample = new PointerSample();
      [-0.5, 0, 0.5].forEach((y, i) => {
        aim(sample, placement, [0, 0, 3], [0, y, 0]);
        send(eraser, sample, i === 0 ? 'down' : 'move');
        preview.frame(eraser.liveSamples, radius);
      });
      const previewed = [...(shown as ReadonlyMap<CurveId, readonly Float64Array[]> | null)!.values()][0];
      expect(previewed.map(curveLength)).toEqual([expect.closeTo(0.7, 6), expect.closeTo(0.7, 6)]);
      send(eraser, sample, 'up');
      const pieces = doc.getCurves();
      expect(pieces).toHaveLength(2);
      for (const piece of pieces) expect(curveLength(piece.points)).toBeCloseTo(0.7, 6);
      const ends = pieces.map((c) => Math.min(Math.abs(c.points[0]), Math.abs(c.points.at(-3)!))).sort();
      expect(ends[0]).toBeCloseTo(radius, 6);
      expect(ends[1]).toBeCloseTo(radius, 6);
    });
  });

  it('snaps to a key and picks a curve within the model-space pick tolerance, not beyond it', () => {
    atScale(rock, scale, (placement) => {
      const doc = new DrawingDocument({ ids: createIdFactory('v'), now: () => 1 });
      const projector = new SurfaceProjector(rock.meshes, rock.root);
      // A few pixels' angle seen from the eye: about 2 cm (model) at the rock's distance, at any display scale.
      const spread = 0.0072;
      const tolerance = (hit: SurfaceHit) => pickToleranceAt(hit, spread, projector.worldPerModel);
      const tool = new VectorTool(
        doc,
        new History(doc),
        projector,
        BvhSurfaceQuery.fromModel(rock),
        boundsDiagonal(rock.bounds),
        { setSelection: () => {}, setDraft: () => {}, setHover: () => {}, setGroup: () => {} },
        () => ({ color: [0, 1, 0], width: 3 }),
        tolerance,
        () => {},
      );
      const sample = new PointerSample();
      const eye = [0, 0.6, 3];
      const hit = new SurfaceHit();
      /** Aims at a model point; the hit there (model point and tolerance) is what a tap would see. */
      const aimAt = (target: number[]) => {
        aim(sample, placement, eye, target);
        expect(projector.pick(sample.ray, hit)).toBe(true);
        return { point: hit.pointModel.clone(), tolerance: tolerance(hit) };
      };
      const tap = (target: number[]) => {
        aimAt(target);
        send(tool, sample, 'down');
        send(tool, sample, 'up');
      };
      tap([-0.6, 0.3, 0.23]);
      tap([-0.3, 0.35, 0.23]);
      const a = doc.getCurve(tool.finishDraft()!)!;
      tool.select(null);
      const key = Array.from(a.keys.subarray(KEY_STRIDE, KEY_STRIDE + 3));
      /** How far the hit at `target` is from `to`, in tolerances at that hit. */
      const ratio = (target: number[], to: (p: Vector3) => number) => {
        const at = aimAt(target);
        return to(at.point) / at.tolerance;
      };
      const fromKey = (p: Vector3) => Math.hypot(p.x - key[0], p.y - key[1], p.z - key[2]);
      const fromA = (p: Vector3) => nearestOnCurve(a.points, a.keyIndex, false, p.x, p.y, p.z).distance;

      // Tapline taps beside A's second key, at about half and twice the tolerance: the first snaps onto it.
      const near = [key[0] + 0.01, key[1], key[2]];
      const far = [key[0] + 0.04, key[1], key[2]];
      expect(ratio(near, fromKey)).toBeLessThan(0.8);
      expect(ratio(far, fromKey)).toBeGreaterThan(1.25);
      const endKey = (id: CurveId) => Array.from(doc.getCurve(id)!.keys.subarray(KEY_STRIDE, KEY_STRIDE + 3));
      tap([0.2, 0.6, 0.23]);
      tap(near);
      expect(endKey(tool.finishDraft()!)).toEqual(key);
      tool.select(null);
      tap([0.2, 0.2, 0.23]);
      tap(far);
      expect(endKey(tool.finishDraft()!)).not.toEqual(key);
      tool.select(null);

      // Taps below the middle of A: at about half the tolerance one selects A; at twice, it starts a Tapline.
      const mid = 3 * Math.floor(a.points.length / 6);
      const below = (offset: number) => [a.points[mid], a.points[mid + 1] - offset, a.points[mid + 2]];
      expect(ratio(below(0.01), fromA)).toBeLessThan(0.8);
      expect(ratio(below(0.04), fromA)).toBeGreaterThan(1.25);
      tap(below(0.01));
      expect(tool.selection?.curveId).toBe(a.id);
      tool.select(null);
      tap(below(0.04));
      expect(tool.selection).toBeNull();
      expect(tool.draftKeyCount).toBe(1);
    });
  });
});
