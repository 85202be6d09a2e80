/**
 * The collaboration server's room endpoints (see src/server/collabServer.ts), from the browser: create a room,
 * resolve a short code. Answers are checked field by field; a failure is an Error whose message the UI shows.
 */
import { type RoomRole, roomApiBase } from '../core/collab/roomLink';

export interface CreatedRoom {
  readonly roomId: string;
  readonly editToken: string;
  readonly viewToken: string;
  readonly hasPassword: boolean;
  readonly code: string;
  readonly codeRole: RoomRole;
  /** Milliseconds since the epoch. */
  readonly codeExpiresAt: number;
}

export interface ResolvedCode {
  readonly roomId: string;
  readonly role: RoomRole;
  readonly token: string;
  readonly hasPassword: boolean;
  readonly expiresAt: number;
}

/** A room on `server` (ws: or wss:), with a password if given; its code joins with `codeRole`. */
export async function createRoom(
  server: string,
  options: { password?: string; codeRole?: RoomRole } = {},
): Promise<CreatedRoom> {
  const body = await request(server, '/rooms', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(options),
  });
  return {
    roomId: field(body, 'roomId', 'string'),
    editToken: field(body, 'editToken', 'string'),
    viewToken: field(body, 'viewToken', 'string'),
    hasPassword: field(body, 'hasPassword', 'boolean'),
    code: field(body, 'code', 'string'),
    codeRole: field(body, 'codeRole', 'string') as RoomRole,
    codeExpiresAt: field(body, 'codeExpiresAt', 'number'),
  };
}

/** The room a short code stands for; rejects with "unknown or expired" when the server does not know it. */
export async function resolveRoomCode(server: string, code: string): Promise<ResolvedCode> {
  const body = await request(server, `/rooms/code/${encodeURIComponent(code)}`, { method: 'GET' });
  const role = field(body, 'role', 'string');
  if (role !== 'edit' && role !== 'view') throw new Error('the server answered with an unknown role');
  return {
    roomId: field(body, 'roomId', 'string'),
    role,
    token: field(body, 'token', 'string'),
    hasPassword: field(body, 'hasPassword', 'boolean'),
    expiresAt: field(body, 'expiresAt', 'number'),
  };
}

async function request(server: string, path: string, init: RequestInit): Promise<Record<string, unknown>> {
  const base = roomApiBase(server);
  let response: Response;
  try {
    // No cookies, no referrer: the server needs neither, and a room's answers carry tokens.
    response = await fetch(`${base}${path}`, { ...init, credentials: 'omit', referrerPolicy: 'no-referrer' });
  } catch {
    throw new Error(`the collaboration server at ${server} does not answer (is it running? see npm run collab)`);
  }
  let body: unknown;
  try {
    body = await response.json();
  } catch {
    throw new Error(`the server at ${server} answered ${response.status} without JSON: is it a Draw2Vector server?`);
  }
  if (typeof body !== 'object' || body === null || Array.isArray(body))
    throw new Error(`the server at ${server} answered ${response.status} with an unexpected body`);
  const record = body as Record<string, unknown>;
  if (!response.ok) {
    const error = typeof record.error === 'string' ? record.error.slice(0, 200) : `status ${response.status}`;
    throw new Error(error);
  }
  return record;
}

function field<T extends 'string' | 'number' | 'boolean'>(
  body: Record<string, unknown>,
  name: string,
  type: T,
): T extends 'string' ? string : T extends 'number' ? number : boolean {
  const value = body[name];
  if (typeof value !== type) throw new Error(`the server's answer lacks ${name}`);
  return value as T extends 'string' ? string : T extends 'number' ? number : boolean;
}
