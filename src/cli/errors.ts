/**
 * Failures the CLI reports as one line on stderr. Messages start with the file they are about, like
 * {@link CsvFormatError} and ModelLoadError, which the CLI prints as they are.
 */

/** A failure of the run (a missing file, a write that failed): exit status 1. */
export class CliError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'CliError';
  }
}

/** A command line that cannot be run (unknown command or flag, bad flag value): usage, exit status 2. */
export class UsageError extends Error {
  constructor(
    message: string,
    /** The command whose usage to show, or null for the overview. */
    readonly command: string | null = null,
  ) {
    super(message);
    this.name = 'UsageError';
  }
}

/** An error's message, or the thrown value as text. */
export function errorText(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
