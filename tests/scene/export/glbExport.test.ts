/**
 * GLB export in Node: the annotations-only variant and an untextured model without bake go through three's
 * GLTFExporter, the Khronos validator and three's GLTFLoader; the bake (its PNG needs a canvas) runs with a
 * minimal OffscreenCanvas stand-in whose PNG encoding is the test helper's, so the image's orientation is
 * checked against the glTF convention. Reading textures on the GPU is left to the browser tests.
 */
import { createRequire } from 'node:module';
import { Group, type Line, type LineLoop, type Mesh, Points, PointsMaterial, Vector3 } from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { describe, expect, it } from 'vitest';
import type { CurveId, LayerId } from '../../../src/core/document/ids';
import type { CurveRecord } from '../../../src/core/document/records';
import type { ModelFrame } from '../../../src/core/georef/modelFrame';
import { boundsDiagonal } from '../../../src/core/model/inspectMesh';
import { KEY_STRIDE } from '../../../src/core/vectorize/types';
import { type CurveExtras, exportGlb, type GlbLayer } from '../../../src/scene/export/glbExport';
import type { LoadedModel } from '../../../src/scene/loading/loadModel';
import { installFileReader, useCanvasStandIn } from './exporterGlobals';
import { fakePaint, pixelAt } from './fakePaint';
import { decodePng } from './pngDecode';
import { loadQuadGlb } from './quadModels';

/** The Khronos validator (npm gltf-validator, untyped). */
const validator = createRequire(import.meta.url)('gltf-validator') as {
  validateBytes(data: Uint8Array): Promise<{
    issues: { numErrors: number; messages: { code: string; message: string; severity: number; pointer?: string }[] };
  }>;
};

/** The parts of glTF JSON the tests read. */
interface GltfJson {
  asset: { extras?: unknown };
  nodes: { name?: string; mesh?: number; translation?: number[]; extras?: Record<string, unknown> }[];
  meshes: { primitives: { mode?: number; material?: number }[] }[];
  materials: {
    pbrMetallicRoughness: { baseColorFactor?: number[]; baseColorTexture?: { index: number } };
    extensions?: Record<string, unknown>;
  }[];
  textures: { source: number }[];
  images: { mimeType: string; bufferView: number }[];
  bufferViews: { byteOffset?: number; byteLength: number }[];
}

installFileReader();

const LAYER_A = 'layer:a' as LayerId;
const LAYER_HIDDEN = 'layer:hidden' as LayerId;
const LAYERS = new Map<string, GlbLayer>([
  [LAYER_A, { name: 'Faults', visible: true }],
  [LAYER_HIDDEN, { name: 'Hidden', visible: false }],
]);

function curve(
  id: string,
  points: number[][],
  options: { closed?: boolean; layerId?: LayerId; visible?: boolean; color?: [number, number, number] } = {},
): CurveRecord {
  const closed = options.closed ?? false;
  const keyPoints = closed ? points.slice(0, -1) : points;
  const keys = new Float64Array(keyPoints.length * KEY_STRIDE);
  keyPoints.forEach((p, k) => {
    keys.set([p[0], p[1], p[2], 0, 0, 1, 0, 0], k * KEY_STRIDE);
  });
  return {
    typeName: 'curve',
    id: id as CurveId,
    layerId: options.layerId ?? LAYER_A,
    color: options.color ?? [0.9, 0.2, 0.05],
    width: 3,
    visible: options.visible ?? true,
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

const CURVES: CurveRecord[] = [
  curve('curve:open', [
    [0.1, 0.1, 0],
    [0.4, 0.23456789, 0],
    [0.9, 0.7, 1e-7],
  ]),
  curve(
    'curve:loop',
    [
      [0.2, 0.2, 0],
      [0.8, 0.2, 0],
      [0.8, 0.8, 0],
      [0.2, 0.2, 0],
    ],
    { closed: true, color: [0, 0.5, 1] },
  ),
  curve(
    'curve:hidden',
    [
      [0, 0, 0],
      [1, 1, 0],
    ],
    { visible: false },
  ),
  curve(
    'curve:on-hidden-layer',
    [
      [0, 1, 0],
      [1, 0, 0],
    ],
    { layerId: LAYER_HIDDEN },
  ),
];
const EXPORTED = ['curve:open', 'curve:loop'];

/** A quad far from the origin (UTM-like), re-centred by the loader, with a georeference. */
async function farModel(): Promise<LoadedModel> {
  const model = await loadQuadGlb([{ name: 'scan', translation: [500_000, 5_000_000, 300] }]);
  expect(model.frame.offset).not.toEqual([0, 0, 0]);
  const frame: ModelFrame = {
    ...model.frame,
    georeference: { origin: [32_000_000.5, 1_000_000.25, 12.5], epsg: 25832, source: 'user' },
  };
  return { ...model, frame };
}

/** The JSON chunk of a GLB. */
function glbJson(glb: ArrayBuffer): GltfJson {
  const view = new DataView(glb);
  const length = view.getUint32(12, true);
  return JSON.parse(new TextDecoder().decode(new Uint8Array(glb, 20, length)));
}

/** The bytes of a bufferView of a GLB. */
function bufferView(glb: ArrayBuffer, json: GltfJson, index: number): Uint8Array {
  const view = new DataView(glb);
  const jsonLength = view.getUint32(12, true);
  const binStart = 20 + jsonLength + 8;
  const bv = json.bufferViews[index];
  return new Uint8Array(glb, binStart + (bv.byteOffset ?? 0), bv.byteLength);
}

async function expectValid(glb: ArrayBuffer): Promise<void> {
  const report = await validator.validateBytes(new Uint8Array(glb));
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  expect(errors, JSON.stringify(errors)).toEqual([]);
  expect(report.issues.numErrors).toBe(0);
}

function reimport(glb: ArrayBuffer): Promise<Group> {
  return new Promise((resolve, reject) => new GLTFLoader().parse(glb, '', (gltf) => resolve(gltf.scene), reject));
}

/** Compares the re-imported curves with the records: ids, colours, closed flags, points within 1e-6 of D. */
function expectCurves(scene: Group, model: LoadedModel): void {
  scene.updateMatrixWorld(true);
  const lines: (Line | LineLoop)[] = [];
  scene.traverse((o) => {
    if (o.userData.draw2vector?.id) lines.push(o as Line);
  });
  expect(lines.map((l) => l.userData.draw2vector.id).sort()).toEqual([...EXPORTED].sort());
  const d = boundsDiagonal(model.bounds);
  const offset = model.frame.offset;
  for (const line of lines) {
    const extras = line.userData.draw2vector as CurveExtras;
    const record = CURVES.find((c) => c.id === extras.id)!;
    expect(extras.color).toEqual([...record.color]);
    expect(extras.closed).toBe(record.closed);
    expect(extras.layer).toBe('Faults');
    expect(extras.layerId).toBe(record.layerId);
    expect((line as LineLoop).isLineLoop === true).toBe(record.closed);
    // Both lie on the quad they were drawn on (keys' normal +Z, the quad's): that plane is the face's.
    expect(extras.orientation).toMatchObject({ undefinedReason: expect.stringMatching(/surface's own plane/) });
    // Keys: file space (model + offset), in float64.
    expect(extras.keys.length).toBe(record.keys.length / KEY_STRIDE);
    extras.keys.forEach((key, k) => {
      for (let c = 0; c < 3; c++)
        expect(Math.abs(key[c] - offset[c] - record.keys[k * KEY_STRIDE + c])).toBeLessThan(1e-9);
    });
    // Points: the scene's coordinates are file space; a closed curve's loop leaves out the repeated end.
    const position = line.geometry.getAttribute('position');
    const expectedCount = record.points.length / 3 - (record.closed ? 1 : 0);
    expect(position.count).toBe(expectedCount);
    const p = new Vector3();
    for (let i = 0; i < expectedCount; i++) {
      p.fromBufferAttribute(position, i).applyMatrix4(line.matrixWorld);
      const error = Math.hypot(
        p.x - offset[0] - record.points[3 * i],
        p.y - offset[1] - record.points[3 * i + 1],
        p.z - offset[2] - record.points[3 * i + 2],
      );
      expect(error).toBeLessThan(1e-6 * d);
    }
    // The material holds the same colour (linear, as glTF wants; three converts back).
    const material = line.material as unknown as {
      color: { getRGB(t: { r: number; g: number; b: number }, s: string): void };
    };
    const srgb = { r: 0, g: 0, b: 0 };
    material.color.getRGB(srgb, 'srgb');
    expect(srgb.r).toBeCloseTo(record.color[0], 4);
    expect(srgb.g).toBeCloseTo(record.color[1], 4);
    expect(srgb.b).toBeCloseTo(record.color[2], 4);
  }
}

describe('exportGlb', () => {
  it('annotations only: just the curves, in the model file frame, valid, and re-imported the same', async () => {
    const model = await farModel();
    const glb = await exportGlb(model, null, CURVES, LAYERS, { bake: false, annotationsOnly: true });
    await expectValid(glb);
    const json = glbJson(glb);
    expect(json.meshes.every((m) => m.primitives.every((p) => p.mode === 2 || p.mode === 3))).toBe(true);
    const root = json.nodes.find((n) => n.name === 'draw2vector')!;
    expect(root.translation).toEqual([...model.frame.offset]);
    const georeference = { origin: [32_000_000.5, 1_000_000.25, 12.5], epsg: 25832 };
    expect(root.extras?.georeference).toEqual(georeference);
    expect(root.extras?.draw2vector).toMatchObject({ offset: [...model.frame.offset], up: 'y' });
    expect(json.asset.extras).toEqual({ georeference });
    const scene = await reimport(glb);
    let meshes = 0;
    scene.traverse((o) => {
      if ((o as Mesh).isMesh) meshes++;
    });
    expect(meshes).toBe(0);
    expectCurves(scene, model);
  });

  it('full, untextured, without bake: the model at its file coordinates plus the curves; the app objects untouched', async () => {
    const model = await farModel();
    const mesh = model.meshes[0];
    const material = mesh.material;
    const positions = mesh.geometry.getAttribute('position').array;
    const positionsBefore = Array.from(positions);
    // Objects the app hangs under the model's root (the curve views) are not part of the model.
    const overlay = new Group();
    overlay.name = 'app-overlay';
    overlay.add(new Points(undefined, new PointsMaterial()));
    model.root.add(overlay);
    const childrenBefore = [...model.root.children];

    const glb = await exportGlb(model, null, CURVES, LAYERS, { bake: false, annotationsOnly: false });
    await expectValid(glb);
    expect(mesh.material).toBe(material);
    expect(mesh.geometry.getAttribute('position').array).toBe(positions);
    expect(Array.from(positions)).toEqual(positionsBefore);
    expect(model.root.children).toEqual(childrenBefore);
    const json = glbJson(glb);
    expect(json.nodes.some((n) => n.name === 'app-overlay')).toBe(false);
    expect(json.materials.some((m) => m.extensions?.KHR_materials_unlit === undefined)).toBe(true);

    const scene = await reimport(glb);
    scene.updateMatrixWorld(true);
    const quads: Mesh[] = [];
    scene.traverse((o) => {
      if ((o as Mesh).isMesh) quads.push(o as Mesh);
    });
    expect(quads).toHaveLength(1);
    // The quad's corners come back at the file's coordinates (translation 500 000, 5 000 000, 300).
    const corner = new Vector3().fromBufferAttribute(quads[0].geometry.getAttribute('position'), 2);
    corner.applyMatrix4(quads[0].matrixWorld);
    expect(corner.x).toBeCloseTo(500_001, 6);
    expect(corner.y).toBeCloseTo(5_000_001, 6);
    expect(corner.z).toBeCloseTo(300, 6);
    expect(quads[0].geometry.getAttribute('uv')).toBeTruthy();
    expectCurves(scene, model);
  });

  it("writes each curve's orientation into its extras, in the model's up and north", async () => {
    const model = await farModel(); // glTF: up +Y, north −Z
    // The trace a bed dipping 60° → 098° leaves on a pillar (east-north-up), in glTF axes.
    const rad = (deg: number) => (deg * Math.PI) / 180;
    const [ne, nn, nu] = [
      Math.sin(rad(60)) * Math.sin(rad(98)),
      Math.sin(rad(60)) * Math.cos(rad(98)),
      Math.cos(rad(60)),
    ];
    const pillar = Array.from({ length: 30 }, (_, i) => {
      const a = rad(4 * i);
      const [e, n] = [Math.cos(a), Math.sin(a)];
      return [e, -(ne * e + nn * n) / nu, -n];
    });
    const straight = [0, 1, 2, 3].map((i) => [0.1 * i, 0.05 * i, 0]);
    const curves = [curve('curve:bed', pillar), curve('curve:straight', straight)];
    const glb = await exportGlb(model, null, curves, LAYERS, { bake: false, annotationsOnly: true });
    await expectValid(glb);
    const extrasOf = (name: string) =>
      glbJson(glb).nodes.find((n) => n.name === name)?.extras?.draw2vector as CurveExtras;
    const bed = extrasOf('curve:bed').orientation;
    if (!('dipDeg' in bed)) throw new Error(bed.undefinedReason);
    expect(bed.dipDeg).toBeCloseTo(60, 9);
    expect(bed.dipDirectionDeg).toBeCloseTo(98, 9);
    expect(Object.keys(bed)).toEqual(['dipDeg', 'dipDirectionDeg', 'planarity', 'linearity', 'strength']);
    expect(extrasOf('curve:straight').orientation).toMatchObject({
      undefinedReason: expect.stringMatching(/nearly straight/),
    });
    // three's GLTFLoader hands them back in userData.
    const scene = await reimport(glb);
    const lines: Line[] = [];
    scene.traverse((o) => {
      if (o.userData.draw2vector?.id === 'curve:bed') lines.push(o as Line);
    });
    expect(lines[0].userData.draw2vector.orientation).toEqual(bed);
    // Told other axes (a user setting), the same points are another plane.
    const zUp = await exportGlb(model, null, curves, LAYERS, {
      bake: false,
      annotationsOnly: true,
      orientationAxes: { up: [0, 0, 1], north: [0, 1, 0] },
    });
    const other = glbJson(zUp).nodes.find((n) => n.name === 'curve:bed')?.extras?.draw2vector as CurveExtras;
    expect('dipDeg' in other.orientation && Math.abs(other.orientation.dipDeg - 60) > 1).toBe(true);
  });

  describe('bake (with a canvas stand-in)', () => {
    useCanvasStandIn();

    it('bakes the displayed paint over the base colour; v = 0 is the top row of the image, as glTF says', async () => {
      const model = await farModel();
      const size = 8;
      // Painted at UV (0.3, 0.8): render-target column 2, row 6 from v = 0.
      const paint = fakePaint(
        size,
        [true],
        [{ meshIndex: 0, layerId: LAYER_A, u: 0.3, v: 0.8, rgba: [0, 255, 0, 255] }],
      );
      const glb = await exportGlb(model, paint, CURVES, LAYERS, { bake: true, annotationsOnly: false });
      await expectValid(glb);
      const json = glbJson(glb);
      const quadNode = json.nodes.find((n) => n.mesh !== undefined && json.meshes[n.mesh].primitives[0].mode === 4);
      const primitive = json.meshes[quadNode!.mesh!].primitives[0];
      const material = json.materials[primitive.material!];
      // The colour factor is white: the base colour is in the texture.
      expect(material.pbrMetallicRoughness.baseColorFactor ?? [1, 1, 1, 1]).toEqual([1, 1, 1, 1]);
      const texture = json.textures[material.pbrMetallicRoughness.baseColorTexture!.index];
      const image = json.images[texture.source];
      expect(image.mimeType).toBe('image/png');
      const png = decodePng(bufferView(glb, json, image.bufferView));
      expect([png.width, png.height]).toEqual([size, size]);
      // glTF: UV (0, 0) is the image's top-left corner, so v = 0.8 is row 0.8 × 8 = 6 from the top.
      expect(pixelAt(png, 2, 6)).toEqual([0, 255, 0, 255]);
      expect(pixelAt(png, 2, 1)).toEqual([255, 255, 255, 255]);
      expect(pixelAt(png, 5, 6)).toEqual([255, 255, 255, 255]);
      // The app's material still has no map.
      expect((model.meshes[0].material as { map: unknown }).map).toBeNull();
    });
  });
});
