import type { Mesh } from 'three';
import type { GLTFParser } from 'three/addons/loaders/GLTFLoader.js';
import { describe, expect, it, vi } from 'vitest';
import { BufferViewsInTasksPlugin } from '../../../src/scene/loading/bufferViewsInTasks';
import { loadModel } from '../../../src/scene/loading/loadModel';
import { cubeArrays } from '../../helpers/fixtures';
import { buildGlb, buildGltf } from '../../helpers/glb';
import { nodeServices } from '../../helpers/nodeServices';

/** A stand-in for GLTFLoader's parser: the JSON, its extensions, and its own loadBufferView (a spy). */
function parserOf(json: Record<string, unknown>) {
  return {
    json,
    extensions: {} as Record<string, unknown>,
    loadBufferView: vi.fn(async () => new ArrayBuffer(0)),
  };
}

describe('BufferViewsInTasksPlugin', () => {
  // A "file": 12 bytes before the chunk, the chunk (16 bytes: 0..15), 8 bytes of another chunk after it.
  const file = new Uint8Array(36);
  for (let i = 0; i < 16; i++) file[12 + i] = i;
  file.fill(0xee, 28);
  const bin = file.subarray(12, 28);
  const json = {
    buffers: [{ byteLength: 16 }],
    bufferViews: [
      { buffer: 0, byteOffset: 4, byteLength: 8 },
      { buffer: 0, byteLength: 4 },
      { buffer: 0, byteOffset: 12, byteLength: 100 },
    ],
  };

  it("copies a GLB's views straight out of the file's bytes, without GLTFLoader's whole copy of the chunk", async () => {
    const parser = parserOf(json);
    const plugin = new BufferViewsInTasksPlugin(parser as unknown as GLTFParser, bin);
    plugin.beforeRoot();
    expect(new Uint8Array(await plugin.loadBufferView(0)!)).toEqual(Uint8Array.of(4, 5, 6, 7, 8, 9, 10, 11));
    expect(new Uint8Array(await plugin.loadBufferView(1)!)).toEqual(Uint8Array.of(0, 1, 2, 3));
    // A range past the chunk stops at its end, as GLTFLoader's slice of the chunk would: never into the next chunk.
    expect(new Uint8Array(await plugin.loadBufferView(2)!)).toEqual(Uint8Array.of(12, 13, 14, 15));
    expect(parser.loadBufferView).not.toHaveBeenCalled();
  });

  it('gives the whole chunk, copied once, only to what asks for the buffer itself', () => {
    const parser = parserOf(json);
    new BufferViewsInTasksPlugin(parser as unknown as GLTFParser, bin).beforeRoot();
    const extension = parser.extensions.KHR_binary_glTF as { body: ArrayBuffer };
    const body = extension.body;
    expect(new Uint8Array(body)).toEqual(bin);
    expect(body).not.toBe(file.buffer);
    expect(extension.body).toBe(body);
  });

  it('leaves small views of a .gltf to GLTFLoader and gives big ones a task of their own', async () => {
    const gltf = {
      buffers: [{ uri: 'a.bin', byteLength: 4 << 20 }],
      bufferViews: [{ byteLength: 64 }, { byteLength: 2 << 20 }],
    };
    const parser = parserOf(gltf);
    const plugin = new BufferViewsInTasksPlugin(parser as unknown as GLTFParser, null);
    expect(plugin.beforeRoot()).toBeNull();
    expect(parser.extensions.KHR_binary_glTF).toBeUndefined();
    expect(plugin.loadBufferView(0)).toBeNull();
    const big = plugin.loadBufferView(1);
    expect(big).toBeInstanceOf(Promise);
    // The copy waits for the next task.
    expect(parser.loadBufferView).not.toHaveBeenCalled();
    await big;
    expect(parser.loadBufferView).toHaveBeenCalledWith(1);
  });

  it('loads a GLB exactly as the same glTF whose buffer GLTFLoader reads itself (a data: URI)', async () => {
    const cube = cubeArrays();
    const shifted = cube.positions.map((v, i) => v + (i % 3) * 10);
    const uvs = new Float32Array((cube.positions.length / 3) * 2).map((_, i) => i / 100);
    const meshes = [
      { positions: cube.positions, index: cube.index, name: 'a' },
      { positions: shifted, index: cube.index, uvs, name: 'b' },
    ];
    const { json, bin } = buildGltf(meshes);
    const uri = `data:application/octet-stream;base64,${Buffer.from(bin).toString('base64')}`;
    const gltf = JSON.stringify({ ...json, buffers: [{ byteLength: bin.length, uri }] });
    const fromGlb = await loadModel({ kind: 'bytes', name: 'two.glb', bytes: buildGlb(meshes) }, nodeServices());
    const fromGltf = await loadModel(
      { kind: 'bytes', name: 'two.gltf', bytes: new TextEncoder().encode(gltf).buffer as ArrayBuffer },
      nodeServices(),
    );
    const arrays = (m: Mesh) => ({
      name: m.name,
      index: Array.from(m.geometry.index?.array ?? []),
      ...Object.fromEntries(Object.entries(m.geometry.attributes).map(([k, a]) => [k, Array.from(a.array)])),
    });
    expect(fromGlb.meshes.map((m) => m.name).sort()).toEqual(['a', 'b']);
    expect(fromGlb.meshes.map(arrays)).toEqual(fromGltf.meshes.map(arrays));
    expect(fromGlb.triangleCount).toBe(24);
  });
});
