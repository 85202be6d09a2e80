import { describe, expect, it } from 'vitest';
import { FOLLOW_MEASURES, type FollowMeasure } from '../../src/core/follow/followSettings';
import type { DrawingState } from '../../src/ui/DrawingController';
import type { FollowPanelState, SelectedCurveState } from '../../src/ui/VectorPanel';
import { DEFAULT_LAYOUT, layoutPanel } from '../../src/xr/panel/layout';
import { XrPanel } from '../../src/xr/panel/XrPanel';
import {
  nextFollowMeasure,
  selectionReadout,
  stepCorridor,
  type XrPanelExtras,
  xrItemStates,
  xrPanelRows,
} from '../../src/xr/xrPanelLayout';

/** The session controller's panel options. */
const XR_LAYOUT = { ...DEFAULT_LAYOUT, width: 0.52, labelWidth: 0.06 };
const EXTRAS: XrPanelExtras = { rayFilter: true, scale: 1, startOverArmed: false, selectSeveral: false };

function drawingState(
  layers = ['1'],
  follow: Partial<FollowPanelState> = {},
  selection: Partial<Pick<DrawingState['vector'], 'selected' | 'group'>> = {},
): DrawingState {
  return {
    banner: 'Freehand',
    panel: {
      tool: 'freehand',
      colorHex: '#f21f1a',
      radius: 0.005,
      radiusMin: 0.001,
      radiusMax: 0.05,
      units: 'm',
      projection: 'spraycan',
      layers: layers.map((id) => ({ id, name: `Layer ${id}`, visible: true, strokeCount: 0 })),
      activeLayerId: layers[0],
      paintable: true,
      canUndo: false,
      canRedo: false,
    },
    vector: {
      vectorizable: 1,
      vectorizing: false,
      bitmapPolicy: 'keep',
      vectorizedStrokes: 0,
      draftKeys: 0,
      selected: null,
      group: null,
      follow: {
        enabled: false,
        measure: 'darkness',
        mix: 'darkness',
        corridorPercent: null,
        corridorDefault: '2.0 % = 4.8 cm',
        status: '',
        ...follow,
      },
      curveCount: 0,
      modelScale: 1,
      snapToKeys: true,
      showDiscs: false,
      ...selection,
    },
  };
}

function selected(orientation: string, orientationUndefined = false): SelectedCurveState {
  return {
    id: 'curve-1',
    colorHex: '#ffffff',
    width: 2,
    closed: false,
    smoothing: 'follow',
    keyCount: 5,
    selectedKey: null,
    length: '65.00 cm',
    area: null,
    orientation,
    orientationUndefined,
  };
}

const itemStates = (state: DrawingState, extras = EXTRAS) => new Map(xrItemStates(state, extras, 'mimicry'));

describe('XR panel: Follow and the selection read-out', () => {
  it('steps the corridor through auto, 1, 2, 3 and 5 % of D, and from a desktop value to the step beside it', () => {
    const up: (number | null)[] = [null];
    for (let next = stepCorridor(null, 1); next !== undefined; next = stepCorridor(next, 1)) up.push(next);
    expect(up).toEqual([null, 1, 2, 3, 5]);
    const down: (number | null)[] = [5];
    for (let next = stepCorridor(5, -1); next !== undefined; next = stepCorridor(next, -1)) down.push(next);
    expect(down).toEqual([5, 3, 2, 1, null]);
    expect(stepCorridor(2.5, -1)).toBe(2);
    expect(stepCorridor(2.5, 1)).toBe(3);
    expect(stepCorridor(0.4, -1)).toBeNull();
    expect(stepCorridor(12, -1)).toBe(5);
    expect(stepCorridor(12, 1)).toBeUndefined();
  });

  it('cycles the cost through every measure, and from a mix to the first', () => {
    const seen: FollowMeasure[] = [];
    let m: FollowMeasure = 'darkness';
    for (let i = 0; i < FOLLOW_MEASURES.length; i++) {
      seen.push(m);
      m = nextFollowMeasure(m);
    }
    expect(seen).toEqual([...FOLLOW_MEASURES]);
    expect(m).toBe('darkness');
    expect(nextFollowMeasure('mix')).toBe(FOLLOW_MEASURES[0]);
  });

  it('shows the Follow settings and Select several on their items', () => {
    const auto = itemStates(drawingState());
    expect(auto.get('follow-toggle')).toEqual({ active: false });
    expect(auto.get('follow-cost')).toEqual({ label: 'Cost: darkness' });
    expect(auto.get('corridor-value')).toEqual({ label: 'Corridor auto 2.0 % = 4.8 cm' });
    expect(auto.get('corridor-narrower')).toEqual({ disabled: true });
    expect(auto.get('corridor-wider')).toEqual({ disabled: false });
    expect(auto.get('select-several')).toEqual({ active: false });

    const widest = itemStates(drawingState(['1'], { enabled: true, measure: 'valley', corridorPercent: 5 }), {
      ...EXTRAS,
      selectSeveral: true,
    });
    expect(widest.get('follow-toggle')).toEqual({ active: true });
    expect(widest.get('follow-cost')).toEqual({ label: 'Cost: valley' });
    expect(widest.get('corridor-value')).toEqual({ label: 'Corridor 5 % of D' });
    expect(widest.get('corridor-narrower')).toEqual({ disabled: false });
    expect(widest.get('corridor-wider')).toEqual({ disabled: true });
    expect(widest.get('select-several')).toEqual({ active: true });
  });

  it("reads out the group's orientation, else the selected curve's or its warning, else that none is selected", () => {
    expect(selectionReadout(drawingState())).toBe('No curve selected (Vector tool: tap one)');
    const one = drawingState(['1'], {}, { selected: selected('Orientation dip 60° → 098° · planarity 0.93') });
    expect(selectionReadout(one)).toBe('Orientation dip 60° → 098° · planarity 0.93');
    const warning = 'No plane: the trace is nearly straight: it does not pick out one plane (strength 0.80 < 1.5)';
    expect(selectionReadout(drawingState(['1'], {}, { selected: selected(warning, true) }))).toBe(warning);
    const group = drawingState(
      ['1'],
      {},
      {
        selected: selected(warning, true),
        group: { count: 3, orientation: 'Orientation dip 58° → 101° · planarity 0.88', orientationUndefined: false },
      },
    );
    expect(selectionReadout(group)).toBe('3 curves · Orientation dip 58° → 101° · planarity 0.88');
    expect(itemStates(group).get('selection-orientation')).toEqual({
      label: '3 curves · Orientation dip 58° → 101° · planarity 0.88',
    });
  });

  it('keeps the panel short: + Layer beside an odd last layer, eight rows with the default layer', () => {
    const one = layoutPanel(xrPanelRows(drawingState(['1'])), XR_LAYOUT);
    expect(one.rows).toHaveLength(8);
    const layerRow = one.rows.find((r) => r.label === 'Layers')!;
    expect(one.slots.slice(layerRow.first, layerRow.first + layerRow.count).map((s) => s.id)).toEqual([
      'layer-select-1',
      'layer-visible-1',
      'layer-add',
    ]);
    // Two layers fill their row: + Layer gets its own.
    const two = layoutPanel(xrPanelRows(drawingState(['1', '2'])), XR_LAYOUT);
    expect(two.rows).toHaveLength(9);
    expect(two.slots.find((s) => s.id === 'layer-add')!.row).toBe(two.rows.length - 3);
    // The default panel, banner included, subtends under 25° at 0.7 m (HoloLens 2 sees 29° vertically).
    const extent = one.banner.y1 - one.body.y0;
    expect((2 * Math.atan(extent / 2 / 0.7) * 180) / Math.PI).toBeLessThan(25);
  });

  it('lays the Follow row out beside Vectorize; the read-out is drawn, never pressed', () => {
    const state = drawingState(['1'], {}, { selected: selected('Orientation dip 60° → 098° · planarity 0.93') });
    const panel = new XrPanel(xrPanelRows(state), { width: XR_LAYOUT.width, labelWidth: XR_LAYOUT.labelWidth });
    for (const [id, s] of xrItemStates(state, EXTRAS, 'mimicry')) panel.setItemState(id, s);
    const items = panel.items();
    const ids = items.map((i) => i.id);
    const vectorize = items.find((i) => i.id === 'vectorize')!;
    const follow = items.find((i) => i.id === 'follow-toggle')!;
    // The row right below the Edit row (y down the panel).
    expect(follow.position[1]).toBeLessThan(vectorize.position[1]);
    expect(ids.indexOf('follow-toggle')).toBeGreaterThan(ids.indexOf('snap'));
    expect(ids.slice(ids.indexOf('follow-toggle'), ids.indexOf('selection-orientation') + 1)).toEqual([
      'follow-toggle',
      'follow-cost',
      'corridor-narrower',
      'corridor-value',
      'corridor-wider',
      'select-several',
      'selection-orientation',
    ]);
    expect(items.find((i) => i.id === 'selection-orientation')!.label).toBe(
      'Orientation dip 60° → 098° · planarity 0.93',
    );
    const pressed: string[] = [];
    panel.onPress = (id) => pressed.push(id);
    expect(panel.press('selection-orientation', 0)).toBe(false);
    expect(panel.press('corridor-value', 0)).toBe(false);
    expect(panel.press('corridor-narrower', 0)).toBe(false); // disabled at auto
    expect(panel.press('follow-cost', 0)).toBe(true);
    expect(pressed).toEqual(['follow-cost']);
    panel.dispose();
  });
});
