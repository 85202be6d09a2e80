/**
 * The model-file half of the hostile-input corpus (issue 15, item 2): every case is built here, in code, from a
 * unit cube (12 triangles) and a seeded random generator, so the corpus is the same on every run and nothing
 * is committed but this file. Each case is one opened selection (the model first, then its companions) and
 * what the app must answer: a ModelLoadError whose message names the file and the problem, or, for what
 * can be recovered (a texture, a material library), a warning and the model loaded.
 */
import { createRandom } from '../../src/core/math/random';
import { CUBE_CORNERS, CUBE_TRIANGLES, cubeArrays, cubeObj, cubePlyAscii, cubePlyBinary } from '../helpers/fixtures';
import { buildGltf } from '../helpers/glb';

/** glTF JSON as the cases edit it: any depth, any field (that is the point of them). */
// biome-ignore lint/suspicious/noExplicitAny: hostile cases write whatever they like into the JSON.
export type Json = Record<string, any>;

export interface HostileFile {
  name: string;
  bytes: Uint8Array;
}

export interface HostileModelCase {
  name: string;
  /** The model file first, then the files opened with it. */
  files: HostileFile[];
  expect:
    | {
        error: RegExp;
        /** Refused from what the file declares, before three's loaders (GLTFLoader, PLYLoader) run. */
        beforeLoaders: boolean;
      }
    | { warning: RegExp; triangles: number };
}

const SEED = 15;
const text = (s: string) => new TextEncoder().encode(s);
const file = (name: string, bytes: Uint8Array | string): HostileFile => ({
  name,
  bytes: typeof bytes === 'string' ? text(bytes) : bytes,
});

/** The cube as glTF JSON (deep-copied, free to mutate) and its binary buffer. */
export function cubeGltf(): { json: Json; bin: Uint8Array } {
  const { json, bin } = buildGltf([cubeArrays()]);
  return { json: structuredClone(json) as Json, bin };
}

/** A GLB container of `json` and `bin`, with each header field open to lies. */
export function packGlb(
  json: Json | string,
  bin: Uint8Array | null,
  lie: { magic?: number; version?: number; length?: number; jsonLength?: number; jsonType?: number } = {},
): Uint8Array {
  const jsonBytes = text(typeof json === 'string' ? json : JSON.stringify(json));
  const jsonPadded = jsonBytes.length + ((4 - (jsonBytes.length % 4)) % 4);
  const binPadded = bin ? bin.length + ((4 - (bin.length % 4)) % 4) : 0;
  const total = 12 + 8 + jsonPadded + (bin ? 8 + binPadded : 0);
  const out = new Uint8Array(total);
  const view = new DataView(out.buffer);
  view.setUint32(0, lie.magic ?? 0x46546c67, true);
  view.setUint32(4, lie.version ?? 2, true);
  view.setUint32(8, lie.length ?? total, true);
  view.setUint32(12, lie.jsonLength ?? jsonPadded, true);
  view.setUint32(16, lie.jsonType ?? 0x4e4f534a, true);
  out.set(jsonBytes, 20);
  out.fill(0x20, 20 + jsonBytes.length, 20 + jsonPadded);
  if (bin) {
    view.setUint32(20 + jsonPadded, binPadded, true);
    view.setUint32(24 + jsonPadded, 0x004e4942, true);
    out.set(bin, 28 + jsonPadded);
  }
  return out;
}

/** The cube GLB after `edit` changed its JSON (and perhaps its buffer). */
function glb(edit: (json: Json, bin: Uint8Array) => Uint8Array | undefined): Uint8Array {
  const { json, bin } = cubeGltf();
  const newBin = edit(json, bin) ?? bin;
  return packGlb(json, newBin);
}

/** The cube as a .gltf whose buffer is a data: URI, after `edit`. */
function gltfWithDataBuffer(edit: (json: Json) => void = () => {}): Uint8Array {
  const { json, bin } = cubeGltf();
  json.buffers[0].uri = `data:application/octet-stream;base64,${Buffer.from(bin).toString('base64')}`;
  edit(json);
  return text(JSON.stringify(json));
}

/** The cube .gltf whose one buffer has `uri` (and no companion file). */
function gltfBufferUri(uri: string): Uint8Array {
  const { json } = cubeGltf();
  json.buffers[0].uri = uri;
  return text(JSON.stringify(json));
}

/** A PNG that is only a signature and an IHDR chunk declaring `width` × `height` (no pixels follow). */
export function pngHeader(width: number, height: number): Uint8Array {
  const out = new Uint8Array(33);
  out.set([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 13, 0x49, 0x48, 0x44, 0x52]);
  const view = new DataView(out.buffer);
  view.setUint32(16, width);
  view.setUint32(20, height);
  out.set([8, 6, 0, 0, 0], 24); // 8-bit RGBA, CRC left zero
  return out;
}

/** A JPEG that is only SOI, a JFIF APP0 and a baseline frame header declaring `width` × `height`. */
function jpegHeader(width: number, height: number): Uint8Array {
  return new Uint8Array([
    0xff,
    0xd8,
    0xff,
    0xe0,
    0,
    16,
    0x4a,
    0x46,
    0x49,
    0x46,
    0,
    1,
    1,
    0,
    0,
    1,
    0,
    1,
    0,
    0,
    0xff,
    0xc0,
    0,
    17,
    8,
    height >> 8,
    height & 255,
    width >> 8,
    width & 255,
    3,
    1,
    0x22,
    0,
    2,
    0x11,
    1,
    3,
    0x11,
    1,
  ]);
}

/** The cube GLB with a base-colour texture whose embedded image is `image`, and UVs so it is used. */
function texturedGlb(image: Uint8Array, mimeType: 'image/png' | 'image/jpeg' = 'image/png'): Uint8Array {
  const { positions, index } = cubeArrays();
  const uvs = new Float32Array((positions.length / 3) * 2).map((_, i) => (i % 3) / 2);
  const { json, bin } = buildGltf([{ positions, index, uvs, texture: { mimeType, bytes: image } }]);
  return packGlb(structuredClone(json) as Json, bin);
}

/** The cube .gltf (data: buffer) with a texture whose image is `image` (a URI or a KTX2 source). */
function gltfWithImage(image: Json, ktx2 = false): Uint8Array {
  return gltfWithDataBuffer((json) => {
    json.images = [image];
    json.textures = [ktx2 ? { extensions: { KHR_texture_basisu: { source: 0 } } } : { source: 0 }];
    json.materials = [{ pbrMetallicRoughness: { baseColorTexture: { index: 0 } } }];
    json.meshes[0].primitives[0].material = 0;
    if (ktx2) json.extensionsUsed = ['KHR_texture_basisu'];
  });
}

/** ASCII PLY of the cube, UTF-16 with a byte-order mark. */
function utf16(textValue: string, endian: 'le' | 'be'): Uint8Array {
  const out = new Uint8Array(2 + 2 * textValue.length);
  out.set(endian === 'le' ? [0xff, 0xfe] : [0xfe, 0xff]);
  for (let i = 0; i < textValue.length; i++) {
    const c = textValue.charCodeAt(i);
    out[2 + 2 * i + (endian === 'le' ? 0 : 1)] = c & 255;
    out[2 + 2 * i + (endian === 'le' ? 1 : 0)] = c >> 8;
  }
  return out;
}

/** A binary PLY header (little-endian) declaring `vertices` float xyz vertices and `faces` uchar/int faces. */
function plyBinaryHeader(vertices: number | string, faces: number | string, countType = 'uchar'): string {
  return [
    'ply',
    'format binary_little_endian 1.0',
    `element vertex ${vertices}`,
    'property float x',
    'property float y',
    'property float z',
    `element face ${faces}`,
    `property list ${countType} int vertex_indices`,
    'end_header',
    '',
  ].join('\n');
}

function concat(...parts: (Uint8Array | string)[]): Uint8Array {
  const bytes = parts.map((p) => (typeof p === 'string' ? text(p) : p));
  const out = new Uint8Array(bytes.reduce((n, b) => n + b.length, 0));
  let at = 0;
  for (const b of bytes) {
    out.set(b, at);
    at += b.length;
  }
  return out;
}

const error = (re: RegExp, beforeLoaders = true) => ({ error: re, beforeLoaders });
const warning = (re: RegExp, triangles = 12) => ({ warning: re, triangles });

/** Every case, in a fixed order; `seed` drives the random bytes. */
export function hostileModelCases(seed = SEED): HostileModelCase[] {
  const random = createRandom(seed);
  const noise = (n: number) => Uint8Array.from({ length: n }, () => Math.floor(random() * 256));
  const good = cubeGltf();
  const goodGlb = packGlb(good.json, good.bin);
  const cases: HostileModelCase[] = [];
  const add = (name: string, files: HostileFile[], expect: HostileModelCase['expect']) =>
    cases.push({ name, files, expect });

  // ——— GLB container ———
  add(
    'GLB: bad magic',
    [file('magic.glb', concat(text('XXXX'), goodGlb.subarray(4)))],
    error(/it is not a GLB file: it starts with the bytes 58 58 58 58, not "glTF"/),
  );
  add('GLB: random bytes', [file('noise.glb', noise(4096))], error(/could not be read as glTF/));
  add(
    'GLB: version 1',
    [file('v1.glb', packGlb(good.json, good.bin, { version: 1 }))],
    error(/a GLB of version 1: only version 2/),
  );
  add(
    'GLB: version 3',
    [file('v3.glb', packGlb(good.json, good.bin, { version: 3 }))],
    error(/a GLB of version 3: only version 2/),
  );
  add(
    'GLB: truncated header',
    [file('stub.glb', goodGlb.subarray(0, 7))],
    error(/it is 7 bytes long, too short for a GLB header/),
  );
  add(
    'GLB: length beyond the file',
    [file('long.glb', packGlb(good.json, good.bin, { length: goodGlb.length + 5000 }))],
    error(/its header says it is [\d,]+ bytes long, but the file has [\d,]+/),
  );
  const cutJson = goodGlb.slice(0, 60);
  new DataView(cutJson.buffer).setUint32(8, cutJson.length, true);
  add(
    'GLB: truncated JSON chunk',
    [file('cut-json.glb', cutJson)],
    error(/its JSON chunk declares [\d,]+ bytes, but only 40 follow/),
  );
  const cutBin = goodGlb.slice(0, goodGlb.length - 50);
  new DataView(cutBin.buffer).setUint32(8, cutBin.length, true);
  add(
    'GLB: truncated BIN chunk',
    [file('cut-bin.glb', cutBin)],
    error(/its BIN chunk declares [\d,]+ bytes, but only [\d,]+ follow/),
  );
  add(
    'GLB: chunk length beyond the file',
    [file('huge-chunk.glb', packGlb(good.json, good.bin, { jsonLength: 0xfffffff0 }))],
    error(/its JSON chunk declares 4,294,967,280 bytes/),
  );
  add(
    'GLB: first chunk is not JSON',
    [file('bin-first.glb', packGlb(good.json, good.bin, { jsonType: 0x004e4942 }))],
    error(/its first chunk is a BIN chunk, not the JSON chunk/),
  );
  add(
    'GLB: buffer longer than its BIN chunk',
    [
      file(
        'short-bin.glb',
        glb((j) => {
          j.buffers[0].byteLength += 4096;
        }),
      ),
    ],
    error(/buffer 0 declares [\d,]+ bytes, but the GLB's BIN chunk has [\d,]+/),
  );

  // ——— glTF JSON ———
  add(
    'glTF: malformed JSON',
    [file('broken.gltf', '{"asset": {"version": "2.0"}, "scenes": [')],
    error(/its JSON is malformed/),
  );
  add('glTF: JSON that is not an object', [file('list.gltf', '[1, 2, 3]')], error(/its JSON is not an object/));
  add(
    'glTF: version 1.0',
    [
      file(
        'old.gltf',
        gltfWithDataBuffer((j) => {
          j.asset.version = '1.0';
        }),
      ),
    ],
    error(/it is glTF "1\.0": only glTF 2\.0/),
  );
  add(
    'glTF: no asset',
    [
      file(
        'no-asset.gltf',
        gltfWithDataBuffer((j) => {
          delete j.asset;
        }),
      ),
    ],
    error(/no "asset" with a version/),
  );
  add(
    'glTF: accessor count 2^31',
    [
      file(
        'count.glb',
        glb((j) => {
          j.accessors[0].count = 2 ** 31;
        }),
      ),
    ],
    error(/accessor 0 declares 2,147,483,648 elements; at most 90,000,000 are read/),
  );
  add(
    'glTF: zero-filled accessors of 1.3 GB',
    [
      file(
        'zeros.glb',
        glb((j) => {
          j.accessors.push({ componentType: 5126, count: 80_000_000, type: 'VEC4' });
          j.meshes[0].primitives[0].attributes.COLOR_0 = j.accessors.length - 1;
        }),
      ),
    ],
    error(/its accessors and compressed data would take 1,280,000,000 bytes beyond the file's own/),
  );
  add(
    'glTF: accessor beyond its buffer view',
    [
      file(
        'acc-count.glb',
        glb((j) => {
          j.accessors[0].count += 10;
        }),
      ),
    ],
    error(/accessor 0 needs [\d,]+ bytes of buffer view 0, which has 96/),
  );
  add(
    'glTF: accessor byteOffset beyond its buffer view',
    [
      file(
        'acc-offset.glb',
        glb((j) => {
          j.accessors[1].byteOffset = 1_000_000;
        }),
      ),
    ],
    error(/accessor 1 needs 1,000,144 bytes of buffer view 1, which has 144/),
  );
  add(
    'glTF: buffer view byteLength beyond the buffer',
    [
      file(
        'view-length.glb',
        glb((j) => {
          j.bufferViews[1].byteLength = 1e9;
        }),
      ),
    ],
    error(/buffer view 1 \(bytes 96 to 1,000,000,096\) reaches beyond buffer 0, which has 240 bytes/),
  );
  add(
    'glTF: buffer view byteOffset beyond the buffer',
    [
      file(
        'view-offset.glb',
        glb((j) => {
          j.bufferViews[0].byteOffset = 2 ** 32;
        }),
      ),
    ],
    error(/buffer view 0 \(bytes 4,294,967,296 to [\d,]+\) reaches beyond buffer 0/),
  );
  add(
    'glTF: no buffers',
    [
      file(
        'no-buffers.glb',
        glb((j) => {
          delete j.buffers;
        }),
      ),
    ],
    error(/buffer view 0 refers to buffer 0, but the file has none/),
  );
  add(
    'glTF: buffer index out of range',
    [
      file(
        'buffer-index.glb',
        glb((j) => {
          j.bufferViews[1].buffer = 7;
        }),
      ),
    ],
    error(/buffer view 1 refers to buffer 7, but the file has only 1/),
  );
  add(
    'glTF: .gltf buffer without a uri',
    [file('no-uri.gltf', gltfBufferUri(undefined as unknown as string))],
    error(/buffer 0 has no uri: its data is missing/),
  );
  add(
    'glTF: missing .bin',
    [file('lonely.gltf', gltfBufferUri('lonely.bin'))],
    error(/^lonely\.gltf: its buffer "lonely\.bin" is not among the opened files: open it together with the model/),
  );
  add(
    'glTF: data: buffer shorter than declared',
    [
      file(
        'short-data.gltf',
        gltfWithDataBuffer((j) => {
          j.buffers[0].byteLength = 4096;
        }),
      ),
    ],
    error(/its buffer "data:application\/octet-stream;base64,[^"]*…" declares 4,096 bytes, but holds 240/),
  );
  add(
    'glTF: out-of-range vertex indices',
    [
      file(
        'bad-index.glb',
        glb((_j, bin) => {
          new DataView(bin.buffer, bin.byteOffset).setUint32(96 + 5 * 4, 4000, true);
        }),
      ),
    ],
    error(/1 triangle indices are out of range \(the first bad triangle is 1; the mesh has 8 vertices\)/, false),
  );
  add(
    'glTF: NaN positions',
    [
      file(
        'nan.glb',
        glb((_j, bin) => {
          new DataView(bin.buffer, bin.byteOffset).setFloat32(3 * 4, Number.NaN, true);
        }),
      ),
    ],
    error(/1 vertices have non-finite \(NaN or infinite\) coordinates \(the first is vertex 1\)/, false),
  );
  add(
    'glTF: infinite positions',
    [
      file(
        'inf.glb',
        glb((_j, bin) => {
          const view = new DataView(bin.buffer, bin.byteOffset);
          view.setFloat32(6 * 4, Number.POSITIVE_INFINITY, true);
          view.setFloat32(9 * 4 + 4, Number.NEGATIVE_INFINITY, true);
        }),
      ),
    ],
    error(/2 vertices have non-finite \(NaN or infinite\) coordinates \(the first is vertex 2\)/, false),
  );
  add(
    'glTF: only zero-area triangles',
    [
      file(
        'flat.glb',
        glb((_j, bin) => {
          // Every corner onto one line: the cube keeps its 12 triangles, none of them with an area.
          const view = new DataView(bin.buffer, bin.byteOffset);
          CUBE_CORNERS.forEach((_, i) => {
            view.setFloat32(12 * i, i, true);
            view.setFloat32(12 * i + 4, 2 * i, true);
            view.setFloat32(12 * i + 8, 0, true);
          });
        }),
      ),
    ],
    error(/all 12 triangles are degenerate \(zero-area\): there is no surface to draw on/, false),
  );
  add(
    'glTF: points only',
    [
      file(
        'points.glb',
        glb((j) => {
          j.meshes[0].primitives[0].mode = 0;
        }),
      ),
    ],
    error(/the file holds no triangle meshes to draw on \(only points, lines or nothing\)/, false),
  );
  add(
    'glTF: lines only',
    [
      file(
        'lines.glb',
        glb((j) => {
          j.meshes[0].primitives[0].mode = 1;
        }),
      ),
    ],
    error(/the file holds no triangle meshes to draw on/, false),
  );
  add(
    'glTF: no meshes',
    [
      file(
        'empty.glb',
        glb((j) => {
          delete j.meshes;
          delete j.nodes[0].mesh;
        }),
      ),
    ],
    error(/the file holds no triangle meshes to draw on/, false),
  );
  add(
    'glTF: no scene',
    [
      file(
        'no-scene.glb',
        glb((j) => {
          delete j.scenes;
          delete j.scene;
        }),
      ),
    ],
    error(/it holds no scene: the file has nothing to show/),
  );
  add(
    'glTF: node is its own child',
    [
      file(
        'self.glb',
        glb((j) => {
          j.nodes[0].children = [0];
        }),
      ),
    ],
    error(/node 0 is its own child: the node hierarchy must be a tree/),
  );
  add(
    'glTF: node cycle A → B → A',
    [
      file(
        'cycle.glb',
        glb((j) => {
          j.nodes[0].children = [1];
          j.nodes.push({ children: [0] });
        }),
      ),
    ],
    error(/node 0 is its own ancestor \(0 → 1 → 0\)/),
  );
  add(
    'glTF: child node out of range',
    [
      file(
        'orphan.glb',
        glb((j) => {
          j.nodes[0].children = [99];
        }),
      ),
    ],
    error(/node 0 refers to child node 99, but the file has only 1/),
  );
  add(
    'glTF: 2,000 scenes',
    [
      file(
        'scenes.glb',
        glb((j) => {
          j.scenes = Array.from({ length: 2000 }, () => ({ nodes: [0] }));
        }),
      ),
    ],
    error(/it has 2,000 scenes; at most 1,000 are read/),
  );
  add(
    'glTF: 250,000 nodes',
    [
      file(
        'nodes.glb',
        glb((j) => {
          for (let i = 0; i < 250_000; i++) j.nodes.push({});
        }),
      ),
    ],
    error(/it has 250,001 nodes; at most 200,000 are read/),
  );
  add(
    'glTF: 40 M triangles by instancing',
    [
      file(
        'instances.glb',
        glb((j) => {
          j.accessors.push({ componentType: 5125, count: 60_000_000, type: 'SCALAR' });
          j.meshes[0].primitives[0].indices = j.accessors.length - 1;
          j.nodes.push({ mesh: 0 });
          j.scenes[0].nodes.push(1);
        }),
      ),
    ],
    error(/it declares 40,000,000 triangles; at most 30,000,000 can be loaded/),
  );
  add(
    'glTF: material names a texture that does not exist',
    [
      file(
        'no-texture.glb',
        glb((j) => {
          j.materials = [{ pbrMetallicRoughness: { baseColorTexture: { index: 5 } } }];
          j.meshes[0].primitives[0].material = 0;
        }),
      ),
    ],
    error(/material 0's baseColorTexture refers to texture 5, but the file has none/),
  );

  // ——— textures: recoverable, the model loads without them ———
  add(
    'texture: undecodable image bytes',
    [file('noise-texture.glb', texturedGlb(noise(512)))],
    warning(/^noise-texture\.glb: the texture image 0 is not an image: its bytes are none of PNG, JPEG/),
  );
  add(
    'texture: PNG declaring 100,000 × 100,000 pixels',
    [file('giant-png.glb', texturedGlb(pngHeader(100_000, 100_000)))],
    warning(/^giant-png\.glb: the texture image 0 declares 100,000 × 100,000 pixels, more than a texture may have/),
  );
  add(
    'texture: JPEG declaring 65,000 × 65,000 pixels',
    [file('giant-jpeg.glb', texturedGlb(jpegHeader(65_000, 65_000), 'image/jpeg'))],
    warning(/^giant-jpeg\.glb: the texture image 0 declares 65,000 × 65,000 pixels/),
  );
  add(
    'texture: PNG cut inside its header',
    [file('cut-png.glb', texturedGlb(pngHeader(64, 64).subarray(0, 12)))],
    warning(/^cut-png\.glb: the texture image 0 is a PNG image whose header is cut off/),
  );
  add(
    'texture: http: image',
    [file('web-texture.gltf', gltfWithImage({ uri: 'http://127.0.0.1:1/x.png' }))],
    warning(
      /^web-texture\.gltf: the texture "http:\/\/127\.0\.0\.1:1\/x\.png" is a web address \(http:\); a model opened from this computer never makes the app fetch anything/,
    ),
  );
  add(
    'texture: KTX2 image at an https: address',
    [file('web-ktx2.gltf', gltfWithImage({ uri: 'https://example.com/x.ktx2' }, true))],
    warning(/^web-ktx2\.gltf: the texture "https:\/\/example\.com\/x\.ktx2" is a web address \(https:\)/),
  );
  add(
    'texture: ../secret.png',
    [file('up-texture.gltf', gltfWithImage({ uri: '../secret.png' }))],
    warning(
      /^up-texture\.gltf: the texture "\.\.\/secret\.png" points outside the opened files: open it together with the model/,
    ),
  );
  add(
    'texture: image not opened with the model',
    [file('lonely-texture.gltf', gltfWithImage({ uri: 'rock.png' }))],
    warning(/^lonely-texture\.gltf: the texture "rock\.png" is not among the opened files/),
  );

  // ——— URIs pointing outside the opened files: refused, nothing fetched ———
  const buffers: [string, string, RegExp][] = [
    ['../secret.bin', 'up.gltf', /"\.\.\/secret\.bin" points outside the opened files/],
    ['/etc/passwd', 'passwd.gltf', /"\/etc\/passwd" points outside the opened files/],
    ['C:\\Windows\\secret.bin', 'drive.gltf', /"C:\\Windows\\secret\.bin" points outside the opened files/],
    [
      'file:///etc/passwd',
      'file-url.gltf',
      /"file:\/\/\/etc\/passwd" is a file: address; a model opened from this computer never makes the app fetch anything/,
    ],
    ['http://127.0.0.1:1/x.bin', 'http.gltf', /"http:\/\/127\.0\.0\.1:1\/x\.bin" is a web address \(http:\)/],
    ['https://example.com/x.bin', 'https.gltf', /"https:\/\/example\.com\/x\.bin" is a web address \(https:\)/],
    ['//example.com/x.bin', 'scheme-relative.gltf', /"\/\/example\.com\/x\.bin" points outside the opened files/],
    ['..%2fsecret.bin', 'encoded.gltf', /"\.\.%2fsecret\.bin" points outside the opened files/],
    ['%zz.bin', 'bad-escape.gltf', /"%zz\.bin" is not among the opened files/],
  ];
  for (const [uri, name, message] of buffers) {
    add(
      `URI: buffer "${uri}"`,
      [file(name, gltfBufferUri(uri))],
      error(new RegExp(`^${name.replace('.', '\\.')}: its buffer ${message.source}`)),
    );
  }

  // ——— PLY ———
  const ply = cubePlyAscii();
  add(
    'PLY: declares more vertices than it has',
    [file('many-vertices.ply', ply.replace('element vertex 8', 'element vertex 10'))],
    error(
      /could not be read as PLY: the file is truncated or corrupt \(its data ends in face 11 of the 12 its header declares\)/,
    ),
  );
  add(
    'PLY: declares fewer faces than it has',
    [file('few-faces.ply', ply.replace('element face 12', 'element face 10'))],
    error(
      /has 8 more values after the 8 vertices and 10 faces its header declares: the element counts in its header are wrong/,
    ),
  );
  const binary = new Uint8Array(cubePlyBinary());
  add(
    'PLY: truncated binary data',
    [file('cut.ply', binary.subarray(0, binary.length - 40))],
    error(
      /could not be read as PLY: the file is truncated or corrupt \(its data ends in face 9 of the 12 its header declares\)/,
    ),
  );
  add(
    'PLY: binary data beyond its counts',
    [file('long.ply', concat(binary, noise(26)))],
    error(/has 26 more bytes after the 8 vertices and 12 faces its header declares/),
  );
  add(
    'PLY: 2^31 faces declared',
    [file('faces.ply', concat(plyBinaryHeader(8, 2 ** 31), noise(256)))],
    error(/declares 2,147,483,648 faces; at most 30,000,000 triangles can be loaded/),
  );
  add(
    'PLY: 2^31 vertices declared',
    [file('vertices.ply', concat(plyBinaryHeader(2 ** 31, 12), noise(256)))],
    error(/declares 2,147,483,648 vertices; at most 90,000,000 can be loaded/),
  );
  add(
    'PLY: negative count',
    [file('negative.ply', ply.replace('element face 12', 'element face -5'))],
    error(/its header gives the element "face" an invalid count \("-5"\)/),
  );
  add(
    'PLY: negative list length',
    [
      file(
        'negative-list.ply',
        (() => {
          const header = plyBinaryHeader(3, 1, 'char');
          const body = new Uint8Array(3 * 12 + 13);
          body[36] = 0xff; // a list of −1 indices
          return concat(header, body);
        })(),
      ),
    ],
    error(/face 1 has a negative list length \(-1\)/),
  );
  add(
    'PLY: unknown property type',
    [file('type.ply', ply.replace('property float x', 'property float128 x'))],
    error(/a property of unknown type \("property float128 x"\)/),
  );
  add(
    'PLY: unknown format',
    [file('format.ply', ply.replace('format ascii 1.0', 'format binary_middle_endian 1.0'))],
    error(/its header gives an unknown format \("binary_middle_endian"\)/),
  );
  add(
    'PLY: no end_header',
    [file('endless.ply', ply.replace('end_header', 'end_heade'))],
    error(/has no "end_header" line in its first 65,536 bytes/),
  );
  add(
    'PLY: negative vertex index',
    [file('neg-index.ply', cubePlyAscii({ faces: [...CUBE_TRIANGLES.slice(0, 11), [0, 1, -1]] }))],
    error(/1 triangle indices are out of range \(the first bad triangle is 11; the mesh has 8 vertices\)/, false),
  );
  add(
    'PLY: vertex index out of range',
    [file('big-index.ply', cubePlyAscii({ faces: [...CUBE_TRIANGLES.slice(0, 11), [0, 1, 99]] }))],
    error(/1 triangle indices are out of range/, false),
  );
  add(
    'PLY: UTF-16LE text with a BOM',
    [file('utf16.ply', utf16(ply, 'le'))],
    warning(/^utf16\.ply is UTF-16LE text; it was read as such/),
  );

  // ——— OBJ and MTL ———
  const obj = cubeObj();
  add(
    'OBJ: UTF-16LE text with a BOM',
    [file('utf16le.obj', utf16(obj, 'le'))],
    warning(/^utf16le\.obj is UTF-16LE text; it was read as such/),
  );
  add(
    'OBJ: UTF-16BE text with a BOM',
    [file('utf16be.obj', utf16(obj, 'be'))],
    warning(/^utf16be\.obj is UTF-16BE text/),
  );
  add(
    'OBJ: vertex index 0',
    [file('zero.obj', cubeObj({ extraLines: ['f 0 1 2'] }))],
    error(
      /^zero\.obj: line 22: face refers to vertex 0, but only 8 vertices are defined before it \(index out of range\)/,
      false,
    ),
  );
  add(
    'OBJ: negative index beyond the vertices',
    [file('negative.obj', cubeObj({ extraLines: ['f -1 -2 -99'] }))],
    error(/^negative\.obj: line 22: face refers to vertex -99.*index out of range/, false),
  );
  add(
    'OBJ: index out of range',
    [file('far.obj', cubeObj({ extraLines: ['f 1 2 42'] }))],
    error(/^far\.obj: line 22: face refers to vertex 42/, false),
  );
  add(
    'OBJ: NaN vertex',
    [file('nan.obj', obj.replace('v 1 1 0', 'v nan 1 0'))],
    error(/^nan\.obj: line 4: vertex 3 has a non-finite coordinate/, false),
  );
  add(
    'OBJ: lines and points only',
    [file('wire.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\np 3\n')],
    error(/^wire\.obj: the file holds no triangle meshes/, false),
  );
  add(
    'OBJ: missing MTL',
    [file('bare.obj', cubeObj({ mtllib: 'missing.mtl' }))],
    warning(/^bare\.obj refers to the material library "missing\.mtl", which was not given/),
  );
  add(
    'OBJ: mtllib ../evil.mtl',
    [file('evil.obj', cubeObj({ mtllib: '../evil.mtl' }))],
    warning(/^evil\.obj refers to the material library "\.\.\/evil\.mtl", which was not given/),
  );
  add(
    'OBJ: mtllib at an http: address',
    [file('web.obj', cubeObj({ mtllib: 'http://127.0.0.1:1/evil.mtl' }))],
    warning(/^web\.obj: the material library "http:\/\/127\.0\.0\.1:1\/evil\.mtl" is a web address \(http:\)/),
  );
  const mtl = (map: string) => `newmtl rock\nKd 0.8 0.2 0.1\nmap_Kd ${map}\n`;
  add(
    'MTL: names a texture that was not opened',
    [file('tex.obj', cubeObj({ mtllib: 'tex.mtl' })), file('tex.mtl', mtl('rock.png'))],
    warning(
      /^tex\.obj: the material "rock" of "tex\.mtl" names the texture "rock\.png", which is not among the opened files/,
    ),
  );
  add(
    'MTL: map_Kd /etc/passwd',
    [file('passwd.obj', cubeObj({ mtllib: 'passwd.mtl' })), file('passwd.mtl', mtl('/etc/passwd'))],
    warning(
      /^passwd\.obj: the material "rock" of "passwd\.mtl" names the texture "\/etc\/passwd", which points outside the opened files/,
    ),
  );
  add(
    'MTL: map_Kd at an http: address',
    [
      file('webmap.obj', cubeObj({ mtllib: 'webmap.mtl' })),
      file('webmap.mtl', mtl('-s 1 1 1 http://127.0.0.1:1/x.png')),
    ],
    warning(
      /^webmap\.obj: the material "rock" of "webmap\.mtl" names the texture "http:\/\/127\.0\.0\.1:1\/x\.png", which is a web address/,
    ),
  );
  return cases;
}
