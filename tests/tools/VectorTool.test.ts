import { beforeAll, describe, expect, it } from 'vitest';
import { buildCurve, splineOptions } from '../../src/core/curves/buildCurve';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { type CurveId, createIdFactory } from '../../src/core/document/ids';
import { History } from '../../src/core/history/History';
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE } from '../../src/core/vectorize/types';
import { PointerSample } from '../../src/input/pointer';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import { SurfaceHit } from '../../src/scene/picking/SurfacePicker';
import { SurfaceProjector } from '../../src/scene/projection/SurfaceProjector';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { VectorTool } from '../../src/tools/VectorTool';
import { nodeServices } from '../helpers/nodeServices';

/** Taps and drags like the mouse adapter: rays from a camera in front of the rock's front face (z ≈ 0.24). */
class TestPointer {
  readonly sample = new PointerSample();
  constructor(private readonly tool: VectorTool) {}
  private aim(x: number, y: number): void {
    this.sample.ray.origin.set(0, 0.6, 3);
    this.sample.ray.direction.set(x, y, 0.23).sub(this.sample.ray.origin).normalize();
  }
  private send(phase: PointerSample['phase'], pressed: boolean): void {
    this.sample.phase = phase;
    this.sample.pressed = pressed;
    this.tool.handle(this.sample);
  }
  tap(x: number, y: number): void {
    this.aim(x, y);
    if (!this.tool.claim(this.sample)) throw new Error(`the tap at ${x}, ${y} misses the rock`);
    this.send('down', true);
    this.send('up', false);
  }
  drag(path: [number, number][], cancel = false): void {
    this.aim(...path[0]);
    this.send('down', true);
    for (const p of path.slice(1)) {
      this.aim(...p);
      this.send('move', true);
    }
    this.send(cancel ? 'cancel' : 'up', false);
  }
}

describe('VectorTool (Tapline and key-point editing)', () => {
  let model: LoadedModel;
  let surface: BvhSurfaceQuery;
  let diagonal: number;
  beforeAll(async () => {
    model = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.03, textureSize: 0 } },
      nodeServices(),
    );
    surface = BvhSurfaceQuery.fromModel(model);
    diagonal = boundsDiagonal(model.bounds);
  });

  function setup(hidden: ReadonlySet<string> = new Set()) {
    const doc = new DrawingDocument({ ids: createIdFactory('v'), now: () => 1 });
    const history = new History(doc);
    const projector = new SurfaceProjector(model.meshes, model.root);
    const drafts: (Float64Array | null)[] = [];
    const hovered: (string | null)[] = [];
    const groups: string[][] = [];
    const view = {
      setSelection: () => {},
      setDraft: (points: Float64Array | null) => drafts.push(points),
      setHover: (id: string | null) => hovered.push(id),
      setGroup: (ids: readonly string[]) => groups.push([...ids]),
      hides: (id: string) => hidden.has(id),
    };
    const tool = new VectorTool(
      doc,
      history,
      projector,
      surface,
      diagonal,
      view,
      () => ({ color: [0, 1, 0], width: 3 }),
      () => 0.02, // 2 cm pick tolerance
      () => {},
    );
    return { doc, history, tool, pointer: new TestPointer(tool), drafts, hovered, projector };
  }

  const distanceToSurface = (x: number, y: number, z: number) => {
    const p = createSurfacePoint();
    surface.closestPoint(x, y, z, Number.POSITIVE_INFINITY, p);
    return Math.hypot(p.x - x, p.y - y, p.z - z);
  };
  const worstOffSurface = (points: Float64Array) => {
    let worst = 0;
    for (let i = 0; i < points.length; i += 3)
      worst = Math.max(worst, distanceToSurface(points[i], points[i + 1], points[i + 2]));
    return worst;
  };

  it('taps join into a surface curve; a tap on the first point closes it, in one undo step', () => {
    const { doc, history, tool, pointer, drafts } = setup();
    pointer.tap(-0.5, 0.3);
    pointer.tap(-0.2, 0.3);
    pointer.tap(-0.2, 0.6);
    expect(tool.draftKeyCount).toBe(3);
    expect(drafts.at(-1)!.length).toBeGreaterThan(3 * 3);
    expect(doc.curveCount).toBe(0);
    pointer.tap(-0.5, 0.3);
    expect(tool.isDrawingTapline).toBe(false);
    const [curve] = doc.getCurves();
    expect(curve.closed).toBe(true);
    expect(curve.smoothing).toBe('none');
    expect(curve.keys.length / KEY_STRIDE).toBe(3);
    expect(worstOffSurface(curve.points)).toBeLessThan(1e-4 * diagonal);
    expect(tool.selection).toEqual({ curveId: curve.id, key: null });
    expect(history.undoCount).toBe(1);
  });

  it('Enter-style finish makes an open curve; cancel leaves nothing', () => {
    const { doc, tool, pointer } = setup();
    pointer.tap(-0.5, 0.3);
    pointer.tap(0.2, 0.4);
    tool.cancelDraft();
    expect(doc.curveCount).toBe(0);
    pointer.tap(-0.5, 0.3);
    pointer.tap(0.2, 0.4);
    const id = tool.finishDraft(false)!;
    expect(doc.getCurve(id)!.closed).toBe(false);
    expect(doc.getCurve(id)!.keyIndex).toEqual(Int32Array.from([0, doc.getCurve(id)!.points.length / 3 - 1]));
  });

  it('a drag moves a key along the surface live, and is one undo step; a cancelled drag leaves no trace', () => {
    const { doc, history, tool, pointer } = setup();
    pointer.tap(-0.6, 0.3);
    pointer.tap(-0.3, 0.35);
    pointer.tap(0.0, 0.3);
    const id = tool.finishDraft()!;
    const before = doc.getCurve(id)!;
    const undoBefore = history.undoCount;
    let updates = 0;
    const off = doc.subscribe(() => updates++);
    pointer.drag([
      [-0.3, 0.35],
      [-0.3, 0.4],
      [-0.3, 0.45],
      [-0.3, 0.5],
    ]);
    off();
    const after = doc.getCurve(id)!;
    expect(updates).toBeGreaterThanOrEqual(3); // live: every move re-lays the curve
    expect(after.keys[1 * KEY_STRIDE + 1]).toBeGreaterThan(before.keys[1 * KEY_STRIDE + 1] + 0.1);
    expect(worstOffSurface(after.keys.filter((_, i) => i % KEY_STRIDE < 3))).toBeLessThan(1e-9);
    expect(worstOffSurface(after.points)).toBeLessThan(1e-4 * diagonal);
    expect(history.undoCount).toBe(undoBefore + 1);
    history.undo();
    expect(doc.getCurve(id)!.keys).toEqual(before.keys);
    history.redo();
    expect(doc.getCurve(id)!.keys).toEqual(after.keys);

    // A drag the system cancels (pointer lost) puts everything back and records nothing.
    tool.select({ curveId: id, key: null });
    pointer.drag(
      [
        [-0.3, 0.5],
        [-0.1, 0.6],
      ],
      true,
    );
    expect(doc.getCurve(id)!.keys).toEqual(after.keys);
    expect(history.undoCount).toBe(undoBefore + 1);
    expect(history.redoCount).toBe(0);
  });

  it("a dragged key re-lays the curve with the curve's own Catmull-Rom kind and points per span", () => {
    const { doc, tool, pointer } = setup();
    pointer.tap(-0.6, 0.3);
    pointer.tap(-0.3, 0.35);
    pointer.tap(0.0, 0.3);
    pointer.tap(0.3, 0.4);
    const id = tool.finishDraft()!;
    const spline = { catmullRomKind: 'chordal' as const, samplesPerSpan: 4 };
    doc.apply({ type: 'updateCurve', id, changes: { spline } });
    tool.select({ curveId: id, key: null });
    expect(tool.setSmoothing('catmull-rom')).toBe(true);
    pointer.drag([
      [-0.3, 0.35],
      [-0.3, 0.42],
      [-0.3, 0.5],
    ]);
    const after = doc.getCurve(id)!;
    expect(after.spline).toEqual(spline);
    const own = buildCurve(after.keys, false, 'catmull-rom', surface, diagonal, splineOptions(spline));
    const defaults = buildCurve(after.keys, false, 'catmull-rom', surface, diagonal);
    // Laid with its own spline: 5 steps per span, not the default 2 (a whole re-lay gives the same points).
    expect(after.keyIndex[1] - after.keyIndex[0]).toBeGreaterThanOrEqual(5);
    expect(after.points.length).toBe(own.points.length);
    expect(after.points.length).toBeGreaterThan(defaults.points.length);
    let worst = 0;
    for (let i = 0; i < own.points.length; i++) worst = Math.max(worst, Math.abs(after.points[i] - own.points[i]));
    expect(worst).toBeLessThan(1e-9 * diagonal);
  });

  it('a tap on the selected curve inserts a key there; delete removes the selected key, then the curve', () => {
    const { doc, tool, pointer } = setup();
    pointer.tap(-0.6, 0.3);
    pointer.tap(0.0, 0.3);
    const id = tool.finishDraft()!;
    tool.select({ curveId: id, key: null });
    const curve = doc.getCurve(id)!;
    const mid = Math.floor(curve.points.length / 6) * 3;
    // Aim at the middle of the line: the ray through its midpoint from the test camera.
    pointer.tap(-0.3, 0.3);
    const inserted = doc.getCurve(id)!;
    expect(inserted.keys.length / KEY_STRIDE).toBe(3);
    expect(tool.selection).toEqual({ curveId: id, key: 1 });
    expect(Math.abs(inserted.keys[KEY_STRIDE] - curve.points[mid])).toBeLessThan(0.1);
    expect(tool.deleteSelection()).toBe(true);
    expect(doc.getCurve(id)!.keys.length / KEY_STRIDE).toBe(2);
    expect(tool.deleteSelection()).toBe(true); // no key selected: the curve goes
    expect(doc.getCurve(id)).toBeUndefined();
  });

  it('edits of a curve that an undo removed are refused quietly', () => {
    const { doc, history, tool, pointer } = setup();
    pointer.tap(-0.6, 0.3);
    pointer.tap(0.0, 0.3);
    const id = tool.finishDraft()!;
    history.undo();
    expect(doc.getCurve(id)).toBeUndefined();
    const p = createSurfacePoint();
    expect(tool.moveKey(0, p)).toBe(false);
    expect(tool.setClosed(true)).toBe(false);
    expect(tool.deleteSelection()).toBe(false);
    expect(tool.selection).toBeNull();
    expect(doc.curveCount).toBe(0);
  });

  it('moveKey projects an off-surface target back onto the surface', () => {
    const { doc, tool, pointer } = setup();
    pointer.tap(-0.6, 0.3);
    pointer.tap(0.0, 0.3);
    const id = tool.finishDraft()!;
    const target = createSurfacePoint();
    Object.assign(target, { x: -0.3, y: 0.5, z: 0.6, nx: 0, ny: 0, nz: 1, mesh: 0, face: 0 }); // 36 cm in front
    expect(tool.moveKey(1, target)).toBe(true);
    const key = doc.getCurve(id)!.keys.subarray(KEY_STRIDE, KEY_STRIDE + 3);
    expect(distanceToSurface(key[0], key[1], key[2])).toBeLessThan(1e-9);
  });

  it('hovering a curve highlights what a tap would select', () => {
    const { tool, pointer, hovered, projector } = setup();
    pointer.tap(-0.6, 0.3);
    pointer.tap(0.0, 0.3);
    const id = tool.finishDraft()!;
    const hit = new SurfaceHit();
    const ray = pointer.sample.ray;
    ray.origin.set(0, 0.6, 3);
    ray.direction.set(-0.3, 0.3, 0.23).sub(ray.origin).normalize();
    expect(projector.pick(ray, hit)).toBe(true);
    tool.hover(hit);
    expect(hovered.at(-1)).toBe(id);
    ray.direction.set(-0.3, 0.7, 0.23).sub(ray.origin).normalize();
    projector.pick(ray, hit);
    tool.hover(hit);
    expect(hovered.at(-1)).toBeNull();
  });

  it('a curve the view hides (a study reference) is neither hovered, selected nor snapped to', () => {
    const hidden = new Set<string>();
    const { tool, pointer, hovered, projector, doc } = setup(hidden);
    pointer.tap(-0.6, 0.3);
    pointer.tap(0.0, 0.3);
    const id = tool.finishDraft()!;
    tool.select(null);
    hidden.add(id);
    const hit = new SurfaceHit();
    const ray = pointer.sample.ray;
    ray.origin.set(0, 0.6, 3);
    ray.direction.set(-0.3, 0.3, 0.23).sub(ray.origin).normalize();
    expect(projector.pick(ray, hit)).toBe(true);
    tool.hover(hit);
    expect(hovered.at(-1)).toBeNull();
    // A tap on it starts a Tapline instead of selecting it, and a tap on its key does not snap there.
    pointer.tap(-0.3, 0.3);
    expect(tool.selection).toBeNull();
    expect(tool.isDrawingTapline).toBe(true);
    pointer.tap(-0.597, 0.302);
    const next = tool.finishDraft()!;
    const key = Array.from(doc.getCurve(next)!.keys.subarray(KEY_STRIDE, 2 * KEY_STRIDE));
    expect(key).not.toEqual(Array.from(doc.getCurve(id)!.keys.subarray(0, KEY_STRIDE)));
    // Shown again: hovered (away from the new curve, which starts at x = −0.3).
    hidden.delete(id);
    tool.select(null);
    ray.direction.set(-0.1, 0.3, 0.23).sub(ray.origin).normalize();
    expect(projector.pick(ray, hit)).toBe(true);
    tool.hover(hit);
    expect(hovered.at(-1)).toBe(id);
  });

  it("Tapline taps and dragged keys snap exactly to other curves' key points nearby; off, they do not", () => {
    const { doc, tool, pointer } = setup();
    const keyOf = (id: CurveId, k: number) =>
      Array.from(doc.getCurve(id)!.keys.subarray(k * KEY_STRIDE, (k + 1) * KEY_STRIDE));
    pointer.tap(-0.6, 0.3);
    pointer.tap(-0.3, 0.35);
    const a = tool.finishDraft()!;
    tool.select(null);
    // A second line ending a few millimetres from A's second key (within the 2 cm tolerance) ends on it.
    pointer.tap(0.2, 0.6);
    pointer.tap(-0.297, 0.352);
    const b = tool.finishDraft()!;
    expect(keyOf(b, 1)).toEqual(keyOf(a, 1));
    tool.select(null);
    // Off: the tap stays where it was.
    tool.snapToKeys = false;
    pointer.tap(0.2, 0.2);
    pointer.tap(-0.297, 0.352);
    const c = tool.finishDraft()!;
    const [cx, cy, cz] = keyOf(c, 1);
    const [ax, ay, az] = keyOf(a, 1);
    const apart = Math.hypot(cx - ax, cy - ay, cz - az);
    expect(apart).toBeGreaterThan(1e-4);
    expect(apart).toBeLessThan(0.02);
    // On again: dragging C's end near A's first key drops it on that key; C's own keys never attract it.
    tool.snapToKeys = true;
    tool.select({ curveId: c, key: null });
    pointer.drag([
      [-0.297, 0.352],
      [-0.45, 0.32],
      [-0.597, 0.302],
    ]);
    expect(keyOf(c, 1)).toEqual(keyOf(a, 0));
    expect(keyOf(c, 0)).not.toEqual(keyOf(a, 0));
  });
});
