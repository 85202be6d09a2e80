/** A load that failed. `message` names the file and the problem, ready for the UI. */
export class ModelLoadError extends Error {
  constructor(
    readonly sourceLabel: string,
    /** The problem alone, as it reads after "<sourceLabel>: ". */
    readonly problem: string,
  ) {
    super(`${sourceLabel}: ${problem}`);
    this.name = 'ModelLoadError';
  }
}

/** What an error says, whatever was thrown. */
export function errorText(error: unknown): string {
  if (error instanceof Error) return error.message;
  if (error && typeof error === 'object' && 'message' in error) return String((error as { message: unknown }).message);
  return String(error);
}

export function formatBytes(n: number): string {
  if (n >= 1024 ** 3) return `${(n / 1024 ** 3).toFixed(2)} GiB`;
  if (n >= 1024 ** 2) return `${(n / 1024 ** 2).toFixed(1)} MiB`;
  if (n >= 1024) return `${(n / 1024).toFixed(1)} KiB`;
  return `${n} B`;
}
