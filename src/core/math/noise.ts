import { createRandom } from './random';

/**
 * Seeded 3D gradient noise (Perlin's improved noise, 2002) and fractal sums of it, for the
 * generated rock's relief and colour. Output of {@link GradientNoise3.sample} lies in about [-1, 1].
 */
export class GradientNoise3 {
  private readonly perm = new Uint8Array(512);

  constructor(seed: number) {
    const random = createRandom(seed);
    const p = new Uint8Array(256);
    for (let i = 0; i < 256; i++) p[i] = i;
    for (let i = 255; i > 0; i--) {
      const j = Math.floor(random() * (i + 1));
      const t = p[i];
      p[i] = p[j];
      p[j] = t;
    }
    for (let i = 0; i < 512; i++) this.perm[i] = p[i & 255];
  }

  sample(x: number, y: number, z: number): number {
    const perm = this.perm;
    const fx = Math.floor(x);
    const fy = Math.floor(y);
    const fz = Math.floor(z);
    const X = fx & 255;
    const Y = fy & 255;
    const Z = fz & 255;
    x -= fx;
    y -= fy;
    z -= fz;
    const u = fade(x);
    const v = fade(y);
    const w = fade(z);
    const A = perm[X] + Y;
    const AA = perm[A] + Z;
    const AB = perm[A + 1] + Z;
    const B = perm[X + 1] + Y;
    const BA = perm[B] + Z;
    const BB = perm[B + 1] + Z;
    return lerp(
      w,
      lerp(
        v,
        lerp(u, grad(perm[AA], x, y, z), grad(perm[BA], x - 1, y, z)),
        lerp(u, grad(perm[AB], x, y - 1, z), grad(perm[BB], x - 1, y - 1, z)),
      ),
      lerp(
        v,
        lerp(u, grad(perm[AA + 1], x, y, z - 1), grad(perm[BA + 1], x - 1, y, z - 1)),
        lerp(u, grad(perm[AB + 1], x, y - 1, z - 1), grad(perm[BB + 1], x - 1, y - 1, z - 1)),
      ),
    );
  }

  /** Fractal Brownian motion: `octaves` layers, each at twice the frequency and half the amplitude. */
  fbm(x: number, y: number, z: number, octaves: number): number {
    let sum = 0;
    let amplitude = 1;
    let norm = 0;
    for (let o = 0; o < octaves; o++) {
      sum += amplitude * this.sample(x, y, z);
      norm += amplitude;
      amplitude *= 0.5;
      // The odd offsets keep octaves from lining up at the lattice origin.
      x = x * 2.03 + 17.1;
      y = y * 2.03 + 3.7;
      z = z * 2.03 + 11.3;
    }
    return sum / norm;
  }
}

function fade(t: number): number {
  return t * t * t * (t * (t * 6 - 15) + 10);
}

function lerp(t: number, a: number, b: number): number {
  return a + t * (b - a);
}

function grad(hash: number, x: number, y: number, z: number): number {
  const h = hash & 15;
  const u = h < 8 ? x : y;
  const v = h < 4 ? y : h === 12 || h === 14 ? x : z;
  return ((h & 1) === 0 ? u : -u) + ((h & 2) === 0 ? v : -v);
}
