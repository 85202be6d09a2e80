import type { PaintReadback } from '../../../src/scene/export/bakePaint';

/** One painted texel, written as the paint engine's readback holds it: premultiplied linear RGBA8. */
export interface PaintedTexel {
  meshIndex: number;
  layerId: string;
  u: number;
  v: number;
  rgba: [number, number, number, number];
}

/**
 * A paint engine's readback without a GPU: `size`-square layers whose texels are transparent except the given
 * ones, placed as the engine's render targets are (column ⌊u·size⌋, row ⌊v·size⌋ counted from v = 0). The
 * display is the layers stacked (the last texel written wins). `glRenderer` is null: no textures can be read.
 */
export function fakePaint(size: number, paintable: boolean[], texels: PaintedTexel[]): PaintReadback {
  const layers = new Map<string, Uint8Array>();
  const display = new Map<number, Uint8Array>();
  const at = (u: number, v: number) => (Math.floor(v * size) * size + Math.floor(u * size)) * 4;
  for (const t of texels) {
    const key = `${t.meshIndex}/${t.layerId}`;
    const layer = layers.get(key) ?? new Uint8Array(size * size * 4);
    layer.set(t.rgba, at(t.u, t.v));
    layers.set(key, layer);
    const shown = display.get(t.meshIndex) ?? new Uint8Array(size * size * 4);
    shown.set(t.rgba, at(t.u, t.v));
    display.set(t.meshIndex, shown);
  }
  return {
    sizeOf: (meshIndex) => (paintable[meshIndex] ? size : 0),
    readLayer(meshIndex, layerId) {
      if (!paintable[meshIndex]) return null;
      return { size, pixels: layers.get(`${meshIndex}/${layerId}`) ?? new Uint8Array(size * size * 4) };
    },
    readDisplay(meshIndex) {
      if (!paintable[meshIndex]) return null;
      return { size, pixels: display.get(meshIndex) ?? new Uint8Array(size * size * 4) };
    },
    glRenderer: null,
  };
}

/** RGBA of pixel (x, y) of a decoded image, y counted from the top. */
export function pixelAt(image: { width: number; pixels: Uint8Array }, x: number, y: number): number[] {
  const o = (y * image.width + x) * 4;
  return [...image.pixels.subarray(o, o + 4)];
}
