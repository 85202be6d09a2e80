/**
 * The CLI's entry, built to dist-cli/draw2vector.mjs (vite.cli.config.ts) and started by
 * bin/draw2vector.mjs. Sets the exit status instead of calling process.exit, so stdout is flushed.
 */
import { run } from './main';

process.exitCode = await run(process.argv.slice(2), {
  out: (text) => process.stdout.write(`${text}\n`),
  err: (text) => process.stderr.write(`${text}\n`),
});
