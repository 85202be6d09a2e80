/**
 * Seeded pseudo-random numbers, so that generated models, test corpora and benchmarks are
 * reproducible bit for bit. mulberry32 (Tommy Ettinger's public-domain generator): 32-bit state,
 * good enough statistics for geometry and noise, and fast.
 */
export type Random = () => number;

/** Returns a generator of uniform numbers in [0, 1) for the given 32-bit seed. */
export function createRandom(seed: number): Random {
  let state = seed >>> 0;
  return () => {
    state = (state + 0x6d2b79f5) >>> 0;
    let t = state;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
