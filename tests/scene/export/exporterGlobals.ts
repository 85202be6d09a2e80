import { afterAll, beforeAll } from 'vitest';
import { encodePng } from '../../helpers/png';

/** GLTFExporter reads its Blob back with FileReader, which Node lacks: a minimal one (idempotent). */
export function installFileReader(): void {
  if (typeof globalThis.FileReader !== 'undefined') return;
  class NodeFileReader {
    result: ArrayBuffer | string | null = null;
    onloadend: (() => void) | null = null;
    readAsArrayBuffer(blob: Blob): void {
      void blob.arrayBuffer().then((buffer) => {
        this.result = buffer;
        this.onloadend?.();
      });
    }
  }
  (globalThis as { FileReader?: unknown }).FileReader = NodeFileReader;
}

/**
 * For the tests of the enclosing `describe`: a minimal OffscreenCanvas (and ImageData) so GLTFExporter can
 * write DataTextures in Node, as PNG through the test helper's encoder. It refuses to flip (the export's data
 * textures are written with flipY false) and draws no images (Node has no image textures).
 */
export function useCanvasStandIn(): void {
  const saved: Record<string, unknown> = {};
  beforeAll(() => {
    saved.OffscreenCanvas = (globalThis as Record<string, unknown>).OffscreenCanvas;
    saved.ImageData = (globalThis as Record<string, unknown>).ImageData;
    class StandInImageData {
      constructor(
        readonly data: Uint8ClampedArray,
        readonly width: number,
        readonly height: number,
      ) {}
    }
    class StandInCanvas {
      image: StandInImageData | null = null;
      constructor(
        public width: number,
        public height: number,
      ) {}
      getContext() {
        return {
          translate: () => {
            throw new Error('the bake must not be flipped by the exporter');
          },
          scale: () => {},
          putImageData: (image: StandInImageData) => {
            this.image = image;
          },
        };
      }
      async convertToBlob() {
        const image = this.image!;
        return new Blob([encodePng(image.width, image.height, new Uint8Array(image.data)) as Uint8Array<ArrayBuffer>]);
      }
    }
    Object.assign(globalThis, { OffscreenCanvas: StandInCanvas, ImageData: StandInImageData });
  });
  afterAll(() => Object.assign(globalThis, saved));
}
