// Runs one measurement of tests/bench/collabMeasure.ts for collab.bench.ts, in a process of its own, which
// collab.bench.ts starts with NODE_ENV=production (see there why). Loads the TypeScript through Vite's module runner,
// as run.mjs loads the benches; Vite keeps a NODE_ENV that is set.
//
//   node tests/bench/collabClientsChild.mjs <measure> <JSON array of its arguments>
//
// IPC: sends {result} or {error} once, then exits.
import { dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { runnerImport } from 'vite';

// The bench that started this process is gone: nothing is left to report to.
process.on('disconnect', () => process.exit(1));
const [measure, args] = process.argv.slice(2);
const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
try {
  const { module } = await runnerImport(resolve(root, 'tests/bench/collabMeasure.ts'), { root, logLevel: 'error' });
  const result = await module[measure](...JSON.parse(args));
  process.send({ result }, () => process.exit(0));
} catch (error) {
  process.send({ error: String(error?.stack ?? error) }, () => process.exit(1));
}
