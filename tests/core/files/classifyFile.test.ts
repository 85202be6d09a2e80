import { describe, expect, it } from 'vitest';
import { classifyFile, splitDrop } from '../../../src/core/files/classifyFile';

const bytes = (text: string) => new TextEncoder().encode(text);

describe('classifyFile', () => {
  it('routes by extension first', () => {
    expect(classifyFile('site.d2v.json', bytes('{}'))).toBe('session');
    expect(classifyFile('site.ZIP', bytes(''))).toBe('bundle');
    expect(classifyFile('strokes.csv', bytes(''))).toBe('strokes-csv');
    expect(classifyFile('outcrop.glb', bytes('glTF'))).toBe('model');
    // A .gltf is JSON too, but a model.
    expect(classifyFile('scene.gltf', bytes('{"asset":{"version":"2.0"}}'))).toBe('model');
    expect(classifyFile('texture.png', bytes(''))).toBe('model');
  });

  it('looks at the content when the name says nothing', () => {
    expect(classifyFile('download', new Uint8Array([0x50, 0x4b, 0x03, 0x04, 0]))).toBe('bundle');
    expect(classifyFile('site.json', bytes('  {"format":"draw2vector-session","version":1}'))).toBe('session');
    expect(classifyFile('export.txt', bytes('\uFEFFstroke_id,stage,point_index,x,y,z\n'))).toBe('strokes-csv');
    expect(classifyFile('other.json', bytes('{"a":1}'))).toBe('model');
  });

  it('splits a drop into drawings and model files', () => {
    const files = [{ name: 'a.obj' }, { name: 'a.mtl' }, { name: 'a.d2v.json' }];
    const { drawings, modelFiles } = splitDrop(files, ['model', 'model', 'session']);
    expect(modelFiles.map((f) => f.name)).toEqual(['a.obj', 'a.mtl']);
    expect(drawings).toEqual([{ file: files[2], role: 'session' }]);
  });
});
