import type * as NodeFs from 'node:fs';
import type * as NodeModule from 'node:module';
import createXatlasModule, { type XatlasModule } from 'xatlas-web';
import { withEmbindWithoutEval } from './embindWithoutEval';

/**
 * Loads xatlas (the npm package `xatlas-web`, an Emscripten build that bundles its WebAssembly,
 * so nothing comes from a CDN). The .wasm is compiled once; every atlas job gets a fresh instance
 * from it, because the build never frees its input and output buffers (dropping the instance
 * frees its whole heap).
 *
 * In the surface worker the app fetches the .wasm that Vite emits (`?url` import) and hands it to
 * `setXatlasWasm` before the first job. In Node (Vitest) the file is read from node_modules.
 */
let compiled: WebAssembly.Module | null = null;
let unavailable: string | null = null;

export function setXatlasWasm(module: WebAssembly.Module): void {
  compiled = module;
  unavailable = null;
}

/** Records why the .wasm could not be loaded; `createXatlasInstance` then throws with it. */
export function setXatlasUnavailable(reason: string): void {
  unavailable = reason;
}

/** Compiles the .wasm from a fetch response or its bytes and keeps it for `createXatlasInstance`. */
export async function loadXatlasWasm(source: Response | PromiseLike<Response> | ArrayBuffer): Promise<void> {
  if (source instanceof ArrayBuffer) {
    setXatlasWasm(await WebAssembly.compile(source));
    return;
  }
  const response = await source;
  if (!response.ok) throw new Error(`xatlas-web.wasm could not be loaded (HTTP ${response.status})`);
  setXatlasWasm(await WebAssembly.compile(await response.arrayBuffer()));
}

/** Whether an instance can be created (the .wasm was given, or can be read from disk in Node). */
export function xatlasAvailable(): boolean {
  if (!compiled) compiled = compileFromNodeModules();
  return compiled !== null;
}

/** A new, independent xatlas instance, created synchronously from the compiled module. */
export function createXatlasInstance(): XatlasModule {
  if (!xatlasAvailable() || !compiled) throw new Error(unavailable ?? 'the xatlas WebAssembly module is not loaded');
  const wasm = compiled;
  // The build recognises only windows and classic workers: it looks for importScripts and
  // self.location while it initialises, and for nothing else once we instantiate it ourselves.
  // Module workers have both; Node has neither, so stand-ins exist for the synchronous call only.
  const scope = globalThis as Record<string, unknown>;
  const added: string[] = [];
  if (typeof scope.importScripts !== 'function') {
    scope.importScripts = () => {};
    added.push('importScripts');
  }
  if (typeof scope.self !== 'object' || scope.self === null) {
    scope.self = { location: { href: '' } };
    added.push('self');
  }
  try {
    // Its embind glue would build functions with `new Function`, which the app's CSP forbids.
    const instance = withEmbindWithoutEval(() =>
      createXatlasModule({
        instantiateWasm(imports, receiveInstance) {
          const created = new WebAssembly.Instance(wasm, imports);
          receiveInstance(created);
          return created.exports;
        },
        print() {},
        printErr() {},
      }),
    );
    if (typeof instance.createAtlas !== 'function') throw new Error('xatlas did not initialise synchronously');
    return instance;
  } finally {
    for (const key of added) delete scope[key];
  }
}

/** Node only (tests run the surface job inline): read the .wasm next to the package's script. */
function compileFromNodeModules(): WebAssembly.Module | null {
  const getBuiltinModule = (globalThis as { process?: { getBuiltinModule?: (id: string) => unknown } }).process
    ?.getBuiltinModule;
  if (typeof getBuiltinModule !== 'function') return null;
  const fs = getBuiltinModule('node:fs') as typeof NodeFs;
  const { createRequire } = getBuiltinModule('node:module') as typeof NodeModule;
  const path = createRequire(import.meta.url).resolve('xatlas-web/dist/xatlas-web.wasm');
  return new WebAssembly.Module(fs.readFileSync(path));
}
