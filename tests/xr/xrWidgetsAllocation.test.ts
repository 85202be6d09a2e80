/**
 * The per-frame paths of the XR panel and handles allocate no objects. Measured with V8's sampling heap profiler
 * (through node:inspector, including objects that minor and major collections freed), which records the size of
 * each sampled allocation and the stack it came from. Counted: samples with one of our panel/handles functions on
 * the stack. One object per frame (a Vector3, an array, a closure, an iterator) gives thousands of samples over a run.
 *
 * Not counted: boxed numbers (HeapNumbers, told apart by their size, calibrated first). The JIT boxes a double when
 * it crosses a call it did not inline, e.g. a three.js `dot()` result; whether it inlines depends on its heuristics
 * from run to run (0–4 boxes per frame here), so no source change removes them for good. Also allowed: a few dozen
 * one-off samples of any size while the JIT re-optimizes. Heap-growth counters are not used: too noisy in a worker.
 */
import { Session } from 'node:inspector';
import { Box3, Group, Ray, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { createHandleHit, ModelHandles } from '../../src/xr/handles/ModelHandles';
import { createPanelHit, PokeGate, XrPanel } from '../../src/xr/panel/XrPanel';

interface ProfileNode {
  id: number;
  callFrame: { functionName: string; url: string };
  children: ProfileNode[];
}

interface Profile {
  head: ProfileNode;
  samples: { size: number; nodeId: number }[];
}

function post<T>(session: Session, method: string, params: object = {}): Promise<T> {
  return new Promise((resolve, reject) =>
    session.post(method, params, (error, result) => (error ? reject(error) : resolve(result as T))),
  );
}

async function sample(frame: (i: number) => void, frames: number): Promise<Profile> {
  for (let i = 0; i < frames; i++) frame(i); // warm-up: JIT and inline caches settle
  const session = new Session();
  session.connect();
  try {
    await post(session, 'HeapProfiler.enable');
    await post(session, 'HeapProfiler.startSampling', {
      samplingInterval: 64,
      includeObjectsCollectedByMajorGC: true,
      includeObjectsCollectedByMinorGC: true,
    });
    for (let i = 0; i < frames; i++) frame(i);
    return (await post<{ profile: Profile }>(session, 'HeapProfiler.stopSampling')).profile;
  } finally {
    session.disconnect();
  }
}

/** The sampled size of one boxed number on this V8 (it depends on pointer compression). */
async function boxedNumberSize(): Promise<number> {
  const holder: { x: unknown } = { x: 'tagged' };
  const profile = await sample((i) => {
    holder.x = i * 0.5;
  }, 5000);
  const counts = new Map<number, number>();
  for (const s of profile.samples) counts.set(s.size, (counts.get(s.size) ?? 0) + 1);
  return [...counts].sort((a, b) => b[1] - a[1])[0][0];
}

const OURS = /src\/xr\/(panel|handles)\//;

/** Samples of anything but boxed numbers allocated with our code on the stack. */
async function objectSamples(frame: (i: number) => void, frames: number): Promise<number> {
  const box = await boxedNumberSize();
  const profile = await sample(frame, frames);
  const ours = new Set<number>();
  const mark = (node: ProfileNode, inOurs: boolean) => {
    const here = inOurs || OURS.test(node.callFrame.url);
    if (here) ours.add(node.id);
    for (const child of node.children) mark(child, here);
  };
  mark(profile.head, false);
  let count = 0;
  for (const s of profile.samples) if (ours.has(s.nodeId) && s.size !== box) count++;
  return count;
}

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
    const samples = await objectSamples((i) => {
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
    }, FRAMES);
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
    const samples = await objectSamples((i) => {
      dir.copy(ray.direction).applyAxisAngle(target.up, Math.sin(i * 0.01) * 0.2);
      handles.updateRayDrag(1, ray.origin, dir);
      handles.setHover(2, handles.hitTest(ray, hit) ? hit.handle : null);
    }, FRAMES);
    handles.endDrag(1);
    expect(samples).toBeLessThan(FRAMES / 40);
  });
});
