/**
 * The GLB export's scene as a worker payload: a scene built as exportGlb builds it (an untextured mesh with
 * paint baked in, meshes sharing a DataTexture-mapped material's texture, curves sharing a material, a
 * georeference) goes through sceneToPayload → payloadToScene and GLTFExporter writes the same GLB as from the
 * original. The payload holds copies; what it cannot carry is refused, and exportGlb then writes in-thread.
 */
import { createRequire } from 'node:module';
import {
  DataTexture,
  InterleavedBuffer,
  InterleavedBufferAttribute,
  type Line,
  type Material,
  type Mesh,
  MeshPhysicalMaterial,
  MeshStandardMaterial,
  RGBAFormat,
  type Scene,
  SRGBColorSpace,
  type Texture,
  UnsignedByteType,
} from 'three';
import { describe, expect, it } from 'vitest';
import type { CurveId, LayerId } from '../../../src/core/document/ids';
import type { CurveRecord } from '../../../src/core/document/records';
import type { ModelFrame } from '../../../src/core/georef/modelFrame';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';
import {
  payloadToScene,
  ScenePayloadUnsupportedError,
  sceneToPayload,
} from '../../../src/scene/export/exportScenePayload';
import {
  buildGlbScene,
  exportGlb,
  type GlbJob,
  type GlbLayer,
  type GlbWorkerRun,
  writeGlb,
} from '../../../src/scene/export/glbExport';
import type { LoadedModel } from '../../../src/scene/loading/loadModel';
import { installFileReader, useCanvasStandIn } from './exporterGlobals';
import { fakePaint } from './fakePaint';
import { loadQuadGlb } from './quadModels';

installFileReader();

const validator = createRequire(import.meta.url)('gltf-validator') as {
  validateBytes(data: Uint8Array): Promise<{ issues: { numErrors: number } }>;
};

const LAYER = 'layer:a' as LayerId;
const LAYERS = new Map<string, GlbLayer>([[LAYER, { name: 'Faults', visible: true }]]);

function curve(id: string, points: number[][], closed: boolean, color: [number, number, number]): CurveRecord {
  const keyPoints = closed ? points.slice(0, -1) : points;
  const keys = new Float64Array(keyPoints.length * KEY_STRIDE);
  keyPoints.forEach((p, k) => {
    keys.set([p[0], p[1], p[2], 0, 0, 1, 0, 0], k * KEY_STRIDE);
  });
  return {
    typeName: 'curve',
    id: id as CurveId,
    layerId: LAYER,
    color,
    width: 3,
    visible: true,
    closed,
    smoothing: 'none',
    follow: null,
    spline: null,
    keys,
    points: new Float64Array(points.flat()),
    keyIndex: Int32Array.from(keyPoints.map((_, k) => k)),
    sourceStrokeId: null,
    createdAt: 1,
  };
}

const RED: [number, number, number] = [0.9, 0.2, 0.05];
// Two curves of one colour: they share one material in the export scene.
const CURVES = [
  curve(
    'curve:open',
    [
      [0.1, 0.1, 0],
      [0.4, 0.2345, 0],
      [0.9, 0.7, 1e-7],
    ],
    false,
    RED,
  ),
  curve(
    'curve:loop',
    [
      [0.2, 0.2, 0],
      [0.8, 0.2, 0],
      [0.8, 0.8, 0],
      [0.2, 0.2, 0],
    ],
    true,
    RED,
  ),
  curve(
    'curve:blue',
    [
      [0, 0, 0],
      [1, 1, 0],
    ],
    false,
    [0, 0.5, 1],
  ),
];

/** A 4×4 RGBA8 texture with distinct texels. */
function checker(): DataTexture {
  const pixels = new Uint8Array(4 * 4 * 4);
  for (let i = 0; i < 16; i++) pixels.set([i * 16, 255 - i * 16, (i * 7) % 256, 255], i * 4);
  const texture = new DataTexture(pixels, 4, 4, RGBAFormat, UnsignedByteType);
  texture.colorSpace = SRGBColorSpace;
  texture.flipY = false;
  texture.offset.set(0.25, 0);
  texture.repeat.set(2, 1);
  texture.name = 'checker';
  texture.needsUpdate = true;
  return texture;
}

/**
 * Three quads far from the origin with a georeference: "scan" untextured (painted in the bake test), "rock" and
 * "rock-2" sharing one material mapped with a DataTexture.
 */
async function texturedModel(): Promise<LoadedModel> {
  const model = await loadQuadGlb([
    { name: 'scan', translation: [500_000, 5_000_000, 300] },
    { name: 'rock', translation: [500_002, 5_000_000, 300] },
    { name: 'rock-2', translation: [500_004, 5_000_000, 300] },
  ]);
  const rockMaterial = new MeshStandardMaterial({ name: 'rock', map: checker(), roughness: 0.7, metalness: 0.1 });
  model.meshes[1].material = rockMaterial;
  model.meshes[2].material = rockMaterial;
  const frame: ModelFrame = {
    ...model.frame,
    georeference: { origin: [32_000_000.5, 1_000_000.25, 12.5], epsg: 25832, source: 'user' },
  };
  return { ...model, frame };
}

/** The JSON chunk and the binary chunk of a GLB. */
function chunks(glb: ArrayBuffer): { json: Record<string, unknown>; bin: Uint8Array } {
  const view = new DataView(glb);
  const jsonLength = view.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(new Uint8Array(glb, 20, jsonLength)));
  const binLength = view.getUint32(20 + jsonLength, true);
  return { json, bin: new Uint8Array(glb, 20 + jsonLength + 8, binLength) };
}

/** Through the payload and back, as the worker does, but in this thread. */
async function roundTrip(scene: Scene): Promise<Scene> {
  const { payload } = await sceneToPayload(scene);
  return payloadToScene(structuredClone(payload));
}

function meshNamed(scene: Scene, name: string): Mesh {
  const mesh = scene.getObjectByName(name) as Mesh | undefined;
  if (!mesh?.isMesh) throw new Error(`no mesh ${name}`);
  return mesh;
}

function expectSameGlb(a: ArrayBuffer, b: ArrayBuffer): void {
  const ca = chunks(a);
  const cb = chunks(b);
  expect(cb.json).toEqual(ca.json);
  expect(cb.bin.byteLength).toBe(ca.bin.byteLength);
  expect(Buffer.from(cb.bin).equals(Buffer.from(ca.bin))).toBe(true);
}

describe('exportScenePayload', () => {
  useCanvasStandIn();

  it('a full export scene (bake, DataTexture map, curves, georeference) gives the same GLB through the payload', async () => {
    const model = await texturedModel();
    const paint = fakePaint(
      8,
      [true, false, false],
      [{ meshIndex: 0, layerId: LAYER, u: 0.3, v: 0.8, rgba: [0, 255, 0, 255] }],
    );
    const options = { bake: true, annotationsOnly: false };
    const { scene, georeference } = buildGlbScene(model, paint, CURVES, LAYERS, options);
    const direct = await writeGlb(scene, georeference, model.name);
    const rebuilt = await roundTrip(scene);
    const viaPayload = await writeGlb(rebuilt, georeference, model.name);
    expectSameGlb(direct, viaPayload);

    // The file really holds what the test means to compare: three meshes, two images, three curves.
    const json = chunks(viaPayload).json as { images: unknown[]; meshes: unknown[]; nodes: { name?: string }[] };
    expect(json.images).toHaveLength(2);
    expect(json.nodes.filter((n) => n.name?.startsWith('curve:'))).toHaveLength(3);
    expect((await validator.validateBytes(new Uint8Array(viaPayload))).issues.numErrors).toBe(0);
  });

  it('annotations only gives the same GLB through the payload', async () => {
    const model = await texturedModel();
    const { scene, georeference } = buildGlbScene(model, null, CURVES, LAYERS, { bake: false, annotationsOnly: true });
    const direct = await writeGlb(scene, georeference, model.name);
    expectSameGlb(direct, await writeGlb(await roundTrip(scene), georeference, model.name));
  });

  it('shares what the scene shares: materials, textures and geometries', async () => {
    const model = await texturedModel();
    const { scene } = buildGlbScene(model, null, CURVES, LAYERS, { bake: false, annotationsOnly: false });
    const { payload } = await sceneToPayload(scene);
    // Three materials for the quads (exportGlb copies one per mesh), two for the curves (one per colour); the
    // rock copies keep the app's one texture.
    expect(payload.materials).toHaveLength(5);
    expect(payload.textures).toHaveLength(1);
    expect(payload.images).toHaveLength(1);
    const rebuilt = payloadToScene(payload);
    const open = rebuilt.getObjectByName('curve:open') as Line;
    const loop = rebuilt.getObjectByName('curve:loop') as Line;
    const blue = rebuilt.getObjectByName('curve:blue') as Line;
    expect(open.material).toBe(loop.material);
    expect(open.material).not.toBe(blue.material);
    const rock = meshNamed(rebuilt, 'rock');
    const rock2 = meshNamed(rebuilt, 'rock-2');
    const rockMap = (rock.material as MeshStandardMaterial).map as Texture;
    expect((rock2.material as MeshStandardMaterial).map).toBe(rockMap);
    expect(rock.geometry.getAttribute('uv').count).toBe(4);
    // The texture's settings come through.
    expect(rockMap.name).toBe('checker');
    expect(rockMap.offset.toArray()).toEqual([0.25, 0]);
    expect(rockMap.repeat.toArray()).toEqual([2, 1]);
    expect(rockMap.colorSpace).toBe(SRGBColorSpace);
    expect(rockMap.flipY).toBe(false);
    expect((rock.material as MeshStandardMaterial).roughness).toBeCloseTo(0.7, 12);
    // Node userData (the curve extras) arrives whole.
    expect(open.userData.draw2vector.id).toBe('curve:open');
    expect(open.userData.draw2vector.keys).toHaveLength(3);
  });

  it('holds copies: the transferred buffers are not the app’s, and later edits of the source do not reach it', async () => {
    const model = await texturedModel();
    const { scene } = buildGlbScene(model, null, CURVES, LAYERS, { bake: false, annotationsOnly: false });
    const sourceMesh = meshNamed(scene, 'rock');
    const position = sourceMesh.geometry.getAttribute('position');
    const map = (sourceMesh.material as MeshStandardMaterial).map as DataTexture;
    const { payload, transfer } = await sceneToPayload(scene);
    const appBuffers = new Set<ArrayBufferLike>([position.array.buffer, map.image.data!.buffer]);
    for (const m of model.meshes) for (const a of Object.values(m.geometry.attributes)) appBuffers.add(a.array.buffer);
    expect(transfer.length).toBeGreaterThan(0);
    for (const buffer of transfer) expect(appBuffers.has(buffer as ArrayBuffer)).toBe(false);

    const before = structuredClone(payload);
    position.setXYZ(0, 42, 42, 42);
    (position.array as Float32Array)[5] = -7;
    map.image.data![0] = 1;
    map.image.data![1] = 2;
    expect(payload).toEqual(before);
    const rebuilt = payloadToScene(payload);
    expect(meshNamed(rebuilt, 'rock').geometry.getAttribute('position').getX(0)).toBe(0);
  });

  it('de-interleaves interleaved attributes into the same accessors', async () => {
    const model = await texturedModel();
    const { scene, georeference } = buildGlbScene(model, null, [], LAYERS, { bake: false, annotationsOnly: false });
    const mesh = meshNamed(scene, 'scan');
    const plain = mesh.geometry.clone();
    // position and uv interleaved in one buffer (stride 5), as GLTFLoader makes them for interleaved files.
    const position = plain.getAttribute('position');
    const uv = plain.getAttribute('uv');
    const data = new Float32Array(position.count * 5);
    for (let i = 0; i < position.count; i++)
      data.set([position.getX(i), position.getY(i), position.getZ(i), uv.getX(i), uv.getY(i)], i * 5);
    const buffer = new InterleavedBuffer(data, 5);
    plain.setAttribute('position', new InterleavedBufferAttribute(buffer, 3, 0));
    plain.setAttribute('uv', new InterleavedBufferAttribute(buffer, 2, 3));
    mesh.geometry = plain;
    const direct = await writeGlb(scene, georeference, model.name);
    expectSameGlb(direct, await writeGlb(await roundTrip(scene), georeference, model.name));
  });

  it('refuses what it does not carry, naming the object', async () => {
    const model = await texturedModel();
    const { scene } = buildGlbScene(model, null, CURVES, LAYERS, { bake: false, annotationsOnly: false });
    const mesh = meshNamed(scene, 'rock');
    mesh.material = new MeshPhysicalMaterial({ clearcoat: 1 }) as Material;
    await expect(sceneToPayload(scene)).rejects.toThrow(ScenePayloadUnsupportedError);
    await expect(sceneToPayload(scene)).rejects.toThrow(/"rock" has a MeshPhysicalMaterial/);
  });

  it('exportGlb with a worker run gives the same file as in-thread; what the payload cannot carry is written in-thread', async () => {
    const model = await texturedModel();
    const jobs: GlbJob[] = [];
    const run: GlbWorkerRun = async (job) => {
      jobs.push(job);
      return writeGlb(payloadToScene(structuredClone(job.scene)), job.georeference, 'worker');
    };
    const options = { bake: false, annotationsOnly: false };
    const inThread = await exportGlb(model, null, CURVES, LAYERS, options);
    const viaRun = await exportGlb(model, null, CURVES, LAYERS, options, run);
    expect(jobs).toHaveLength(1);
    expect(jobs[0].georeference).toEqual({ origin: [32_000_000.5, 1_000_000.25, 12.5], epsg: 25832 });
    expectSameGlb(inThread, viaRun);

    // A physical material (a glTF with clearcoat) cannot go through the payload: the same GLB, written here.
    model.meshes[1].material = new MeshPhysicalMaterial({ name: 'coated', clearcoat: 1 });
    const warn = console.warn;
    const warnings: string[] = [];
    console.warn = (message: string) => warnings.push(message);
    try {
      const fallback = await exportGlb(model, null, CURVES, LAYERS, options, run);
      expect(jobs).toHaveLength(1);
      expect(warnings.some((w) => /written on the main thread/.test(w))).toBe(true);
      const json = chunks(fallback).json as { extensionsUsed?: string[] };
      expect(json.extensionsUsed).toContain('KHR_materials_clearcoat');
    } finally {
      console.warn = warn;
    }
  });
});
