import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { BVH_LIBRARY } from '../../src/scene/surface/bvhSignature';

describe('BVH signature', () => {
  it('names the installed three-mesh-bvh release (face indices follow its triangle order)', () => {
    const pkg = JSON.parse(readFileSync('node_modules/three-mesh-bvh/package.json', 'utf8'));
    expect(BVH_LIBRARY).toBe(`three-mesh-bvh@${pkg.version}`);
  });
});
