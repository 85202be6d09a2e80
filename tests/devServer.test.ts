import { spawn } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';

const ROOT = fileURLToPath(new URL('..', import.meta.url));

/** Starts the dev server as `npm start` does, on another port, and returns its output once it is up. */
function startDevServer(env: NodeJS.ProcessEnv): Promise<string> {
  return new Promise((resolve, reject) => {
    const child = spawn(process.execPath, ['node_modules/vite/bin/vite.js', '--mode', 'start', '--port', '5391'], {
      cwd: ROOT,
      env,
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let output = '';
    const done = (error?: Error) => {
      clearTimeout(timer);
      child.kill();
      if (error) reject(error);
      else resolve(output);
    };
    // Xdg-open fails a moment after the server is up: wait a little past "Local:" for its error, if any.
    const onData = (chunk: Buffer) => {
      output += chunk.toString();
      if (/Local:/.test(output)) setTimeout(() => done(), 1500);
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', onData);
    child.on('exit', (code) => {
      if (!/Local:/.test(output)) done(new Error(`vite exited with ${code} before serving:\n${output}`));
    });
    const timer = setTimeout(() => done(new Error(`vite did not start:\n${output}`)), 45_000);
  });
}

describe('npm start', () => {
  it('on a machine without a desktop serves the app and prints its address, no error or stack trace', async () => {
    // No display, and an opener that is not there (as on a server without xdg-open): trying to open a browser
    // would print "Error: spawn … ENOENT" with its stack.
    const env: NodeJS.ProcessEnv = { ...process.env, BROWSER: '/nonexistent/xdg-open' };
    delete env.DISPLAY;
    delete env.WAYLAND_DISPLAY;
    delete env.CI;
    const output = await startDevServer(env);
    expect(output).toMatch(/Local:\s+http:\/\/127\.0\.0\.1:5391\//);
    expect(output).not.toMatch(/Error|ENOENT|xdg-open|\n\s+at /);
  });
});
