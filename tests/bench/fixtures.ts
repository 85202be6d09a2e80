import {
  type GeneratedMesh,
  generateRockSlab,
  rockSlabCellSizeFor,
  rockSlabTriangleCount,
} from '../../src/core/model/rockSlab';

export interface RockFixture {
  /** Exact triangle count of the generated mesh. */
  triangles: number;
  /** Generates the rock on first use; later calls share it (the 4M rock takes seconds). */
  mesh(): Promise<GeneratedMesh>;
}

const cache = new Map<number, RockFixture>();

/** The generated rock slab, untextured, with about `targetTriangles` triangles; one per size per run. */
export function rockFixture(targetTriangles: number, log: (message: string) => void): RockFixture {
  let fixture = cache.get(targetTriangles);
  if (!fixture) {
    const options = { cellSizeM: rockSlabCellSizeFor(targetTriangles), textureSize: 0 };
    const triangles = rockSlabTriangleCount(options);
    let generated: Promise<GeneratedMesh> | null = null;
    fixture = {
      triangles,
      mesh() {
        generated ??= Promise.resolve().then(() => {
          const t0 = performance.now();
          const mesh = generateRockSlab(options);
          log(
            `rock of ${triangles.toLocaleString('en-US')} triangles generated in ${Math.round(performance.now() - t0)} ms`,
          );
          return mesh;
        });
        return generated;
      },
    };
    cache.set(targetTriangles, fixture);
  }
  return fixture;
}
