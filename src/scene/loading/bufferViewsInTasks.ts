import type { GLTFLoaderPlugin, GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { yieldToMain } from '../scheduling';

/**
 * GLTFLoader copies each buffer view out of the binary chunk (`slice`) in promise callbacks of one task:
 * at 1M triangles ~40 MB of copies, ~0.1 s of main thread under the parse. This plugin gives each view
 * of a few MB its own task; the copy itself is GLTFLoader's own (`parser.loadBufferView`), unchanged.
 * Views of extensions (meshopt) stay with their plugins, which run before this one.
 */
export class BufferViewsInTasksPlugin implements GLTFLoaderPlugin {
  readonly name = 'D2V_buffer_views_in_tasks';

  constructor(private readonly parser: GLTFParser) {}

  loadBufferView(index: number): Promise<ArrayBuffer> | null {
    const view = this.parser.json.bufferViews?.[index] as { byteLength?: number } | undefined;
    if (!view || !((view.byteLength ?? 0) >= SPLIT_BYTES)) return null;
    return yieldToMain().then(() => this.parser.loadBufferView(index) as Promise<ArrayBuffer>);
  }
}

/** Smaller views are copied in the task that asks for them: their copies cost well under 10 ms. */
const SPLIT_BYTES = 1 << 20;
