import { BufferAttribute, Mesh, type Object3D } from 'three';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { PLYLoader } from 'three/addons/loaders/PLYLoader.js';
import type { Vec3 } from '../../core/georef/modelFrame';
import { ModelFileProblem } from '../../core/model/gltfPreflight';
import { checkObjSize, checkPly, decodeModelText, textEncodingOf } from '../../core/model/meshTextPreflight';
import {
  isZeroOffset,
  objVertexBounds,
  offsetFor,
  plyWithDoublePositions,
  positionBounds,
  shiftedFloat32,
  shiftObjVertices,
} from './fileCoordinates';
import { type MeshPayload, payloadFromGeometry } from './meshPayload';

/** What the parse worker returns for an OBJ or PLY file. */
export interface ParsedMeshFile {
  /** Positions in model space: file coordinates minus `offset`. */
  meshes: MeshPayload[];
  /** OBJ `mtllib` names; empty for PLY. */
  mtllib: string[];
  /**
   * File space = model space + offset (file units). Non-zero only when a coordinate lies beyond 10⁵
   * (see `chooseOffset` in core/georef/modelFrame.ts); it was subtracted in float64, before any float32.
   */
  offset: Vec3;
  /** Why the file is refused (a bad PLY header, counts beyond the limits), worded to follow "<file>: ". */
  problem?: string;
  /** What the loader should know but did not refuse (UTF-16 text), worded to follow "<file>: ". */
  warnings?: string[];
}

/**
 * Parses an OBJ or PLY file into mesh payloads with three.js's own loaders. Runs in the parse
 * worker (or inline in Node tests); it needs no DOM. Lines and points in OBJ files are skipped:
 * only triangles can be drawn on. Positions far from the origin keep their float64 precision: the
 * offset is taken off before three's loaders store them as float32 (see fileCoordinates.ts).
 */
export function parseMeshFile(format: 'obj' | 'ply', bytes: ArrayBuffer): ParsedMeshFile {
  // UTF-16 text (with its byte-order mark) is read as such: three's loaders expect UTF-8.
  const encoding = textEncodingOf(new Uint8Array(bytes, 0, Math.min(2, bytes.byteLength)));
  const warnings =
    encoding === 'utf-8' ? [] : [`is ${encoding.toUpperCase()} text; it was read as such (most tools expect UTF-8)`];
  try {
    if (encoding !== 'utf-8' && format === 'ply') bytes = new TextEncoder().encode(decodeModelText(bytes)).buffer;
    // Declared counts against the limits and the data, before three's loaders allocate for them.
    if (format === 'ply') checkPly(bytes);
    return { ...parseChecked(format, bytes), warnings };
  } catch (error) {
    if (!(error instanceof ModelFileProblem)) throw error;
    return { meshes: [], mtllib: [], offset: [0, 0, 0], problem: error.message, warnings };
  }
}

function parseChecked(format: 'obj' | 'ply', bytes: ArrayBuffer): ParsedMeshFile {
  if (format === 'ply') {
    // Declared double, ASCII positions come out of PLYLoader as the float64 the text says.
    const geometry = new PLYLoader().parse(plyWithDoublePositions(bytes));
    const position = geometry.getAttribute('position');
    const offset = offsetFor(positionBounds(position.array));
    if (!(position.array instanceof Float32Array) || !isZeroOffset(offset)) {
      geometry.setAttribute('position', new BufferAttribute(shiftedFloat32(position.array, offset), 3));
    }
    // Normals are computed here, in the worker, so big scans cost the main thread nothing; from the
    // float32 positions the app will use.
    if (!geometry.getAttribute('normal') && geometry.index) geometry.computeVertexNormals();
    const payload = payloadFromGeometry('PLY mesh', geometry);
    // A PLY without faces is a point cloud, not a triangle soup: give it an empty index so the
    // surface check reports "no usable triangles".
    if (!payload.index) payload.index = new Uint32Array(0);
    return { meshes: [payload], mtllib: [], offset };
  }
  let text = decodeModelText(bytes);
  checkObjSize(text);
  const offset = offsetFor(objVertexBounds(text));
  // Almost every file: the text goes to OBJLoader untouched. Far ones get their vertex lines re-centred.
  if (!isZeroOffset(offset)) text = shiftObjVertices(text, offset);
  const group = new OBJLoader().parse(text);
  const meshes: MeshPayload[] = [];
  group.traverse((o: Object3D) => {
    if (!(o instanceof Mesh)) return;
    const materials = Array.isArray(o.material) ? o.material : [o.material];
    if (!o.geometry.getAttribute('normal')) o.geometry.computeVertexNormals();
    meshes.push(
      payloadFromGeometry(
        o.name || `OBJ mesh ${meshes.length + 1}`,
        o.geometry,
        materials.map((m) => m.name),
      ),
    );
  });
  return { meshes, mtllib: (group as unknown as { materialLibraries?: string[] }).materialLibraries ?? [], offset };
}

/**
 * Finds the first line of an OBJ file that explains non-finite positions after parsing: a vertex
 * with NaN/Infinity coordinates, or a face that refers to a vertex the file does not have
 * (three's OBJLoader turns those into NaN). Only called when something is already wrong.
 */
export function diagnoseObj(bytes: ArrayBuffer): string | null {
  const lines = decodeModelText(bytes).split(/\r?\n/);
  let vertexCount = 0;
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i].trim();
    if (line.startsWith('v ')) {
      vertexCount++;
      const coords = line.slice(2).trim().split(/\s+/).slice(0, 3).map(Number);
      if (coords.length < 3 || coords.some((c) => !Number.isFinite(c))) {
        return `line ${i + 1}: vertex ${vertexCount} has a non-finite coordinate ("${line.slice(0, 60)}")`;
      }
    } else if (line.startsWith('f ')) {
      for (const corner of line.slice(2).trim().split(/\s+/)) {
        const ref = Number.parseInt(corner.split('/')[0], 10);
        const resolved = ref < 0 ? vertexCount + ref + 1 : ref;
        if (!Number.isFinite(resolved) || resolved < 1 || resolved > vertexCount) {
          return `line ${i + 1}: face refers to vertex ${ref}, but only ${vertexCount} vertices are defined before it (index out of range)`;
        }
      }
    }
  }
  return null;
}
