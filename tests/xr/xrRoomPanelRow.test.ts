import { describe, expect, it } from 'vitest';
import type { ParticipantRow } from '../../src/core/collab/presence';
import { DEFAULT_LAYOUT } from '../../src/xr/panel/layout';
import { XrPanel } from '../../src/xr/panel/XrPanel';
import { xrRoomPanelItemStates, xrRoomPanelRow, xrRoomPanelSignature } from '../../src/xr/xrPanelLayout';

const row = (clientId: number, name: string, isLocal = false): ParticipantRow => ({
  clientId,
  name,
  colour: '#33ccff',
  role: 'edit',
  inXr: false,
  isLocal,
  following: false,
});

const IN_ROOM = [row(1, 'Me', true), row(2, 'Ana')];

/** The panel's items (id and label) after the row and its states were applied, as the XR controller does. */
function shown(rows: readonly ParticipantRow[], note: string) {
  const panel = new XrPanel([xrRoomPanelRow(rows, note)], { width: 0.52, labelWidth: DEFAULT_LAYOUT.labelWidth });
  for (const [id, state] of xrRoomPanelItemStates(rows, note)) panel.setItemState(id, state);
  return panel.items().map((i) => [i.id, i.label]);
}

describe('XR panel: the Room row, in and out of a room', () => {
  it('out of a room: Share, Join by code, and the note (the code once Share made the room)', () => {
    expect(shown([], '')).toEqual([
      ['room-share', 'Share'],
      ['room-join', 'Join by code'],
      ['room-note', ''],
    ]);
    expect(shown([], 'Creating the room…').at(-1)).toEqual(['room-note', 'Creating the room…']);
  });

  it('in a room: the others with Follow, and the code only when there is one', () => {
    expect(shown(IN_ROOM, '')).toEqual([
      ['room-share', 'Share'],
      ['room-colour-2', ''],
      ['room-follow-2', 'Ana'],
    ]);
    expect(shown(IN_ROOM, 'Code K7M-4QX').at(-1)).toEqual(['room-note', 'Code K7M-4QX']);
  });

  it('is rebuilt when the room starts or ends, who is shown changes, or a note appears; not for a new note', () => {
    const signatures = [
      xrRoomPanelSignature([], ''),
      xrRoomPanelSignature(IN_ROOM, ''),
      xrRoomPanelSignature(IN_ROOM, 'Code K7M-4QX'),
      xrRoomPanelSignature([...IN_ROOM, row(3, 'Bea')], 'Code K7M-4QX'),
    ];
    expect(new Set(signatures).size).toBe(signatures.length);
    expect(xrRoomPanelSignature([], 'Creating the room…')).toBe(xrRoomPanelSignature([], 'Code K7M-4QX'));
    expect(xrRoomPanelSignature(IN_ROOM, 'Code K7M-4QX')).toBe(xrRoomPanelSignature(IN_ROOM, 'Code: the host has it'));
  });
});
