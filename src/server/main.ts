/**
 * `npm run collab`: the collaboration server for one meeting, on this machine (see collabServer.ts).
 * Built for Node 20 by `npm run build:server` (vite.server.config.ts) to dist-server/collab.mjs.
 *
 *   npm run collab -- [--port 1234] [--host 127.0.0.1] [--data .collab-data] [--cors-origin https://app.example]
 *                     [--redis redis://127.0.0.1:6379 [--instance <name>]] [--max-message-mib 64]
 *
 * The token secret can come from the environment (DRAW2VECTOR_COLLAB_SECRET, ≥ 16 characters), which several
 * instances behind one address must share; otherwise it is generated once and kept in the data directory.
 * Several instances share rooms through one Redis (--redis), and one data directory (a shared volume).
 */
import { networkInterfaces } from 'node:os';
import { resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import { RedisConnectionError, startCollabServer } from './collabServer';

const USAGE = `Usage: npm run collab -- [options]
  --port <n>           port of HTTP and WebSocket (default 1234; 0 = any free port)
  --host <address>     address to listen on (default 127.0.0.1; 0.0.0.0 for the LAN)
  --data <dir>         where rooms are kept (default .collab-data in the project)
  --cors-origin <url>  an origin allowed to create rooms from a browser (repeatable; default any)
  --redis <url>        share rooms with the other instances on this Redis (redis://host:6379); they must
                       share the data directory and the secret too
  --instance <name>    this instance's name among them, stable across restarts (default <host name>-<port>)
  --max-message-mib <n> the largest message accepted (default 64: a drawing of about 2,000 strokes at once)
  --help               this text`;

/** A mistake of the user's: reported in one line, without a stack trace. */
class UsageError extends Error {}

async function main(): Promise<void> {
  const { values } = parseArgs({
    options: {
      port: { type: 'string' },
      host: { type: 'string' },
      data: { type: 'string' },
      'cors-origin': { type: 'string', multiple: true },
      redis: { type: 'string' },
      instance: { type: 'string' },
      'max-message-mib': { type: 'string' },
      help: { type: 'boolean' },
    },
    strict: true,
  });
  if (values.help) {
    process.stdout.write(`${USAGE}\n`);
    return;
  }
  const port = values.port === undefined ? 1234 : Number(values.port);
  if (!Number.isInteger(port) || port < 0 || port > 65535)
    throw new UsageError(
      `--port must be a whole number from 0 to 65535 (got ${JSON.stringify(values.port)}); see --help`,
    );
  const host = values.host ?? '127.0.0.1';
  // Beside dist-server/, where this file is built: the project's root.
  const projectRoot = fileURLToPath(new URL('..', import.meta.url));
  const dataDir = resolve(values.data ?? resolve(projectRoot, '.collab-data'));
  const secret = process.env.DRAW2VECTOR_COLLAB_SECRET;
  if (secret !== undefined && secret.length < 16)
    throw new UsageError('DRAW2VECTOR_COLLAB_SECRET must have at least 16 characters');
  const maxMessageMib = values['max-message-mib'] === undefined ? 64 : Number(values['max-message-mib']);
  if (!(maxMessageMib >= 1 && maxMessageMib <= 2048))
    throw new UsageError(
      `--max-message-mib must be a number from 1 to 2048 (got ${JSON.stringify(values['max-message-mib'])})`,
    );
  if (values.instance !== undefined && values.redis === undefined)
    throw new UsageError('--instance names one of several instances: it goes with --redis');

  const server = await startCollabServer({
    port,
    host,
    dataDir,
    secret,
    corsOrigins: values['cors-origin'] ?? '*',
    maxMessageBytes: Math.round(maxMessageMib * 1024 * 1024),
    ...(values.redis === undefined ? {} : { redis: { url: values.redis, instance: values.instance } }),
    log: (line) => process.stderr.write(`${new Date().toISOString()} ${line}\n`),
  }).catch((error: NodeJS.ErrnoException) => {
    if (error.syscall === 'listen') {
      if (error.code === 'EADDRINUSE')
        throw new UsageError(`port ${port} on ${host} is already in use (another server?): choose another with --port`);
      if (error.code === 'EACCES') throw new UsageError(`not allowed to listen on port ${port} of ${host}`);
      if (error.code === 'EADDRNOTAVAIL') throw new UsageError(`${host} is not an address of this machine`);
    }
    if (error.code === 'ENOTFOUND') throw new UsageError(`unknown host ${host}`);
    // A bad --redis URL or --instance name, or a Redis that does not answer: collabServer says which in one line.
    if (error instanceof RangeError || error instanceof RedisConnectionError) throw new UsageError(error.message);
    // A file system error on the data directory (permissions, a file in the way, a read-only disk).
    if (error.path !== undefined) throw new UsageError(`cannot use ${dataDir} as the data directory: ${error.message}`);
    throw error;
  });

  const lines = [`Draw2Vector collaboration server: ${server.url} (rooms: ${server.httpUrl}/rooms)`];
  if (host === '0.0.0.0' || host === '::') {
    for (const addresses of Object.values(networkInterfaces()))
      for (const address of addresses ?? [])
        if (address.family === 'IPv4' && !address.internal)
          lines.push(`  on the LAN: ws://${address.address}:${server.port}`);
  }
  if (values.redis !== undefined) {
    const redis = new URL(values.redis);
    if (redis.password) redis.password = '***';
    lines.push(`Sharing rooms with the other instances through ${redis.href}`);
  }
  lines.push(`Rooms are kept in ${dataDir}`, 'Press Ctrl+C to stop (open rooms are saved first).');
  process.stdout.write(`${lines.join('\n')}\n`);

  let stopping = false;
  const stop = (): void => {
    // A second Ctrl+C does not wait for the rooms to be saved.
    if (stopping) process.exit(130);
    stopping = true;
    process.stdout.write('Stopping: saving open rooms…\n');
    server.stop().then(
      () => process.exit(0),
      (error: unknown) => {
        process.stderr.write(`collab: ${error instanceof Error ? error.message : String(error)}\n`);
        process.exit(1);
      },
    );
  };
  process.on('SIGINT', stop);
  process.on('SIGTERM', stop);
}

// A rejection nobody awaited (a library's background work) is reported, not allowed to stop the meeting's server.
process.on('unhandledRejection', (reason) =>
  process.stderr.write(
    `${new Date().toISOString()} unhandled: ${reason instanceof Error ? reason.message : String(reason)}\n`,
  ),
);

main().catch((error: unknown) => {
  const badArguments = (error as { code?: string }).code?.startsWith('ERR_PARSE_ARGS') === true;
  const known = badArguments || error instanceof UsageError;
  process.stderr.write(`collab: ${error instanceof Error ? error.message : String(error)}\n`);
  if (badArguments) process.stderr.write(`${USAGE}\n`);
  // Only a bug deserves a stack trace.
  else if (!known && error instanceof Error && error.stack) process.stderr.write(`${error.stack}\n`);
  process.exit(known ? 2 : 1);
});
