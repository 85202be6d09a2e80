import { BoxGeometry, Group, type Material, Mesh, MeshBasicMaterial, type Sprite, Vector3 } from 'three';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { LoadedModel } from '../../../src/scene/loading/loadModel';
import { ReferenceView } from '../../../src/scene/study/ReferenceView';

// The dot labels draw on a canvas; Node has none. A canvas without a 2D context leaves them blank (the view
// allows for that), which is all these tests need: they count materials, not pixels.
const hadDocument = 'document' in globalThis;
beforeAll(() => {
  if (!hadDocument)
    (globalThis as { document?: unknown }).document = {
      createElement: () => ({ width: 0, height: 0, getContext: () => null }),
    };
});
afterAll(() => {
  if (!hadDocument) delete (globalThis as { document?: unknown }).document;
});

function model(): LoadedModel {
  const root = new Group();
  const mesh = new Mesh(new BoxGeometry(2, 1, 0.5), new MeshBasicMaterial());
  root.add(mesh);
  return { root, meshes: [mesh], bounds: { min: [-1, -0.5, -0.25], max: [1, 0.5, 0.25] } } as unknown as LoadedModel;
}

const dots = (dx: number) => Float64Array.from({ length: 30 }, (_, i) => (i % 3 === 0 ? dx + i / 30 : 0));

function dotMaterials(view: ReferenceView): Set<Material> {
  const out = new Set<Material>();
  view.group.traverse((o) => {
    if (o.userData.studyDot) out.add((o as Sprite | Mesh).material as Material);
  });
  return out;
}

describe('ReferenceView', () => {
  it('builds the dots’ materials once: new dot sets (δ, the task) reuse them, dispose frees them', () => {
    const view = new ReferenceView(model(), new Vector3(1, 0, 0));
    view.setDots(dots(0), 0.01);
    const first = dotMaterials(view);
    expect(first.size).toBe(11); // the dots' one, and one label per number
    for (let k = 1; k <= 5; k++) view.setDots(dots(k * 0.01), 0.01 * k);
    expect(dotMaterials(view)).toEqual(first);
    view.setDots(null, 0.01);
    expect(dotMaterials(view).size).toBe(0);
    view.setDots(dots(0), 0.02);
    expect(dotMaterials(view)).toEqual(first);
    const disposed = new Set<Material>();
    for (const m of first) m.addEventListener('dispose', () => disposed.add(m));
    view.dispose();
    expect(disposed).toEqual(first);
  });
});
