/**
 * The rooms of the collaboration server on disk: ids, signed tokens, passwords, short codes and each room's Yjs state.
 *
 * Layout of the data directory:
 *   secret               the HMAC key of the tokens (when the server is not given one), created once, mode 0600
 *   rooms/<id>.json      the room's metadata: creation time, the password's salted scrypt hash
 *   rooms/<id>.ydoc      the room's Yjs state, one binary update (`Y.encodeStateAsUpdate`)
 *   rooms/<id>.<instance>.ydoc  the same, written by one of several instances sharing the room through Redis
 *   codes/<CODE>.json    a short room code: the room, the role it grants, when it expires
 *
 * Why one file per room and not a database: the only query is "the whole state of room X", read when the room
 * loads and replaced whole when Hocuspocus stores it, which a file does with no native module (sqlite3's prebuilt
 * binaries are downloaded from GitHub, better-sqlite3 12 needs Node 22). Every write goes to a temporary file that
 * is fsynced and then renamed over the old one, so a crash leaves the old state or the new one, never half of one.
 *
 * Several instances (scale-out through Redis) share one data directory, and each writes only its own state file of a
 * room, which is a complete CRDT state of what that instance holds: its own clients' changes and those Redis relayed.
 * Loading merges every file of the room. No two processes ever write one file, so no lock is needed and no store of
 * one instance can overwrite another's changes, whichever stores last. A file that no instance has written for
{@link STALE_STATE_MS} (its instance is gone: renamed, scaled in) is removed once a store of another instance holds
all of it, so the directory does not keep every instance that ever ran.
 */
import { createHmac, randomBytes, randomInt, scrypt, timingSafeEqual } from 'node:crypto';
import { mkdir, open, readdir, readFile, rename, rm, stat } from 'node:fs/promises';
import { dirname, join } from 'node:path';
import * as Y from 'yjs';
import type { RoomCredentials, RoomRole } from './credentials';

/** Characters of a room code: no 0/O, 1/I/L, so that a code read aloud or typed on a headset's keyboard is not ambiguous. */
export const ROOM_CODE_ALPHABET = '23456789ABCDEFGHJKMNPQRSTUVWXYZ';
export const ROOM_CODE_LENGTH = 6;
export const DEFAULT_CODE_TTL_MS = 60 * 60 * 1000;
/** A password longer than this is refused when a room is created (scrypt's cost grows with it). */
export const MAX_PASSWORD_LENGTH = 256;

/** 16 random bytes (128 bits) as base64url. */
const ROOM_ID = /^[A-Za-z0-9_-]{22}$/;
/** The name of an instance in its state files' names: no dot, no path. */
const INSTANCE_NAME = /^[A-Za-z0-9_-]{1,64}$/;
const TOKEN_CONTEXT = 'draw2vector room token v1';
/**
 * A state file not written for this long belongs to an instance that is gone: a live instance rewrites its file at
 * every store of the room (a few seconds after each change). Such a file is removed once a store holds all of it.
 */
export const STALE_STATE_MS = 24 * 60 * 60 * 1000;
// scrypt's recommended interactive cost: ~16 MiB and some tens of ms per check, which also slows guessing.
const SCRYPT = { N: 16384, r: 8, p: 1, keyLength: 32 } as const;

export interface RoomStoreOptions {
  readonly dataDir: string;
  /** The HMAC key of the tokens; read from (or created in) `<dataDir>/secret` when not given. */
  readonly secret?: string | Uint8Array;
  /** Milliseconds since the epoch; injectable so that code expiry can be tested without waiting. */
  readonly now?: () => number;
  /** How often a room's stores look for stale state files of other instances. @default one hour */
  readonly staleCheckIntervalMs?: number;
}

export interface CreateRoomOptions {
  readonly password?: string;
  /** The role the room's short code grants. @default 'view' */
  readonly codeRole?: RoomRole;
  /** @default {@link DEFAULT_CODE_TTL_MS} */
  readonly codeTtlMs?: number;
}

export interface CreatedRoom {
  readonly roomId: string;
  readonly editToken: string;
  readonly viewToken: string;
  readonly hasPassword: boolean;
  readonly code: RoomCode;
}

export interface RoomCode {
  readonly code: string;
  readonly role: RoomRole;
  /** Milliseconds since the epoch. */
  readonly expiresAt: number;
}

export interface ResolvedCode extends RoomCode {
  readonly roomId: string;
  /** The token of `role` for the room. */
  readonly token: string;
  readonly hasPassword: boolean;
}

export type Authorization =
  | { readonly ok: true; readonly role: RoomRole }
  | { readonly ok: false; readonly reason: string };

interface PasswordHash {
  readonly algorithm: 'scrypt';
  readonly N: number;
  readonly r: number;
  readonly p: number;
  readonly salt: string;
  readonly hash: string;
}

interface RoomMeta {
  readonly format: 1;
  readonly roomId: string;
  readonly createdAt: number;
  readonly password?: PasswordHash;
}

interface StoredCode {
  readonly roomId: string;
  readonly role: RoomRole;
  readonly expiresAt: number;
}

export class RoomStore {
  private readonly roomsDir: string;
  private readonly codesDir: string;
  private readonly now: () => number;
  /** Per room, when its stale state files were last looked for. */
  private readonly staleChecked = new Map<string, number>();

  private constructor(
    private readonly secret: Buffer,
    dataDir: string,
    now: () => number,
    private readonly staleCheckIntervalMs: number,
  ) {
    this.roomsDir = join(dataDir, 'rooms');
    this.codesDir = join(dataDir, 'codes');
    this.now = now;
  }

  /** Opens (creating if needed) the store in `options.dataDir`, and clears what a crash or time left behind. */
  static async open(options: RoomStoreOptions): Promise<RoomStore> {
    const { dataDir } = options;
    await mkdir(join(dataDir, 'rooms'), { recursive: true });
    await mkdir(join(dataDir, 'codes'), { recursive: true });
    const secret =
      options.secret === undefined
        ? await readOrCreateSecret(join(dataDir, 'secret'))
        : Buffer.from(typeof options.secret === 'string' ? Buffer.from(options.secret, 'utf8') : options.secret);
    if (secret.length < 16) throw new Error('the server secret must be at least 16 bytes long');
    const store = new RoomStore(
      secret,
      dataDir,
      options.now ?? Date.now,
      options.staleCheckIntervalMs ?? 60 * 60 * 1000,
    );
    await store.sweep();
    return store;
  }

  static isRoomId(value: string): boolean {
    return ROOM_ID.test(value);
  }

  async createRoom(options: CreateRoomOptions = {}): Promise<CreatedRoom> {
    const roomId = randomBytes(16).toString('base64url');
    const meta: RoomMeta = {
      format: 1,
      roomId,
      createdAt: this.now(),
      ...(options.password !== undefined ? { password: await hashPassword(options.password) } : {}),
    };
    await writeFileAtomic(this.metaPath(roomId), JSON.stringify(meta));
    const code = await this.issueCode(roomId, options.codeRole ?? 'view', options.codeTtlMs ?? DEFAULT_CODE_TTL_MS);
    return {
      roomId,
      editToken: this.tokenFor(roomId, 'edit'),
      viewToken: this.tokenFor(roomId, 'view'),
      hasPassword: meta.password !== undefined,
      code,
    };
  }

  /** A new short code for an existing room, granting `role`, valid for `ttlMs`. */
  async issueCode(roomId: string, role: RoomRole, ttlMs: number = DEFAULT_CODE_TTL_MS): Promise<RoomCode> {
    const stored: StoredCode = { roomId, role, expiresAt: this.now() + ttlMs };
    // 31^6 ≈ 8.9·10^8 codes: a collision with a live one is rare; the exclusive create makes it harmless.
    for (let attempt = 0; attempt < 20; attempt++) {
      const code = randomCode();
      try {
        const handle = await open(join(this.codesDir, `${code}.json`), 'wx', 0o600);
        try {
          await handle.writeFile(JSON.stringify(stored));
          await handle.sync();
        } finally {
          await handle.close();
        }
        return { code, role, expiresAt: stored.expiresAt };
      } catch (error) {
        if ((error as NodeJS.ErrnoException).code !== 'EEXIST') throw error;
      }
    }
    throw new Error('could not find a free room code');
  }

  /** The room and link a code stands for, or undefined if it is unknown or expired. Spaces, dashes and case are ignored. */
  async resolveCode(typed: string): Promise<ResolvedCode | undefined> {
    const code = normalizeCode(typed);
    if (code === undefined) return undefined;
    const path = join(this.codesDir, `${code}.json`);
    const stored = await readJson<StoredCode>(path);
    if (!stored) return undefined;
    if (stored.expiresAt <= this.now()) {
      await rm(path, { force: true });
      return undefined;
    }
    const meta = await this.meta(stored.roomId);
    if (!meta) return undefined;
    return {
      code,
      roomId: stored.roomId,
      role: stored.role,
      token: this.tokenFor(stored.roomId, stored.role),
      expiresAt: stored.expiresAt,
      hasPassword: meta.password !== undefined,
    };
  }

  /** The token of the `role` link of the room: `<role>.<HMAC-SHA256 of the room id and role>`. */
  tokenFor(roomId: string, role: RoomRole): string {
    return `${role}.${this.mac(roomId, role).toString('base64url')}`;
  }

  /** Whether `credentials` let their sender into `roomId`, and with which role. Never throws on hostile input. */
  async authorize(roomId: string, credentials: RoomCredentials | undefined): Promise<Authorization> {
    if (!credentials) return { ok: false, reason: 'malformed credentials' };
    if (!RoomStore.isRoomId(roomId)) return { ok: false, reason: 'no such room' };
    const role = this.verifyToken(roomId, credentials.token);
    if (!role) return { ok: false, reason: 'invalid token' };
    const meta = await this.meta(roomId);
    if (!meta) return { ok: false, reason: 'no such room' };
    if (meta.password && !(await verifyPassword(credentials.password, meta.password)))
      return { ok: false, reason: credentials.password === undefined ? 'password required' : 'wrong password' };
    return { ok: true, role };
  }

  async roomExists(roomId: string): Promise<boolean> {
    return RoomStore.isRoomId(roomId) && (await this.meta(roomId)) !== undefined;
  }

  static isInstanceName(value: string): boolean {
    return INSTANCE_NAME.test(value);
  }

  /** The room's stored Yjs state (every instance's file merged), or undefined if nothing was stored yet. */
  async loadState(roomId: string): Promise<Uint8Array | undefined> {
    if (!RoomStore.isRoomId(roomId)) throw new Error(`not a room id: ${JSON.stringify(roomId)}`);
    const names = (await readdir(this.roomsDir)).filter(
      (name) => name.startsWith(`${roomId}.`) && name.endsWith('.ydoc'),
    );
    const states: Uint8Array[] = [];
    for (const name of names) {
      try {
        states.push(new Uint8Array(await readFile(join(this.roomsDir, name))));
      } catch (error) {
        // Swept away between the listing and the read: nothing to merge from it.
        if ((error as NodeJS.ErrnoException).code !== 'ENOENT') throw error;
      }
    }
    if (states.length <= 1) return states[0];
    return Y.mergeUpdates(states);
  }

  /** Replaces the room's state file, or `instance`'s own state file of the room (see the module comment). */
  async storeState(roomId: string, state: Uint8Array, instance?: string): Promise<void> {
    if (!RoomStore.isRoomId(roomId)) throw new Error(`not a room id: ${JSON.stringify(roomId)}`);
    if (instance !== undefined && !RoomStore.isInstanceName(instance))
      throw new Error(`not an instance name: ${JSON.stringify(instance)}`);
    await writeFileAtomic(this.statePath(roomId, instance), state);
    if (instance !== undefined) await this.removeStaleStates(roomId, instance, state);
  }

  /**
   * Removes the room's other state files that are stale ({@link STALE_STATE_MS}) and wholly held by `state`, the one
   * `instance` has just stored: merging them into it would change nothing (no update, no deletion it lacks, nothing
   * pending on a change it lacks). Looked for at most once per `staleCheckIntervalMs` per room (a listing of the
   * directory). A file is first claimed by renaming it to a name loading still merges, then read and checked: a file
   * its instance rewrote meanwhile is either the one renamed (checked, and kept unless held) or a new one (untouched).
   * A failure leaves the files as they are: the store itself has succeeded, and the next look tries again.
   */
  private async removeStaleStates(roomId: string, instance: string, state: Uint8Array): Promise<void> {
    const now = this.now();
    const checked = this.staleChecked.get(roomId);
    if (checked !== undefined && now - checked < this.staleCheckIntervalMs) return;
    this.staleChecked.set(roomId, now);
    if (this.staleChecked.size > 10_000)
      for (const [room, at] of this.staleChecked)
        if (now - at >= this.staleCheckIntervalMs) this.staleChecked.delete(room);
    try {
      const own = this.statePath(roomId, instance);
      const stale: string[] = [];
      for (const name of await readdir(this.roomsDir)) {
        const path = join(this.roomsDir, name);
        if (path === own || !name.startsWith(`${roomId}.`) || !name.endsWith('.ydoc')) continue;
        if (await this.isStale(path)) stale.push(path);
      }
      if (stale.length === 0) return;
      const held = new Y.Doc({ gc: false });
      Y.applyUpdate(held, state);
      const before = Y.snapshot(held);
      held.destroy();
      for (const path of stale) {
        if (!(await this.isStale(path))) continue;
        const claimed = join(this.roomsDir, `${roomId}.reap-${randomBytes(6).toString('base64url')}.ydoc`);
        await rename(path, claimed);
        const probe = new Y.Doc({ gc: false });
        Y.applyUpdate(probe, state);
        Y.applyUpdate(probe, new Uint8Array(await readFile(claimed)));
        const heldAll =
          probe.store.pendingStructs === null &&
          probe.store.pendingDs === null &&
          Y.equalSnapshots(before, Y.snapshot(probe));
        probe.destroy();
        if (heldAll) await rm(claimed, { force: true });
      }
    } catch {
      // A file gone meanwhile, one that does not decode, a directory error: nothing is removed then.
    }
  }

  private async isStale(path: string): Promise<boolean> {
    try {
      return this.now() - (await stat(path)).mtimeMs > STALE_STATE_MS;
    } catch {
      return false;
    }
  }

  statePath(roomId: string, instance?: string): string {
    return join(this.roomsDir, instance === undefined ? `${roomId}.ydoc` : `${roomId}.${instance}.ydoc`);
  }

  private metaPath(roomId: string): string {
    return join(this.roomsDir, `${roomId}.json`);
  }

  private async meta(roomId: string): Promise<RoomMeta | undefined> {
    const meta = await readJson<RoomMeta>(this.metaPath(roomId));
    return meta?.roomId === roomId ? meta : undefined;
  }

  private mac(roomId: string, role: RoomRole): Buffer {
    return createHmac('sha256', this.secret).update(`${TOKEN_CONTEXT}\0${roomId}\0${role}`).digest();
  }

  private verifyToken(roomId: string, token: string): RoomRole | undefined {
    const dot = token.indexOf('.');
    const role = token.slice(0, dot);
    if (role !== 'edit' && role !== 'view') return undefined;
    const sent = Buffer.from(token.slice(dot + 1), 'base64url');
    const expected = this.mac(roomId, role);
    // The length is no secret; the bytes are compared in constant time.
    return sent.length === expected.length && timingSafeEqual(sent, expected) ? role : undefined;
  }

  /** Removes expired codes and the temporary files of writes a crash interrupted. */
  private async sweep(): Promise<void> {
    for (const name of await readdir(this.codesDir)) {
      const path = join(this.codesDir, name);
      const stored = name.endsWith('.json') ? await readJson<StoredCode>(path) : undefined;
      if (!stored || stored.expiresAt <= this.now()) await rm(path, { force: true });
    }
    for (const name of await readdir(this.roomsDir))
      if (name.endsWith('.tmp')) await rm(join(this.roomsDir, name), { force: true });
  }
}

function randomCode(): string {
  let code = '';
  for (let i = 0; i < ROOM_CODE_LENGTH; i++) code += ROOM_CODE_ALPHABET[randomInt(ROOM_CODE_ALPHABET.length)];
  return code;
}

function normalizeCode(typed: string): string | undefined {
  const code = typed.replace(/[\s-]/g, '').toUpperCase();
  if (code.length !== ROOM_CODE_LENGTH) return undefined;
  for (const char of code) if (!ROOM_CODE_ALPHABET.includes(char)) return undefined;
  return code;
}

function scryptAsync(password: string, salt: Buffer, N: number, r: number, p: number): Promise<Buffer> {
  return new Promise((resolve, reject) =>
    scrypt(password, salt, SCRYPT.keyLength, { N, r, p, maxmem: 64 * 1024 * 1024 }, (error, key) =>
      error ? reject(error) : resolve(key),
    ),
  );
}

async function hashPassword(password: string): Promise<PasswordHash> {
  if (password.length === 0 || password.length > MAX_PASSWORD_LENGTH)
    throw new RangeError(`a password must have 1 to ${MAX_PASSWORD_LENGTH} characters`);
  const salt = randomBytes(16);
  const hash = await scryptAsync(password, salt, SCRYPT.N, SCRYPT.r, SCRYPT.p);
  return {
    algorithm: 'scrypt',
    N: SCRYPT.N,
    r: SCRYPT.r,
    p: SCRYPT.p,
    salt: salt.toString('base64url'),
    hash: hash.toString('base64url'),
  };
}

async function verifyPassword(password: string | undefined, stored: PasswordHash): Promise<boolean> {
  if (password === undefined || password.length > MAX_PASSWORD_LENGTH) return false;
  const expected = Buffer.from(stored.hash, 'base64url');
  const hash = await scryptAsync(password, Buffer.from(stored.salt, 'base64url'), stored.N, stored.r, stored.p);
  return hash.length === expected.length && timingSafeEqual(hash, expected);
}

async function readOrCreateSecret(path: string): Promise<Buffer> {
  try {
    const handle = await open(path, 'wx', 0o600);
    const secret = randomBytes(32);
    try {
      await handle.writeFile(secret.toString('base64url'));
      await handle.sync();
    } finally {
      await handle.close();
    }
    return secret;
  } catch (error) {
    if ((error as NodeJS.ErrnoException).code !== 'EEXIST') throw error;
    return Buffer.from((await readFile(path, 'utf8')).trim(), 'base64url');
  }
}

async function readJson<T>(path: string): Promise<T | undefined> {
  try {
    return JSON.parse(await readFile(path, 'utf8')) as T;
  } catch (error) {
    if ((error as NodeJS.ErrnoException).code === 'ENOENT' || error instanceof SyntaxError) return undefined;
    throw error;
  }
}

/** Replaces `path` with `data` so that a crash leaves either the old content or the new (see the module comment). */
export async function writeFileAtomic(path: string, data: string | Uint8Array): Promise<void> {
  const temporary = `${path}.${randomBytes(6).toString('hex')}.tmp`;
  const handle = await open(temporary, 'wx', 0o600);
  try {
    await handle.writeFile(data);
    await handle.sync();
  } finally {
    await handle.close();
  }
  try {
    await rename(temporary, path);
  } catch (error) {
    await rm(temporary, { force: true });
    throw error;
  }
  // The rename lives in the directory: sync it too, or a power cut may undo it.
  const directory = await open(dirname(path), 'r');
  try {
    await directory.sync();
  } finally {
    await directory.close();
  }
}
