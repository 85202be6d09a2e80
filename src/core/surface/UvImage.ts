/**
 * A colour texture as feature following reads it: RGBA8 sRGB, in the mesh's UV layout — texel (x, y) covers
 * u ∈ [x/W, (x+1)/W), v ∈ [y/H, (y+1)/H), i.e. row 0 at v = 0, any flipY already applied. Wrapping is repeat.
 */
export interface UvImage {
  width: number;
  height: number;
  data: Uint8Array | Uint8ClampedArray;
  /** Where it came from, for messages. */
  name: string;
}
