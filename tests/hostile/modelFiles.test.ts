/**
 * The hostile model files (tests/hostile/hostileModels.ts) through the app's own loader in Node: loadModel with
 * the loader services the app's workers run (parse and surface jobs inline). Each case must end in a
 * ModelLoadError or a warning that names the file and the problem; refusals of what a file declares must come
 * before three's loaders build anything; nothing may be fetched for a file opened from disk; and the loader
 * must load a good model right after, as the app keeps its current model.
 */
import type { GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { PLYLoader } from 'three/addons/loaders/PLYLoader.js';
import { afterAll, beforeAll, describe, expect, it, type MockInstance, vi } from 'vitest';
import { DropImagesPlugin } from '../../src/scene/loading/gltfPreflight';
import { type LoadedModel, loadModel, ModelLoadError, type ModelSource } from '../../src/scene/loading/loadModel';
import { cubeObj, cubePlyAscii } from '../helpers/fixtures';
import { nodeServices } from '../helpers/nodeServices';
import { cubeGltf, type HostileFile, hostileModelCases, type Json, packGlb, pngHeader } from './hostileModels';

const realFetch = globalThis.fetch;
/** Every URL anything asked `fetch` for, blob: and data: ones (read from memory) left out. */
let fetched: string[] = [];
/** What the fake model server at http://models.test/ holds. */
const server = new Map<string, Uint8Array>();
let fetchSpy: MockInstance<typeof fetch>;

beforeAll(() => {
  fetchSpy = vi.spyOn(globalThis, 'fetch').mockImplementation(async (input, init) => {
    const url = input instanceof Request ? input.url : String(input);
    if (/^(blob|data):/i.test(url)) return realFetch(input, init);
    fetched.push(url);
    const body = server.get(url);
    if (!body) throw new TypeError('fetch failed (no network in this test)');
    return new Response(body as Uint8Array<ArrayBuffer>, { status: 200 });
  });
});
afterAll(() => fetchSpy.mockRestore());

/**
 * The app's loader services run inline, without the UV atlas (seconds of xatlas per case, and no part of
 * reading a file), with GLTFLoader's creation counted.
 */
function services() {
  const s = nodeServices(globalThis.fetch);
  return {
    ...s,
    createGLTFLoader: vi.fn(s.createGLTFLoader),
    prepareSurfaces: ((meshes, onProgress, signal) =>
      s.prepareSurfaces(
        meshes.map((m) => ({ ...m, needsUVs: false })),
        onProgress,
        signal,
      )) as typeof s.prepareSurfaces,
  };
}

function source(files: HostileFile[]): ModelSource {
  const [main, ...rest] = files;
  const own = (b: Uint8Array) => b.slice().buffer as ArrayBuffer;
  return {
    kind: 'bytes',
    name: main.name,
    bytes: own(main.bytes),
    companions: new Map(rest.map((f) => [f.name, new Blob([own(f.bytes)])])),
  };
}

async function outcome(promise: Promise<LoadedModel>): Promise<LoadedModel | Error> {
  return promise.catch((e: unknown) => e as Error);
}

/** A good model of each format, loaded right after a case: the loader must still work. */
const GOOD: Record<string, () => HostileFile> = {
  glb: () => ({ name: 'good.glb', bytes: packGlb(cubeGltf().json, cubeGltf().bin) }),
  gltf: () => {
    const { json, bin } = cubeGltf();
    json.buffers[0].uri = `data:application/octet-stream;base64,${Buffer.from(bin).toString('base64')}`;
    return { name: 'good.gltf', bytes: new TextEncoder().encode(JSON.stringify(json)) };
  },
  obj: () => ({ name: 'good.obj', bytes: new TextEncoder().encode(cubeObj()) }),
  ply: () => ({ name: 'good.ply', bytes: new TextEncoder().encode(cubePlyAscii()) }),
};

const CASES = hostileModelCases();

describe('hostile model files: the app loader in Node', () => {
  it('has at least 50 named cases, each name once', () => {
    expect(CASES.length).toBeGreaterThanOrEqual(50);
    expect(new Set(CASES.map((c) => c.name)).size).toBe(CASES.length);
  });

  it.each(CASES.map((c) => [c.name, c] as const))('%s', async (_name, c) => {
    fetched = [];
    const plyParse = vi.spyOn(PLYLoader.prototype, 'parse');
    const objParse = vi.spyOn(OBJLoader.prototype, 'parse');
    const loaderServices = services();
    const buffersBefore = process.memoryUsage().arrayBuffers;
    try {
      const result = await outcome(loadModel(source(c.files), loaderServices));
      const main = c.files[0].name;
      if ('error' in c.expect) {
        expect(result).toBeInstanceOf(ModelLoadError);
        const message = (result as Error).message;
        expect(message.startsWith(`${main}: `), message).toBe(true);
        expect(message).toMatch(c.expect.error);
        if (c.expect.beforeLoaders) {
          expect(loaderServices.createGLTFLoader).not.toHaveBeenCalled();
          expect(plyParse).not.toHaveBeenCalled();
          expect(objParse).not.toHaveBeenCalled();
        }
      } else {
        expect(result).not.toBeInstanceOf(Error);
        const model = result as LoadedModel;
        expect(model.triangleCount).toBe(c.expect.triangles);
        const expected = c.expect.warning;
        const warning = model.warnings.find((w) => expected.test(w));
        expect(warning, model.warnings.join('\n')).toBeDefined();
        expect(warning!.startsWith(main)).toBe(true);
      }
      // Read nothing but the opened files: no web address, no path on the app's server.
      expect(fetched).toEqual([]);
      // Declared sizes were refused, not allocated (the cases themselves are a few kilobytes).
      expect(process.memoryUsage().arrayBuffers - buffersBefore).toBeLessThan(256 * 1024 ** 2);
    } finally {
      plyParse.mockRestore();
      objParse.mockRestore();
    }
    const format = c.files[0].name.split('.').pop()!;
    const good = await loadModel(source([GOOD[format]()]), services());
    expect(good.triangleCount).toBe(12);
    expect(good.warnings).toEqual([]);
  });
});

describe('hostile model files: a model opened by URL', () => {
  const MODEL = 'http://models.test/scans/cube.gltf';

  function serveGltf(edit: (json: Json) => void): void {
    const { json, bin } = cubeGltf();
    json.buffers[0].uri = 'cube.bin';
    edit(json);
    server.clear();
    server.set(MODEL, new TextEncoder().encode(JSON.stringify(json)));
    server.set('http://models.test/scans/cube.bin', bin);
    server.set('http://models.test/shared/cube.bin', bin);
  }

  it('fetches its buffer from the same server, also from a folder above', async () => {
    for (const uri of ['cube.bin', '../shared/cube.bin', 'http://models.test/shared/cube.bin']) {
      serveGltf((json) => {
        json.buffers[0].uri = uri;
      });
      fetched = [];
      const model = await loadModel({ kind: 'url', url: MODEL }, services());
      expect(model.triangleCount).toBe(12);
      expect(fetched[0]).toBe(MODEL);
      expect(fetched[1]).toMatch(/^http:\/\/models\.test\/(scans|shared)\/cube\.bin$/);
    }
  });

  it.each([
    ['https://other.test/cube.bin', /is on another server \(https:\/\/other\.test\) than the model/],
    ['http://127.0.0.1:1/x.bin', /is on another server \(http:\/\/127\.0\.0\.1:1\) than the model/],
    ['file:///etc/passwd', /is a file: address: only the model's own server \(http:\/\/models\.test\)/],
  ])('refuses a buffer at %s, naming it, and fetches only the model', async (uri, reason) => {
    serveGltf((json) => {
      json.buffers[0].uri = uri;
    });
    fetched = [];
    const error = await outcome(loadModel({ kind: 'url', url: MODEL }, services()));
    expect(error).toBeInstanceOf(ModelLoadError);
    expect((error as Error).message).toContain(`${MODEL}: its buffer "${uri}" `);
    expect((error as Error).message).toMatch(reason);
    expect(fetched).toEqual([MODEL]);
  });

  it('leaves out a texture on another server with a warning, and never asks for it', async () => {
    serveGltf((json) => {
      json.images = [{ uri: 'https://tracker.test/pixel.png' }];
      json.textures = [{ source: 0 }];
      json.materials = [{ pbrMetallicRoughness: { baseColorTexture: { index: 0 } } }];
      json.meshes[0].primitives[0].material = 0;
    });
    fetched = [];
    const model = await loadModel({ kind: 'url', url: MODEL }, services());
    expect(model.triangleCount).toBe(12);
    expect(model.warnings.join('\n')).toMatch(
      /^cube\.gltf: the texture "https:\/\/tracker\.test\/pixel\.png" is on another server/m,
    );
    expect(fetched).toEqual([MODEL, 'http://models.test/scans/cube.bin']);
  });

  it('checks an image embedded in a GLB opened by URL as one from disk', async () => {
    // Images of a URL model are fetched by the texture loader, which the browser's decoders bound; the
    // checks here read only what is already in memory. A GLB's embedded image is checked all the same.
    const { json, bin } = cubeGltf();
    const image = pngHeader(100_000, 100_000);
    const padded = new Uint8Array(bin.length + 36);
    padded.set(bin);
    padded.set(image, bin.length);
    json.bufferViews.push({ buffer: 0, byteOffset: bin.length, byteLength: image.length });
    json.buffers[0].byteLength = padded.length;
    json.images = [{ bufferView: json.bufferViews.length - 1, mimeType: 'image/png' }];
    json.textures = [{ source: 0 }];
    json.materials = [{ pbrMetallicRoughness: { baseColorTexture: { index: 0 } } }];
    json.meshes[0].primitives[0].material = 0;
    server.clear();
    server.set('http://models.test/giant.glb', packGlb(json, padded));
    const model = await loadModel({ kind: 'url', url: 'http://models.test/giant.glb' }, services());
    expect(model.warnings.join('\n')).toMatch(/giant\.glb: the texture image 0 declares 100,000 × 100,000 pixels/);
  });
});

describe('hostile model files: images of a model from disk', () => {
  it('points images at the opened files (for the KTX2 loader, whose own manager would ask the server) and drops refused ones', () => {
    const json = {
      images: [{ uri: 'rock.ktx2' }, { uri: 'http://127.0.0.1:1/x.png' }, { uri: 'data:image/png;base64,AAAA' }],
      textures: [{ extensions: { KHR_texture_basisu: { source: 0 } } }, { source: 1 }, { source: 2 }],
      materials: [{ pbrMetallicRoughness: { baseColorTexture: { index: 1 } }, emissiveTexture: { index: 0 } }],
    };
    const plugin = new DropImagesPlugin({ json } as unknown as GLTFParser, new Map([[1, 'refused']]), (uri) =>
      uri === 'rock.ktx2' ? 'blob:nodedata:rock' : null,
    );
    plugin.beforeRoot();
    expect(json.images.map((i) => i.uri)).toEqual([
      'blob:nodedata:rock',
      'http://127.0.0.1:1/x.png',
      'data:image/png;base64,AAAA',
    ]);
    expect(json.materials[0]).toEqual({ pbrMetallicRoughness: {}, emissiveTexture: { index: 0 } });
  });
});
