import { Vector3 } from 'three';
import { beforeAll, describe, expect, it } from 'vitest';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { createIdFactory } from '../../src/core/document/ids';
import { S, SAMPLE_STRIDE } from '../../src/core/document/samples';
import { PointerSample } from '../../src/input/pointer';
import { type LoadedModel, loadModel } from '../../src/scene/loading/loadModel';
import { SurfaceProjector } from '../../src/scene/projection/SurfaceProjector';
import { type BrushSettings, FreehandTool, projectionFor } from '../../src/tools/FreehandTool';
import { nodeServices } from '../helpers/nodeServices';

/** Drives the tool like the mouse adapter does: rays from a camera in front of the rock. */
class TestPointer {
  readonly sample = new PointerSample();
  private time = 0;
  constructor(private readonly tool: FreehandTool) {}

  private aim(x: number, y: number): void {
    this.sample.ray.origin.set(0, 0.6, 3);
    this.sample.ray.direction.set(x, y, 0.23).sub(this.sample.ray.origin).normalize();
    this.time += 16.7;
    this.sample.timeMs = this.time;
  }
  down(x: number, y: number) {
    this.aim(x, y);
    this.sample.phase = 'down';
    this.sample.pressed = true;
    this.tool.handle(this.sample);
    return this;
  }
  move(x: number, y: number) {
    this.aim(x, y);
    this.sample.phase = 'move';
    this.tool.handle(this.sample);
    return this;
  }
  up() {
    this.sample.phase = 'up';
    this.sample.pressed = false;
    this.tool.handle(this.sample);
    return this;
  }
  cancel() {
    this.sample.phase = 'cancel';
    this.sample.pressed = false;
    this.tool.handle(this.sample);
    return this;
  }
}

describe('FreehandTool', () => {
  let model: LoadedModel;
  beforeAll(async () => {
    model = await loadModel(
      { kind: 'generated', id: 'rock-slab', options: { cellSizeM: 0.03, textureSize: 0 } },
      nodeServices(),
    );
  });

  function setup(brush: Partial<BrushSettings> = {}) {
    const doc = new DrawingDocument({ ids: createIdFactory('t') });
    const settings: BrushSettings = { color: [1, 0, 0], radius: 0.01, projection: 'spraycan', ...brush };
    const tool = new FreehandTool(
      doc,
      new SurfaceProjector(model.meshes, model.root),
      null,
      null,
      () => settings,
      () => {},
    );
    return { doc, tool, pointer: new TestPointer(tool) };
  }

  it('records one complete stroke per press, with the brush style and every sample field', () => {
    const { doc, pointer } = setup();
    pointer.down(-0.5, 0.5);
    for (let i = 1; i <= 20; i++) pointer.move(-0.5 + i * 0.02, 0.5 + i * 0.005);
    pointer.up();
    const strokes = doc.getStrokes();
    expect(strokes).toHaveLength(1);
    const s = strokes[0];
    expect(s.color).toEqual([1, 0, 0]);
    expect(s.radius).toBe(0.01);
    expect(s.projection).toBe('spraycan');
    expect(s.device).toBe('mouse');
    expect(s.layerId).toBe(doc.activeLayerId);
    const n = s.samples.length / SAMPLE_STRIDE;
    expect(n).toBeGreaterThanOrEqual(21);
    for (let i = 0; i < n; i++) {
      const o = i * SAMPLE_STRIDE;
      for (let f = 0; f < SAMPLE_STRIDE; f++) expect(Number.isFinite(s.samples[o + f])).toBe(true);
      // On the front face, where the rays point.
      expect(s.samples[o + S.pz]).toBeGreaterThan(0.18);
      expect(Math.hypot(s.samples[o + S.nx], s.samples[o + S.ny], s.samples[o + S.nz])).toBeCloseTo(1, 6);
    }
  });

  it('projects screen pointers by the brush projection and XR input by mimicry unless set otherwise', () => {
    const { doc, pointer } = setup({ projection: 'spraycan' });
    const draw = (device: PointerSample['device']) => {
      pointer.sample.device = device;
      pointer.down(-0.5, 0.5).move(-0.45, 0.5).move(-0.4, 0.5).up();
      return doc.getStrokes().at(-1)!;
    };
    expect(draw('mouse').projection).toBe('spraycan');
    expect(draw('pen').projection).toBe('spraycan');
    const xr = draw('xr-controller');
    expect([xr.projection, xr.device]).toEqual(['mimicry', 'xr-controller']);
    expect(draw('xr-hand').projection).toBe('mimicry');
    expect(projectionFor({ color: [0, 0, 0], radius: 1, projection: 'mimicry' }, 'touch')).toBe('mimicry');
    expect(
      projectionFor({ color: [0, 0, 0], radius: 1, projection: 'mimicry', xrProjection: 'spraycan' }, 'xr-hand'),
    ).toBe('spraycan');
  });

  it('fills gaps of fast moves along the surface: no two samples farther apart than half the radius', () => {
    const { doc, pointer } = setup({ radius: 0.008 });
    pointer.down(-0.8, 0.3).move(0, 0.9).move(0.8, 0.3).up();
    const s = doc.getStrokes()[0].samples;
    let filled = 0;
    for (let o = SAMPLE_STRIDE; o < s.length; o += SAMPLE_STRIDE) {
      const d = Math.hypot(
        s[o] - s[o - SAMPLE_STRIDE],
        s[o + 1] - s[o + 1 - SAMPLE_STRIDE],
        s[o + 2] - s[o + 2 - SAMPLE_STRIDE],
      );
      expect(d).toBeLessThanOrEqual(0.004 * 1.001);
      filled += s[o + S.filled];
    }
    expect(filled).toBeGreaterThan(100);
  });

  it('fills gaps at half the radius in model units whatever the display scale', () => {
    for (const scale of [0.5, 2]) {
      model.root.scale.setScalar(scale);
      model.root.updateMatrixWorld(true);
      try {
        const { doc, pointer } = setup({ radius: 0.008 });
        pointer
          .down(-0.8 * scale, 0.3 * scale)
          .move(0, 0.9 * scale)
          .move(0.8 * scale, 0.3 * scale)
          .up();
        const s = doc.getStrokes()[0].samples;
        let worst = 0;
        for (let o = SAMPLE_STRIDE; o < s.length; o += SAMPLE_STRIDE)
          worst = Math.max(
            worst,
            Math.hypot(
              s[o] - s[o - SAMPLE_STRIDE],
              s[o + 1] - s[o + 1 - SAMPLE_STRIDE],
              s[o + 2] - s[o + 2 - SAMPLE_STRIDE],
            ),
          );
        expect(worst, `scale ${scale}`).toBeLessThanOrEqual(0.004 * 1.001);
        expect(worst, `scale ${scale}`).toBeGreaterThan(0.003);
      } finally {
        model.root.scale.setScalar(1);
        model.root.updateMatrixWorld(true);
      }
    }
  });

  it('ends the stroke when the ray leaves the model, and starts a new one when it comes back', () => {
    const { doc, pointer } = setup();
    pointer.down(-0.5, 0.5).move(-0.4, 0.5).move(-3, 0.5).move(-3.2, 0.5).move(0.2, 0.5).move(0.3, 0.5).up();
    const strokes = doc.getStrokes();
    expect(strokes).toHaveLength(2);
    for (const st of strokes) for (const v of st.samples) expect(Number.isNaN(v)).toBe(false);
  });

  it('a cancelled stroke leaves no trace; a press off the model draws nothing', () => {
    const { doc, pointer } = setup();
    pointer.down(-0.5, 0.5).move(-0.4, 0.5).cancel();
    pointer.down(-5, 5).move(-4, 5).up();
    expect(doc.getStrokes()).toHaveLength(0);
  });

  it('never writes NaN: a NaN ray mid-stroke pauses it', () => {
    const { doc, tool, pointer } = setup({ projection: 'mimicry' });
    pointer.down(-0.5, 0.5).move(-0.45, 0.5);
    pointer.sample.ray.direction.set(Number.NaN, 0, -1);
    pointer.sample.phase = 'move';
    tool.handle(pointer.sample);
    pointer.move(-0.4, 0.5).up();
    for (const st of doc.getStrokes()) for (const v of st.samples) expect(Number.isNaN(v)).toBe(false);
    expect(doc.getStrokes().length).toBeGreaterThanOrEqual(1);
  });

  it('mimicry follows the surface from the first hit (strokes stay on the front face)', () => {
    const { doc, pointer } = setup({ projection: 'mimicry' });
    pointer.down(-0.3, 0.4);
    for (let i = 1; i <= 30; i++) pointer.move(-0.3 + i * 0.02, 0.4);
    pointer.up();
    const s = doc.getStrokes()[0];
    expect(s.projection).toBe('mimicry');
    const end = s.samples.length - SAMPLE_STRIDE;
    expect(s.samples[end + S.px]).toBeGreaterThan(0.2);
    expect(s.samples[end + S.pz]).toBeGreaterThan(0.18);
    expect(new Vector3(s.samples[end + S.nx], s.samples[end + S.ny], s.samples[end + S.nz]).z).toBeGreaterThan(0.5);
  });
});
