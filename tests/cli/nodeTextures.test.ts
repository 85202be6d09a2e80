import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { encode as encodeJpeg } from 'jpeg-js';
import type { Mesh } from 'three';
import { afterAll, describe, expect, it } from 'vitest';
import { CliError } from '../../src/cli/errors';
import { loadModelFile, loadModelWithImages } from '../../src/cli/loadModelFile';
import { objMaterialLibraries, parseMtl, textureOptions } from '../../src/cli/nodeTextures';
import type { UvImage } from '../../src/core/surface/UvImage';
import { buildGltf, type FixtureMesh } from '../helpers/glb';
import { encodePng } from '../helpers/png';

/**
 * The CLI's texture reading (nodeTextures.ts through loadModelWithImages): base-colour images per mesh, in
 * the UV layout of core/surface/UvImage.ts, from GLB, glTF and OBJ files written here; what is refused.
 */
const dir = mkdtempSync(join(tmpdir(), 'd2v-cli-textures-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

/** A 4 × 4 RGBA image, top row first as files store it, every texel a different colour. */
function pattern(seed = 0): Uint8Array {
  const rgba = new Uint8Array(4 * 4 * 4);
  for (let y = 0; y < 4; y++) {
    for (let x = 0; x < 4; x++)
      rgba.set([40 + 50 * x, 40 + 50 * y, 200 - 30 * x - 10 * y - seed, 255], 4 * (4 * y + x));
  }
  return rgba;
}

/** A unit quad whose corners' UVs are the centres of the four corner texels of a 4 × 4 image. */
const QUAD = {
  positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]),
  index: new Uint32Array([0, 1, 2, 0, 2, 3]),
  uvs: new Float32Array([0.125, 0.125, 0.875, 0.125, 0.875, 0.875, 0.125, 0.875]),
};

function texelAt(image: UvImage, u: number, v: number): number[] {
  const x = Math.floor(u * image.width);
  const y = Math.floor(v * image.height);
  return [...image.data.subarray(4 * (y * image.width + x), 4 * (y * image.width + x) + 4)];
}

/** The texel of a top-row-first image at column x, row y from the top. */
function storedTexel(rgba: Uint8Array, width: number, x: number, yFromTop: number): number[] {
  return [...rgba.subarray(4 * (yFromTop * width + x), 4 * (yFromTop * width + x) + 4)];
}

/**
 * Checks every vertex of `mesh`: the image at its UV is the texel three.js shows there. glTF puts v = 0 at
 * the image's top row (flipY false), OBJ at its bottom row (TextureLoader, flipY true).
 */
function expectTexelsAtUvs(mesh: Mesh, image: UvImage, stored: Uint8Array, vZeroAt: 'top' | 'bottom'): void {
  const uv = mesh.geometry.getAttribute('uv');
  expect(uv.count).toBeGreaterThan(0);
  for (let i = 0; i < uv.count; i++) {
    const u = uv.getX(i);
    const v = uv.getY(i);
    const column = Math.floor(u * 4);
    const row = vZeroAt === 'top' ? Math.floor(v * 4) : 3 - Math.floor(v * 4);
    expect(texelAt(image, u, v)).toEqual(storedTexel(stored, 4, column, row));
  }
}

function flipped(rgba: Uint8Array, width: number, height: number): Uint8Array {
  const out = new Uint8Array(rgba.length);
  for (let y = 0; y < height; y++)
    out.set(rgba.subarray(y * width * 4, (y + 1) * width * 4), (height - 1 - y) * width * 4);
  return out;
}

/** Packs glTF JSON and its buffer as a GLB (the fixture builder's layout, for JSON edited after building). */
function glb(json: object, bin: Uint8Array): Uint8Array {
  const text = new TextEncoder().encode(JSON.stringify(json));
  const jsonLength = text.length + ((4 - (text.length % 4)) % 4);
  const out = new Uint8Array(12 + 8 + jsonLength + 8 + bin.length);
  const view = new DataView(out.buffer);
  view.setUint32(0, 0x46546c67, true);
  view.setUint32(4, 2, true);
  view.setUint32(8, out.length, true);
  view.setUint32(12, jsonLength, true);
  view.setUint32(16, 0x4e4f534a, true);
  out.set(text, 20);
  out.fill(0x20, 20 + text.length, 20 + jsonLength);
  view.setUint32(20 + jsonLength, bin.length, true);
  view.setUint32(24 + jsonLength, 0x004e4942, true);
  out.set(bin, 28 + jsonLength);
  return out;
}

function write(name: string, contents: string | Uint8Array): string {
  const path = join(dir, name);
  mkdirSync(join(path, '..'), { recursive: true });
  writeFileSync(path, contents);
  return path;
}

/** The parts of the fixtures' glTF JSON that the cases edit. */
interface FixtureJson {
  buffers: { uri?: string }[];
  images: { uri?: string; bufferView?: number; mimeType?: string; name?: string }[];
  textures: { source?: number; extensions?: Record<string, { source: number }> }[];
  materials: {
    name?: string;
    pbrMetallicRoughness: { baseColorTexture: { index: number; extensions?: Record<string, unknown> } };
  }[];
  extensionsUsed?: string[];
  extensionsRequired?: string[];
}

function gltfFixture(meshes: FixtureMesh[]): { json: FixtureJson; bin: Uint8Array } {
  const { json, bin } = buildGltf(meshes);
  return { json: json as unknown as FixtureJson, bin };
}

/** A quad with a PNG texture as a glTF JSON + buffer, ready to edit. */
function texturedQuad(png = encodePng(4, 4, pattern())): { json: FixtureJson; bin: Uint8Array } {
  return gltfFixture([{ ...QUAD, name: 'quad', texture: { mimeType: 'image/png', bytes: png } }]);
}

describe('loadModelWithImages: glTF and GLB', () => {
  it('decodes a PNG embedded in a GLB, rows as stored (glTF: v = 0 at the top)', async () => {
    const rgba = pattern();
    const { json, bin } = texturedQuad(encodePng(4, 4, rgba));
    const path = write('embedded-png.glb', glb(json, bin));
    const { model, images, imageProblems } = await loadModelWithImages(path);
    expect(imageProblems).toEqual([]);
    expect(images).toHaveLength(1);
    const image = images[0]!;
    expect([image.width, image.height]).toEqual([4, 4]);
    expect([...image.data]).toEqual([...rgba]);
    expect(image.name).toBe(`${path}: image 0 (embedded)`);
    expectTexelsAtUvs(model.meshes[0], image, rgba, 'top');
  });

  it('decodes a JPEG embedded in a GLB', async () => {
    // 16 × 16 in four 8 × 8 blocks of one colour each (JPEG's own blocks), so the lossy codec keeps them.
    const colours = [
      [200, 40, 40],
      [40, 200, 40],
      [40, 40, 200],
      [220, 200, 60],
    ];
    const rgba = new Uint8Array(16 * 16 * 4);
    for (let y = 0; y < 16; y++) {
      for (let x = 0; x < 16; x++) rgba.set([...colours[2 * (y >> 3) + (x >> 3)], 255], 4 * (16 * y + x));
    }
    const jpeg = encodeJpeg({ data: rgba, width: 16, height: 16 }, 100).data;
    expect([jpeg[0], jpeg[1]]).toEqual([0xff, 0xd8]);
    const { json, bin } = buildGltf([{ ...QUAD, texture: { mimeType: 'image/jpeg', bytes: new Uint8Array(jpeg) } }]);
    const { images, imageProblems } = await loadModelWithImages(write('embedded-jpeg.glb', glb(json, bin)));
    expect(imageProblems).toEqual([]);
    const image = images[0]!;
    expect([image.width, image.height]).toEqual([16, 16]);
    // Block (bx, by) of the stored image is at u = (bx + 0.5) / 2, v = (by + 0.5) / 2 (v = 0 at the top).
    for (let by = 0; by < 2; by++) {
      for (let bx = 0; bx < 2; bx++) {
        const texel = texelAt(image, (bx + 0.5) / 2, (by + 0.5) / 2);
        for (let c = 0; c < 3; c++) expect(Math.abs(texel[c] - colours[2 * by + bx][c])).toBeLessThanOrEqual(3);
        expect(texel[3]).toBe(255);
      }
    }
  });

  it('gives each mesh of a multi-mesh GLB its own texture', async () => {
    const a = pattern(0);
    const b = pattern(90);
    const { json, bin } = buildGltf([
      { ...QUAD, name: 'left', texture: { mimeType: 'image/png', bytes: encodePng(4, 4, a) } },
      { ...QUAD, name: 'untextured', translation: [4, 0, 0] },
      { ...QUAD, name: 'right', translation: [2, 0, 0], texture: { mimeType: 'image/png', bytes: encodePng(4, 4, b) } },
    ]);
    const { model, images, imageProblems } = await loadModelWithImages(write('three-meshes.glb', glb(json, bin)));
    expect(imageProblems).toEqual([]);
    const byName = new Map(model.meshes.map((m, i) => [m.name, images[i]]));
    expect([...byName.keys()].sort()).toEqual(['left', 'right', 'untextured']);
    expect([...byName.get('left')!.data]).toEqual([...a]);
    expect([...byName.get('right')!.data]).toEqual([...b]);
    expect(byName.get('untextured')).toBeNull();
  });

  it('reads a .gltf image beside it (percent-encoded URI, in a subfolder) and from a data: URI', async () => {
    const rgba = pattern(20);
    const png = encodePng(4, 4, rgba);
    const { json, bin } = texturedQuad(png);
    json.buffers[0].uri = 'quad.bin';
    json.images[0] = { uri: 'textures/rock%20colour.png' };
    write('beside/quad.bin', bin);
    write('beside/textures/rock colour.png', png);
    const path = write('beside/quad.gltf', JSON.stringify(json));
    const beside = await loadModelWithImages(path);
    expect(beside.imageProblems).toEqual([]);
    expect([...beside.images[0]!.data]).toEqual([...rgba]);
    expect(beside.images[0]!.name).toBe(`${path}: textures/rock%20colour.png`);
    expectTexelsAtUvs(beside.model.meshes[0], beside.images[0]!, rgba, 'top');

    json.images[0] = { uri: `data:image/png;base64,${Buffer.from(png).toString('base64')}` };
    const inline = await loadModelWithImages(write('beside/inline.gltf', JSON.stringify(json)));
    expect(inline.imageProblems).toEqual([]);
    expect([...inline.images[0]!.data]).toEqual([...rgba]);
  });

  it('refuses KTX2 and WebP textures, naming texture and material, and still loads the model', async () => {
    const { json, bin } = gltfFixture([
      { ...QUAD, name: 'ktx', texture: { mimeType: 'image/ktx2', bytes: new Uint8Array(16) } },
    ]);
    json.images[0].name = 'albedo.ktx2';
    json.materials[0].name = 'Rock';
    const ktx2 = await loadModelWithImages(write('ktx2.glb', glb(json, bin)));
    expect(ktx2.model.triangleCount).toBe(2);
    expect(ktx2.images).toEqual([null]);
    expect(ktx2.imageProblems).toEqual([
      {
        meshes: [0],
        texture: 'albedo.ktx2',
        material: 'Rock',
        message: `${join(dir, 'ktx2.glb')}: texture "albedo.ktx2" of material "Rock" is KTX2 (KHR_texture_basisu): not supported (only PNG and JPEG textures are read)`,
      },
    ]);

    // EXT_texture_webp without a fallback, and a WebP image as a plain source.
    const webp = texturedQuad();
    webp.json.images[0] = { bufferView: webp.json.images[0].bufferView, mimeType: 'image/webp', name: 'bark.webp' };
    webp.json.textures[0] = { extensions: { EXT_texture_webp: { source: 0 } } };
    webp.json.extensionsUsed = ['EXT_texture_webp'];
    webp.json.extensionsRequired = ['EXT_texture_webp'];
    const viaExtension = await loadModelWithImages(write('webp-ext.glb', glb(webp.json, webp.bin)));
    expect(viaExtension.images).toEqual([null]);
    expect(viaExtension.imageProblems.map((p) => p.message)).toEqual([
      `${join(dir, 'webp-ext.glb')}: texture "bark.webp" of material "material 0" is WebP (EXT_texture_webp): not supported (only PNG and JPEG textures are read)`,
    ]);
    webp.json.textures[0] = { source: 0 };
    delete webp.json.extensionsUsed;
    delete webp.json.extensionsRequired;
    const plain = await loadModelWithImages(write('webp-plain.glb', glb(webp.json, webp.bin)));
    expect(plain.imageProblems.map((p) => p.message)).toEqual([
      `${join(dir, 'webp-plain.glb')}: texture "bark.webp" of material "material 0" is WebP (image/webp): not supported (only PNG and JPEG textures are read)`,
    ]);
  });

  it('uses the PNG fallback of a texture that also has a WebP source', async () => {
    const rgba = pattern(5);
    const { json, bin } = texturedQuad(encodePng(4, 4, rgba));
    json.images.push({ bufferView: json.images[0].bufferView, mimeType: 'image/webp' });
    json.textures[0] = { source: 0, extensions: { EXT_texture_webp: { source: 1 } } };
    json.extensionsUsed = ['EXT_texture_webp'];
    const { images, imageProblems } = await loadModelWithImages(write('webp-fallback.glb', glb(json, bin)));
    expect(imageProblems).toEqual([]);
    expect([...images[0]!.data]).toEqual([...rgba]);
  });

  it('refuses a texture with a KHR_texture_transform that moves it', async () => {
    const { json, bin } = texturedQuad();
    json.materials[0].pbrMetallicRoughness.baseColorTexture.extensions = {
      KHR_texture_transform: { scale: [2, 2] },
    };
    json.extensionsUsed = ['KHR_texture_transform'];
    const { images, imageProblems } = await loadModelWithImages(write('transform.glb', glb(json, bin)));
    expect(images).toEqual([null]);
    expect(imageProblems.map((p) => p.message)).toEqual([
      `${join(dir, 'transform.glb')}: texture "image 0 (embedded)" of material "material 0" has a UV transform (KHR_texture_transform: offset 0, 0, scale 2, 2, rotation 0): not supported`,
    ]);
  });

  it('refuses images over the size limit or the memory budget, and says so', async () => {
    const wide = buildGltf([
      { ...QUAD, texture: { mimeType: 'image/png', bytes: encodePng(16385, 1, new Uint8Array(16385 * 4)) } },
    ]);
    const tooWide = await loadModelWithImages(write('wide.glb', glb(wide.json, wide.bin)));
    expect(tooWide.images).toEqual([null]);
    expect(tooWide.imageProblems[0].message).toMatch(/is 16385 × 1 texels, more than the 16384 × 16384 that are read$/);

    const { json, bin } = texturedQuad();
    const overBudget = await loadModelWithImages(write('budget.glb', glb(json, bin)), { budgetBytes: 40 });
    expect(overBudget.images).toEqual([null]);
    expect(overBudget.imageProblems[0].message).toMatch(
      /image 0 \(embedded\)" of material "material 0" would take 64 B decoded \(4 × 4\), beyond the 40 B allowed for the model's textures \(0 B already used\)$/,
    );
  });

  it('names a missing or corrupt image file and loads the model without it', async () => {
    const { json, bin } = texturedQuad();
    json.buffers[0].uri = 'quad.bin';
    write('broken/quad.bin', bin);
    json.images[0] = { uri: 'gone.png' };
    const missing = await loadModelWithImages(write('broken/missing.gltf', JSON.stringify(json)));
    expect(missing.model.triangleCount).toBe(2);
    expect(missing.imageProblems[0].message).toMatch(
      /missing\.gltf: texture "gone\.png" of material "material 0" could not be read \(.*gone\.png: no such file\)$/,
    );
    const png = encodePng(4, 4, pattern());
    write('broken/cut.png', png.subarray(0, 40));
    json.images[0] = { uri: 'cut.png' };
    const cut = await loadModelWithImages(write('broken/cut.gltf', JSON.stringify(json)));
    expect(cut.images).toEqual([null]);
    expect(cut.imageProblems[0].message).toMatch(
      /texture "cut\.png" of material "material 0" could not be decoded as PNG/,
    );
  });

  it('refuses image and buffer URIs outside the model folder, absolute paths and URLs with a CliError', async () => {
    write('secret.png', encodePng(4, 4, pattern()));
    const { json, bin } = texturedQuad();
    json.buffers[0].uri = 'quad.bin';
    write('jail/quad.bin', bin);
    const cases: [string, RegExp][] = [
      ['../secret.png', /is "\.\.\/secret\.png", outside the model's folder/],
      ['textures/../../secret.png', /is "textures\/\.\.\/\.\.\/secret\.png", outside the model's folder/],
      [join(dir, 'secret.png'), /, an absolute path:/],
      ['http://example.org/a.png', /is "http:\/\/example\.org\/a\.png", a URL \(http:\)/],
      ['file:///etc/passwd', /, a URL \(file:\)/],
    ];
    for (const [uri, problem] of cases) {
      json.images[0] = { uri };
      const path = write('jail/model.gltf', JSON.stringify(json));
      const error = await loadModelWithImages(path).catch((e: unknown) => e);
      expect(error).toBeInstanceOf(CliError);
      expect((error as Error).message).toMatch(problem);
      expect((error as Error).message).toContain(`${path}: the texture of material "material 0" is "${uri}"`);
      expect((error as Error).message).toContain(
        `only files in the model's folder (${join(dir, 'jail')}) and below are read`,
      );
    }
    // Buffers too, with or without images.
    json.images[0] = { uri: 'ok.png' };
    json.buffers[0].uri = '../quad.bin';
    const error = await loadModelFile(write('jail/escape.gltf', JSON.stringify(json))).catch((e: unknown) => e);
    expect(error).toBeInstanceOf(CliError);
    expect((error as Error).message).toMatch(
      /escape\.gltf: its buffer is "\.\.\/quad\.bin", outside the model's folder/,
    );
  });
});

describe('loadModelWithImages: OBJ with MTL', () => {
  const obj = (mtllib: string, materials: string[] = ['Rock']) =>
    [
      `mtllib ${mtllib}`,
      'v 0 0 0',
      'v 1 0 0',
      'v 1 1 0',
      'v 0 1 0',
      'vt 0.125 0.125',
      'vt 0.875 0.125',
      'vt 0.875 0.875',
      'vt 0.125 0.875',
      `usemtl ${materials[0]}`,
      'f 1/1 2/2 3/3',
      ...(materials.length > 1 ? [`usemtl ${materials[1]}`] : []),
      'f 1/1 3/3 4/4',
      '',
    ].join('\n');

  it('reads the map_Kd beside it, rows turned to v = 0 first (OBJ: v = 0 at the bottom)', async () => {
    const rgba = pattern(30);
    write('obj/rock colour.png', encodePng(4, 4, rgba));
    write('obj/quad.mtl', 'newmtl Rock\nKd 1 1 1\nmap_Kd rock colour.png\nmap_Bump missing-normal.png\n');
    const path = write('obj/quad.obj', obj('quad.mtl'));
    const { model, images, imageProblems, warnings } = await loadModelWithImages(path);
    expect(warnings).toEqual([]);
    expect(imageProblems).toEqual([]);
    expect((model.meshes[0].material as { name: string }).name).toBe('Rock');
    const image = images[0]!;
    expect([...image.data]).toEqual([...flipped(rgba, 4, 4)]);
    expect(image.name).toBe(`${path}: rock colour.png`);
    expectTexelsAtUvs(model.meshes[0], image, rgba, 'bottom');
  });

  it('says when the material library is missing', async () => {
    const path = write('obj4/lonely.obj', obj('gone.mtl'));
    const { images, imageProblems } = await loadModelWithImages(path);
    expect(images).toEqual([null]);
    expect(imageProblems.map((p) => p.message)).toEqual([
      `${path}: material library "gone.mtl" could not be read (${join(dir, 'obj4', 'gone.mtl')}: no such file)`,
    ]);
  });

  it('refuses a WebP map_Kd, and a mesh whose materials use different textures', async () => {
    write(
      'obj2/bark.webp',
      new Uint8Array([...new TextEncoder().encode('RIFF'), 0, 0, 0, 0, ...new TextEncoder().encode('WEBP')]),
    );
    write('obj2/a.png', encodePng(4, 4, pattern()));
    write('obj2/m.mtl', 'newmtl Bark\nmap_Kd bark.webp\nnewmtl A\nmap_Kd a.png\n');
    const webp = await loadModelWithImages(write('obj2/webp.obj', obj('m.mtl', ['Bark'])));
    expect(webp.images).toEqual([null]);
    expect(webp.imageProblems.map((p) => p.message)).toEqual([
      `${join(dir, 'obj2/webp.obj')}: texture "bark.webp" of material "Bark" is WebP: not supported (only PNG and JPEG textures are read)`,
    ]);
    const mixed = await loadModelWithImages(write('obj2/mixed.obj', obj('m.mtl', ['Bark', 'A'])));
    expect(mixed.images).toEqual([null]);
    expect(mixed.imageProblems[0].message).toMatch(
      /: texture "bark\.webp" of material "Bark" is one of the textures of mesh "OBJ mesh 1" \(its 2 materials use "bark\.webp", "a\.png"\): only one texture per mesh is read$/,
    );
  });

  it('refuses a map_Kd or mtllib outside the model folder with a CliError', async () => {
    write('obj3/up.mtl', 'newmtl Rock\nmap_Kd ../secret.png\n');
    const error = await loadModelWithImages(write('obj3/up.obj', obj('up.mtl'))).catch((e: unknown) => e);
    expect(error).toBeInstanceOf(CliError);
    expect((error as Error).message).toMatch(
      /up\.obj: the texture of material "Rock" is "\.\.\/secret\.png", outside the model's folder/,
    );
    const library = await loadModelWithImages(write('obj3/lib.obj', obj('../x.mtl'))).catch((e: unknown) => e);
    expect(library).toBeInstanceOf(CliError);
    expect((library as Error).message).toMatch(
      /lib\.obj: its material library is "\.\.\/x\.mtl", outside the model's folder/,
    );
  });
});

describe('OBJ and MTL reading, as three.js reads them', () => {
  it('finds mtllib lines without decoding the file, as OBJLoader does', () => {
    const text =
      '# mtllib not.mtl\n  mtllib first lib.mtl\r\nv 0 0 0\nusemtl x mtllib no.mtl\nmtllib second.mtl\nmtllib second.mtl';
    expect(objMaterialLibraries(new TextEncoder().encode(text).buffer as ArrayBuffer)).toEqual([
      'first lib.mtl',
      'second.mtl',
    ]);
  });

  it('reads each material’s last map_Kd and gives the loader the MTL without texture lines', () => {
    const mtl = [
      'newmtl A',
      'Kd 0.5 0.5 0.5',
      'map_Kd old.png',
      'MAP_KD -bm 0.2 a.png',
      'bump a_normal.png',
      'newmtl B',
      'map_Kd b.png',
      'newmtl B',
      'Ka 1 1 1',
    ].join('\n');
    const { materials, maps, stripped } = parseMtl(mtl);
    expect([...materials]).toEqual(['A', 'B']);
    expect([...maps]).toEqual([['A', '-bm 0.2 a.png']]);
    expect(stripped).toBe(['newmtl A', 'Kd 0.5 0.5 0.5', 'newmtl B', 'newmtl B', 'Ka 1 1 1'].join('\n'));
  });

  it('separates map_Kd options from the file name, and reports -o/-s that move the texture', () => {
    expect(textureOptions('-s 1 1 1 -o 0 0 0 rock colour.png')).toEqual({ file: 'rock colour.png', transform: null });
    expect(textureOptions('-clamp on -s 2 2 tex.png')).toEqual({ file: 'tex.png', transform: '-s 2 2' });
    expect(textureOptions('-o 0.5 -blendu off tex.png')).toEqual({ file: 'tex.png', transform: '-o 0.5' });
    expect(textureOptions('-s.png')).toEqual({ file: '-s.png', transform: null });
  });
});
