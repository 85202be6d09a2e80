import { GCProfiler } from 'node:v8';

/**
 * The benchmark registry's vocabulary. A bench module exports `entries(options)`: a list of
 * {@link BenchEntry}; `npm run bench` (tests/bench/run.mjs) runs them in order, prints a table and
 * writes bench-results/bench.json. To add a benchmark, write a module and list it in registry.ts.
 */
export interface BenchOptions {
  /** `--quick`: smaller inputs and fewer repetitions, for checking that the benches still run. */
  quick: boolean;
  /** `--profile`: benches that can say where time goes do one extra, unmeasured, profiled run. */
  profile: boolean;
  /** `--trace`: the long-session bench records Chrome traces of its open and restore (what long tasks wait on). */
  trace?: boolean;
  /** `--gl-probe`: times slow WebGL calls (no trace, so the run is as unobserved as can be) and names them per long task. */
  glProbe?: boolean;
  /** Prints progress below the table rows (stderr, so stdout stays the table). */
  log(message: string): void;
}

export interface BenchEntry {
  /** Unique and stable across runs, so results can be compared over time. */
  name: string;
  /** A group `--only=<group>` selects exactly (other names may contain the same text, e.g. "long" in "longest"). */
  group?: string;
  /** Unit of every sample, e.g. 'ms' or 'µs/ray'. */
  unit: string;
  /** Facts about the input (triangle count, ray count, hit rate…); the runner saves them. Filled by `run` too. */
  meta: Record<string, unknown>;
  /** One number per repetition; the runner reports their median, min and max. Throw {@link BenchSkip} to skip. */
  run(): Promise<number[]>;
}

/** Thrown by an entry that cannot run here (no browser, a build failed…); the runner records the reason. */
export class BenchSkip extends Error {
  override name = 'BenchSkip';
}

/** Memoizes an async computation shared by several entries (a generated mesh, a set of browser runs). */
export function once<T>(compute: () => Promise<T>): () => Promise<T> {
  let promise: Promise<T> | null = null;
  return () => {
    promise ??= compute();
    return promise;
  };
}

export function median(samples: readonly number[]): number {
  const sorted = [...samples].sort((a, b) => a - b);
  const mid = sorted.length >> 1;
  return sorted.length % 2 ? sorted[mid] : (sorted[mid - 1] + sorted[mid]) / 2;
}

/** Asks V8 to collect garbage between measurements when Node runs with --expose-gc (run.mjs does). */
export function collectGarbage(): void {
  (globalThis as { gc?: () => void }).gc?.();
}

/**
 * Memory over one pass of `frames` frames: heapUsed growth before collecting (`heapGrowthBytes`;
 * V8's own collections during the pass, counted in `gcRunsDuringFrames`, hide garbage from it),
 * after a full collection (`heapRetainedBytes`, what the frames keep), and the bytes allocated per
 * frame (`allocatedBytesPerFrame`: the growth plus what each collection during the pass freed,
 * from node:v8's GCProfiler).
 */
export function measureHeap(pass: () => unknown, frames: number): Record<string, number | boolean> {
  const exposed = typeof (globalThis as { gc?: unknown }).gc === 'function';
  collectGarbage();
  const profiler = new GCProfiler();
  const before = process.memoryUsage().heapUsed;
  profiler.start();
  pass();
  const after = process.memoryUsage().heapUsed;
  const { statistics } = profiler.stop();
  let freed = 0;
  for (const s of statistics) freed += s.beforeGC.heapStatistics.usedHeapSize - s.afterGC.heapStatistics.usedHeapSize;
  collectGarbage();
  const retained = process.memoryUsage().heapUsed;
  return {
    gcExposed: exposed,
    heapGrowthBytes: after - before,
    gcRunsDuringFrames: statistics.length,
    heapRetainedBytes: retained - before,
    allocatedBytesPerFrame: Math.round((after - before + freed) / frames),
  };
}
