import type { GLTFLoaderPlugin, GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { yieldToMain } from '../scheduling';

interface BufferViewDef {
  buffer?: number;
  byteOffset?: number;
  byteLength?: number;
}

/**
 * How GLTFLoader gets a glTF's buffer views, without stalling the main thread:
 *
 * - **A GLB's BIN chunk is never copied whole.** Given a GLB, GLTFLoader copies its BIN chunk into a buffer of its
 *   own (`slice`: 66–83 ms at 26.8 MB on the CI VM) and then copies every view out of that. loadModel hands it the
 *   JSON that the preflight parsed instead, with this plugin: each view of the GLB's buffer is copied straight out
 *   of the file's bytes (the same bytes GLTFLoader would copy; the preflight checked every range). Only what asks
 *   for the buffer itself (a meshopt view's compressed bytes) gets the whole chunk, copied then.
 * - **Views of a few MB get a task each**: at 1 M triangles their copies are ~40 MB, ~0.1 s of main thread in the
 *   promise callbacks of one task otherwise.
 *
 * Views of extensions (meshopt) stay with their plugins, which GLTFLoader registers before this one.
 */
export class BufferViewsInTasksPlugin implements GLTFLoaderPlugin {
  readonly name = 'D2V_buffer_views_in_tasks';

  /** `glbBin`: the GLB's BIN chunk (a view into the file's bytes), or null for a .gltf. */
  constructor(
    private readonly parser: GLTFParser,
    private readonly glbBin: Uint8Array | null = null,
  ) {}

  beforeRoot(): null {
    const bin = this.glbBin;
    if (!bin) return null;
    // GLTFLoader reads a GLB's buffer 0 from this extension object, which it makes itself only when given the GLB.
    let whole: ArrayBuffer | null = null;
    this.parser.extensions.KHR_binary_glTF = {
      name: 'KHR_binary_glTF',
      get body(): ArrayBuffer {
        whole ??= bin.slice().buffer;
        return whole;
      },
    };
    return null;
  }

  loadBufferView(index: number): Promise<ArrayBuffer> | null {
    const view = this.parser.json.bufferViews?.[index] as BufferViewDef | undefined;
    if (!view) return null;
    const inBin = this.glbBin !== null && (view.buffer ?? 0) === 0 && this.parser.json.buffers?.[0]?.uri === undefined;
    const big = (view.byteLength ?? 0) >= SPLIT_BYTES;
    if (!inBin && !big) return null;
    const load = (): Promise<ArrayBuffer> =>
      inBin ? Promise.resolve(this.copyFromBin(view)) : (this.parser.loadBufferView(index) as Promise<ArrayBuffer>);
    return big ? yieldToMain().then(load) : load();
  }

  /** The view's bytes, as GLTFLoader's own `slice` of the chunk gives them (clamped to the chunk). */
  private copyFromBin(view: BufferViewDef): ArrayBuffer {
    const bin = this.glbBin!;
    const start = Math.min(view.byteOffset ?? 0, bin.byteLength);
    const end = Math.min(start + (view.byteLength ?? 0), bin.byteLength);
    return bin.buffer.slice(bin.byteOffset + start, bin.byteOffset + end) as ArrayBuffer;
  }
}

/** Smaller views are copied in the task that asks for them: their copies cost well under 10 ms. */
const SPLIT_BYTES = 1 << 20;
