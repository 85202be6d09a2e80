/**
 * The simulated hand: how fast it moves along a ground-truth curve and how it strays from it. Lengths are
 * fractions of the model's bounding-box diagonal D (so one model suits a 15 cm bunny and a 300 m terrain),
 * speeds are the study's m/s scaled by D / 2.36 m (the study rock's diagonal), times are seconds.
 */
import type { Random } from '../math/random';

/** Pointer sampling rate of the recorded freehand stroke (Hz): one sample every 1000/60 ms. */
export const SAMPLE_RATE_HZ = 60;

/** Diagonal of the study's rock model (m): speeds in m/s are scaled by D / this. */
export const STUDY_MODEL_DIAGONAL_M = 2.36;

/**
 * Mean hand speed along the curve (m/s, scaled by D / 2.36 m), drawn uniformly per stroke: the speed the
 * issue's hand model and its RDP reference figures (≈93% at a 1% tolerance) are stated for. The profile is
 * minimum jerk (slow–fast–slow), so the peak is 1.875 × the mean (0.375–1.125 m/s).
 */
export const HAND_MEAN_SPEED_MIN_M_PER_S = 0.2;
export const HAND_MEAN_SPEED_MAX_M_PER_S = 0.6;

/** RMS of the low-frequency drift, as a fraction of D: of the 3D offset vector, split equally over x, y, z. */
export const DRIFT_RMS_FRACTION = 0.005;
/** Sinusoids per axis summed into the drift, each with its own frequency, phase and weight. */
export const DRIFT_COMPONENTS = 3;
/** Frequency range of the drift's sinusoids (Hz): slow wandering of the hand, a few per stroke at most. */
export const DRIFT_FREQ_MIN_HZ = 0.15;
export const DRIFT_FREQ_MAX_HZ = 1.2;

/** Physiological tremor frequency range (Hz); one frequency per stroke, its own phase per axis. */
export const TREMOR_FREQ_MIN_HZ = 8;
export const TREMOR_FREQ_MAX_HZ = 12;
/** Peak tremor amplitude per axis as a fraction of D, drawn uniformly per stroke and axis. */
export const TREMOR_AMPLITUDE_MIN_FRACTION = 0.001;
export const TREMOR_AMPLITUDE_MAX_FRACTION = 0.002;

/** Standard deviation of the white (Gaussian) tracking noise per axis and sample, as a fraction of D. */
export const NOISE_SIGMA_FRACTION = 0.0003;

/**
 * Minimum-jerk progress: the fraction of the path covered at normalized time τ ∈ [0, 1],
 * 10τ³ − 15τ⁴ + 6τ⁵ (slow–fast–slow, zero speed and acceleration at both ends, peak speed 1.875 × mean).
 */
export function minimumJerkProgress(tau: number): number {
  const t = tau < 0 ? 0 : tau > 1 ? 1 : tau;
  return t * t * t * (10 + t * (-15 + 6 * t));
}

/** Peak speed over mean speed of the minimum-jerk profile. */
export const MINIMUM_JERK_PEAK_RATIO = 1.875;

/** One stroke's hand perturbation: drift and tremor as functions of time, plus white noise per sample. */
export class HandPerturbation {
  /** Per axis and component: amplitude (model units), angular frequency (rad/s), phase (rad). */
  private readonly drift: Float64Array;
  private readonly tremor: Float64Array;
  private readonly noiseSigma: number;

  /** Draws a stroke's perturbation parameters from `random` for a model of diagonal `modelDiagonal`. */
  constructor(random: Random, modelDiagonal: number) {
    const D = modelDiagonal;
    this.drift = new Float64Array(3 * DRIFT_COMPONENTS * 3);
    // Equal mean square per axis; within an axis, Σ a²/2 = (RMS² / 3) fixes the scale of the weights.
    const axisMeanSquare = (DRIFT_RMS_FRACTION * D) ** 2 / 3;
    for (let axis = 0; axis < 3; axis++) {
      const weights: number[] = [];
      for (let k = 0; k < DRIFT_COMPONENTS; k++) weights.push(0.5 + 0.5 * random());
      const sumSq = weights.reduce((s, w) => s + w * w, 0);
      for (let k = 0; k < DRIFT_COMPONENTS; k++) {
        const o = 3 * (axis * DRIFT_COMPONENTS + k);
        this.drift[o] = weights[k] * Math.sqrt((2 * axisMeanSquare) / sumSq);
        this.drift[o + 1] = 2 * Math.PI * uniform(random, DRIFT_FREQ_MIN_HZ, DRIFT_FREQ_MAX_HZ);
        this.drift[o + 2] = 2 * Math.PI * random();
      }
    }
    const tremorOmega = 2 * Math.PI * uniform(random, TREMOR_FREQ_MIN_HZ, TREMOR_FREQ_MAX_HZ);
    this.tremor = new Float64Array(9);
    for (let axis = 0; axis < 3; axis++) {
      this.tremor[3 * axis] = D * uniform(random, TREMOR_AMPLITUDE_MIN_FRACTION, TREMOR_AMPLITUDE_MAX_FRACTION);
      this.tremor[3 * axis + 1] = tremorOmega;
      this.tremor[3 * axis + 2] = 2 * Math.PI * random();
    }
    this.noiseSigma = NOISE_SIGMA_FRACTION * D;
  }

  /** Drift offset (model units) at time `t` (s), written to out[0..2]. */
  driftAt(t: number, out: Float64Array): void {
    for (let axis = 0; axis < 3; axis++) {
      let v = 0;
      for (let k = 0; k < DRIFT_COMPONENTS; k++) {
        const o = 3 * (axis * DRIFT_COMPONENTS + k);
        v += this.drift[o] * Math.sin(this.drift[o + 1] * t + this.drift[o + 2]);
      }
      out[axis] = v;
    }
  }

  /** Tremor offset (model units) at time `t` (s), written to out[0..2]. */
  tremorAt(t: number, out: Float64Array): void {
    for (let axis = 0; axis < 3; axis++) {
      out[axis] = this.tremor[3 * axis] * Math.sin(this.tremor[3 * axis + 1] * t + this.tremor[3 * axis + 2]);
    }
  }

  /** A fresh white-noise offset (model units), written to out[0..2]. */
  noise(random: Random, out: Float64Array): void {
    for (let axis = 0; axis < 3; axis++) out[axis] = this.noiseSigma * gaussian(random);
  }
}

/** Uniform in [lo, hi). */
export function uniform(random: Random, lo: number, hi: number): number {
  return lo + (hi - lo) * random();
}

/** Standard normal deviate (Box–Muller; one of the pair, for simplicity). */
export function gaussian(random: Random): number {
  const u = 1 - random(); // (0, 1]: log stays finite
  return Math.sqrt(-2 * Math.log(u)) * Math.cos(2 * Math.PI * random());
}
