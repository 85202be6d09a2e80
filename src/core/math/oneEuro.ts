/**
 * The One-Euro filter (Casiez, Roussel & Vogel, CHI 2012): a first-order low-pass whose cutoff rises with
 * the signal's speed, so a still pointer is steady (low cutoff removes jitter) and a fast one lags little
 * (high cutoff). Used on XR target rays, whose angular jitter a hand ray amplifies at the model's distance.
 *
 *   cutoff = minCutoffHz + beta · |filtered derivative|,   α(cutoff) = 1 / (1 + 1 / (2π · cutoff · dt))
 *
 * One instance filters a fixed number of channels (3 for a point or a direction); the speed is the norm of
 * the channels' derivative, so the cutoff is the same for all of them (no per-axis distortion). Nothing
 * allocates after construction.
 */
export interface OneEuroSettings {
  /** Cutoff at rest, Hz: lower is steadier and laggier. */
  minCutoffHz: number;
  /** Cutoff increase per unit of speed (per channel unit per second). */
  beta: number;
  /** Cutoff of the derivative's own low-pass, Hz. @default 1 */
  derivativeCutoffHz?: number;
}

/** The time of a sample, ms. An object, not a number argument: V8 boxes doubles passed to calls. */
export interface OneEuroClock {
  nowMs: number;
}

export class OneEuroFilter {
  readonly value: Float64Array;
  private readonly derivative: Float64Array;
  private lastTimeMs = Number.NaN;

  constructor(
    readonly channels: number,
    public settings: OneEuroSettings,
  ) {
    this.value = new Float64Array(channels);
    this.derivative = new Float64Array(channels);
  }

  /** Forgets the history: the next sample passes through unfiltered. */
  reset(): void {
    this.lastTimeMs = Number.NaN;
    this.derivative.fill(0);
  }

  /**
   * Filters one sample (read from `input` at `offset`, `channels` values) taken at `clock.nowMs`; the result is
   * in {@link value}. A sample at the same or an earlier time than the last one replaces nothing but the value.
   */
  filter(input: ArrayLike<number>, clock: OneEuroClock, offset = 0): Float64Array {
    const timeMs = clock.nowMs;
    const n = this.channels;
    const v = this.value;
    const dt = (timeMs - this.lastTimeMs) / 1000;
    if (!(dt > 0)) {
      // First sample (or a clock that did not advance): take it as it is.
      if (Number.isNaN(this.lastTimeMs)) for (let i = 0; i < n; i++) v[i] = input[offset + i];
      this.lastTimeMs = Number.isNaN(this.lastTimeMs) ? timeMs : this.lastTimeMs;
      return v;
    }
    this.lastTimeMs = timeMs;
    const d = this.derivative;
    // α = 1 / (1 + τ/dt), τ = 1 / (2π·cutoff); written out here (a helper's return value would be boxed).
    const ad = 1 / (1 + 1 / (2 * Math.PI * (this.settings.derivativeCutoffHz ?? 1) * dt));
    let speed2 = 0;
    for (let i = 0; i < n; i++) {
      const raw = (input[offset + i] - v[i]) / dt;
      d[i] += ad * (raw - d[i]);
      speed2 += d[i] * d[i];
    }
    const cutoff = this.settings.minCutoffHz + this.settings.beta * Math.sqrt(speed2);
    const a = 1 / (1 + 1 / (2 * Math.PI * cutoff * dt));
    for (let i = 0; i < n; i++) v[i] += a * (input[offset + i] - v[i]);
    return v;
  }
}
