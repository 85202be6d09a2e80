/** Where a command prints: stdout for results (tables, JSON), stderr for warnings. One line per call. */
export interface CliOutput {
  out(text: string): void;
  err(text: string): void;
}
