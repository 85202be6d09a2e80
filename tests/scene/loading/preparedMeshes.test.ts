import { BufferAttribute, type Mesh } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { describe, expect, it } from 'vitest';
import { generateRockSlab } from '../../../src/core/model/rockSlab';
import { uvGroupsOf } from '../../../src/core/surface/uvGroups';
import { loadModel, type ModelLoaderServices } from '../../../src/scene/loading/loadModel';
import { preparedSurfaceArea, preparedUVGroups, takeSurfaceCopy } from '../../../src/scene/loading/preparedMeshes';
import { serializeSurfaces, surfaceEntriesOf } from '../../../src/scene/surface/BvhSurfaceQuery';
import { prepareSurfaces } from '../../../src/workers/surfaceJob';
import { buildGlb } from '../../helpers/glb';
import { nodeServices } from '../../helpers/nodeServices';

/**
 * The surface worker measures, while a model loads, what the main thread would otherwise compute in the
 * task that shows it (issue 15, main-thread stalls): the paint engine's surface area and UV-bounds groups,
 * and the vectorize worker's copy of positions and BVH. Each must equal the main thread's own result.
 */
const rock = () => {
  const g = generateRockSlab({ cellSizeM: 0.08 });
  return buildGlb([{ positions: g.positions, index: g.index, normals: g.normals, uvs: g.uvs }]);
};

/** As the browser services: the jobs ask for the workers' copy (the UVs are lent by the loader itself). */
function servicesWithCopies(lent: { uvs: number }): ModelLoaderServices {
  return {
    ...nodeServices(),
    prepareSurfaces: async (meshes, onProgress) => {
      lent.uvs += meshes.filter((m) => m.uvs).length;
      return prepareSurfaces(
        meshes.map((m) => ({ ...m, copyForWorkers: true })),
        onProgress,
      );
    },
  };
}

function areaOf(mesh: Mesh): number {
  const p = mesh.geometry.getAttribute('position').array;
  const index = mesh.geometry.index!.array;
  let area = 0;
  for (let i = 0; i < index.length; i += 3) {
    const [a, b, c] = [3 * index[i], 3 * index[i + 1], 3 * index[i + 2]];
    const e = [p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]];
    const f = [p[c] - p[a], p[c + 1] - p[a + 1], p[c + 2] - p[a + 2]];
    area += Math.hypot(e[1] * f[2] - e[2] * f[1], e[2] * f[0] - e[0] * f[2], e[0] * f[1] - e[1] * f[0]) / 2;
  }
  return area;
}

describe('facts prepared by the surface worker', () => {
  it('match what the main thread computes: area, UV-bounds groups, the surface copy', async () => {
    const lent = { uvs: 0 };
    const model = await loadModel({ kind: 'bytes', name: 'rock.glb', bytes: rock() }, servicesWithCopies(lent));
    const mesh = model.meshes[0];
    const geometry = mesh.geometry;
    expect(lent.uvs).toBe(1);
    // The lent UVs came back into the geometry.
    expect(geometry.getAttribute('uv').array.byteLength).toBe(geometry.getAttribute('position').count * 8);

    expect(preparedSurfaceArea(geometry)).toBeCloseTo(areaOf(mesh), 9);
    const bvh = geometry.boundsTree as MeshBVH;
    const groups = preparedUVGroups(geometry);
    expect(groups).not.toBeNull();
    expect(groups).toEqual(uvGroupsOf(bvh, geometry.index!.array, geometry.getAttribute('uv') as BufferAttribute));

    const own = MeshBVH.serialize(bvh, { cloneBuffers: true });
    const { payload } = serializeSurfaces(surfaceEntriesOf(model));
    const sent = payload.meshes[0];
    expect(sent.positions).toEqual(geometry.getAttribute('position').array);
    expect(sent.positions.buffer).not.toBe(geometry.getAttribute('position').array.buffer);
    expect(sent.bvh.index).toEqual(own.index);
    expect(sent.bvh.roots.map((r) => new Uint8Array(r))).toEqual(own.roots.map((r) => new Uint8Array(r)));
    // Used once (its buffers are transferred away); the next serialization copies on the main thread.
    expect(takeSurfaceCopy(geometry)).toBeNull();
    expect(serializeSurfaces(surfaceEntriesOf(model)).payload.meshes[0].bvh.index).toEqual(own.index);
  });

  it('are dropped once the geometry no longer has the arrays they were made from', async () => {
    const model = await loadModel({ kind: 'bytes', name: 'rock.glb', bytes: rock() }, servicesWithCopies({ uvs: 0 }));
    const geometry = model.meshes[0].geometry;
    geometry.setAttribute('uv', new BufferAttribute(new Float32Array(geometry.getAttribute('uv').array), 2));
    expect(preparedUVGroups(geometry)).toBeNull();
    expect(preparedSurfaceArea(geometry)).not.toBeNull();
    geometry.setIndex(new BufferAttribute(new Uint32Array(geometry.index!.array), 1));
    expect(preparedSurfaceArea(geometry)).toBeNull();
    expect(takeSurfaceCopy(geometry)).toBeNull();
  });

  it('without a request for copies, the worker makes none (Node tools and the CLI keep their memory)', async () => {
    const model = await loadModel({ kind: 'bytes', name: 'rock.glb', bytes: rock() }, nodeServices());
    expect(takeSurfaceCopy(model.meshes[0].geometry)).toBeNull();
    expect(preparedSurfaceArea(model.meshes[0].geometry)).not.toBeNull();
  });
});
