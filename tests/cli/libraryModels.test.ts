import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { librarySource } from '../../src/cli/libraryModels';
import { loadModelFile, loadModelWithImages } from '../../src/cli/loadModelFile';
import { run } from '../../src/cli/main';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import type { CsvStroke } from '../../src/core/csv/strokesCsvFormat';
import { writeStrokesCsv } from '../../src/core/csv/writeStrokesCsv';
import { generateRockSlab } from '../../src/core/model/rockSlab';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';

/** `--model <id>`: the app's generated library models in the CLI, with their texture. */
const dir = mkdtempSync(join(tmpdir(), 'd2v-cli-library-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

const manifest = JSON.parse(readFileSync(new URL('../../public/library.json', import.meta.url), 'utf8')) as {
  models: { id: string; generated?: string; options?: Record<string, number> }[];
};

describe('library models in the CLI', () => {
  it('knows every generated entry of public/library.json, with its options', () => {
    const generated = manifest.models.filter((m) => m.generated === 'rock-slab');
    expect(generated.map((m) => m.id)).toEqual(['rock-slab', 'rock-slab-hd', 'rock-slab-lite']);
    for (const entry of generated) {
      expect(librarySource(entry.id)).toEqual({ kind: 'generated', id: 'rock-slab', options: entry.options ?? {} });
    }
    expect(librarySource('./rock-slab')).toBeNull();
    expect(librarySource('rock-slab.glb')).toBeNull();
  });

  it("loads rock-slab with its texture as a UvImage: generateRockSlab's bytes, rows from v = 0", async () => {
    const { model, diagonal, images, imageProblems } = await loadModelWithImages('rock-slab');
    const reference = generateRockSlab({});
    expect(model.triangleCount).toBe(reference.index.length / 3);
    expect(diagonal).toBeCloseTo(Math.hypot(2, 1.16, 0.45), 1);
    expect(imageProblems).toEqual([]);
    expect(images).toHaveLength(1);
    const image = images[0]!;
    expect([image.width, image.height]).toEqual([reference.texture!.width, reference.texture!.height]);
    expect(image.data.length).toBe(reference.texture!.data.length);
    expect(Buffer.from(image.data).equals(Buffer.from(reference.texture!.data))).toBe(true);
    expect(image.name).toBe('rock-slab (generated) texture');
  });

  it('vectorize --model rock-slab-lite: strokes on the generated rock', async () => {
    // A stroke across the slab's front face (+z), its points on the surface.
    const { model } = await loadModelFile('rock-slab-lite');
    const surface = BvhSurfaceQuery.fromModel(model);
    const hit = createSurfacePoint();
    const n = 40;
    const points = new Float64Array(3 * n);
    const rayDirections = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      expect(surface.closestPoint(-0.6 + (1.2 * i) / (n - 1), 0.5 + 0.1 * Math.sin(i / 5), 2, Infinity, hit)).toBe(
        true,
      );
      points.set([hit.x, hit.y, hit.z], 3 * i);
      rayDirections.set([0, 0, -1], 3 * i);
    }
    const stroke: CsvStroke = {
      id: 'across',
      color: '#ff0000',
      layer: null,
      radius: null,
      freehand: {
        points,
        normals: null,
        uvs: null,
        rayOrigins: null,
        rayDirections,
        t: Float64Array.from({ length: n }, (_, i) => i * 16.7),
        pressure: null,
        world: null,
      },
      vector: null,
    };
    const input = join(dir, 'rock-strokes.csv');
    const output = join(dir, 'rock-vector.csv');
    writeFileSync(input, writeStrokesCsv([stroke], { decimals: 6 }));
    const out: string[] = [];
    const err: string[] = [];
    const status = await run(['vectorize', '--model', 'rock-slab-lite', '--in', input, '--out', output], {
      out: (t) => out.push(t),
      err: (t) => err.push(t),
    });
    expect(err).toEqual([]);
    expect(status).toBe(0);
    expect(out[0]).toMatch(/ on rock-slab-lite: D = 2\.3\d* m, /);
    const written = parseStrokesCsv(readFileSync(output, 'utf8'), output).strokes.get('across')!;
    expect(written.vector!.keys.length).toBeGreaterThanOrEqual(2);
  });

  it('names the built-in models when neither a file nor an id is given', async () => {
    await expect(loadModelFile('rock-slab-xl')).rejects.toThrow(
      'rock-slab-xl: no such file (nor a built-in model: rock-slab, rock-slab-hd, rock-slab-lite)',
    );
  });
});
