/**
 * The collaboration server of the e2e specs, run as the README runs it: `npm run collab` is `npm run build:server`
 * then `node dist-server/collab.mjs`; the e2e run builds it once (e2e/globalSetup.ts: never a stale build), the specs start the
 * built file with `--port` and `--data <a temporary directory>` as a child process they can kill and restart on the
 * same data.
 */
import { type ChildProcess, execFileSync, spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const BUILT = 'dist-server/collab.mjs';
const STARTED = /collaboration server: (ws:\/\/\S+)/;

/** Builds dist-server/collab.mjs from the current sources (`npm run build:server`). */
export function buildServer(): void {
  execFileSync('npm', ['run', 'build:server'], { stdio: 'inherit' });
  if (!existsSync(BUILT)) throw new Error(`npm run build:server did not write ${BUILT}`);
}

export class CollabServerProcess {
  readonly dataDir: string;
  private child: ChildProcess | null = null;
  /** The port the first start got (0: any free one), kept by restarts. */
  private port = 0;
  url = '';
  /** What the server wrote to stderr (refusals, errors), for failure messages. */
  readonly log: string[] = [];

  /** More options after `--port` and `--data` (`--redis`, `--instance`). */
  private readonly args: readonly string[];

  /**
   * `dataDir`: another instance's (instances that share rooms share it too); `port`: a fixed one (the production
   * build's CSP lets the page reach only the default port's room endpoints on loopback); `args`: more options.
   */
  constructor(options: { dataDir?: string; port?: number; args?: readonly string[] } = {}) {
    this.dataDir = options.dataDir ?? mkdtempSync(join(tmpdir(), 'd2v-e2e-collab-'));
    this.port = options.port ?? 0;
    this.args = options.args ?? [];
  }

  /** Starts the server (again, on the same port and data directory) and resolves once it listens. */
  async start(): Promise<string> {
    const child = spawn(process.execPath, [BUILT, '--port', String(this.port), '--data', this.dataDir, ...this.args], {
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    this.child = child;
    child.stderr!.on('data', (chunk: Buffer) => this.log.push(chunk.toString()));
    this.url = await new Promise<string>((resolve, reject) => {
      let out = '';
      child.stdout!.on('data', (chunk: Buffer) => {
        out += chunk.toString();
        const started = STARTED.exec(out);
        if (started) resolve(started[1]);
      });
      child.once('exit', (code) => reject(new Error(`the collab server exited (${code}): ${this.log.join('')}`)));
    });
    this.port = Number(new URL(this.url).port);
    return this.url;
  }

  /** Kills the server outright (SIGKILL: nothing is saved on the way out) and waits until it is gone. */
  async kill(): Promise<void> {
    const child = this.child;
    this.child = null;
    if (!child || child.exitCode !== null) return;
    const exited = new Promise((resolve) => child.once('exit', resolve));
    child.kill('SIGKILL');
    await exited;
  }

  /** Stops the server and removes its data. */
  async dispose(): Promise<void> {
    await this.kill();
    rmSync(this.dataDir, { recursive: true, force: true });
  }
}

/** Debian's redis-server (apt-get install redis-server), which the Redis spec starts; CI requires it (D2V_REQUIRE_REDIS=1). */
export const REDIS_SERVER = '/usr/bin/redis-server';

/** A real redis-server on a free loopback port, without persistence, as the scale-out spec needs one. */
export class RedisProcess {
  private child: ChildProcess | null = null;
  url = '';

  async start(): Promise<string> {
    const port = await freePort();
    const child = spawn(
      REDIS_SERVER,
      ['--port', String(port), '--bind', '127.0.0.1', '--save', '', '--appendonly', 'no'],
      {
        stdio: ['ignore', 'pipe', 'pipe'],
      },
    );
    this.child = child;
    let output = '';
    await new Promise<void>((resolve, reject) => {
      child.stdout!.on('data', (chunk: Buffer) => {
        output += chunk.toString();
        if (output.includes('Ready to accept connections')) resolve();
      });
      child.once('error', reject);
      child.once('exit', (code) => reject(new Error(`redis-server exited (${code}): ${output}`)));
    });
    this.url = `redis://127.0.0.1:${port}`;
    return this.url;
  }

  async dispose(): Promise<void> {
    const child = this.child;
    this.child = null;
    if (!child || child.exitCode !== null) return;
    const exited = new Promise((resolve) => child.once('exit', resolve));
    child.kill();
    await exited;
  }
}

/** A free port on loopback: the one the system hands out for a moment. */
async function freePort(): Promise<number> {
  const probe = createServer();
  await new Promise<void>((resolve) => probe.listen(0, '127.0.0.1', resolve));
  const { port } = probe.address() as { port: number };
  await new Promise((resolve) => probe.close(resolve));
  return port;
}
