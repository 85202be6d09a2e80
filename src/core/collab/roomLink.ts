/**
 * Room links, room codes and the room's model (live collaboration, issue 16). Pure: no DOM, no fetch.
 *
 * A link is the app's address with the room in its query:
 *   ?model=<library id or URL>&room=<id>&role=edit|view&token=<token>&collab=<ws: or wss: server URL>
 * `model` is the app's own `?model=` (the link alone opens the room's model); `collab` alone (no room) only sets
 * the server that Share proposes. Everything in a link is untrusted: parsing is strict and says what is wrong, and
 * the only address a link can make the app contact is its ws:/wss: server (and the HTTP endpoints beside it).
 */

export type RoomRole = 'edit' | 'view';

/** The model a room draws on, as the host records it in the room (the `room` map of its Y.Doc). */
export type RoomModel =
  | { readonly kind: 'library'; readonly id: string }
  | { readonly kind: 'url'; readonly url: string }
  | { readonly kind: 'file'; readonly name: string; readonly sha256: string; readonly bytes: number };

export interface RoomLink {
  readonly roomId: string;
  readonly role: RoomRole;
  readonly token: string;
  /** The sync server, a ws: or wss: URL. */
  readonly server: string;
  /** Opens with the link (a file cannot travel in a link). */
  readonly model?: Extract<RoomModel, { kind: 'library' | 'url' }>;
}

export type ParsedLink =
  /** No room in the query; `server` when `?collab=` names one. */
  | { readonly kind: 'none'; readonly server?: string }
  | { readonly kind: 'link'; readonly link: RoomLink }
  | { readonly kind: 'invalid'; readonly error: string };

/** The collaboration server's default port (`npm run collab`). */
export const DEFAULT_COLLAB_PORT = 1234;
/** The name of the map in the room's Y.Doc that holds the room's own facts (its model). */
export const ROOM_MAP = 'room';
/** Characters and length of a room code, as the server issues them (no 0/O, 1/I/L). */
export const ROOM_CODE_ALPHABET = '23456789ABCDEFGHJKMNPQRSTUVWXYZ';
export const ROOM_CODE_LENGTH = 6;

/** A room id: 16 random bytes (128 bits) in base64url. */
const ROOM_ID = /^[A-Za-z0-9_-]{22}$/;
/** `<role>.<HMAC-SHA256 in base64url>` */
const TOKEN = /^(edit|view)\.[A-Za-z0-9_-]{43}$/;
const SHA256_HEX = /^[0-9a-f]{64}$/;
const LIBRARY_ID = /^[A-Za-z0-9._-]{1,100}$/;
const MAX_URL_LENGTH = 2048;
const MAX_FILE_NAME_LENGTH = 255;
const ROOM_PARAMS = ['room', 'role', 'token'] as const;

/** The link of `link`'s role: `appUrl` (the page's address) without its query, with the room's. */
export function formatRoomLink(appUrl: string, link: RoomLink): string {
  const url = new URL(appUrl);
  url.search = '';
  url.hash = '';
  if (link.model) url.searchParams.set('model', link.model.kind === 'library' ? link.model.id : link.model.url);
  url.searchParams.set('room', link.roomId);
  url.searchParams.set('role', link.role);
  url.searchParams.set('token', link.token);
  url.searchParams.set('collab', link.server);
  return url.toString();
}

/**
 * The room a page's query names, strictly: with any of room, role or token present, all three must be valid and
 * agree, and `collab` must be a ws:/wss: URL. `isLibraryId` tells a library entry's `model` from a URL.
 */
export function parseRoomLink(search: string, isLibraryId: (id: string) => boolean = () => false): ParsedLink {
  const params = new URLSearchParams(search);
  const collab = params.get('collab');
  const server = collab === null ? undefined : parseServerUrl(collab);
  if (server && !server.ok) return { kind: 'invalid', error: `The link's collaboration server: ${server.error}` };
  if (!ROOM_PARAMS.some((name) => params.has(name)))
    return server ? { kind: 'none', server: server.url } : { kind: 'none' };
  const missing = ROOM_PARAMS.filter((name) => !params.get(name));
  if (missing.length > 0) return invalid(`it lacks ${missing.join(', ')} (copy the whole link)`);
  if (!server) return invalid('it names no collaboration server (collab=ws://… or wss://…)');
  const roomId = params.get('room')!;
  if (!ROOM_ID.test(roomId)) return invalid('its room id is not one the server issues (22 letters, digits, - or _)');
  const role = params.get('role')!;
  if (role !== 'edit' && role !== 'view') return invalid(`its role must be edit or view (got ${quote(role)})`);
  const token = params.get('token')!;
  if (!TOKEN.test(token)) return invalid('its token is malformed (a cut or altered link?)');
  if (!token.startsWith(`${role}.`)) return invalid(`its token is not the ${role} link's`);
  const modelParam = params.get('model');
  let model: RoomLink['model'];
  if (modelParam) {
    if (isLibraryId(modelParam)) model = { kind: 'library', id: modelParam };
    else {
      const url = parseModelUrl(modelParam);
      if (!url) return invalid('its model is neither a library model nor an http(s) address');
      model = { kind: 'url', url };
    }
  }
  return { kind: 'link', link: { roomId, role, token, server: server.url, ...(model && { model }) } };
}

function invalid(why: string): ParsedLink {
  return { kind: 'invalid', error: `This room link cannot be used: ${why}.` };
}

/** A collaboration server's address as typed or linked: ws: or wss:, a host, no credentials. */
export function parseServerUrl(text: string): { ok: true; url: string } | { ok: false; error: string } {
  const trimmed = text.trim();
  if (trimmed.length === 0) return { ok: false, error: 'no address given' };
  if (trimmed.length > MAX_URL_LENGTH) return { ok: false, error: `longer than ${MAX_URL_LENGTH} characters` };
  let url: URL;
  try {
    url = new URL(trimmed);
  } catch {
    return { ok: false, error: `${quote(trimmed)} is not an address (ws://host:port or wss://host)` };
  }
  if (url.protocol !== 'ws:' && url.protocol !== 'wss:')
    return { ok: false, error: `it must start with ws:// or wss:// (got ${quote(url.protocol)})` };
  if (url.username || url.password) return { ok: false, error: 'it must not carry a user name or password' };
  if (!url.hostname) return { ok: false, error: 'it names no host' };
  url.hash = '';
  // The URL class writes "ws://host:1234/" for "ws://host:1234": keep the address as short as it was meant.
  const formatted = url.pathname === '/' && !url.search ? `${url.protocol}//${url.host}` : url.toString();
  return { ok: true, url: formatted };
}

/** The server Share proposes without `?collab=`: this page's host on the default port, wss: under https:. */
export function defaultServerUrl(pageUrl: string): string {
  const page = new URL(pageUrl);
  return `${page.protocol === 'https:' ? 'wss' : 'ws'}://${page.hostname}:${DEFAULT_COLLAB_PORT}`;
}

/**
 * The HTTP base of the room endpoints beside a ws:/wss: server: the same host, port and path (a server behind a
 * proxy under /collab has its endpoints under /collab too), without a trailing slash.
 */
export function roomApiBase(server: string): string {
  const url = new URL(server);
  const path = url.pathname.replace(/\/+$/, '');
  return `${url.protocol === 'wss:' ? 'https:' : 'http:'}//${url.host}${path}`;
}

/** A typed room code as the server keeps it (spaces, dashes and case ignored), or undefined if it cannot be one. */
export function normalizeRoomCode(typed: string): string | undefined {
  const code = typed.replace(/[\s-]/g, '').toUpperCase();
  if (code.length !== ROOM_CODE_LENGTH) return undefined;
  for (const char of code) if (!ROOM_CODE_ALPHABET.includes(char)) return undefined;
  return code;
}

/** The room model a room's map holds, checked (it comes from the room: any participant may have written it). */
export function parseRoomModel(value: unknown): RoomModel | undefined {
  if (typeof value !== 'object' || value === null || Array.isArray(value)) return undefined;
  const own = (field: string): unknown =>
    Object.hasOwn(value, field) ? (value as Record<string, unknown>)[field] : undefined;
  const kind = own('kind');
  if (kind === 'library') {
    const id = own('id');
    return typeof id === 'string' && LIBRARY_ID.test(id) ? { kind, id } : undefined;
  }
  if (kind === 'url') {
    const url = typeof own('url') === 'string' ? parseModelUrl(own('url') as string) : undefined;
    return url ? { kind, url } : undefined;
  }
  if (kind === 'file') {
    const name = own('name');
    const sha256 = own('sha256');
    const bytes = own('bytes');
    if (typeof name !== 'string' || name.length === 0 || name.length > MAX_FILE_NAME_LENGTH) return undefined;
    if (typeof sha256 !== 'string' || !SHA256_HEX.test(sha256)) return undefined;
    if (typeof bytes !== 'number' || !Number.isSafeInteger(bytes) || bytes < 0) return undefined;
    return { kind, name, sha256, bytes };
  }
  return undefined;
}

/** Whether two room models name the same model. */
export function sameRoomModel(a: RoomModel, b: RoomModel): boolean {
  if (a.kind === 'library' && b.kind === 'library') return a.id === b.id;
  if (a.kind === 'url' && b.kind === 'url') return a.url === b.url;
  if (a.kind === 'file' && b.kind === 'file') return a.sha256 === b.sha256;
  return false;
}

/** An absolute http(s) model address, as the app opens with `?model=`. */
function parseModelUrl(text: string): string | undefined {
  if (text.length > MAX_URL_LENGTH) return undefined;
  try {
    const url = new URL(text);
    return url.protocol === 'https:' || url.protocol === 'http:' ? url.toString() : undefined;
  } catch {
    return undefined;
  }
}

function quote(text: string): string {
  return JSON.stringify(text.length > 40 ? `${text.slice(0, 40)}…` : text);
}
