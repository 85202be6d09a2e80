/**
 * The collaboration server of the e2e specs, run as the README runs it: `npm run collab` is `npm run build:server`
 * then `node dist-server/collab.mjs`; the specs build it (under a second, so never a stale build), then start the
 * built file with `--port` and `--data <a temporary directory>` as a child process they can kill and restart on the
 * same data.
 */
import { type ChildProcess, execFileSync, spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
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
  readonly dataDir = mkdtempSync(join(tmpdir(), 'd2v-e2e-collab-'));
  private child: ChildProcess | null = null;
  /** The port the first start got (0: any free one), kept by restarts. */
  private port = 0;
  url = '';
  /** What the server wrote to stderr (refusals, errors), for failure messages. */
  readonly log: string[] = [];

  /** Starts the server (again, on the same port and data directory) and resolves once it listens. */
  async start(): Promise<string> {
    const child = spawn(process.execPath, [BUILT, '--port', String(this.port), '--data', this.dataDir], {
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
