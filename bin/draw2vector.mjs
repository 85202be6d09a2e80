#!/usr/bin/env node
// The `draw2vector` command. The CLI is TypeScript, which Node 20 cannot run: `npm install` builds it to
// dist-cli/ (the "prepare" script), or `npm run build:cli` does. This launcher only starts that build.
import { existsSync } from 'node:fs';
import { fileURLToPath, pathToFileURL } from 'node:url';

const built = fileURLToPath(new URL('../dist-cli/draw2vector.mjs', import.meta.url));
if (!existsSync(built)) {
  const root = fileURLToPath(new URL('..', import.meta.url));
  process.stderr.write(
    `draw2vector: the CLI is not built (${built} is missing): run "npm install" or "npm run build:cli" in ${root}\n`,
  );
  process.exit(1);
}
await import(pathToFileURL(built).href);
