import { describe, expect, it } from 'vitest';
import {
  defaultServerUrl,
  formatRoomLink,
  normalizeRoomCode,
  parseRoomLink,
  parseRoomModel,
  parseServerUrl,
  type RoomLink,
  roomApiBase,
  sameRoomModel,
} from '../../../src/core/collab/roomLink';

const ROOM = 'AbCdEfGhIjKlMnOpQrSt_-';
const MAC = 'x'.repeat(43);
const EDIT: RoomLink = {
  roomId: ROOM,
  role: 'edit',
  token: `edit.${MAC}`,
  server: 'ws://127.0.0.1:1234',
  model: { kind: 'library', id: 'rock-slab' },
};
const isLibrary = (id: string) => id === 'rock-slab';
const searchOf = (link: string) => new URL(link).search;

describe('room links', () => {
  it('round-trip: the link made for a room parses back to it, for either role and a library or URL model', () => {
    const links: RoomLink[] = [
      EDIT,
      { ...EDIT, role: 'view', token: `view.${MAC}`, server: 'wss://collab.example.org/sync' },
      { ...EDIT, model: { kind: 'url', url: 'https://models.example.org/outcrop.glb?v=2' } },
      { roomId: ROOM, role: 'edit', token: `edit.${MAC}`, server: 'ws://[::1]:1234' },
    ];
    for (const link of links) {
      const text = formatRoomLink('https://app.example.org/d2v/?xr=emulate#x', link);
      expect(text.startsWith('https://app.example.org/d2v/?')).toBe(true);
      expect(text).not.toContain('xr=');
      expect(parseRoomLink(searchOf(text), isLibrary)).toEqual({ kind: 'link', link });
    }
  });

  it('the model travels as the app’s own ?model=, so the link alone opens it', () => {
    const params = new URL(formatRoomLink('http://127.0.0.1:5173/', EDIT)).searchParams;
    expect(params.get('model')).toBe('rock-slab');
    expect(params.get('collab')).toBe('ws://127.0.0.1:1234');
  });

  it('a page without a room is no link; ?collab= alone only proposes a server', () => {
    expect(parseRoomLink('')).toEqual({ kind: 'none' });
    expect(parseRoomLink('?model=rock-slab')).toEqual({ kind: 'none' });
    expect(parseRoomLink('?collab=wss://c.example.org')).toEqual({ kind: 'none', server: 'wss://c.example.org' });
  });

  const hostile: [string, Record<string, string>, RegExp][] = [
    ['a missing token', { token: '' }, /lacks token/],
    ['no server', { collab: '' }, /no address given/],
    ['an http server', { collab: 'http://127.0.0.1:1234' }, /must start with ws:\/\/ or wss:\/\//],
    ['a javascript: server', { collab: 'javascript:alert(1)' }, /ws:\/\/ or wss:\/\//],
    ['a server with credentials', { collab: 'ws://me:secret@host:1234' }, /user name or password/],
    ['a short room id', { room: 'abc' }, /room id/],
    ['a room id with a slash', { room: `${ROOM.slice(0, 21)}/` }, /room id/],
    ['an unknown role', { role: 'admin' }, /role must be edit or view/],
    ['a token of the other role', { role: 'view' }, /not the view link's/],
    ['a cut token', { token: `edit.${MAC.slice(1)}` }, /token is malformed/],
    ['a token with markup', { token: `edit.<img src=x>${MAC.slice(12)}` }, /token is malformed/],
    ['a model that is a data: URL', { model: 'data:text/html,<script>' }, /neither a library model nor/],
  ];
  for (const [what, changes, message] of hostile) {
    it(`refuses ${what}, with a message saying why`, () => {
      const params = new URL(formatRoomLink('http://127.0.0.1:5173/', EDIT)).searchParams;
      for (const [name, value] of Object.entries(changes)) params.set(name, value);
      const parsed = parseRoomLink(`?${params}`, isLibrary);
      expect(parsed.kind).toBe('invalid');
      if (parsed.kind === 'invalid') expect(parsed.error).toMatch(message);
    });
  }

  it('a link without a server names what is missing', () => {
    const params = new URL(formatRoomLink('http://127.0.0.1:5173/', EDIT)).searchParams;
    params.delete('collab');
    expect(parseRoomLink(`?${params}`, isLibrary)).toMatchObject({ kind: 'invalid', error: /names no collaboration/ });
  });
});

describe('servers and codes', () => {
  it('server addresses: ws:/wss: kept short, their room endpoints beside them', () => {
    expect(parseServerUrl(' ws://192.168.1.20:1234/ ')).toEqual({ ok: true, url: 'ws://192.168.1.20:1234' });
    expect(parseServerUrl('wss://c.example.org/rooms?x=1')).toEqual({ ok: true, url: 'wss://c.example.org/rooms?x=1' });
    expect(parseServerUrl('not a url')).toMatchObject({ ok: false });
    expect(roomApiBase('ws://127.0.0.1:1234')).toBe('http://127.0.0.1:1234');
    // Behind a proxy under a path, the endpoints are under it too.
    expect(roomApiBase('wss://c.example.org/sync')).toBe('https://c.example.org/sync');
    expect(roomApiBase('wss://c.example.org/collab/')).toBe('https://c.example.org/collab');
  });

  it('the default server is the page’s host on port 1234, wss: under https:', () => {
    expect(defaultServerUrl('http://127.0.0.1:5173/?model=x')).toBe('ws://127.0.0.1:1234');
    expect(defaultServerUrl('https://10.0.0.5:5173/')).toBe('wss://10.0.0.5:1234');
  });

  it('room codes: spaces, dashes and case do not matter; ambiguous characters never match', () => {
    expect(normalizeRoomCode(' k7m-4qx ')).toBe('K7M4QX');
    expect(normalizeRoomCode('K7M4Q')).toBeUndefined();
    expect(normalizeRoomCode('K7M4Q0')).toBeUndefined();
    expect(normalizeRoomCode('K7M4QI')).toBeUndefined();
  });
});

describe("the room's model", () => {
  const sha256 = 'a'.repeat(64);

  it('accepts the three kinds, and compares them by what identifies them', () => {
    expect(parseRoomModel({ kind: 'library', id: 'rock-slab' })).toEqual({ kind: 'library', id: 'rock-slab' });
    expect(parseRoomModel({ kind: 'url', url: 'https://m.example.org/a.glb' })).toEqual({
      kind: 'url',
      url: 'https://m.example.org/a.glb',
    });
    const file = parseRoomModel({ kind: 'file', name: 'outcrop.glb', sha256, bytes: 1200 });
    expect(file).toEqual({ kind: 'file', name: 'outcrop.glb', sha256, bytes: 1200 });
    expect(sameRoomModel(file!, { kind: 'file', name: 'renamed.glb', sha256, bytes: 1200 })).toBe(true);
    expect(sameRoomModel(file!, { kind: 'library', id: 'rock-slab' })).toBe(false);
  });

  it('refuses what a hostile participant may write there', () => {
    const refused: unknown[] = [
      null,
      'rock-slab',
      [],
      { kind: 'library', id: '../../etc/passwd' },
      { kind: 'library', id: 'x'.repeat(101) },
      { kind: 'url', url: 'javascript:alert(1)' },
      { kind: 'url', url: 'file:///etc/passwd' },
      { kind: 'file', name: '', sha256, bytes: 1 },
      { kind: 'file', name: 'a.glb', sha256: 'A'.repeat(64), bytes: 1 },
      { kind: 'file', name: 'a.glb', sha256, bytes: -1 },
      { kind: 'file', name: 'a.glb', sha256, bytes: 1.5 },
      JSON.parse('{"__proto__": {"kind": "library", "id": "rock-slab"}}'),
      { kind: 'script' },
    ];
    for (const value of refused) expect(parseRoomModel(value), JSON.stringify(value)).toBeUndefined();
  });
});
