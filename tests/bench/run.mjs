// `npm run bench`: the project's benchmark runner. It loads the TypeScript bench modules listed
// in tests/bench/registry.ts through Vite's module runner (Node 20 cannot run .ts), runs every
// entry in order, prints a table and writes bench-results/bench.json.
//
//   npm run bench                    full run (a few minutes on 2 cores)
//   npm run bench -- --quick         1M rock only, fewer rays, one browser repetition
//   npm run bench -- --only=browser  entries whose name contains "browser" (case-insensitive)
//   npm run bench -- --only=long     a group: the long-session entries (longSession.bench.ts)
//   npm run bench -- --profile       also one CPU-profiled browser load: where main-thread time goes
//   npm run bench -- --trace         Chrome traces of the long session's open and restore (native waits named)
//   npm run bench -- --gl-probe      no trace: each long task of the open and restore with the slow WebGL calls in it
//   npm run bench -- --out=path.json another output file
//
// It re-runs itself with a larger heap and --expose-gc (4M-triangle meshes, GC between samples).
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdirSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const args = process.argv.slice(2);

if (!process.env.DRAW2VECTOR_BENCH_CHILD) {
  const nodeFlags = ['--max-old-space-size=8192', '--expose-gc'];
  const child = spawnSync(process.execPath, [...nodeFlags, fileURLToPath(import.meta.url), ...args], {
    stdio: 'inherit',
    env: { ...process.env, DRAW2VECTOR_BENCH_CHILD: '1' },
  });
  process.exit(child.status ?? 1);
}

const flag = (name) => args.includes(`--${name}`);
const value = (name) => args.find((a) => a.startsWith(`--${name}=`))?.slice(name.length + 3);
if (flag('help')) {
  console.log(
    'Usage: npm run bench -- [--quick] [--only=<text>] [--profile] [--trace] [--gl-probe] [--out=<file.json>]',
  );
  process.exit(0);
}
const options = {
  quick: flag('quick'),
  profile: flag('profile'),
  trace: flag('trace'),
  glProbe: flag('gl-probe'),
  log: (message) => process.stderr.write(`  · ${message}\n`),
};
const only = value('only')?.toLowerCase();
const outFile = resolve(root, value('out') ?? 'bench-results/bench.json');

process.chdir(root);
const { runnerImport } = await import('vite');
const { module: registry } = await runnerImport(resolve(root, 'tests/bench/registry.ts'), {
  root,
  logLevel: 'error',
});
const all = registry.allEntries(options);
// A group name selects its entries exactly; any other text, the entries whose name contains it.
const grouped = all.some((e) => e.group === only);
const entries = all.filter((e) => !only || (grouped ? e.group === only : e.name.toLowerCase().includes(only)));

const results = [];
let failed = false;
for (const entry of entries) {
  process.stderr.write(`▶ ${entry.name}\n`);
  const t0 = performance.now();
  const result = { name: entry.name, unit: entry.unit };
  try {
    const samples = await entry.run();
    if (samples.length === 0 || samples.some((s) => !Number.isFinite(s))) throw new Error(`bad samples ${samples}`);
    const sorted = [...samples].sort((a, b) => a - b);
    const mid = sorted.length >> 1;
    result.median = round(sorted.length % 2 ? sorted[mid] : (sorted[mid - 1] + sorted[mid]) / 2, 3);
    result.min = round(sorted[0], 3);
    result.max = round(sorted[sorted.length - 1], 3);
    result.samples = samples.map((s) => round(s, 3));
  } catch (error) {
    if (error?.name === 'BenchSkip') {
      result.skipped = error.message;
    } else {
      failed = true;
      result.error = String(error?.stack ?? error);
      process.stderr.write(`  ✗ ${result.error}\n`);
    }
  }
  result.meta = entry.meta;
  result.seconds = round((performance.now() - t0) / 1000, 1);
  results.push(result);
}

const machine = {
  node: process.version,
  platform: `${os.platform()} ${os.release()} ${os.arch()}`,
  cpuModel: os.cpus()[0]?.model ?? 'unknown',
  cores: os.availableParallelism?.() ?? os.cpus().length,
  memoryGiB: round(os.totalmem() / 1024 ** 3, 1),
};
const report = {
  date: new Date().toISOString(),
  commit: gitCommit(),
  quick: options.quick,
  machine,
  entries: results,
};
mkdirSync(dirname(outFile), { recursive: true });
writeFileSync(outFile, `${JSON.stringify(report, null, 2)}\n`);

printTable(results);
console.log(`\n${machine.cpuModel} · ${machine.cores} cores · Node ${machine.node} · ${report.commit}`);
console.log(`Results written to ${outFile}`);
process.exit(failed ? 1 : 0);

function printTable(rows) {
  const header = ['entry', 'median', 'min', 'max', 'unit', 'n', 'details'];
  const lines = rows.map((r) => [
    r.name,
    ...(r.samples ? [fmt(r.median), fmt(r.min), fmt(r.max), r.unit, String(r.samples.length)] : ['—', '', '', '', '']),
    r.skipped ? `skipped: ${r.skipped}` : r.error ? 'FAILED (see above)' : details(r.meta),
  ]);
  const widths = header.map((h, i) => Math.max(h.length, ...lines.map((l) => l[i].length)));
  const numeric = new Set([1, 2, 3, 5]);
  const row = (cells) =>
    cells
      .map((c, i) => (i === cells.length - 1 ? c : numeric.has(i) ? c.padStart(widths[i]) : c.padEnd(widths[i])))
      .join('  ');
  console.log(`\n${row(header)}`);
  console.log(widths.map((w, i) => '─'.repeat(i === widths.length - 1 ? header[i].length : w)).join('  '));
  for (const l of lines) console.log(row(l));
}

function details(meta) {
  return Object.entries(meta ?? {})
    .filter(([, v]) => typeof v !== 'object' || v === null)
    .map(([k, v]) => `${k}=${typeof v === 'number' ? v.toLocaleString('en-US') : v}`)
    .join(' ');
}

function fmt(x) {
  const a = Math.abs(x);
  if (a >= 1000 || Number.isInteger(x)) return Math.round(x).toLocaleString('en-US');
  if (a >= 100) return x.toFixed(0);
  if (a >= 10) return x.toFixed(1);
  return x.toFixed(2);
}

function round(x, digits) {
  const f = 10 ** digits;
  return Math.round(x * f) / f;
}

function gitCommit() {
  try {
    const commit = execFileSync('git', ['rev-parse', '--short', 'HEAD'], { cwd: root, encoding: 'utf8' }).trim();
    const dirty = execFileSync('git', ['status', '--porcelain'], { cwd: root, encoding: 'utf8' }).trim() !== '';
    return dirty ? `${commit}+dirty` : commit;
  } catch {
    return 'unknown';
  }
}
