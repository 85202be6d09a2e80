import { version } from '../../package.json';
import { CsvFormatError } from '../core/csv/CsvFormatError';
import { ModelLoadError } from '../scene/loading/loadModel';
import { parseMetricsArgs, parseVectorizeArgs, wantsHelp } from './args';
import { CliError, errorText, UsageError } from './errors';
import type { CliOutput } from './io';
import { metricsCommand } from './metricsCommand';
import { MAIN_USAGE, USAGES } from './usage';
import { vectorizeCommand } from './vectorizeCommand';

/**
 * Runs `draw2vector` with `argv` (without node and the script) and returns the exit status: 0 done, 1 the
 * run failed (one line on stderr that names the file and the problem), 2 the command line is wrong
 * (the message and the usage on stderr).
 */
export async function run(argv: string[], io: CliOutput): Promise<number> {
  try {
    const [command, ...rest] = argv;
    if (command === undefined) throw new UsageError('no command given');
    if (command === '--help' || command === '-h' || command === 'help') {
      io.out(MAIN_USAGE);
      return 0;
    }
    if (command === '--version' || command === '-V' || command === '-v') {
      io.out(version);
      return 0;
    }
    if (command.startsWith('-')) throw new UsageError(`unknown option ${command}`);
    if (!Object.hasOwn(USAGES, command)) throw new UsageError(`unknown command "${command}"`);
    if (wantsHelp(rest)) {
      io.out(USAGES[command]);
      return 0;
    }
    if (command === 'vectorize') await vectorizeCommand(parseVectorizeArgs(rest), io);
    else await metricsCommand(parseMetricsArgs(rest), io);
    return 0;
  } catch (error) {
    if (error instanceof UsageError) {
      io.err(`draw2vector: ${error.message}`);
      io.err('');
      io.err(error.command ? USAGES[error.command] : MAIN_USAGE);
      return 2;
    }
    // These messages start with the file and say what is wrong with it: print them as they are.
    if (error instanceof CliError || error instanceof CsvFormatError || error instanceof ModelLoadError) {
      io.err(error.message);
      return 1;
    }
    io.err(`draw2vector: unexpected error: ${errorText(error)}`);
    if (process.env.D2V_DEBUG && error instanceof Error && error.stack) io.err(error.stack);
    return 1;
  }
}
