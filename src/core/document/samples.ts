/**
 * The recorded points of a freehand stroke, as a growable struct-of-arrays in one Float64Array,
 * so that appending a sample in the per-frame path allocates nothing (capacity doubles rarely).
 * Doubles, because scans far from the origin (georeferenced) lose millimetres in float32.
 *
 * Every coordinate is in model space: the model file's own coordinates and units.
 */
export const SAMPLE_STRIDE = 19;

/** Field offsets within one sample. */
export const S = {
  /** Surface point, model space. */
  px: 0,
  py: 1,
  pz: 2,
  /** Unit surface normal, model space, facing the pointer. */
  nx: 3,
  ny: 4,
  nz: 5,
  /** Texture coordinate of the point (NaN when the mesh has none). */
  u: 6,
  v: 7,
  /** Pointer ray, model space: origin and unit direction. */
  ox: 8,
  oy: 9,
  oz: 10,
  dx: 11,
  dy: 12,
  dz: 13,
  /** Milliseconds since the stroke started. */
  t: 14,
  /** 0..1; 0.5 when the device reports none. */
  pressure: 15,
  /** Index of the mesh in the model's mesh list, and BVH-ordered triangle index in it. */
  mesh: 16,
  face: 17,
  /** 1 for points inserted by gap filling along the surface, 0 for measured samples. */
  filled: 18,
} as const;

export class SampleBuffer {
  private data: Float64Array;
  private size = 0;

  constructor(initialCapacity = 1024) {
    this.data = new Float64Array(Math.max(1, initialCapacity) * SAMPLE_STRIDE);
  }

  get length(): number {
    return this.size;
  }

  /** The raw storage; valid up to `length * SAMPLE_STRIDE`. Do not keep across appends. */
  get raw(): Float64Array {
    return this.data;
  }

  /** Reserves one sample and returns its base offset into {@link raw}; the caller fills every field. */
  appendSlot(): number {
    if ((this.size + 1) * SAMPLE_STRIDE > this.data.length) {
      const grown = new Float64Array(this.data.length * 2);
      grown.set(this.data);
      this.data = grown;
    }
    const base = this.size * SAMPLE_STRIDE;
    this.size++;
    return base;
  }

  get(i: number, field: number): number {
    return this.data[i * SAMPLE_STRIDE + field];
  }

  /** Drops samples from `length` on (used when a gesture is cancelled part-way). */
  truncate(length: number): void {
    this.size = Math.min(this.size, Math.max(0, length));
  }

  /** A compact, independent copy (what a finished stroke keeps in the document). */
  toArray(): Float64Array {
    return this.data.slice(0, this.size * SAMPLE_STRIDE);
  }

  static from(array: Float64Array): SampleBuffer {
    const b = new SampleBuffer(Math.ceil(array.length / SAMPLE_STRIDE) + 1);
    b.data.set(array);
    b.size = Math.floor(array.length / SAMPLE_STRIDE);
    return b;
  }
}
