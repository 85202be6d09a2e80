import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import vm from 'node:vm';
import { encodeToKTX2 } from 'ktx2-encoder';
import { afterEach, describe, expect, it } from 'vitest';
import createXatlasModule from 'xatlas-web';
import { EVAL_FREE_FUNCTION_PRELUDE, withEmbindWithoutEval } from '../../src/workers/embindWithoutEval';
import { generateUVAtlas } from '../../src/workers/uvAtlas';
import { createXatlasInstance } from '../../src/workers/xatlasRuntime';
import { icosphere } from '../helpers/meshes';

const scope = globalThis as { Function: FunctionConstructor };
const realFunction = scope.Function;

/** Stands in for a CSP without 'unsafe-eval': any code built from a string throws, as in the browser. */
function forbidEval(): void {
  const forbidden = function forbidden(...source: string[]) {
    throw new EvalError(`code generation from strings is forbidden (Function(${source.slice(0, -1).join(', ')}))`);
  };
  forbidden.prototype = realFunction.prototype;
  scope.Function = forbidden as unknown as FunctionConstructor;
}

afterEach(() => {
  scope.Function = realFunction;
});

describe('xatlas without eval (the CSP forbids it)', () => {
  it('initialises and makes an atlas while building functions from strings throws', () => {
    const sphere = icosphere(3);
    forbidEval();
    const atlas = generateUVAtlas(sphere.positions, sphere.index);
    expect(scope.Function).not.toBe(realFunction);
    scope.Function = realFunction;
    expect(atlas.index.length).toBe(sphere.index.length);
    expect(atlas.uvs.length).toBe(2 * atlas.vertexMap.length);
    expect(atlas.uvs.some((x) => x > 0)).toBe(true);
  });

  it('the glue without the stand-in does build functions from strings (so the test above proves something)', async () => {
    const wasm = await WebAssembly.compile(
      readFileSync(createRequire(import.meta.url).resolve('xatlas-web/dist/xatlas-web.wasm')),
    );
    const stand = globalThis as Record<string, unknown>;
    const hadSelf = 'self' in stand;
    stand.importScripts = () => {};
    if (!hadSelf) stand.self = { location: { href: '' } };
    forbidEval();
    try {
      expect(() =>
        createXatlasModule({
          instantiateWasm(imports, receive) {
            const created = new WebAssembly.Instance(wasm, imports);
            receive(created);
            return created.exports;
          },
          print() {},
          printErr() {},
        }),
      ).toThrow(/code generation from strings is forbidden \(Function\(body\)\)/);
    } finally {
      delete stand.importScripts;
      if (!hadSelf) delete stand.self;
    }
  });

  it('bound functions keep embind checks: a wrong argument count throws its BindingError', () => {
    forbidEval();
    const xatlas = createXatlasInstance();
    const createMesh = xatlas.createMesh as unknown as (...args: unknown[]) => unknown;
    expect(() => createMesh(3)).toThrow(/function .*createMesh.* called with 1 arguments, expected 4 args!/);
  });

  it('refuses source text it does not know, naming it, and puts Function back', () => {
    expect(() => withEmbindWithoutEval(() => new scope.Function('a', 'b', 'return a + b'))).toThrow(
      /does not know: Function\(a, b\)/,
    );
    expect(scope.Function).toBe(realFunction);
  });
});

interface BasisModule {
  initializeBasis(): void;
  KTX2File: new (
    bytes: Uint8Array,
  ) => {
    isValid(): boolean;
    getWidth(): number;
    getLevels(): number;
    startTranscoding(): boolean;
    close(): void;
    delete(): void;
  };
}

/** three's basis_transcoder.js as KTX2Loader's blob worker runs it, in a context where eval is disallowed. */
async function basisWithoutEval(prelude: string, strings = false): Promise<BasisModule> {
  const basis = createRequire(import.meta.url).resolve('three/examples/jsm/libs/basis/basis_transcoder.js');
  const wasm = new Uint8Array(readFileSync(basis.replace(/\.js$/, '.wasm')));
  const context = vm.createContext(
    { importScripts() {}, location: { href: 'http://localhost/' } },
    { codeGeneration: { strings, wasm: true } },
  );
  vm.runInContext('globalThis.self = globalThis;', context);
  const BASIS = vm.runInContext(`${prelude}${readFileSync(basis, 'utf8')}\nBASIS`, context) as (
    module: object,
  ) => Promise<unknown>;
  return new Promise((resolve, reject) => {
    const module = { wasmBinary: wasm, onRuntimeInitialized: () => resolve(module as unknown as BasisModule) };
    BASIS(module).catch(reject);
  });
}

describe("three's Basis transcoder (KTX2) without eval", () => {
  it('needs eval as shipped', async () => {
    await expect(basisWithoutEval('')).rejects.toThrow(/Code generation from strings disallowed/);
  });

  it('behind the prelude its bound classes read a real KTX2 file exactly as with eval', async () => {
    const w = 16;
    const rgba = new Uint8Array(w * w * 4).fill(200);
    const ktx2 = new Uint8Array(
      await encodeToKTX2(new Uint8Array(1), {
        isUASTC: false,
        generateMipmap: true,
        imageDecoder: async () => ({ data: rgba, width: w, height: w }),
      }),
    );
    const read = async (basis: BasisModule) => {
      basis.initializeBasis();
      const file = new basis.KTX2File(ktx2);
      const wrongCall = (() => {
        try {
          (file.getWidth as unknown as (x: number) => number)(1);
          return 'no error';
        } catch (error) {
          return String((error as Error).message);
        }
      })();
      const facts = [file.isValid(), file.getWidth(), file.getLevels(), file.startTranscoding(), wrongCall];
      file.close();
      file.delete();
      return facts;
    };
    const withEval = await read(await basisWithoutEval('', true));
    expect(withEval[1]).toBe(w);
    expect(withEval[4]).toMatch(/called with 1 arguments/);
    expect(await read(await basisWithoutEval(EVAL_FREE_FUNCTION_PRELUDE))).toEqual(withEval);
  });
});
