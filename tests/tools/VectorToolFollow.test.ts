import { beforeAll, describe, expect, it } from 'vitest';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { type CurveId, createIdFactory } from '../../src/core/document/ids';
import { DEFAULT_FOLLOW, type FollowSettings } from '../../src/core/follow/followSettings';
import { History } from '../../src/core/history/History';
import { distancesToPolyline } from '../../src/core/metrics/polylineDistance';
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import { rockSlabTruthTraces } from '../../src/core/model/rockSlabTruth';
import { meshAppearance } from '../../src/core/surface/meshAppearance';
import { KEY_STRIDE } from '../../src/core/vectorize/types';
import { PointerSample } from '../../src/input/pointer';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import { SurfaceHit } from '../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../src/scene/projection/SurfaceProjector';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { modelImages, modelLooks } from '../../src/scene/surface/meshLooks';
import { VectorTool } from '../../src/tools/VectorTool';
import { nodeServices } from '../helpers/nodeServices';

/** Rays from a camera in front of the rock's front face (z ≈ 0.24), as the mouse adapter makes them. */
class TestPointer {
  readonly sample = new PointerSample();
  constructor(private readonly tool: VectorTool) {}
  private aim(x: number, y: number): void {
    this.sample.ray.origin.set(0, 0.6, 3);
    this.sample.ray.direction.set(x, y, 0.23).sub(this.sample.ray.origin).normalize();
  }
  tap(x: number, y: number, addToSelection = false): void {
    this.aim(x, y);
    if (!this.tool.claim(this.sample)) throw new Error(`the tap at ${x}, ${y} misses the rock`);
    this.sample.addToSelection = addToSelection;
    for (const [phase, pressed] of [
      ['down', true],
      ['up', false],
    ] as const) {
      this.sample.phase = phase;
      this.sample.pressed = pressed;
      this.tool.handle(this.sample);
    }
    this.sample.addToSelection = false;
  }
}

/** x of the fault trace on the front face at height y (the plane of rockSlab.ts at z ≈ 0.235). */
const faultX = (y: number) => (0.416 - 0.5 * y) / 0.86;

describe('VectorTool with Follow (Tapline segments on the feature) and multi-selection', () => {
  let model: LoadedModel;
  let surface: BvhSurfaceQuery;
  let diagonal: number;
  let trace: Float64Array;
  beforeAll(async () => {
    model = await loadModel({ kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.02 } }, nodeServices());
    surface = BvhSurfaceQuery.fromModel(model);
    diagonal = boundsDiagonal(model.bounds);
    trace = rockSlabTruthTraces({}).find((t) => t.kind === 'fault')!.points;
  }, 60_000);

  function setup(follow: FollowSettings | null) {
    const doc = new DrawingDocument({ ids: createIdFactory('f'), now: () => 1 });
    const history = new History(doc);
    const projector = new SurfaceProjector(model.meshes, model.root);
    const drafts: (Float64Array | null)[] = [];
    const groups: string[][] = [];
    const view = {
      setSelection: () => {},
      setDraft: (points: Float64Array | null) => drafts.push(points),
      setHover: () => {},
      setGroup: (ids: readonly string[]) => groups.push([...ids]),
    };
    const tool = new VectorTool(
      doc,
      history,
      projector,
      surface,
      diagonal,
      view,
      () => ({ color: [0, 1, 0], width: 3 }),
      () => 0.01,
      () => {},
    );
    const appearance = meshAppearance(surface, modelLooks(model, modelImages(model, null)));
    tool.followContext = (settings) => ({ settings, appearance, halfWidth: 0.02 * diagonal });
    tool.taplineFollow = () => follow;
    return { doc, history, tool, pointer: new TestPointer(tool), drafts, groups, projector };
  }

  const meanToTrace = (points: Float64Array) => {
    const d = distancesToPolyline(points, trace, true);
    return d.reduce((a, b) => a + b, 0) / d.length;
  };

  it('two taps on the fault make a segment along it, shown live under the cursor', () => {
    const { doc, tool, pointer, drafts, projector } = setup(DEFAULT_FOLLOW);
    pointer.tap(faultX(0.3) + 0.004, 0.3);
    // The preview towards the cursor follows the trace before the second tap.
    const ray = new PointerSample().ray;
    ray.origin.set(0, 0.6, 3);
    ray.direction.set(faultX(0.62), 0.62, 0.23).sub(ray.origin).normalize();
    const hit = new SurfaceHit();
    expect(projector.pick(ray, hit)).toBe(true);
    tool.hover(hit);
    const preview = drafts.at(-1)!;
    expect(meanToTrace(preview)).toBeLessThan(0.003);
    pointer.tap(faultX(0.62) - 0.004, 0.62);
    const id = tool.finishDraft(false) as CurveId;
    const curve = doc.getCurve(id)!;
    expect(curve.smoothing).toBe('follow');
    expect(curve.follow).toEqual(DEFAULT_FOLLOW);
    expect(curve.keys.length / KEY_STRIDE).toBe(2);
    // The straight surface line between the taps would be a few mm off the (wavy) trace; the followed one is on it.
    expect(meanToTrace(curve.points)).toBeLessThan(0.003);
    expect(drafts.length).toBeGreaterThan(0);
  });

  it('toggling Follow on an existing curve is one undo step, and a dragged key re-follows its spans', () => {
    const { doc, history, tool, pointer } = setup(null);
    pointer.tap(faultX(0.3) + 0.006, 0.3);
    pointer.tap(faultX(0.5) - 0.006, 0.5);
    pointer.tap(faultX(0.7) + 0.006, 0.7);
    const id = tool.finishDraft(false) as CurveId;
    const plain = doc.getCurve(id)!;
    expect(plain.smoothing).toBe('none');
    const undoBefore = history.undoCount;
    expect(tool.setSmoothing('follow', DEFAULT_FOLLOW)).toBe(true);
    const followed = doc.getCurve(id)!;
    expect(history.undoCount).toBe(undoBefore + 1);
    expect(followed.smoothing).toBe('follow');
    expect(followed.keys).toEqual(plain.keys);
    expect(meanToTrace(followed.points)).toBeLessThan(meanToTrace(plain.points));
    // Moving the middle key along the trace: the curve stays on the feature.
    const to = { ...surfacePointNear(faultX(0.55), 0.55) };
    expect(tool.moveKey(1, to)).toBe(true);
    expect(meanToTrace(doc.getCurve(id)!.points)).toBeLessThan(0.003);
    history.undo();
    history.undo();
    expect(doc.getCurve(id)!.smoothing).toBe('none');
    expect(doc.getCurve(id)!.points).toEqual(plain.points);
  });

  it('Shift/Ctrl+tap puts curves into the selection together; a plain tap selects one again', () => {
    const { tool, pointer, groups } = setup(null);
    const ids: CurveId[] = [];
    for (const y of [0.3, 0.5, 0.7]) {
      tool.select(null); // a tap beside the selected curve would deselect it, not start a Tapline
      pointer.tap(-0.8, y);
      pointer.tap(-0.5, y);
      ids.push(tool.finishDraft(false) as CurveId);
    }
    tool.select(null);
    pointer.tap(-0.65, 0.3);
    expect(tool.selectedCurveIds).toEqual([ids[0]]);
    pointer.tap(-0.65, 0.7, true);
    expect(tool.selectedCurveIds).toEqual([ids[0], ids[2]]);
    expect(groups.at(-1)).toEqual([ids[0], ids[2]]);
    pointer.tap(-0.65, 0.5, true);
    expect(tool.selectedCurveIds).toEqual(ids);
    // Toggling one out again.
    pointer.tap(-0.65, 0.3, true);
    expect(tool.selectedCurveIds).toEqual([ids[1], ids[2]]);
    expect(tool.selection?.curveId).toBe(ids[2]);
    // The XR panel's "Select several": every tap toggles.
    tool.groupMode = true;
    pointer.tap(-0.65, 0.3);
    expect(tool.selectedCurveIds).toEqual(ids);
    tool.groupMode = false;
    pointer.tap(-0.65, 0.5);
    expect(tool.selectedCurveIds).toEqual([ids[1]]);
    expect(groups.at(-1)).toEqual([]);
  });

  function surfacePointNear(x: number, y: number) {
    const p = { x: 0, y: 0, z: 0, nx: 0, ny: 0, nz: 1, mesh: 0, face: -1 };
    surface.closestPoint(x, y, 0.3, Number.POSITIVE_INFINITY, p);
    return p;
  }
});
