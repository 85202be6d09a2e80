/**
 * What a client sends as its Hocuspocus token (the provider's `token` option) to join a room: the link's token
 * alone, or, for a room with a password, `{"token": …, "password": …}` as JSON. Pure (no Node API), so that the
 * app can import it too.
 */

export type RoomRole = 'edit' | 'view';

export interface RoomCredentials {
  /** The edit or view token of the room's link. */
  readonly token: string;
  /** The room's password, if it has one. */
  readonly password?: string;
}

/** The string to pass as the provider's `token`. */
export function encodeCredentials(credentials: RoomCredentials): string {
  if (credentials.password === undefined) return credentials.token;
  return JSON.stringify({ token: credentials.token, password: credentials.password });
}

/** The credentials a client sent, or undefined if they are not of either form. Never throws. */
export function decodeCredentials(sent: string): RoomCredentials | undefined {
  if (!sent.startsWith('{')) return sent.length > 0 ? { token: sent } : undefined;
  try {
    const parsed: unknown = JSON.parse(sent);
    if (typeof parsed !== 'object' || parsed === null) return undefined;
    const { token, password } = parsed as Record<string, unknown>;
    if (typeof token !== 'string' || (password !== undefined && typeof password !== 'string')) return undefined;
    return password === undefined ? { token } : { token, password };
  } catch {
    return undefined;
  }
}
