import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it, vi } from 'vitest';
import { CliError } from '../../src/cli/errors';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { boundsSize } from '../../src/core/model/inspectMesh';
import { ModelLoadError } from '../../src/scene/loading/loadModel';
import { cubeArrays } from '../helpers/fixtures';
import { buildGltf } from '../helpers/glb';
import { icosphere } from '../helpers/meshes';
import { encodePng } from '../helpers/png';
import { buildDracoGlb } from './dracoGlb';

/** The CLI's model loading, in-process: Node services, Draco, skipped textures, files from disk. */
const dir = mkdtempSync(join(tmpdir(), 'd2v-cli-load-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

describe('loadModelFile (CLI, Node services)', () => {
  it('reads a Draco-compressed GLB with draco3dgltf, and never decodes its texture', async () => {
    const sphere = icosphere(2, 0.5, 0);
    const png = encodePng(2, 2, new Uint8Array(16).fill(200));
    const path = join(dir, 'sphere_draco.glb');
    writeFileSync(path, new Uint8Array(await buildDracoGlb(sphere, png)));
    const errors = vi.spyOn(console, 'error');
    const warnings = vi.spyOn(console, 'warn');
    const { model, diagonal } = await loadModelFile(path);
    expect(model.triangleCount).toBe(sphere.index.length / 3);
    for (const s of boundsSize(model.bounds)) expect(s).toBeCloseTo(1, 3);
    expect(diagonal).toBeCloseTo(Math.sqrt(3), 3);
    expect(model.meshes[0].geometry.boundsTree).toBeTruthy();
    // Without the skip, GLTFLoader would try to decode the PNG (no DOM in Node) and log an error.
    expect(errors).not.toHaveBeenCalled();
    expect(warnings).not.toHaveBeenCalled();
    errors.mockRestore();
    warnings.mockRestore();
  });

  it('reads a .gltf with its external .bin from the same folder', async () => {
    const { positions, index } = cubeArrays();
    const { json, bin } = buildGltf([{ positions, index }]);
    (json.buffers as { uri?: string }[])[0].uri = 'cube%20data.bin';
    writeFileSync(join(dir, 'cube.gltf'), JSON.stringify(json));
    writeFileSync(join(dir, 'cube data.bin'), bin);
    const { model } = await loadModelFile(join(dir, 'cube.gltf'));
    expect(model.triangleCount).toBe(12);
  });

  it('names the missing .bin of a .gltf', async () => {
    const { positions, index } = cubeArrays();
    const { json } = buildGltf([{ positions, index }]);
    (json.buffers as { uri?: string }[])[0].uri = 'gone.bin';
    const path = join(dir, 'lonely.gltf');
    writeFileSync(path, JSON.stringify(json));
    const error = await loadModelFile(path).catch((e: unknown) => e);
    expect(error).toBeInstanceOf(CliError);
    expect((error as Error).message).toMatch(
      /lonely\.gltf: its buffer "gone\.bin" could not be read \(.*gone\.bin: no such file\)/,
    );
  });

  it('passes on ModelLoadError messages, naming the file by the path given', async () => {
    const path = join(dir, 'broken.glb');
    writeFileSync(path, new Uint8Array([0x67, 0x6c, 0x54, 0x46, 2, 0, 0, 0, 99, 0, 0, 0]));
    const error = await loadModelFile(path).catch((e: unknown) => e);
    expect(error).toBeInstanceOf(ModelLoadError);
    expect((error as Error).message).toMatch(
      new RegExp(`^${path.replace(/[.*+?^${}()|[\]\\]/g, '\\$&')}: could not be read as glTF`),
    );
  });

  it('says when the model file does not exist', async () => {
    await expect(loadModelFile(join(dir, 'nope.obj'))).rejects.toThrow(`${join(dir, 'nope.obj')}: no such file`);
  });
});
