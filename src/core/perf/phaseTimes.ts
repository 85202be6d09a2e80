/**
 * Always-on timers of the app's main-thread phases (a render, a paint-replay slice, a document load…), read by the
 * benchmarks through the QA handle. They exist because the long-session bench's one long task (≈ 0.55 s) shows only
 * when nothing external watches the page: a trace, a CPU profile, a WebGL wrapper and even long-animation-frame
 * attribution each make it vanish. Two `performance.now()` per phase change the page's pacing far less.
 *
 * Per phase: count, total and longest. Every phase of at least `ringMinMs` also goes into a ring of recent ones
 * (phase, start, duration on the page clock), so that a long task seen by a `longtask` observer can be matched to the
 * phases that ran inside it. Allocation-free: typed arrays, fixed size.
 *
 * The coarse phases ({@link HEAP_SAMPLED}, none per frame) also note the JS heap's change across them where the page
 * can read it (`performance.memory`; precise with Chromium's `--enable-precise-memory-info`): a phase that ends with
 * less heap than it began with had a garbage collection inside it.
 */

/**
 * The phases timed, outermost first where they nest (a frame holds a render; a render holds a live stroke's stamp
 * draws). Work resumed after a frame (`Viewer.nextFrame` waiters: replay slices, preparation) runs in microtasks after
 * the `frame` phase has ended: it has phases of its own.
 */
export const PHASE_NAMES = [
  /** `Viewer.tick`, one animation frame's callback (XR work, render). */
  'frame',
  /** `Viewer.renderNow`: three's render of the scene. */
  'render',
  /** A slice of a sliced paint replay (PaintSync.runReplays), checkpoints included. */
  'replaySlice',
  /** The synchronous part of a repaint (plans, checkpoint restores, a short replay in full). */
  'replayPlan',
  /** Three's first-use queries of a program (link status, logs, uniforms), `finishFirstUse`. */
  'firstUse',
  /** A copy of a layer's paint kept as a checkpoint. */
  'checkpoint',
  /** One raw stamp draw (RawStampPass.draw): uniforms, the nearby triangles' upload, the draw call. */
  'stampDraw',
  /** The nearby triangles' index upload inside a stamp draw. */
  'stampUpload',
  /** Finishing the paint's programs and surface captures once the GPU is idle (PaintEngine.prepareReplay). */
  'paintPrepare',
  /** `DrawingDocument.load` of an opened session file or a restored autosave, listeners included. */
  'documentLoad',
  /** The drawing panel's and layer list's refresh after a change. */
  'uiRefresh',
  /** A slice of decoding a stored drawing (autosave restore). */
  'restoreDecode',
  /** The autosave's main-thread part of a write (encoding the document for IndexedDB). */
  'autosaveEncode',
  /** The model's GPU upload, per step. */
  'modelUpload',
] as const;

export type PhaseName = (typeof PHASE_NAMES)[number];

/** The phases whose heap change is noted: a few per second at most (reading the heap allocates in Chromium). */
export const HEAP_SAMPLED: ReadonlySet<PhaseName> = new Set<PhaseName>([
  'replaySlice',
  'replayPlan',
  'checkpoint',
  'documentLoad',
  'restoreDecode',
  'autosaveEncode',
]);

const PHASE_INDEX = Object.fromEntries(PHASE_NAMES.map((name, i) => [name, i])) as Record<PhaseName, number>;

export interface PhaseSummary {
  name: PhaseName;
  count: number;
  totalMs: number;
  longestMs: number;
  /** Page-clock start of the longest one. */
  longestAt: number;
}

/** One recent phase of at least the ring's threshold. */
export interface PhaseEntry {
  name: PhaseName;
  start: number;
  ms: number;
  /** The JS heap's change across it in bytes (negative: a collection ran inside it); absent where not read. */
  heapDelta?: number;
}

export interface PhaseTimesSnapshot {
  phases: PhaseSummary[];
  /** Oldest first. */
  recent: PhaseEntry[];
  ringMinMs: number;
}

export interface PhaseTimesOptions {
  /** Phases at least this long go into the ring of recent ones. */
  ringMinMs?: number;
  ringSize?: number;
  now?: () => number;
  /** The JS heap in use, in bytes, or null where the page cannot read it. */
  heapBytes?: () => number | null;
}

const RING_FIELDS = 4;

export class PhaseTimes {
  private readonly count = new Float64Array(PHASE_NAMES.length);
  private readonly total = new Float64Array(PHASE_NAMES.length);
  private readonly longest = new Float64Array(PHASE_NAMES.length);
  private readonly longestAt = new Float64Array(PHASE_NAMES.length);
  private readonly ring: Float64Array;
  private readonly ringSize: number;
  private ringNext = 0;
  private ringFilled = 0;
  private readonly ringMinMs: number;
  private readonly heapAtStart = new Float64Array(PHASE_NAMES.length).fill(Number.NaN);
  private readonly heapBytes: () => number | null;
  readonly now: () => number;

  constructor(options: PhaseTimesOptions = {}) {
    this.ringMinMs = options.ringMinMs ?? 16;
    this.ringSize = Math.max(1, Math.floor(options.ringSize ?? 4096));
    this.ring = new Float64Array(this.ringSize * RING_FIELDS);
    this.now = options.now ?? (() => performance.now());
    this.heapBytes = options.heapBytes ?? (() => null);
  }

  /** The page-clock time the phase `name` starts at: pass it to {@link end} (phases of one name do not nest). */
  start(name: PhaseName): number {
    if (HEAP_SAMPLED.has(name)) this.heapAtStart[PHASE_INDEX[name]] = this.heapBytes() ?? Number.NaN;
    return this.now();
  }

  /** Records a phase that began at `startedAt` (from {@link start}) and ends now; returns its milliseconds. */
  end(name: PhaseName, startedAt: number): number {
    const ms = this.now() - startedAt;
    const i = PHASE_INDEX[name];
    this.count[i]++;
    this.total[i] += ms;
    if (ms > this.longest[i]) {
      this.longest[i] = ms;
      this.longestAt[i] = startedAt;
    }
    let heapDelta = Number.NaN;
    if (!Number.isNaN(this.heapAtStart[i])) {
      heapDelta = (this.heapBytes() ?? Number.NaN) - this.heapAtStart[i];
      this.heapAtStart[i] = Number.NaN;
    }
    if (ms >= this.ringMinMs) {
      const at = this.ringNext * RING_FIELDS;
      this.ring[at] = i;
      this.ring[at + 1] = startedAt;
      this.ring[at + 2] = ms;
      this.ring[at + 3] = heapDelta;
      this.ringNext = (this.ringNext + 1) % this.ringSize;
      this.ringFilled = Math.min(this.ringFilled + 1, this.ringSize);
    }
    return ms;
  }

  /** Times `run` as the phase `name` (for code off the per-frame path: it allocates a closure at the call site). */
  time<T>(name: PhaseName, run: () => T): T {
    const started = this.start(name);
    try {
      return run();
    } finally {
      this.end(name, started);
    }
  }

  snapshot(): PhaseTimesSnapshot {
    const phases = PHASE_NAMES.map((name, i) => ({
      name,
      count: this.count[i],
      totalMs: this.total[i],
      longestMs: this.longest[i],
      longestAt: this.longestAt[i],
    }));
    const recent: PhaseEntry[] = [];
    const first = (this.ringNext - this.ringFilled + this.ringSize) % this.ringSize;
    for (let k = 0; k < this.ringFilled; k++) {
      const at = ((first + k) % this.ringSize) * RING_FIELDS;
      const entry: PhaseEntry = { name: PHASE_NAMES[this.ring[at]], start: this.ring[at + 1], ms: this.ring[at + 2] };
      if (!Number.isNaN(this.ring[at + 3])) entry.heapDelta = this.ring[at + 3];
      recent.push(entry);
    }
    return { phases, recent, ringMinMs: this.ringMinMs };
  }

  reset(): void {
    this.count.fill(0);
    this.total.fill(0);
    this.longest.fill(0);
    this.longestAt.fill(0);
    this.heapAtStart.fill(Number.NaN);
    this.ringNext = 0;
    this.ringFilled = 0;
  }
}

/** The page's JS heap in use where Chromium tells it (`performance.memory`, non-standard), else null. */
function pageHeapBytes(): number | null {
  const memory = (globalThis.performance as { memory?: { usedJSHeapSize: number } } | undefined)?.memory;
  return memory ? memory.usedJSHeapSize : null;
}

/** The app's timers (one page, one main thread). */
export const phaseTimes = new PhaseTimes({ heapBytes: pageHeapBytes });

/**
 * The phases of `entries` that overlap the window [start, start + ms], each clipped to it, and the window's time that
 * no outermost phase covers (where the task spent it outside every timed phase: style, layout, GC between phases…).
 */
export function phasesWithin(
  entries: readonly PhaseEntry[],
  start: number,
  ms: number,
): { inside: PhaseEntry[]; uncoveredMs: number } {
  const end = start + ms;
  const inside = entries
    .filter((e) => e.start < end && e.start + e.ms > start)
    .sort((a, b) => a.start - b.start || b.ms - a.ms);
  let covered = 0;
  let reach = start;
  for (const e of inside) {
    const from = Math.max(e.start, reach);
    const to = Math.min(e.start + e.ms, end);
    if (to > from) covered += to - from;
    reach = Math.max(reach, to);
  }
  return { inside, uncoveredMs: Math.max(0, ms - covered) };
}
