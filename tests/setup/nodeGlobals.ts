/**
 * Node lacks the DOM's ProgressEvent, which three's FileLoader constructs while it streams a
 * resource (an external .bin or .mtl in the loader tests). Only the fields FileLoader sets.
 */
if (typeof globalThis.ProgressEvent === 'undefined') {
  class NodeProgressEvent extends Event {
    readonly lengthComputable: boolean;
    readonly loaded: number;
    readonly total: number;
    constructor(type: string, init: { lengthComputable?: boolean; loaded?: number; total?: number } = {}) {
      super(type);
      this.lengthComputable = init.lengthComputable ?? false;
      this.loaded = init.loaded ?? 0;
      this.total = init.total ?? 0;
    }
  }
  (globalThis as { ProgressEvent?: unknown }).ProgressEvent = NodeProgressEvent;
}
