import { Group, Ray, Vector3 } from 'three';
import { describe, expect, it, vi } from 'vitest';
import type { PanelCanvas } from '../../src/xr/panel/draw';
import {
  createPanelHit,
  MENU_BUTTON_ID,
  type PanelRow,
  POKE_BEHIND_M,
  POKE_FRONT_M,
  POKE_REARM_M,
  PokeGate,
  XrPanel,
} from '../../src/xr/panel/XrPanel';

const SWATCHES = ['#f21f1a', '#ff9a1f', '#ffe629', '#39e75f', '#2ee6e6', '#4d8dff', '#ff4dd8', '#ffffff'];

function rows(layers = ['1']): PanelRow[] {
  return [
    {
      label: 'Tool',
      items: [
        { id: 'tool-freehand', label: 'Freehand', kind: 'toggle' },
        { id: 'tool-vector', label: 'Vector', kind: 'toggle' },
        { id: 'tool-eraser', label: 'Eraser', kind: 'toggle' },
      ],
    },
    { label: 'Colour', items: SWATCHES.map((color, i) => ({ id: `color-${i}`, label: '', kind: 'swatch', color })) },
    {
      label: 'Brush',
      items: [
        { id: 'brush-smaller', label: '−' },
        { id: 'brush-size', label: 'Ø 9 mm', kind: 'label', width: 2 },
        { id: 'brush-larger', label: '+' },
      ],
    },
    {
      label: 'Edit',
      items: [
        { id: 'undo', label: 'Undo' },
        { id: 'redo', label: 'Redo' },
        { id: 'clear-layer', label: 'Clear layer', width: 1.5 },
      ],
    },
    ...layers.map((id) => ({
      label: 'Layer',
      items: [
        { id: `layer-select-${id}`, label: `Layer ${id}`, kind: 'toggle' as const, width: 3 },
        { id: `layer-visible-${id}`, label: 'Shown', kind: 'toggle' as const, width: 1.4 },
      ],
    })),
    { items: [{ id: 'layer-add', label: '+ Layer' }] },
    { items: [{ id: 'close-panel', label: 'Close' }] },
  ];
}

/** A panel placed off-axis, turned, tilted and scaled, as the lead may place it. */
function placedPanel(): { panel: XrPanel; scene: Group } {
  const scene = new Group();
  const holder = new Group();
  holder.position.set(0.2, 0.1, 0);
  holder.scale.setScalar(1.25);
  scene.add(holder);
  const panel = new XrPanel(rows());
  panel.object.position.set(-0.3, 1.3, -0.5);
  panel.object.rotation.set(-0.35, 0.6, 0.1, 'YXZ');
  holder.add(panel.object);
  scene.updateMatrixWorld(true);
  return { panel, scene };
}

function faceNormal(panel: XrPanel): Vector3 {
  return new Vector3(0, 0, 1).transformDirection(panel.object.matrixWorld);
}

/** A ray from `eye` through a world point. */
function rayAt(eye: Vector3, target: readonly number[]): Ray {
  const t = new Vector3(target[0], target[1], target[2]);
  return new Ray(eye.clone(), t.sub(eye).normalize());
}

const EYE = new Vector3(0.1, 1.6, 0.2);

describe('XrPanel hit testing', () => {
  it('hits every item at its world centre on a moved, rotated, scaled panel', () => {
    const { panel } = placedPanel();
    const hit = createPanelHit();
    const items = panel.items();
    expect(items.length).toBe(3 + 8 + 3 + 3 + 2 + 2);
    for (const item of items) {
      const ray = rayAt(EYE, item.position);
      expect(panel.hitTest(ray, hit)).toBe(true);
      expect(hit.part).toBe('body');
      // A read-only label blocks the ray but is no button.
      expect(hit.itemId).toBe(item.id === 'brush-size' ? null : item.id);
      expect(hit.point.distanceTo(new Vector3(...item.position))).toBeLessThan(1e-9);
      expect(hit.distance).toBeCloseTo(EYE.distanceTo(new Vector3(...item.position)), 9);
    }
  });

  it('between two items: a hit (it must block strokes) without an item', () => {
    const { panel } = placedPanel();
    const byId = new Map(panel.items().map((i) => [i.id, i.position]));
    const a = new Vector3(...byId.get('color-2')!);
    const b = new Vector3(...byId.get('color-3')!);
    const gap = a.clone().add(b).multiplyScalar(0.5); // equal widths: the middle of the gap
    const hit = createPanelHit();
    expect(panel.hitTest(rayAt(EYE, gap.toArray()), hit)).toBe(true);
    expect(hit.itemId).toBeNull();
    // Between two rows as well.
    const below = new Vector3(...byId.get('tool-vector')!)
      .add(new Vector3(...byId.get('brush-size')!))
      .multiplyScalar(0.5);
    expect(panel.hitTest(rayAt(EYE, below.toArray()), hit)).toBe(true);
    expect(hit.itemId).toBeNull();
  });

  it('misses off the panel, from behind and for rays pointing away', () => {
    const { panel } = placedPanel();
    const hit = createPanelHit();
    const centre = new Vector3(...panel.items()[0].position);
    const n = faceNormal(panel);
    // Far beside the panel, in its plane.
    const side = centre.clone().add(new Vector3(1, 0, 0).transformDirection(panel.object.matrixWorld));
    expect(panel.hitTest(new Ray(side.clone().addScaledVector(n, 0.5), n.clone().negate()), hit)).toBe(false);
    // From behind the face.
    expect(panel.hitTest(new Ray(centre.clone().addScaledVector(n, -0.5), n.clone()), hit)).toBe(false);
    // Pointing away from it.
    expect(panel.hitTest(new Ray(centre.clone().addScaledVector(n, 0.5), n.clone()), hit)).toBe(false);
  });

  it('closed: the body neither shows nor hits; the menu button and the banner stay', () => {
    const { panel } = placedPanel();
    const hit = createPanelHit();
    panel.setOpen(false);
    expect(panel.isOpen).toBe(false);
    for (const item of panel.items()) {
      expect(item.visible).toBe(false);
      expect(panel.hitTest(rayAt(EYE, item.position), hit)).toBe(false);
    }
    expect(panel.hitTestMenuButton(rayAt(EYE, panel.menuButtonPosition()), hit)).toBe(true);
    expect(hit.itemId).toBe(MENU_BUTTON_ID);
    // The menu button's own test ignores the body.
    expect(panel.hitTestMenuButton(rayAt(EYE, panel.items()[0].position), hit)).toBe(false);
    // Pressing it summons the body again.
    const onPress = vi.fn();
    panel.onPress = onPress;
    expect(panel.press(MENU_BUTTON_ID)).toBe(true);
    expect(panel.isOpen).toBe(true);
    expect(onPress).toHaveBeenCalledWith(MENU_BUTTON_ID);
    expect(panel.hitTest(rayAt(EYE, panel.items()[0].position), hit)).toBe(true);
    expect(panel.items()[0].visible).toBe(true);
  });

  it('the banner blocks rays (no item) whether the body is open or not', () => {
    const { panel } = placedPanel();
    const hit = createPanelHit();
    // The banner spans the body's width just above its top edge: aim above the first row's middle item.
    const m = panel.object.matrixWorld;
    const bannerCentre = new Vector3(0, 0.021, 0).applyMatrix4(m);
    for (const open of [true, false]) {
      panel.setOpen(open);
      expect(panel.hitTest(rayAt(EYE, bannerCentre.toArray()), hit)).toBe(true);
      expect(hit.part).toBe('banner');
      expect(hit.itemId).toBeNull();
    }
  });

  it('a hidden panel object hits nothing', () => {
    const { panel } = placedPanel();
    panel.object.visible = false;
    const hit = createPanelHit();
    expect(panel.hitTest(rayAt(EYE, panel.items()[0].position), hit)).toBe(false);
    expect(panel.hitTestMenuButton(rayAt(EYE, panel.menuButtonPosition()), hit)).toBe(false);
  });

  it('setRows re-lays out the layer rows and keeps the state of persisting items', () => {
    const { panel } = placedPanel();
    panel.setItemState('tool-vector', { active: true });
    const height = panel.size().bodyHeight;
    panel.setRows(rows(['1', '2', '3']));
    expect(panel.size().bodyHeight).toBeGreaterThan(height);
    const items = panel.items();
    expect(items.find((i) => i.id === 'tool-vector')!.active).toBe(true);
    const hit = createPanelHit();
    for (const id of ['layer-select-3', 'layer-visible-2', 'close-panel']) {
      const item = items.find((i) => i.id === id)!;
      expect(panel.hitTest(rayAt(EYE, item.position), hit)).toBe(true);
      expect(hit.itemId).toBe(id);
    }
    expect(() =>
      panel.setRows([
        {
          items: [
            { id: 'a', label: 'A' },
            { id: 'a', label: 'A' },
          ],
        },
      ]),
    ).toThrow(/duplicate/);
  });
});

describe('XrPanel state and redraws', () => {
  it('redraws only when something changed, at most once per update', () => {
    const panel = new XrPanel(rows());
    panel.update(0);
    const base = panel.redrawCount;
    expect(base).toBe(1);
    panel.update(16);
    expect(panel.redrawCount).toBe(base);
    // No change: no redraw.
    panel.setItemState('tool-freehand', { active: false });
    panel.setItemState('undo', { disabled: false, label: 'Undo' });
    panel.setHover(1, null);
    panel.setBanner('', '#ffffff');
    panel.update(32);
    expect(panel.redrawCount).toBe(base);
    // Several changes in a frame: one redraw.
    panel.setItemState('tool-freehand', { active: true });
    panel.setItemState('undo', { disabled: true });
    panel.setItemState('brush-size', { label: 'Ø 12 mm' });
    panel.setHover(1, 'redo');
    panel.setHover(2, 'redo');
    expect(panel.redrawCount).toBe(base);
    panel.update(48);
    expect(panel.redrawCount).toBe(base + 1);
    // Every frame the same hover: nothing.
    for (let f = 0; f < 10; f++) {
      panel.setHover(1, 'redo');
      panel.setItemState('tool-freehand', { active: true });
      panel.update(64 + f * 16);
    }
    expect(panel.redrawCount).toBe(base + 1);
    // Unknown ids are ignored.
    panel.setItemState('nope', { active: true });
    panel.update(300);
    expect(panel.redrawCount).toBe(base + 1);
    const item = panel.items().find((i) => i.id === 'undo')!;
    expect(item.disabled).toBe(true);
    expect(panel.items().find((i) => i.id === 'brush-size')!.label).toBe('Ø 12 mm');
  });

  it('a dismissed body redraws only once it is summoned again', () => {
    const panel = new XrPanel(rows());
    panel.update(0);
    const base = panel.redrawCount;
    panel.setOpen(false);
    panel.setItemState('undo', { disabled: true });
    panel.setHover(1, 'redo');
    panel.update(16);
    expect(panel.redrawCount).toBe(base);
    panel.setOpen(true);
    panel.update(32);
    expect(panel.redrawCount).toBe(base + 1);
  });

  it('a press redraws at once (highlight in the same frame), calls onPress, and the flash ends later', () => {
    const panel = new XrPanel(rows(), { pressFlashMs: 100 });
    panel.update(0);
    const pressed: string[] = [];
    panel.onPress = (id) => pressed.push(id);
    const before = panel.redrawCount;
    expect(panel.press('undo', 1000)).toBe(true);
    expect(panel.redrawCount).toBe(before + 1);
    expect(pressed).toEqual(['undo']);
    panel.update(1050);
    expect(panel.redrawCount).toBe(before + 1);
    panel.update(1100);
    expect(panel.redrawCount).toBe(before + 2); // the flash ends
    panel.update(1116);
    expect(panel.redrawCount).toBe(before + 2);
  });

  it('ignores presses on disabled, read-only, unknown and hidden items', () => {
    const panel = new XrPanel(rows());
    const onPress = vi.fn();
    panel.onPress = onPress;
    panel.setItemState('redo', { disabled: true });
    expect(panel.press('redo')).toBe(false);
    expect(panel.press('brush-size')).toBe(false);
    expect(panel.press('nope')).toBe(false);
    panel.setOpen(false);
    expect(panel.press('undo')).toBe(false);
    expect(onPress).not.toHaveBeenCalled();
  });

  it('draws the pressed flash in yellow and the hover outline in cyan, with a canvas', () => {
    const styles: string[] = [];
    const ctx = new Proxy(
      {},
      {
        get: (_t, key) => (key === 'measureText' ? () => ({ width: 10 }) : () => {}),
        set: (_t, key, value) => {
          if (key === 'fillStyle' || key === 'strokeStyle') styles.push(String(value));
          return true;
        },
      },
    );
    const fake = (width: number, height: number) =>
      ({ width, height, getContext: () => ctx }) as unknown as PanelCanvas;
    const panel = new XrPanel(rows(), { createCanvas: fake });
    panel.update(0);
    styles.length = 0;
    panel.setHover(3, 'redo');
    panel.update(16);
    expect(styles).toContain('#00ffff');
    expect(styles).not.toContain('#ffe600');
    styles.length = 0;
    panel.press('undo', 20);
    expect(styles).toContain('#ffe600');
    panel.dispose();
  });
});

describe('XrPanel poke', () => {
  it('touches over an item within the poke depth, in front of and behind the face', () => {
    const { panel } = placedPanel();
    const n = faceNormal(panel);
    const undo = new Vector3(...panel.items().find((i) => i.id === 'undo')!.position);
    const hit = createPanelHit();
    const at = (d: number) => undo.clone().addScaledVector(n, d);
    expect(panel.pokeTest(at(0.004), hit)).toBe(true);
    expect(hit.itemId).toBe('undo');
    expect(hit.distance).toBeCloseTo(0.004, 9);
    expect(hit.point.distanceTo(undo)).toBeLessThan(1e-9);
    expect(panel.pokeTest(at(-0.01), hit)).toBe(true);
    expect(panel.pokeTest(at(POKE_FRONT_M + 0.002), hit)).toBe(false);
    expect(hit.itemId).toBe('undo'); // laterally over it, too far in front
    expect(panel.pokeTest(at(-POKE_BEHIND_M - 0.002), hit)).toBe(false);
    // Over the menu button.
    const menu = new Vector3(...panel.menuButtonPosition());
    expect(panel.pokeTest(menu.clone().addScaledVector(n, 0.002), hit)).toBe(true);
    expect(hit.itemId).toBe(MENU_BUTTON_ID);
    // Closed: no poke on the body.
    panel.setOpen(false);
    expect(panel.pokeTest(at(0.002), hit)).toBe(false);
  });

  it('PokeGate presses once per approach from the front', () => {
    const { panel } = placedPanel();
    const n = faceNormal(panel);
    const undo = new Vector3(...panel.items().find((i) => i.id === 'undo')!.position);
    const redo = new Vector3(...panel.items().find((i) => i.id === 'redo')!.position);
    const gate = new PokeGate();
    const hit = createPanelHit();
    const step = (p: Vector3, d: number) => gate.update(7, panel, p.clone().addScaledVector(n, d), hit);
    expect(step(undo, 0.05)).toBeNull();
    expect(step(undo, 0.012)).toBeNull();
    expect(step(undo, 0.005)).toBe('undo');
    // Jitter at the boundary and pushing through press nothing more.
    expect(step(undo, 0.009)).toBeNull();
    expect(step(undo, 0.006)).toBeNull();
    expect(step(undo, -0.02)).toBeNull();
    expect(step(undo, -0.05)).toBeNull();
    expect(step(undo, 0.0)).toBeNull();
    // Sliding along the face onto another button: nothing.
    expect(step(redo, 0.0)).toBeNull();
    // Back out past the re-arm distance, then in again: a second press.
    expect(step(redo, POKE_REARM_M + 0.005)).toBeNull();
    expect(step(redo, 0.003)).toBe('redo');
    // Another source has its own state; a source first seen on the face does not press.
    expect(gate.update(8, panel, undo.clone().addScaledVector(n, 0.002), hit)).toBeNull();
  });
});
