/**
 * Editing curves live, in Node on the generated rock of about 1M triangles: ms to lay a curve of 10, 50
 * and 200 keys onto the surface (`buildCurve`, Catmull-Rom, default settings; what a key drag costs per
 * frame when everything is rebuilt), then ms per drag frame of one key of a 200-key curve with
 * `rebuildAround` (only the spans the key shapes), and ms to measure a closed outline's enclosed area.
 */
import { BufferAttribute, BufferGeometry, Matrix4 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { buildCurve, rebuildAround } from '../../src/core/curves/buildCurve';
import { replaceKey } from '../../src/core/curves/editKeys';
import { enclosedArea } from '../../src/core/curves/measure';
import { boundsDiagonal, inspectTriangleMesh } from '../../src/core/model/inspectMesh';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE } from '../../src/core/vectorize/types';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { rockKeys } from '../core/curves/fixtures';
import type { TestSurface } from '../helpers/surfaces';
import { type BenchEntry, type BenchOptions, collectGarbage, median, once } from './bench';
import { rockFixture } from './fixtures';

const KEY_SEED = 5_005;
/** Frames of one simulated drag, and the key's step per frame (metres). */
const DRAG_FRAMES = 60;
const DRAG_STEP_M = 0.002;

export function entries(options: BenchOptions): BenchEntry[] {
  const passes = options.quick ? 3 : 7;
  const builds = options.quick ? 10 : 30;
  const rockMesh = rockFixture(1_000_000, options.log);
  const setup = once(async (): Promise<TestSurface> => {
    const mesh = await rockMesh.mesh();
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(mesh.positions, 3));
    geometry.setIndex(new BufferAttribute(mesh.index, 1));
    geometry.boundsTree = new MeshBVH(geometry);
    const bounds = inspectTriangleMesh(mesh.positions, mesh.index).bounds;
    if (!bounds) throw new Error('curves bench: the rock has no bounds');
    return {
      name: 'rock',
      surface: new BvhSurfaceQuery([{ geometry, matrix: new Matrix4() }]),
      bounds,
      diagonal: boundsDiagonal(bounds),
      triangleCount: rockMesh.triangles,
    };
  });

  const buildEntry = (count: number): BenchEntry => ({
    name: `node: curves, buildCurve ${count} keys, rock 1M`,
    unit: 'ms/build',
    meta: {},
    async run() {
      const rock = await setup();
      const keys = rockKeys(rock, count, KEY_SEED + count);
      const build = () => buildCurve(keys, false, 'catmull-rom', rock.surface, rock.diagonal);
      this.meta.points = build().points.length / 3;
      const samples: number[] = [];
      for (let p = 0; p < passes; p++) {
        collectGarbage();
        const times: number[] = [];
        for (let b = 0; b < builds; b++) {
          const t0 = performance.now();
          build();
          times.push(performance.now() - t0);
        }
        samples.push(median(times));
      }
      return samples;
    },
  });

  return [
    buildEntry(10),
    buildEntry(50),
    buildEntry(200),
    {
      name: 'node: curves, drag a key of a 200-key curve (rebuildAround), rock 1M',
      unit: 'ms/frame',
      meta: {},
      async run() {
        const rock = await setup();
        const keys = rockKeys(rock, 200, KEY_SEED + 200);
        const hit = createSurfacePoint();
        const dragged = 100;
        const samples: number[] = [];
        for (let p = 0; p < passes; p++) {
          collectGarbage();
          let current = keys;
          let curve = buildCurve(current, false, 'catmull-rom', rock.surface, rock.diagonal);
          const times: number[] = [];
          for (let f = 0; f < DRAG_FRAMES; f++) {
            const b = dragged * KEY_STRIDE;
            const x = current[b] + DRAG_STEP_M;
            const y = current[b + 1] + DRAG_STEP_M / 2;
            const t0 = performance.now();
            if (rock.surface.raycast(x, y, rock.bounds.max[2] + 1, 0, 0, -1, 10, hit)) {
              current = replaceKey(current, dragged, hit);
              curve = rebuildAround(curve, current, dragged, false, 'catmull-rom', rock.surface, rock.diagonal);
            }
            times.push(performance.now() - t0);
          }
          samples.push(median(times));
        }
        return samples;
      },
    },
    {
      name: 'node: curves, enclosedArea of a closed 50-key outline, rock 1M',
      unit: 'ms',
      meta: {},
      async run() {
        const rock = await setup();
        const keys = rockKeys(rock, 50, KEY_SEED, true);
        const curve = buildCurve(keys, true, 'catmull-rom', rock.surface, rock.diagonal);
        const first = enclosedArea(curve.points, rock.surface);
        this.meta.areaM2 = first.area;
        this.meta.projectedAreaM2 = first.projectedArea;
        this.meta.points = curve.points.length / 3;
        const samples: number[] = [];
        for (let p = 0; p < passes; p++) {
          collectGarbage();
          const t0 = performance.now();
          enclosedArea(curve.points, rock.surface);
          samples.push(performance.now() - t0);
        }
        return samples;
      },
    },
  ];
}
