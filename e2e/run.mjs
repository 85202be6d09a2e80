// Runs the Playwright suite. Where no system Chromium exists (a developer's laptop), it first
// fetches Playwright's own browser; on Debian and in CI it uses /usr/bin/chromium and never downloads.
import { spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';

const hasSystemChromium = Boolean(process.env.CHROMIUM_PATH) || existsSync('/usr/bin/chromium');
const run = (args) => spawnSync('npx', args, { stdio: 'inherit', shell: process.platform === 'win32' }).status ?? 1;

if (!hasSystemChromium) {
  if (process.env.CI) {
    console.error('e2e: no Chromium at /usr/bin/chromium (or CHROMIUM_PATH); .ci/run installs it with apt.');
    process.exit(1);
  }
  console.log(
    "e2e: no system Chromium found; installing Playwright's Chromium once (npx playwright install chromium).",
  );
  if (run(['playwright', 'install', 'chromium']) !== 0) process.exit(1);
}
process.exit(run(['playwright', 'test', ...process.argv.slice(2)]));
