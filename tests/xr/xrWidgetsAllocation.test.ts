/**
 * The per-frame paths of the XR panel and handles allocate no objects (see tests/helpers/allocationSampler.ts for
 * how it is measured and what is not counted).
 */
import { Box3, Group, Ray, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { createHandleHit, ModelHandles } from '../../src/xr/handles/ModelHandles';
import { createPanelHit, PokeGate, XrPanel } from '../../src/xr/panel/XrPanel';
import { objectSamples } from '../helpers/allocationSampler';

const OURS = /src\/xr\/(panel|handles)\//;
const FRAMES = 20_000;
// A 48-byte object a frame gives ~0.75 × FRAMES samples (mean interval 64 bytes); JIT one-offs (code, feedback)
// gave up to ~50 samples here, however many frames run.

describe('XR widgets allocate nothing per frame', () => {
  it('panel: ray hit tests, menu button, hover, poke gate, update', async () => {
    const panel = new XrPanel([
      {
        label: 'Tool',
        items: [
          { id: 'a', label: 'A' },
          { id: 'b', label: 'B' },
        ],
      },
      { items: [{ id: 'c', label: 'C' }] },
    ]);
    panel.object.position.set(0, 1.4, -0.6);
    panel.object.rotation.y = 0.3;
    panel.update(0);
    const ray = new Ray(new Vector3(0, 1.6, 0), new Vector3());
    const target = new Vector3();
    const tip = new Vector3();
    const hit = createPanelHit();
    const gate = new PokeGate();
    const centres = [panel.items()[0].position, panel.items()[1].position];
    const samples = await objectSamples(
      (i) => {
        const p = centres[(i >> 6) & 1];
        target.set(p[0], p[1], p[2]);
        ray.direction.copy(target).sub(ray.origin).normalize();
        for (let source = 0; source < 2; source++) {
          panel.hitTestMenuButton(ray, hit);
          panel.setHover(source, panel.hitTest(ray, hit) ? hit.itemId : null);
        }
        tip.copy(target).addScaledVector(ray.direction, (i % 40) * 0.002 - 0.04);
        gate.update(3, panel, tip, hit);
        // The hover moves every 64 frames: redraws (which draw nothing in Node) happen then only.
        panel.update(i * 16);
      },
      FRAMES,
      OURS,
    );
    expect(samples).toBeLessThan(FRAMES / 40);
  });

  it('handles: hit tests, hover and ray drags', async () => {
    const target = new Group();
    target.position.set(0, 1.2, -1.2);
    const box = new Box3(new Vector3(-0.5, -0.5, -0.5), new Vector3(0.5, 0.5, 0.5));
    const handles = new ModelHandles(target, (out) => out.copy(box));
    const ray = new Ray(new Vector3(0, 1.6, 0), new Vector3());
    const hit = createHandleHit();
    const bar = handles.handles()[0].position;
    ray.direction.set(bar[0], bar[1] - 1.6, bar[2]).normalize();
    expect(handles.hitTest(ray, hit)).toBe(true);
    handles.beginRayDrag(1, 'grab', ray.origin, ray.direction, hit.point);
    const dir = new Vector3();
    const samples = await objectSamples(
      (i) => {
        dir.copy(ray.direction).applyAxisAngle(target.up, Math.sin(i * 0.01) * 0.2);
        handles.updateRayDrag(1, ray.origin, dir);
        handles.setHover(2, handles.hitTest(ray, hit) ? hit.handle : null);
      },
      FRAMES,
      OURS,
    );
    handles.endDrag(1);
    expect(samples).toBeLessThan(FRAMES / 40);
  });
});
