import { describe, expect, it } from 'vitest';
import { sanitizeName, UniqueNames } from '../../../src/scene/export/exportNames';
import { exportTextureMaps } from '../../../src/scene/export/textureMaps';
import { fakePaint, pixelAt } from './fakePaint';
import { decodePng } from './pngDecode';
import { loadQuadGlb, loadQuadObj } from './quadModels';

const SIZE = 8;
const GREEN: [number, number, number, number] = [0, 255, 0, 255];
/** Painted at UV (0.3, 0.8): render-target column 2, row 6 counted from v = 0. */
const U = 0.3;
const V = 0.8;

describe('exportTextureMaps', () => {
  it('places a texel painted at UV (u, v) at column u·w, row v·h from the top for glTF (flipY false)', async () => {
    const model = await loadQuadGlb([{ name: 'scan' }]);
    const paint = fakePaint(SIZE, [true], [{ meshIndex: 0, layerId: 'layer:a', u: U, v: V, rgba: GREEN }]);
    const files = await exportTextureMaps(paint, model, [{ id: 'layer:a', name: 'Faults' }]);
    expect(files.map((f) => f.name)).toEqual(['scan_Faults.png', 'scan_Faults_over_texture.png']);
    const alone = decodePng(files[0].png);
    expect([alone.width, alone.height]).toEqual([SIZE, SIZE]);
    expect(pixelAt(alone, 2, 6)).toEqual([0, 255, 0, 255]);
    // Transparent elsewhere, in particular at the mirrored row.
    expect(pixelAt(alone, 2, SIZE - 1 - 6)).toEqual([0, 0, 0, 0]);
    let painted = 0;
    for (let i = 3; i < alone.pixels.length; i += 4) if (alone.pixels[i] > 0) painted++;
    expect(painted).toBe(1);
    // Over the base colour (GLTFLoader's default material: white), opaque everywhere.
    const over = decodePng(files[1].png);
    expect(pixelAt(over, 2, 6)).toEqual([0, 255, 0, 255]);
    expect(pixelAt(over, 2, 1)).toEqual([255, 255, 255, 255]);
  });

  it('places it at row (1 − v)·h from the top for OBJ, whose textures load with flipY', async () => {
    const model = await loadQuadObj('quad');
    const paint = fakePaint(SIZE, [true], [{ meshIndex: 0, layerId: 'layer:a', u: U, v: V, rgba: GREEN }]);
    const [alone] = await exportTextureMaps(paint, model, [{ id: 'layer:a', name: 'Faults' }]);
    expect(pixelAt(decodePng(alone.png), 2, SIZE - 1 - 6)).toEqual([0, 255, 0, 255]);
  });

  it('un-premultiplies and sRGB-encodes paint, and blends it over the base in linear light', async () => {
    const model = await loadQuadGlb([{ name: 'scan' }]);
    // Linear red 0.5 at half coverage, premultiplied.
    const paint = fakePaint(
      SIZE,
      [true],
      [{ meshIndex: 0, layerId: 'layer:a', u: 0.1, v: 0.1, rgba: [64, 0, 0, 128] }],
    );
    const [alone, over] = await exportTextureMaps(paint, model, [{ id: 'layer:a', name: 'a' }]);
    expect(pixelAt(decodePng(alone.png), 0, 0)).toEqual([188, 0, 0, 128]);
    // 64/255 + white (1.0) × (1 − 128/255) in linear light (red), 0 + 1 × (1 − 128/255) (green, blue).
    const srgb = (c: number) => Math.round((1.055 * c ** (1 / 2.4) - 0.055) * 255);
    const keep = 1 - 128 / 255;
    const [r, g, b, a] = pixelAt(decodePng(over.png), 0, 0);
    expect(Math.abs(r - srgb(64 / 255 + keep))).toBeLessThanOrEqual(1);
    expect(Math.abs(g - srgb(keep))).toBeLessThanOrEqual(1);
    expect([b, a]).toEqual([g, 255]);
    // Blending the sRGB bytes instead would give 127: much darker.
    expect(g).toBeGreaterThan(180);
  });

  it('writes one file pair per painted mesh and layer, named after both, sanitized and unique', async () => {
    const model = await loadQuadGlb([{ name: 'north wall' }, { name: 'south' }, { name: 'roof' }]);
    const meshNames = model.meshes.map((m) => m.name);
    const paint = fakePaint(
      SIZE,
      [true, true, false],
      [
        { meshIndex: 0, layerId: 'layer:a', u: 0.5, v: 0.5, rgba: GREEN },
        { meshIndex: 1, layerId: 'layer:b', u: 0.5, v: 0.5, rgba: GREEN },
        { meshIndex: 2, layerId: 'layer:a', u: 0.5, v: 0.5, rgba: GREEN },
      ],
    );
    const layers = [
      { id: 'layer:a', name: 'Faults / joints' },
      { id: 'layer:b', name: 'faults: joints' },
      { id: 'layer:c', name: 'empty' },
    ];
    const files = await exportTextureMaps(paint, model, layers);
    const m0 = sanitizeName(meshNames[0], 'mesh0');
    const m1 = sanitizeName(meshNames[1], 'mesh1');
    expect(files.map((f) => [f.name, f.meshIndex, f.layerId, f.kind])).toEqual([
      [`${m0}_Faults_joints.png`, 0, 'layer:a', 'paint'],
      [`${m0}_Faults_joints_over_texture.png`, 0, 'layer:a', 'over-texture'],
      [`${m1}_faults_joints-2.png`, 1, 'layer:b', 'paint'],
      [`${m1}_faults_joints-2_over_texture.png`, 1, 'layer:b', 'over-texture'],
    ]);
    for (const f of files) expect(f.name).toMatch(/^[A-Za-z0-9._-]+\.png$/);
  });

  it('sanitizes names and keeps them unique ignoring case', () => {
    expect(sanitizeName('  Öl-Schiefer  (Süd) ', 'x')).toBe('Ol-Schiefer_Sud');
    expect(sanitizeName('../..', 'fallback')).toBe('fallback');
    const names = new UniqueNames();
    expect(['a.png', 'A.png', 'a.png', 'a-2.png'].map((n) => names.claim(n))).toEqual([
      'a.png',
      'A-2.png',
      'a-3.png',
      'a-2-2.png',
    ]);
  });
});
