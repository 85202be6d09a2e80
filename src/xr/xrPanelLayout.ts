import type { ParticipantRow } from '../core/collab/presence';
import { FOLLOW_MEASURES, type FollowMeasure } from '../core/follow/followSettings';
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

/**
 * The Follow corridor's − / + steps: half-width in % of the model diagonal D, null for the default ("auto").
 * A headset has no number field to type into: a few steps cover the useful range.
 */
export const XR_CORRIDOR_STEPS: readonly (number | null)[] = [null, 1, 2, 3, 5];

export interface XrPanelExtras {
  rayFilter: boolean;
  /** The placement's "1 : N". */
  scale: number;
  /** Start over was pressed once: the next press within a few seconds confirms it. */
  startOverArmed: boolean;
  /** "Select several": every tap on a curve toggles it in the selection (VectorTool.groupMode). */
  selectSeveral: boolean;
}

/**
 * The corridor one step narrower (−1) or wider (+1) than `percent` (null: auto), or undefined at either end.
 * A value set on the desktop between two steps goes to the step beside it.
 */
export function stepCorridor(percent: number | null, direction: -1 | 1): number | null | undefined {
  const steps = XR_CORRIDOR_STEPS.filter((s): s is number => s !== null);
  if (percent === null) return direction > 0 ? steps[0] : undefined;
  if (direction > 0) return steps.find((s) => s > percent);
  const below = steps.filter((s) => s < percent);
  return below.length ? below[below.length - 1] : null;
}

/** The cost after `current`, in the desktop list's order; a mix (set on the desktop) steps to the first measure. */
export function nextFollowMeasure(current: FollowMeasure | 'mix'): FollowMeasure {
  const i = FOLLOW_MEASURES.indexOf(current as FollowMeasure);
  return FOLLOW_MEASURES[(i + 1) % FOLLOW_MEASURES.length];
}

/** The read-out line: the group's joint orientation, else the selected curve's (or why it has none). */
export function selectionReadout(state: DrawingState): string {
  const { group, selected } = state.vector;
  if (group) return `${group.count} curves · ${group.orientation}`;
  if (selected) return selected.orientation;
  return 'No curve selected (Vector tool: tap one)';
}

export function xrPanelRows(state: DrawingState): PanelRow[] {
  const layerItems = state.panel.layers.flatMap((layer) => [
    { id: `layer-select-${layer.id}`, label: layer.name, kind: 'toggle' as const, width: 2 },
    { id: `layer-visible-${layer.id}`, label: layer.visible ? 'Shown' : 'Hidden', kind: 'toggle' as const, width: 1.2 },
  ]);
  // Two layers per row, "+ Layer" beside the last one where it has room: the panel stays short enough for
  // HoloLens 2's 29° vertical field of view (one row fewer for an odd number of layers, the default one included).
  const layerRows: PanelRow[] = [];
  for (let i = 0; i < layerItems.length; i += 4)
    layerRows.push({ label: i === 0 ? 'Layers' : '', items: layerItems.slice(i, i + 4) });
  const addLayer = { id: 'layer-add', label: '+ Layer', width: 1.2 };
  const last = layerRows[layerRows.length - 1];
  if (last && last.items.length < 4) last.items.push(addLayer);
  else layerRows.push({ label: layerRows.length ? '' : 'Layers', items: [addLayer] });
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
    {
      // Next to Vectorize, which it changes; cost and corridor step through their values (no lists in a headset).
      label: 'Follow',
      items: [
        { id: 'follow-toggle', label: 'Follow', kind: 'toggle', width: 1.1 },
        { id: 'follow-cost', label: '', width: 1.8 },
        { id: 'corridor-narrower', label: '−', width: 0.55 },
        { id: 'corridor-value', label: '', kind: 'label', width: 2.2 },
        { id: 'corridor-wider', label: '+', width: 0.55 },
        { id: 'select-several', label: 'Select several', kind: 'toggle', width: 1.7 },
      ],
    },
    // One full-width line: the warnings are long ("No plane: the trace is nearly straight: …").
    { label: 'Selection', items: [{ id: 'selection-orientation', label: '', kind: 'label' }] },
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
      // Then the paper's study (ui/StudyController.ts), on the same row (a row more would not fit HoloLens 2's
      // field of view): the task and the method step through their values; the status is the short one ("2: 14.3 s
      // repeat"); the questionnaire after Finish is asked on the page.
      label: 'Drawing',
      items: [
        { id: 'save-drawing', label: 'Save', width: 1.1 },
        { id: 'export-all', label: 'Export all', width: 1.4 },
        { id: 'start-over', label: 'Start over', width: 1.6 },
        { id: 'study-task', label: 'Training', width: 1.2 },
        { id: 'study-method', label: 'Freehand', width: 1.1 },
        { id: 'study-start', label: 'Start', kind: 'toggle', width: 0.9 },
        { id: 'study-status', label: '', kind: 'label', width: 1.6 },
        { id: 'study-finish', label: 'Finish', width: 0.9 },
      ],
    },
  ];
}

type XrStudyMethod = 'freehand' | 'freehand-vectorize' | 'freehand-follow' | 'tapline';
/** The study methods, short for the panel's button (the desktop list has the long names). */
export const XR_STUDY_METHOD_LABELS: Record<XrStudyMethod, string> = {
  freehand: 'Freehand',
  'freehand-vectorize': 'Vectorize',
  'freehand-follow': 'Follow',
  tapline: 'Tapline',
};

/** The study items' states (Drawing row) from the study's state (null: study mode not available). */
export function xrStudyItemStates(
  study: { task: 'training' | 'task1' | 'task2'; method: XrStudyMethod; running: boolean; status: string } | null,
): [string, ItemState][] {
  if (!study) return [['study-status', { label: '' }]];
  const task = study.task === 'training' ? 'Training' : study.task === 'task1' ? 'Task 1' : 'Task 2';
  return [
    ['study-task', { label: task, disabled: study.running }],
    ['study-method', { label: XR_STUDY_METHOD_LABELS[study.method], disabled: study.running }],
    ['study-start', { active: study.running, label: study.running ? 'Stop' : 'Start' }],
    ['study-status', { label: study.status }],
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
  const f = v.follow;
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
    ['follow-toggle', { active: f.enabled }],
    ['follow-cost', { label: `Cost: ${f.measure}` }],
    ['corridor-narrower', { disabled: stepCorridor(f.corridorPercent, -1) === undefined }],
    [
      'corridor-value',
      {
        label:
          f.corridorPercent === null ? `Corridor auto ${f.corridorDefault}` : `Corridor ${f.corridorPercent} % of D`,
      },
    ],
    ['corridor-wider', { disabled: stepCorridor(f.corridorPercent, 1) === undefined }],
    ['select-several', { active: extras.selectSeveral }],
    ['selection-orientation', { label: selectionReadout(state) }],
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

/** Other participants the Room row names: a headset panel has room for a few; the page lists everyone. */
export const XR_ROOM_SHOWN = 3;
const ROOM_FOLLOW = 'room-follow-';

/**
 * The Room row, in a shared room: Share, then the first few other participants — their colour (a swatch that is
 * never pressed) and a Follow toggle with their name —, and how many more there are. `rows` as participantRows
 * orders them (the local participant first). Add it to the panel's rows while in a room; rebuild the rows when
 * {@link xrRoomSignature} changes.
 */
export function xrRoomRow(rows: readonly ParticipantRow[]): PanelRow {
  const others = rows.filter((r) => !r.isLocal);
  const items: PanelRow['items'] = [{ id: 'room-share', label: 'Share', width: 1.1 }];
  for (const r of others.slice(0, XR_ROOM_SHOWN)) {
    items.push({ id: `room-colour-${r.clientId}`, label: '', kind: 'swatch', color: r.colour, width: 0.35 });
    items.push({ id: `${ROOM_FOLLOW}${r.clientId}`, label: '', kind: 'toggle', width: 1.9 });
  }
  if (others.length > XR_ROOM_SHOWN) items.push({ id: 'room-more', label: '', kind: 'label', width: 0.8 });
  return { label: 'Room', items };
}

/** The Room row's item states: names (drawn as text), who is in XR, who is followed, how many more. */
export function xrRoomItemStates(rows: readonly ParticipantRow[]): [string, ItemState][] {
  const others = rows.filter((r) => !r.isLocal);
  const items: [string, ItemState][] = others.slice(0, XR_ROOM_SHOWN).flatMap((r): [string, ItemState][] => [
    [`room-colour-${r.clientId}`, { disabled: true }],
    [`${ROOM_FOLLOW}${r.clientId}`, { active: r.following, label: r.inXr ? `${r.name} · XR` : r.name }],
  ]);
  if (others.length > XR_ROOM_SHOWN) items.push(['room-more', { label: `+${others.length - XR_ROOM_SHOWN}` }]);
  return items;
}

/** What changes the Room row's structure: who is shown (not their names or state, which are item states). */
export function xrRoomSignature(rows: readonly ParticipantRow[]): string {
  const others = rows.filter((r) => !r.isLocal);
  return `${others
    .slice(0, XR_ROOM_SHOWN)
    .map((r) => r.clientId)
    .join(',')}|${others.length > XR_ROOM_SHOWN}`;
}

/** The participant a Room row press follows (or stops following), or null when the item is no Follow toggle. */
export function roomFollowTarget(itemId: string): number | null {
  const digits = itemId.startsWith(ROOM_FOLLOW) ? itemId.slice(ROOM_FOLLOW.length) : '';
  const id = /^\d{1,16}$/.test(digits) ? Number(digits) : Number.NaN;
  return Number.isSafeInteger(id) ? id : null;
}

/**
 * The Room row as the panel shows it. In a room (`rows` from presence, never empty there): {@link xrRoomRow}, then
 * `note` (the room code, once this participant created the room) when there is one. Out of a room: Share (creates a
 * room as the page's Share does; its code shows in `note`, for the user to read aloud), and Join by code, which
 * leaves XR for the page's code field (the headset's system keyboard types there; an immersive session has none).
 */
export function xrRoomPanelRow(rows: readonly ParticipantRow[], note: string): PanelRow {
  const row =
    rows.length > 0
      ? xrRoomRow(rows)
      : {
          label: 'Room',
          items: [
            { id: 'room-share', label: 'Share', width: 1.1 },
            { id: 'room-join', label: 'Join by code', width: 1.6 },
          ],
        };
  if (note || rows.length === 0) row.items.push({ id: 'room-note', label: '', kind: 'label', width: 2.4 });
  return row;
}

/** What changes the Room row's structure: in a room or not, who is shown, whether a note shows. */
export function xrRoomPanelSignature(rows: readonly ParticipantRow[], note: string): string {
  return rows.length > 0 ? `in:${xrRoomSignature(rows)}:${note !== ''}` : 'out';
}

export function xrRoomPanelItemStates(rows: readonly ParticipantRow[], note: string): [string, ItemState][] {
  return [...xrRoomItemStates(rows), ['room-note', { label: note }]];
}
