import { execFileSync } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import { expect, test } from '@playwright/test';
import { encodeToKTX2 } from 'ktx2-encoder';
import { generateRockSlab, rockSlabTriangleCount } from '../src/core/model/rockSlab';
import { buildGlb } from '../tests/helpers/glb';
import { collectErrors, openApp, waitForLoad } from './helpers';

// Compressed glTF variants made by the test from the generated rock, with real encoders:
// meshoptimizer's gltfpack (EXT_meshopt_compression) and Basis Universal (KHR_texture_basisu).
const ROCK = { cellSizeM: 0.05, textureSize: 0 } as const;

function rockGlb(texture?: { mimeType: 'image/ktx2'; bytes: Uint8Array }): ArrayBuffer {
  const r = generateRockSlab(ROCK);
  return buildGlb([{ positions: r.positions, normals: r.normals, uvs: r.uvs, index: r.index, texture }]);
}

test('a meshopt-compressed, quantized GLB (gltfpack) loads with the meshopt decoder', async ({ page }, info) => {
  const errors = collectErrors(page);
  const plain = info.outputPath('rock.glb');
  const packed = info.outputPath('rock-meshopt.glb');
  writeFileSync(plain, Buffer.from(rockGlb()));
  execFileSync('npx', ['gltfpack', '-i', plain, '-o', packed, '-cc'], { stdio: 'pipe' });
  const json = readFileSync(packed).toString('latin1');
  expect(json).toContain('EXT_meshopt_compression');
  expect(json).toContain('KHR_mesh_quantization');

  const before = await openApp(page);
  await page.getByTestId('file-input').setInputFiles(packed);
  const s = await waitForLoad(page, before.loadCount);
  expect(s.model?.triangleCount).toBe(rockSlabTriangleCount(ROCK));
  expect(s.model?.bboxSize[0]).toBeGreaterThan(1.95);
  expect(errors).toEqual([]);
});

test('a GLB with a KTX2 (Basis) texture loads, transcodes and renders it', async ({ page }) => {
  const errors = collectErrors(page);
  // A flat green texture: if transcoding failed the rock would render white or black.
  const w = 64;
  const rgba = new Uint8Array(w * w * 4);
  for (let i = 0; i < w * w; i++) rgba.set([40, 190, 70, 255], 4 * i);
  const ktx2 = await encodeToKTX2(new Uint8Array(1), {
    isUASTC: false,
    generateMipmap: true,
    isSetKTX2SRGBTransferFunc: true,
    imageDecoder: async () => ({ data: rgba, width: w, height: w }),
  });
  const before = await openApp(page);
  await page.getByTestId('file-input').setInputFiles({
    name: 'rock-ktx2.glb',
    mimeType: 'model/gltf-binary',
    buffer: Buffer.from(rockGlb({ mimeType: 'image/ktx2', bytes: ktx2 })),
  });
  const s = await waitForLoad(page, before.loadCount);
  expect(s.model?.compressedTextureCount).toBe(1);
  const box = (await page.getByTestId('viewport').boundingBox())!;
  const [r, g, b] = await page.evaluate(
    ([x, y]) => window.draw2vector!.readPixel(x, y),
    [box.x + box.width / 2, box.y + box.height / 2],
  );
  expect(g).toBeGreaterThan(r + 30);
  expect(g).toBeGreaterThan(b + 30);
  expect(errors).toEqual([]);
});
