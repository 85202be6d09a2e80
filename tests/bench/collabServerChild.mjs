// The collaboration server in a process of its own, for tests/bench/collab.bench.ts: the server's memory is then
// its own (not the simulated participants'), and its CPU time is not the clients' event loop. Run with
// --expose-gc and NODE_ENV=production; loads src/server/collabServer.ts through Vite's module runner.
//
//   node --expose-gc tests/bench/collabServerChild.mjs <dataDir>
//
// IPC: sends {type: 'ready', url, httpUrl} once listening; answers 'memory' with process.memoryUsage() after two
// forced collections, 'cpu' with process.cpuUsage(), and 'stop' by stopping the server (which stores every room)
// and exiting.
import { dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { runnerImport } from 'vite';

// The bench process that started this one is gone: stop rather than linger.
process.on('disconnect', () => process.exit(1));
const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const { module } = await runnerImport(resolve(root, 'src/server/collabServer.ts'), { root, logLevel: 'error' });
const server = await module.startCollabServer({
  port: 0,
  dataDir: process.argv[2],
  log: (line) => process.stderr.write(`  collab server: ${line}\n`),
});
process.send({ type: 'ready', url: server.url, httpUrl: server.httpUrl });
process.on('message', async (message) => {
  if (message.type === 'memory') {
    globalThis.gc();
    globalThis.gc();
    process.send({ type: 'memory', usage: process.memoryUsage() });
  } else if (message.type === 'cpu') {
    process.send({ type: 'cpu', usage: process.cpuUsage() });
  } else if (message.type === 'stop') {
    await server.stop();
    process.exit(0);
  }
});
