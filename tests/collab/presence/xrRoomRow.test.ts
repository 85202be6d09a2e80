import { describe, expect, it } from 'vitest';
import type { ParticipantRow } from '../../../src/core/collab/presence';
import { DEFAULT_LAYOUT } from '../../../src/xr/panel/layout';
import { XrPanel } from '../../../src/xr/panel/XrPanel';
import {
  roomFollowTarget,
  XR_ROOM_SHOWN,
  xrRoomItemStates,
  xrRoomRow,
  xrRoomSignature,
} from '../../../src/xr/xrPanelLayout';

const row = (clientId: number, name: string, changes: Partial<ParticipantRow> = {}): ParticipantRow => ({
  clientId,
  name,
  colour: '#33ccff',
  role: 'edit',
  inXr: false,
  isLocal: false,
  following: false,
  ...changes,
});

const ROWS = [
  row(1, 'Me', { isLocal: true }),
  row(2, 'Ana', { inXr: true, following: true }),
  row(3, 'Bea', { colour: '#ff8800' }),
  row(4, 'Cy'),
  row(5, 'Dee'),
  row(6, 'Eve'),
];

describe('XR panel: the Room row', () => {
  it('names the first few others (never the local participant) with their colour, who is in XR and followed', () => {
    const panel = new XrPanel([xrRoomRow(ROWS)], { width: 0.52, labelWidth: DEFAULT_LAYOUT.labelWidth });
    for (const [id, state] of xrRoomItemStates(ROWS)) panel.setItemState(id, state);
    const items = panel.items();
    expect(items.map((i) => i.id)).toEqual([
      'room-share',
      'room-colour-2',
      'room-follow-2',
      'room-colour-3',
      'room-follow-3',
      'room-colour-4',
      'room-follow-4',
      'room-more',
    ]);
    const byId = new Map(items.map((i) => [i.id, i]));
    expect(byId.get('room-follow-2')).toMatchObject({ label: 'Ana · XR', active: true });
    expect(byId.get('room-follow-3')).toMatchObject({ label: 'Bea', active: false });
    expect(byId.get('room-more')!.label).toBe(`+${ROWS.length - 1 - XR_ROOM_SHOWN}`);
    const pressed: string[] = [];
    panel.onPress = (id) => pressed.push(id);
    // The colour is drawn, never pressed; Follow toggles and Share are.
    expect(panel.press('room-colour-3', 0)).toBe(false);
    expect(panel.press('room-more', 0)).toBe(false);
    expect(panel.press('room-follow-3', 1000)).toBe(true);
    expect(panel.press('room-share', 2000)).toBe(true);
    expect(pressed).toEqual(['room-follow-3', 'room-share']);
    expect(pressed.map(roomFollowTarget)).toEqual([3, null]);
  });

  it('shows Share alone with nobody else in the room, and no "more" while all fit', () => {
    expect(xrRoomRow([ROWS[0]]).items.map((i) => i.id)).toEqual(['room-share']);
    expect(xrRoomItemStates([ROWS[0]])).toEqual([]);
    const few = ROWS.slice(0, 1 + XR_ROOM_SHOWN);
    expect(xrRoomRow(few).items.some((i) => i.id === 'room-more')).toBe(false);
  });

  it('rebuilds the row only when who is shown changes, not for a new name or state', () => {
    const signature = xrRoomSignature(ROWS);
    const renamed = ROWS.map((r) => (r.clientId === 2 ? { ...r, name: 'Ana B.', inXr: false, following: false } : r));
    expect(xrRoomSignature(renamed)).toBe(signature);
    expect(xrRoomSignature(ROWS.filter((r) => r.clientId !== 3))).not.toBe(signature);
    expect(xrRoomSignature(ROWS.slice(0, 4))).not.toBe(xrRoomSignature(ROWS.slice(0, 5)));
  });

  it('reads a Follow target only from a Follow toggle with a client id', () => {
    expect(roomFollowTarget('room-follow-123456789')).toBe(123456789);
    for (const id of ['room-follow-', 'room-follow-x', 'room-follow--1', 'room-follow-1.5', 'room-share', 'undo'])
      expect(roomFollowTarget(id)).toBeNull();
  });
});
