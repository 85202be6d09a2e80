import type { Mesh } from 'three';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { PLYLoader } from 'three/addons/loaders/PLYLoader.js';
import { describe, expect, it } from 'vitest';
import {
  objVertexBounds,
  plyWithDoublePositions,
  positionBounds,
  shiftedFloat32,
  shiftObjVertices,
} from '../../../src/scene/loading/fileCoordinates';
import { bytesOf, cubePlyBinary } from '../../helpers/fixtures';
import { meshToObj, meshToPlyAscii, terrainGrid } from '../../helpers/meshes';

const text = (buffer: ArrayBuffer) => new TextDecoder().decode(buffer);

describe('OBJ vertex lines in float64', () => {
  it('finds the bounds of v lines only, as OBJLoader reads them (indentation, tabs, CRLF, colours)', () => {
    const obj = [
      '# v 9e9 9e9 9e9 (a comment)',
      'vn 0 0 1',
      'vt 0.5 0.5',
      '  v 500000.25 5000000.5 300 0.1 0.2 0.3',
      'v\t500010.75\t5000020.125\t301.5\r',
      'v 1e999 nan 299',
      'f 1 2 1',
    ].join('\n');
    expect(objVertexBounds(obj)).toEqual({ min: [500000.25, 5000000.5, 299], max: [500010.75, 5000020.125, 301.5] });
    expect(objVertexBounds('vn 1 2 3\nf 1 2 3\n')).toBeNull();
  });

  it('subtracts the offset from x, y, z of v lines and keeps everything else as written', () => {
    const obj = [
      'mtllib a.mtl',
      '  v 500000.25 5000000.5 300 0.1 0.2 0.3',
      'v\t500010.75\t5000020.125\t301.5\r',
      'vn 500000 5000000 1',
      'v nan 5000001 302',
      'f 1//1 2//1 3//1',
    ].join('\n');
    const shifted = shiftObjVertices(obj, [500000, 5000000, 0]);
    expect(shifted.split('\n')).toEqual([
      'mtllib a.mtl',
      '  v 0.25 0.5 300 0.1 0.2 0.3',
      'v\t10.75\t20.125\t301.5\r',
      'vn 500000 5000000 1',
      'v nan 1 302',
      'f 1//1 2//1 3//1',
    ]);
  });

  it('joins backslash-continued lines first, as OBJLoader does', () => {
    const obj = 'v 500000.5 \\\n5000000.5 7\nf 1 1 1\n';
    expect(objVertexBounds(obj)).toEqual({ min: [500000.5, 5000000.5, 7], max: [500000.5, 5000000.5, 7] });
    expect(shiftObjVertices(obj, [500000, 5000000, 0])).toBe('v 0.5 0.5 7\nf 1 1 1\n');
  });

  it('leaves OBJLoader building the same meshes, in the same vertex order, from the shifted text', () => {
    const grid = terrainGrid([500000, 5000000, 300]);
    const obj = `o first\n${meshToObj(grid)}`;
    const offset = [500000, 5000000, 0] as const;
    const plain = new OBJLoader().parse(obj).children[0] as Mesh;
    const shifted = new OBJLoader().parse(shiftObjVertices(obj, offset)).children[0] as Mesh;
    const a = plain.geometry.getAttribute('position').array;
    const b = shifted.geometry.getAttribute('position').array;
    expect(b.length).toBe(a.length);
    let float32Loss = 0;
    for (let i = 0; i < a.length; i++) {
      // Both orders agree: the float32 file coordinate is the shifted one plus the offset, rounded.
      expect(Math.abs(a[i] - (b[i] + offset[i % 3]))).toBeLessThanOrEqual(0.25);
      float32Loss = Math.max(float32Loss, Math.abs(a[i] - (b[i] + offset[i % 3])));
    }
    // The plain path really loses decimetres at a northing of 5,000 km: that is what the shift is for.
    expect(float32Loss).toBeGreaterThan(0.05);
  });
});

describe('PLY positions in float64', () => {
  it('declares float x, y, z of an ASCII PLY double, so PLYLoader keeps them float64', () => {
    const grid = terrainGrid([500000, 5000000, 300]);
    const upgraded = plyWithDoublePositions(bytesOf(meshToPlyAscii(grid, 'float')));
    expect(text(upgraded)).toContain('property double x\nproperty double y\nproperty double z\n');
    const geometry = new PLYLoader().parse(upgraded);
    const positions = geometry.getAttribute('position').array;
    expect(positions).toBeInstanceOf(Float64Array);
    expect(Array.from(positions)).toEqual(Array.from(grid.positions));
  });

  it('keeps its line endings and only changes vertex position properties', () => {
    const ply = [
      'ply',
      'format ascii 1.0',
      'element vertex 1',
      'property float x',
      'property float y',
      'property float z',
      'property float nx',
      'element camera 1',
      'property float x',
      'end_header',
      '1 2 3 0',
      '9',
    ].join('\r\n');
    expect(text(plyWithDoublePositions(bytesOf(ply)))).toBe(
      ply.replace(
        'property float x\r\nproperty float y\r\nproperty float z',
        'property double x\r\nproperty double y\r\nproperty double z',
      ),
    );
  });

  it('returns binary PLY, and ASCII PLY without float positions, untouched', () => {
    const binary = cubePlyBinary();
    expect(plyWithDoublePositions(binary)).toBe(binary);
    const doubles = bytesOf(meshToPlyAscii(terrainGrid([0, 0, 0]), 'double'));
    expect(plyWithDoublePositions(doubles)).toBe(doubles);
    const notPly = bytesOf('hello');
    expect(plyWithDoublePositions(notPly)).toBe(notPly);
  });
});

describe('float64 positions to float32 model space', () => {
  it('ignores non-finite coordinates in the bounds and keeps them in the output', () => {
    const p = new Float64Array([500000.5, 5000000.25, 1, Number.NaN, 5000010, 2, 500010, Infinity, 3]);
    expect(positionBounds(p)).toEqual({ min: [500000.5, 5000000.25, 1], max: [500010, 5000010, 3] });
    const out = shiftedFloat32(p, [500000, 5000000, 0]);
    expect(Array.from(out)).toEqual([0.5, 0.25, 1, Number.NaN, 10, 2, 10, Infinity, 3]);
    expect(positionBounds(new Float32Array(0))).toBeNull();
  });
});
