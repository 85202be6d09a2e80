/**
 * Node lacks the DOM's ProgressEvent, which three's FileLoader constructs while it reads a resource (a
 * glTF's external .bin, given as a companion file). Only the fields FileLoader sets. Same shim as the
 * tests' setup file, which the CLI cannot import.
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

export {};
