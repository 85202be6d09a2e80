import { readFile } from 'node:fs/promises';
import { join } from 'node:path';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import { ROOM_CODE_ALPHABET } from '../../src/server/roomStore';
import { Harness } from './harness';

const HOUR = 60 * 60 * 1000;
const T0 = 1_765_000_000_000;

let harness: Harness;
beforeEach(() => {
  harness = new Harness();
});
afterEach(() => harness.close());

describe('collab server: creating rooms', () => {
  it('answers an unguessable room id, an edit and a view token and a short code, with CORS', async () => {
    const server = await harness.start({ dataDir: await harness.dataDir() });
    const response = await fetch(`${server.httpUrl}/rooms`, {
      method: 'POST',
      headers: { Origin: 'https://app.example' },
    });
    expect(response.status).toBe(201);
    expect(response.headers.get('access-control-allow-origin')).toBe('*');
    expect(response.headers.get('access-control-allow-credentials')).toBeNull();
    expect(response.headers.get('cache-control')).toBe('no-store');
    const room = await response.json();
    expect(room.roomId).toMatch(/^[A-Za-z0-9_-]{22}$/);
    expect(Buffer.from(room.roomId, 'base64url').length).toBe(16); // 128 bits
    expect(room.editToken).toMatch(/^edit\.[A-Za-z0-9_-]{43}$/);
    expect(room.viewToken).toMatch(/^view\.[A-Za-z0-9_-]{43}$/);
    expect(room.hasPassword).toBe(false);
    expect(room.codeRole).toBe('view');
    expect(room.code).toHaveLength(6);
    for (const char of room.code) expect(ROOM_CODE_ALPHABET).toContain(char);

    const second = await harness.createRoom(server);
    expect(second.roomId).not.toBe(room.roomId);
    expect(second.editToken).not.toBe(room.editToken);

    const preflight = await fetch(`${server.httpUrl}/rooms`, {
      method: 'OPTIONS',
      headers: { Origin: 'https://app.example', 'Access-Control-Request-Method': 'POST' },
    });
    expect(preflight.status).toBe(204);
    expect(preflight.headers.get('access-control-allow-methods')).toContain('POST');
    expect(preflight.headers.get('access-control-allow-headers')).toContain('Content-Type');
  });

  it('allows only the configured origins when given a list', async () => {
    const server = await harness.start({ dataDir: await harness.dataDir(), corsOrigins: ['https://app.example'] });
    const allowed = await fetch(`${server.httpUrl}/rooms`, {
      method: 'POST',
      headers: { Origin: 'https://app.example' },
    });
    expect(allowed.headers.get('access-control-allow-origin')).toBe('https://app.example');
    const other = await fetch(`${server.httpUrl}/rooms`, {
      method: 'POST',
      headers: { Origin: 'https://evil.example' },
    });
    expect(other.headers.get('access-control-allow-origin')).toBeNull();
  });

  it('refuses malformed requests with a clear status', async () => {
    const server = await harness.start({ dataDir: await harness.dataDir() });
    const post = (body: string) => fetch(`${server.httpUrl}/rooms`, { method: 'POST', body });
    expect((await fetch(`${server.httpUrl}/rooms`)).status).toBe(405);
    expect((await post('{not json')).status).toBe(400);
    expect((await post('[1, 2]')).status).toBe(400);
    expect((await post('{"codeRole": "admin"}')).status).toBe(400);
    expect((await post('{"password": ""}')).status).toBe(400);
    expect((await post(JSON.stringify({ password: 'x'.repeat(257) }))).status).toBe(400);
    expect((await post(JSON.stringify({ pad: 'x'.repeat(20_000) }))).status).toBe(413);
    expect((await fetch(`${server.httpUrl}/nothing`)).status).toBe(404);
    const bad = await post('{not json');
    expect(await bad.json()).toEqual({ error: 'the body is not JSON' });
  });

  it('keeps a password only as a salted scrypt hash', async () => {
    const dataDir = await harness.dataDir();
    const server = await harness.start({ dataDir });
    const room = await harness.createRoom(server, { password: 'granite-2026' });
    expect(room.hasPassword).toBe(true);
    const meta = await readFile(join(dataDir, 'rooms', `${room.roomId}.json`), 'utf8');
    expect(meta).not.toContain('granite');
    const { password } = JSON.parse(meta);
    expect(password.algorithm).toBe('scrypt');
    expect(Buffer.from(password.salt, 'base64url').length).toBe(16);
    expect(Buffer.from(password.hash, 'base64url').length).toBe(32);
  });
});

describe('collab server: room codes', () => {
  it('resolve to the link the host chose, typed loosely, until they expire', async () => {
    let now = T0;
    const server = await harness.start({ dataDir: await harness.dataDir(), now: () => now });
    const edit = await harness.createRoom(server, { codeRole: 'edit', password: 'pw' });
    const view = await harness.createRoom(server);
    expect(edit.codeExpiresAt).toBe(T0 + HOUR);

    const resolve = (code: string) => fetch(`${server.httpUrl}/rooms/code/${encodeURIComponent(code)}`);
    const answer = await resolve(edit.code);
    expect(answer.status).toBe(200);
    expect(await answer.json()).toEqual({
      roomId: edit.roomId,
      role: 'edit',
      token: edit.editToken,
      hasPassword: true,
      expiresAt: T0 + HOUR,
    });
    // As typed on a headset: lower case, with a dash or a space.
    const typed = `${view.code.slice(0, 3)}-${view.code.slice(3)}`.toLowerCase();
    expect(await (await resolve(typed)).json()).toMatchObject({
      roomId: view.roomId,
      role: 'view',
      token: view.viewToken,
    });
    expect(await (await resolve(`${view.code.slice(0, 3)} ${view.code.slice(3)}`)).json()).toMatchObject({
      roomId: view.roomId,
    });

    // Unknown codes, and codes with look-alike characters the alphabet leaves out.
    const unknown = [...ROOM_CODE_ALPHABET].find((char) => char !== view.code[0] && char !== edit.code[0])!.repeat(6);
    expect((await resolve(unknown)).status).toBe(404);
    expect((await resolve('O0I1L0')).status).toBe(404);

    now = T0 + HOUR - 1;
    expect((await resolve(edit.code)).status).toBe(200);
    now = T0 + HOUR;
    const expired = await resolve(edit.code);
    expect(expired.status).toBe(404);
    expect(await expired.json()).toEqual({ error: 'unknown or expired room code' });
    // Expiry is for good: going back in time does not revive it.
    now = T0;
    expect((await resolve(edit.code)).status).toBe(404);
    expect((await resolve(view.code)).status).toBe(200);
  });

  it('survive a restart on the same data directory', async () => {
    const dataDir = await harness.dataDir();
    const first = await harness.start({ dataDir });
    const room = await harness.createRoom(first);
    await first.stop();
    const second = await harness.start({ dataDir });
    const answer = await fetch(`${second.httpUrl}/rooms/code/${room.code}`);
    expect(await answer.json()).toMatchObject({ roomId: room.roomId, token: room.viewToken });
  });

  it('can be issued again by an editor, not by a viewer', async () => {
    let now = T0;
    const server = await harness.start({ dataDir: await harness.dataDir(), now: () => now });
    const room = await harness.createRoom(server, { password: 'pw' });
    const issue = (body: object) =>
      fetch(`${server.httpUrl}/rooms/${room.roomId}/codes`, { method: 'POST', body: JSON.stringify(body) });
    now = T0 + 2 * HOUR;
    const issued = await issue({ token: room.editToken, password: 'pw', role: 'edit' });
    expect(issued.status).toBe(201);
    const { code, role, expiresAt } = await issued.json();
    expect([role, expiresAt]).toEqual(['edit', T0 + 3 * HOUR]);
    expect(code).not.toBe(room.code);
    const resolved = await (await fetch(`${server.httpUrl}/rooms/code/${code}`)).json();
    expect(resolved).toMatchObject({ roomId: room.roomId, role: 'edit', token: room.editToken });

    expect((await issue({ token: room.viewToken, password: 'pw' })).status).toBe(403);
    expect((await issue({ token: room.editToken })).status).toBe(403); // the password is needed too
    expect((await issue({ token: room.editToken, password: 'wrong' })).status).toBe(403);
    expect((await issue({ token: room.editToken, password: 'pw', role: 'owner' })).status).toBe(400);
  });
});
