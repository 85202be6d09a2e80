import { formatScaleRatio } from '../core/xr/placement';
import type { DrawingState } from '../ui/DrawingController';
import { formatBrush } from '../ui/DrawingPanel';
import type { ItemState, PanelRow } from './panel/XrPanel';

/**
 * The XR panel's content: the essentials of the desktop panel, by item id (tests press them by these ids
 * through the QA handle's `xr.panel.items`). Pure: rows and item states from the drawing's state.
 */

/** Brush colours that read well on an additive display (no dark colours: black is transparent there). */
export const XR_SWATCHES = ['#f21f1a', '#ff9a1f', '#ffe629', '#39e75f', '#2ee6e6', '#4d8dff', '#ff4dd8', '#ffffff'];

/** Each − / + press multiplies or divides the brush size and the model scale by this. */
export const XR_STEP = 1.25;

export interface XrPanelExtras {
  rayFilter: boolean;
  /** The placement's "1 : N". */
  scale: number;
  /** Start over was pressed once: the next press within a few seconds confirms it. */
  startOverArmed: boolean;
}

export function xrPanelRows(state: DrawingState): PanelRow[] {
  const layerItems = state.panel.layers.flatMap((layer) => [
    { id: `layer-select-${layer.id}`, label: layer.name, kind: 'toggle' as const, width: 2 },
    { id: `layer-visible-${layer.id}`, label: layer.visible ? 'Shown' : 'Hidden', kind: 'toggle' as const, width: 1.2 },
  ]);
  // Two layers per row: the panel stays short enough for HoloLens 2's 29° vertical field of view.
  const layerRows: PanelRow[] = [];
  for (let i = 0; i < layerItems.length; i += 4)
    layerRows.push({ label: i === 0 ? 'Layers' : '', items: layerItems.slice(i, i + 4) });
  layerRows.push({
    label: layerRows.length ? '' : 'Layers',
    items: [{ id: 'layer-add', label: '+ Layer', width: 1.2 }],
  });
  return [
    {
      label: 'Tool',
      items: [
        { id: 'tool-freehand', label: 'Freehand', kind: 'toggle' },
        { id: 'tool-vector', label: 'Vector', kind: 'toggle' },
        { id: 'tool-eraser', label: 'Eraser', kind: 'toggle' },
        { id: 'projection-spraycan', label: 'Spraycan', kind: 'toggle' },
        { id: 'projection-mimicry', label: 'Mimicry', kind: 'toggle' },
      ],
    },
    {
      label: 'Brush',
      items: [
        ...XR_SWATCHES.map((color, i) => ({
          id: `color-${i}`,
          label: '',
          kind: 'swatch' as const,
          color,
          width: 0.55,
        })),
        { id: 'brush-smaller', label: '−', width: 0.6 },
        { id: 'brush-size', label: '', kind: 'label', width: 1.3 },
        { id: 'brush-larger', label: '+', width: 0.6 },
      ],
    },
    {
      label: 'Edit',
      items: [
        { id: 'undo', label: 'Undo' },
        { id: 'redo', label: 'Redo' },
        { id: 'clear-layer', label: 'Clear layer', width: 1.3 },
        { id: 'vectorize', label: 'Vectorize', width: 1.5 },
        { id: 'finish-curve', label: 'Finish' },
        { id: 'snap', label: 'Snap', kind: 'toggle' },
      ],
    },
    ...layerRows,
    {
      label: 'Model',
      items: [
        { id: 'scale-down', label: '−', width: 0.6 },
        { id: 'scale-value', label: '', kind: 'label', width: 1.2 },
        { id: 'scale-up', label: '+', width: 0.6 },
        { id: 'scale-reset', label: 'Reset' },
        { id: 'model-next', label: 'Next model', width: 1.3 },
        { id: 'ray-filter', label: 'Ray filter', kind: 'toggle', width: 1.2 },
        { id: 'close-panel', label: 'Close' },
        { id: 'exit-xr', label: 'Exit XR' },
      ],
    },
    {
      label: 'Drawing',
      items: [
        { id: 'save-drawing', label: 'Save', width: 1.2 },
        { id: 'export-all', label: 'Export all', width: 1.5 },
        { id: 'start-over', label: 'Start over', width: 1.8 },
      ],
    },
  ];
}

/** A signature of what changes the rows' structure (the layer list), so they are rebuilt only then. */
export function xrRowsSignature(state: DrawingState): string {
  return state.panel.layers
    .map((l) => `${l.id}:${l.name}:${l.visible}:${l.id === state.panel.activeLayerId}`)
    .join('|');
}

/** The state of every item that shows one. */
export function xrItemStates(state: DrawingState, extras: XrPanelExtras, xrProjection: string): [string, ItemState][] {
  const p = state.panel;
  const v = state.vector;
  const colorIndex = XR_SWATCHES.findIndex((c) => c.toLowerCase() === p.colorHex.toLowerCase());
  const items: [string, ItemState][] = [
    ['tool-freehand', { active: p.tool === 'freehand' }],
    ['tool-vector', { active: p.tool === 'vector' }],
    ['tool-eraser', { active: p.tool === 'eraser' }],
    ['brush-size', { label: `Ø ${formatBrush(2 * p.radius * extras.scale, 'm')}` }],
    ['brush-smaller', { disabled: p.radius <= p.radiusMin * 1.0001 }],
    ['brush-larger', { disabled: p.radius >= p.radiusMax * 0.9999 }],
    ['projection-spraycan', { active: xrProjection === 'spraycan' }],
    ['projection-mimicry', { active: xrProjection === 'mimicry' }],
    ['undo', { disabled: !p.canUndo }],
    ['redo', { disabled: !p.canRedo }],
    ['clear-layer', { disabled: !p.paintable }],
    [
      'vectorize',
      {
        disabled: v.vectorizable === 0 || v.vectorizing,
        label: v.vectorizing ? 'Vectorizing…' : `Vectorize (${v.vectorizable})`,
      },
    ],
    ['finish-curve', { disabled: v.draftKeys < 2 }],
    ['snap', { active: v.snapToKeys }],
    ['scale-value', { label: formatScaleRatio(extras.scale) }],
    ['ray-filter', { active: extras.rayFilter }],
    [
      'start-over',
      { active: extras.startOverArmed, label: extras.startOverArmed ? 'Press again to clear' : 'Start over' },
    ],
  ];
  XR_SWATCHES.forEach((_, i) => {
    items.push([`color-${i}`, { active: i === colorIndex }]);
  });
  for (const layer of p.layers) {
    items.push([`layer-select-${layer.id}`, { active: layer.id === p.activeLayerId }]);
    items.push([`layer-visible-${layer.id}`, { active: layer.visible }]);
  }
  return items;
}
