import { type ChildProcess, spawn, spawnSync } from 'node:child_process';
import { readdir } from 'node:fs/promises';
import { createServer } from 'node:net';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import { makePeer, shared } from '../core/collab/peers';
import { curveInput, strokeInput } from '../core/document/fixtures';
import { Harness, waitFor } from './harness';

// Debian's package (apt-get install redis-server); CI installs it and requires this test to run.
const installed = spawnSync('redis-server', ['--version']).status === 0;
const required = process.env.D2V_REQUIRE_REDIS === '1';
const title = installed
  ? 'collab server: two instances sharing rooms through Redis'
  : required
    ? 'collab server: two instances sharing rooms through Redis (redis-server is not installed, and D2V_REQUIRE_REDIS=1 requires it)'
    : 'collab server: two instances sharing rooms through Redis (skipped: redis-server is not installed; D2V_REQUIRE_REDIS=1 fails instead)';

let harness: Harness;
let redis: ChildProcess | undefined;
beforeEach(() => {
  harness = new Harness();
});
afterEach(async () => {
  await harness.close();
  if (redis && redis.exitCode === null && redis.signalCode === null) {
    const exited = new Promise((resolve) => redis?.once('exit', resolve));
    redis.kill();
    await exited;
  }
  redis = undefined;
});

/** A free port on loopback: the one the system hands out for a moment. */
async function freePort(): Promise<number> {
  const probe = createServer();
  await new Promise<void>((resolve) => probe.listen(0, '127.0.0.1', resolve));
  const { port } = probe.address() as { port: number };
  await new Promise((resolve) => probe.close(resolve));
  return port;
}

/** A real redis-server on a free port, without persistence, ready for connections. */
async function startRedis(): Promise<string> {
  if (!installed) throw new Error('redis-server is not installed, and D2V_REQUIRE_REDIS=1 requires it');
  const port = await freePort();
  const child = spawn('redis-server', [
    '--port',
    String(port),
    '--bind',
    '127.0.0.1',
    '--save',
    '',
    '--appendonly',
    'no',
  ]);
  redis = child;
  let output = '';
  await new Promise<void>((resolve, reject) => {
    child.stdout?.on('data', (chunk: Buffer) => {
      output += chunk.toString();
      if (output.includes('Ready to accept connections')) resolve();
    });
    child.once('error', reject);
    child.once('exit', (code) => reject(new Error(`redis-server exited (${code}): ${output}`)));
  });
  return `redis://127.0.0.1:${port}`;
}

describe.skipIf(!installed && !required)(title, () => {
  it('relays changes and awareness live between clients of different instances, and stores each side', async () => {
    const url = await startRedis();
    const dataDir = await harness.dataDir();
    const one = await harness.start({ dataDir, redis: { url, instance: 'one' } });
    const two = await harness.start({ dataDir, redis: { url, instance: 'two' } });
    // Created on one instance, joined on both: they share the data directory, its rooms and its secret.
    const room = await harness.createRoom(one);
    const a = await harness.join(one, room.roomId, room.editToken);
    const b = await harness.join(two, room.roomId, room.editToken);

    a.doc.getMap('notes').set('from-a', 'on one');
    await waitFor(() => b.doc.getMap('notes').get('from-a') === 'on one', 'B (on two) to receive A’s change');
    b.doc.getMap('notes').set('from-b', 'on two');
    await waitFor(() => a.doc.getMap('notes').get('from-b') === 'on two', 'A (on one) to receive B’s change');

    a.provider.setAwarenessField('user', { name: 'Ada', color: '#e33' });
    b.provider.setAwarenessField('user', { name: 'Bo', color: '#33e' });
    const names = (client: typeof a) =>
      [...client.provider.awareness!.getStates().values()].map((state) => state.user?.name).sort();
    await waitFor(() => names(b).join() === 'Ada,Bo', 'B to see A’s presence');
    await waitFor(() => names(a).join() === 'Ada,Bo', 'A to see B’s presence');

    // Each instance stores its own file of the room; a server started later on the data directory merges them.
    await Promise.all([one.stop(), two.stop()]);
    const files = (await readdir(`${dataDir}/rooms`)).filter((name) => name.endsWith('.ydoc')).sort();
    expect(files).toEqual([`${room.roomId}.one.ydoc`, `${room.roomId}.two.ydoc`]);
    const alone = await harness.start({ dataDir });
    const c = await harness.join(alone, room.roomId, room.editToken);
    expect(c.doc.getMap('notes').toJSON()).toEqual({ 'from-a': 'on one', 'from-b': 'on two' });
  });

  it('joins a DocumentMirror on each instance: concurrent edits end in the same document', async () => {
    const url = await startRedis();
    const dataDir = await harness.dataDir();
    const one = await harness.start({ dataDir, redis: { url, instance: 'one' } });
    const two = await harness.start({ dataDir, redis: { url, instance: 'two' } });
    const room = await harness.createRoom(one);
    const host = makePeer('host', 1);
    const guest = makePeer('guest', 2);
    const layer = host.doc.getLayers()[0].id;
    host.doc.apply({ type: 'addStroke', stroke: strokeInput(layer) });
    await harness.join(one, room.roomId, room.editToken, host.ydoc);
    host.mirror.join();
    await harness.join(two, room.roomId, room.editToken, guest.ydoc);
    await waitFor(() => guest.ydoc.getMap('records').size === host.ydoc.getMap('records').size, 'the room’s state');
    guest.mirror.join();
    expect(shared(guest)).toBe(shared(host));

    host.doc.apply({ type: 'addStroke', stroke: strokeInput(layer, { color: [0, 1, 0] }) });
    guest.doc.apply({ type: 'addCurve', curve: curveInput(layer) });
    await waitFor(
      () => host.doc.getCurves().length === 1 && guest.doc.getStrokes().length === 2,
      'both changes to reach both documents',
    );
    expect(shared(guest)).toBe(shared(host));
    expect(host.rejected).toEqual([]);
    expect(guest.rejected).toEqual([]);
  });

  it('stops, with every room stored, while Redis is down', async () => {
    const url = await startRedis();
    const dataDir = await harness.dataDir();
    const lines: string[] = [];
    const one = await harness.start({ dataDir, redis: { url, instance: 'one' }, log: (line) => lines.push(line) });
    const room = await harness.createRoom(one);
    const a = await harness.join(one, room.roomId, room.editToken);
    const exited = new Promise((resolve) => redis?.once('exit', resolve));
    redis?.kill('SIGKILL');
    await exited;
    a.doc.getMap('notes').set('while', 'redis is down');
    await waitFor(() => !a.provider.hasUnsyncedChanges, 'the server to confirm the change');
    // The relay's connections are reconnecting: stopping must not wait for them.
    await one.stop();
    const alone = await harness.start({ dataDir });
    const c = await harness.join(alone, room.roomId, room.editToken);
    expect(c.doc.getMap('notes').get('while')).toBe('redis is down');
  });
});
