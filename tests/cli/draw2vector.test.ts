import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import type { CsvStroke } from '../../src/core/csv/strokesCsvFormat';
import { OPTIONAL_COLUMNS } from '../../src/core/csv/strokesCsvFormat';
import { columnsWithData, writeStrokesCsv } from '../../src/core/csv/writeStrokesCsv';
import type { DocumentSnapshot } from '../../src/core/document/records';
import { exportDocumentCsv } from '../../src/core/export/documentCsv';
import type { ModelFrame } from '../../src/core/georef/modelFrame';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { curve, layer, stroke, type Xyz } from '../core/export/csvExportFixtures';
import { icosphere, meshToObj } from '../helpers/meshes';
import { requireSharedModel } from '../helpers/sharedModels';

/**
 * The built CLI, run as a user runs it: `node bin/draw2vector.mjs …` in a child process. The build
 * (dist-cli/) is made once here when it is missing or older than the sources.
 */
const ROOT = fileURLToPath(new URL('../..', import.meta.url));
const BUILT = join(ROOT, 'dist-cli', 'draw2vector.mjs');
const dir = mkdtempSync(join(tmpdir(), 'd2v-cli-'));
const VERSION = (JSON.parse(readFileSync(join(ROOT, 'package.json'), 'utf8')) as { version: string }).version;

function newestSource(path: string): number {
  const s = statSync(path);
  if (!s.isDirectory()) return s.mtimeMs;
  return Math.max(0, ...readdirSync(path).map((name) => newestSource(join(path, name))));
}

beforeAll(() => {
  const sources = Math.max(...['src', 'vite.cli.config.ts', 'package.json'].map((p) => newestSource(join(ROOT, p))));
  if (existsSync(BUILT) && statSync(BUILT).mtimeMs >= sources) return;
  const vite = join(ROOT, 'node_modules', 'vite', 'bin', 'vite.js');
  const build = spawnSync(process.execPath, [vite, 'build', '--config', 'vite.cli.config.ts'], {
    cwd: ROOT,
    encoding: 'utf8',
  });
  if (build.status !== 0) throw new Error(`building the CLI failed:\n${build.stdout}\n${build.stderr}`);
}, 180_000);
afterAll(() => rmSync(dir, { recursive: true, force: true }));

interface Run {
  status: number | null;
  stdout: string;
  stderr: string;
}

function cli(...args: string[]): Run {
  const r = spawnSync(process.execPath, ['bin/draw2vector.mjs', ...args], { cwd: ROOT, encoding: 'utf8' });
  return { status: r.status, stdout: r.stdout, stderr: r.stderr };
}

/** A file in the test folder. */
function file(name: string, contents?: string | Uint8Array): string {
  const path = join(dir, name);
  if (contents !== undefined) writeFileSync(path, contents);
  return path;
}

/** Strokes on the unit sphere: an open arc and a closed circle of latitude, with rays from outside. */
function sphereStrokes(): CsvStroke[] {
  const stroke = (id: string, n: number, at: (t: number) => [number, number, number]): CsvStroke => {
    const points = new Float64Array(3 * n);
    const rayOrigins = new Float64Array(3 * n);
    const rayDirections = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      const [x, y, z] = at(i / (n - 1));
      points.set([x, y, z], 3 * i);
      rayOrigins.set([3 * x, 3 * y, 3 * z], 3 * i);
      rayDirections.set([-x, -y, -z], 3 * i);
    }
    const t = Float64Array.from({ length: n }, (_, i) => i * 16.7);
    return {
      id,
      color: '#ff0000',
      layer: null,
      radius: null,
      freehand: { points, normals: null, uvs: null, rayOrigins, rayDirections, t, pressure: null, world: null },
      vector: null,
    };
  };
  const r = Math.sqrt(1 - 0.3 ** 2);
  return [
    stroke('arc', 60, (t) => {
      const a = -1 + 2 * t;
      const wobble = 0.01 * Math.sin(40 * t);
      return [Math.sin(a) * Math.cos(wobble), Math.sin(wobble), Math.cos(a) * Math.cos(wobble)];
    }),
    // Ends where it starts (the last point repeats the first), so it is closed.
    stroke('ring', 80, (t) => [r * Math.cos(2 * Math.PI * t), r * Math.sin(2 * Math.PI * t), 0.3]),
  ];
}

const HEADER = 'stroke_id,stage,kind,point_index,x,y,z';

describe('draw2vector: command line', () => {
  it('prints help and exits 0', () => {
    const r = cli('--help');
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/^Usage: draw2vector <command> \[options\]/);
    expect(r.stdout).toMatch(/vectorize {3}vectorize the freehand strokes/);
    expect(r.stderr).toBe('');
    const v = cli('vectorize', '--help');
    expect(v.status).toBe(0);
    expect(v.stdout).toMatch(
      /--tolerance <f> +largest distance of the curve from the stroke, a fraction of D \(default 0\.0028\)/,
    );
    expect(cli('metrics', '-h').stdout).toMatch(/^Usage: draw2vector metrics --freehand <csv> --vector <csv>/);
  });

  it('prints the version', () => {
    const r = cli('--version');
    expect(r.status).toBe(0);
    expect(r.stdout).toBe(`${VERSION}\n`);
  });

  const usageCases: [string, string[], string][] = [
    ['no command', [], 'draw2vector: no command given'],
    ['an unknown command', ['frobnicate'], 'draw2vector: unknown command "frobnicate"'],
    ['an unknown global option', ['--verbose'], 'draw2vector: unknown option --verbose'],
    ['an unknown flag', ['vectorize', '--modle', 'x.glb'], 'draw2vector: unknown option --modle for vectorize'],
    ['a flag without its value', ['vectorize', '--in', 'a.csv', '--model'], 'draw2vector: --model needs a value'],
    [
      'a missing required flag',
      ['vectorize', '--in', 'a.csv', '--out', 'b.csv'],
      'draw2vector: vectorize needs --model <file>',
    ],
    [
      'a tolerance out of range',
      ['vectorize', '--model', 'm.obj', '--in', 'a.csv', '--out', 'b.csv', '--tolerance', '2'],
      'draw2vector: --tolerance must be a fraction of the diagonal between 0 and 1 (e.g. 0.003), not 2',
    ],
    [
      'a non-numeric tolerance',
      ['vectorize', '--model', 'm.obj', '--in', 'a.csv', '--out', 'b.csv', '--tolerance', 'tight'],
      'draw2vector: --tolerance must be a number, not "tight"',
    ],
    [
      'an unknown smoothing',
      ['vectorize', '--model', 'm.obj', '--in', 'a.csv', '--out', 'b.csv', '--smoothing', 'bezier'],
      'draw2vector: --smoothing must be catmull-rom, chaikin, none, not "bezier"',
    ],
    [
      'a fractional sample count',
      ['vectorize', '--model', 'm.obj', '--in', 'a.csv', '--out', 'b.csv', '--samples', '1.5'],
      'draw2vector: --samples must be a whole number from 0 to 100, not 1.5',
    ],
    [
      'a stray argument',
      ['metrics', 'a.csv'],
      'draw2vector: unexpected argument "a.csv" (options are written --name value)',
    ],
  ];
  for (const [what, args, message] of usageCases) {
    it(`exits 2 with the usage on ${what}`, () => {
      const r = cli(...args);
      expect(r.status).toBe(2);
      expect(r.stdout).toBe('');
      expect(r.stderr.split('\n')[0]).toBe(message);
      expect(r.stderr).toMatch(/Usage: draw2vector/);
    });
  }
});

describe('draw2vector: failures exit 1 with one line naming the file', () => {
  it('a missing input file', () => {
    const missing = join(dir, 'missing.csv');
    const r = cli(
      'vectorize',
      '--model',
      file('m.obj', meshToObj(icosphere(1, 1, 0))),
      '--in',
      missing,
      '--out',
      file('o1.csv'),
    );
    expect(r.status).toBe(1);
    expect(r.stderr).toBe(`${missing}: no such file\n`);
    expect(existsSync(join(dir, 'o1.csv'))).toBe(false);
  });

  it('a malformed CSV: row and column named, no output written, an existing output kept', () => {
    const input = file('bad.csv', `${HEADER}\ns,freehand,,0,1,2,3\ns,freehand,,1,1,abc,3\n`);
    const out = file('kept.csv', 'old contents\n');
    const r = cli('vectorize', '--model', file('m.obj', meshToObj(icosphere(1, 1, 0))), '--in', input, '--out', out);
    expect(r.status).toBe(1);
    expect(r.stderr).toBe(`${input}: row 3, column "y": "abc" is not a number\n`);
    expect(readFileSync(out, 'utf8')).toBe('old contents\n');
    const fresh = join(dir, 'never.csv');
    expect(cli('vectorize', '--model', join(dir, 'm.obj'), '--in', input, '--out', fresh).status).toBe(1);
    expect(existsSync(fresh)).toBe(false);
    expect(readdirSync(dir).filter((n) => n.endsWith('.tmp'))).toEqual([]);
  });

  it('a model that fails to load (ModelLoadError message)', () => {
    const input = file('ok.csv', writeStrokesCsv(sphereStrokes(), { decimals: 6 }));
    const model = file('broken.glb', new Uint8Array([0x67, 0x6c, 0x54, 0x46, 2, 0, 0, 0, 99, 0, 0, 0]));
    const out = join(dir, 'o2.csv');
    const r = cli('vectorize', '--model', model, '--in', input, '--out', out);
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(
      new RegExp(`^${escapeRegExp(model)}: could not be read as glTF: the file is truncated or corrupt \\(.+\\)\\n$`),
    );
    expect(existsSync(out)).toBe(false);
    const stl = cli('vectorize', '--model', file('model.stl', 'solid x\n'), '--in', input, '--out', out);
    expect(stl.status).toBe(1);
    expect(stl.stderr).toMatch(/model\.stl: unknown format "\.stl": Draw2Vector reads glTF/);
  });

  it('metrics of a file without vector rows', () => {
    const input = file('freehand-only.csv', writeStrokesCsv(sphereStrokes(), { decimals: 6 }));
    const r = cli('metrics', '--freehand', input, '--vector', input);
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/no stroke has both freehand rows .* and vector rows\n$/);
  });
});

describe('draw2vector: vectorize and metrics on a generated model', () => {
  it('vectorizes strokes on a sphere, writes freehand + vector rows, and measures them', async () => {
    const model = file('sphere.obj', meshToObj(icosphere(4, 1, 0)));
    const strokes = sphereStrokes();
    const input = file('sphere-strokes.csv', writeStrokesCsv(strokes, { decimals: 6, columns: OPTIONAL_COLUMNS }));
    const out = join(dir, 'sphere-vector.csv');
    const r = cli('vectorize', '--model', model, '--in', input, '--out', out, '--tolerance', '0.002');
    expect(r.stderr).toBe('');
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/D = 3\.46\d* model units, tolerance 0\.002 D = 0\.006\d* model units/);
    expect(r.stdout).toMatch(
      /^stroke +freehand points +keys +curve points +closed +freehand bytes +key bytes +reduction % +ms$/m,
    );
    expect(r.stdout).toMatch(/^arc +60 +\d+ +\d+ +no /m);
    expect(r.stdout).toMatch(/^ring +80 +\d+ +\d+ +yes /m);
    expect(r.stdout).toMatch(/^total \(2\) +140 +\d+ +\d+ +1 closed /m);
    expect(r.stdout).toMatch(new RegExp(`Wrote ${escapeRegExp(out)}: 2 strokes, \\d+ rows, 6 decimals\\.`));

    const written = parseStrokesCsv(readFileSync(out, 'utf8'), out);
    // The input's columns, kept; key rows fill in nx, ny, nz (the surface normal at each key).
    expect(written.optionalColumns).toEqual(OPTIONAL_COLUMNS);
    const { model: loaded } = await loadModelFile(model);
    const surface = BvhSurfaceQuery.fromModel(loaded);
    const hit = createSurfacePoint();
    const given = parseStrokesCsv(readFileSync(input, 'utf8')).strokes;
    for (const original of strokes) {
      const s = written.strokes.get(original.id)!;
      // The freehand rows are copied (at the model's precision, 6 decimals, as the input was written).
      expect(s.freehand).toEqual(given.get(original.id)!.freehand);
      expect(s.color).toBe('#ff0000');
      expect(s.vector!.keys.length).toBeGreaterThanOrEqual(6);
      const normals = s.vector!.keyNormals!;
      for (let i = 0; i < normals.length; i += 3) {
        expect(Math.hypot(normals[i], normals[i + 1], normals[i + 2])).toBeCloseTo(1, 5);
      }
      expect(s.vector!.keys.length).toBeLessThan(original.freehand!.points.length);
      // Every curve vertex is on the model's surface.
      const c = s.vector!.curve;
      for (let i = 0; i < c.length; i += 3) {
        expect(surface.closestPoint(c[i], c[i + 1], c[i + 2], Infinity, hit)).toBe(true);
        expect(Math.hypot(hit.x - c[i], hit.y - c[i + 1], hit.z - c[i + 2])).toBeLessThan(1e-5);
      }
    }
    expect(written.strokes.get('ring')!.vector!.closed).toBe(true);
    expect(written.strokes.get('arc')!.vector!.closed).toBe(false);

    // Metrics, the same file for both stages, the diagonal from the model.
    const m = cli('metrics', '--freehand', out, '--vector', out, '--model', model, '--json');
    expect(m.stderr).toBe('');
    expect(m.status).toBe(0);
    const json = JSON.parse(m.stdout) as {
      diagonal: { value: number; from: string; model: string };
      strokes: {
        strokeId: string;
        dataSize: { reductionPct: number };
        deviation: { curveToFreehand: { maxPctD: number } };
        deviationOnSurface: { meanPctD: number; maxPctD: number };
      }[];
      total: { strokeCount: number; dataSize: { reductionPct: number }; deviationOnSurface: { maxOfMaxPctD: number } };
    };
    expect(json.diagonal.from).toBe('model');
    expect(json.diagonal.model).toBe(model);
    expect(json.diagonal.value).toBeCloseTo(2 * Math.sqrt(3), 2);
    expect(json.strokes.map((s) => s.strokeId)).toEqual(['arc', 'ring']);
    expect(json.total.strokeCount).toBe(2);
    for (const s of json.strokes) {
      expect(s.dataSize.reductionPct).toBeGreaterThan(50);
      // Within a few tolerances (0.2 % of D) of the freehand stroke.
      expect(s.deviation.curveToFreehand.maxPctD).toBeLessThan(1);
      // With the model, also from the freehand stroke laid on its surface.
      expect(s.deviationOnSurface.maxPctD).toBeGreaterThan(0);
      expect(s.deviationOnSurface.maxPctD).toBeLessThan(1);
      expect(s.deviationOnSurface.meanPctD).toBeLessThanOrEqual(s.deviationOnSurface.maxPctD);
    }
    expect(json.total.deviationOnSurface.maxOfMaxPctD).toBe(
      Math.max(...json.strokes.map((s) => s.deviationOnSurface.maxPctD)),
    );
    const withModel = cli('metrics', '--freehand', out, '--vector', out, '--model', model);
    expect(withModel.status).toBe(0);
    expect(withModel.stdout).toMatch(/^Deviation on the surface \(--model\)/m);
    expect(withModel.stdout).toMatch(/^stroke +mean \(units\) +max \(units\) +mean % D +max % D$/m);

    // Tables, freehand and vector from different files, the diagonal from the points.
    const t = cli('metrics', '--freehand', input, '--vector', out);
    expect(t.status).toBe(0);
    expect(t.stdout).toMatch(
      /^D = [\d.]+ model units: the bounding-box diagonal of all the points \(no --model given\)$/m,
    );
    expect(t.stdout).toMatch(/^Data size: bytes of the minimal CSV rows at \d+ decimals/m);
    expect(t.stdout).toMatch(/^total \(2\) +140 +\d+ +\d+ +\d+ +\d+ +\d+ +\d+\.\d$/m);
    expect(t.stdout).toMatch(
      /^stroke +mean \(units\) +max \(units\) +std \(units\) +mean % D +max % D +std % D +Hausdorff % D$/m,
    );
    expect(t.stdout).toMatch(/^stroke +freehand mean ° +freehand std ° +freehand max ° +curve mean °/m);
    expect(t.stdout).not.toMatch(/Deviation on the surface/);
    expect(t.stdout).toMatch(/^all strokes +[\d.]+ +[\d.]+ +[\d.]+ +[\d.]+/m);
  });
});

describe('draw2vector vectorize: radius and world columns', () => {
  const ORIGIN = [600_000, 5_100_000, 250];
  /** The sphere strokes with a brush radius and world coordinates `world(x, y, z)` on the freehand rows. */
  function withWorld(world: (x: number, y: number, z: number) => number[]): CsvStroke[] {
    return sphereStrokes().map((s, n) => {
      const p = s.freehand!.points;
      const w = new Float64Array(p.length);
      for (let i = 0; i < p.length; i += 3) w.set(world(p[i], p[i + 1], p[i + 2]), i);
      return { ...s, radius: 0.02 * (n + 1), freehand: { ...s.freehand!, world: w } };
    });
  }
  const model = () => file('sphere-world.obj', meshToObj(icosphere(3, 1, 0)));

  // The two axis conventions: (x, −z, y) for a Y-up file, (x, y, z) for a Z-up one.
  const conventions: [string, (x: number, y: number, z: number) => number[]][] = [
    ['Y-up', (x, y, z) => [x + ORIGIN[0], -z + ORIGIN[1], y + ORIGIN[2]]],
    ['Z-up', (x, y, z) => [x + ORIGIN[0], y + ORIGIN[1], z + ORIGIN[2]]],
  ];
  it.each(conventions)(
    'passes radius and freehand world through, and gives vector rows world coordinates (%s file)',
    (up, toWorld) => {
      const strokes = withWorld(toWorld);
      const input = file(
        `world-in-${up}.csv`,
        writeStrokesCsv(strokes, { decimals: 6, columns: columnsWithData(strokes) }),
      );
      const out = join(dir, `world-out-${up}.csv`);
      const r = cli('vectorize', '--model', model(), '--in', input, '--out', out);
      expect(r.stderr).toBe('');
      expect(r.status).toBe(0);
      const written = parseStrokesCsv(readFileSync(out, 'utf8'), out);
      expect(written.optionalColumns).toEqual(expect.arrayContaining(['world_x', 'world_y', 'world_z', 'radius']));
      const given = parseStrokesCsv(readFileSync(input, 'utf8')).strokes;
      for (const [index, id] of ['arc', 'ring'].entries()) {
        const s = written.strokes.get(id)!;
        expect(s.radius).toBe(0.02 * (index + 1));
        expect(s.freehand!.world).toEqual(given.get(id)!.freehand!.world);
        const v = s.vector!;
        for (const [points, world] of [
          [v.keys, v.keyWorld!],
          [v.curve, v.curveWorld!],
        ]) {
          expect(world.length).toBe(points.length);
          for (let i = 0; i < points.length; i += 3) {
            const expected = toWorld(points[i], points[i + 1], points[i + 2]);
            for (let k = 0; k < 3; k++) expect(Math.abs(world[i + k] - expected[k])).toBeLessThan(1e-3);
          }
        }
      }
    },
  );

  it('reads what the app writes (exportDocumentCsv of a georeferenced Y-up model)', () => {
    const [arc, ring] = sphereStrokes();
    const xyz = (p: Float64Array) =>
      Array.from({ length: p.length / 3 }, (_, i) => [p[3 * i], p[3 * i + 1], p[3 * i + 2]] as Xyz);
    const snapshot: DocumentSnapshot = {
      records: [
        layer('layer:1', 'Outcrop, north face', 0),
        stroke('stroke:arc', 'layer:1', xyz(arc.freehand!.points), { radius: 0.03 }),
        stroke('stroke:ring', 'layer:1', xyz(ring.freehand!.points), { withUv: false }),
        curve('curve:drawn', 'layer:1', xyz(ring.freehand!.points).slice(0, 3)),
      ],
    };
    const frame: ModelFrame = {
      offset: [0, 0, 0],
      up: 'y',
      georeference: { origin: [ORIGIN[0], ORIGIN[1], ORIGIN[2]], epsg: 32632, source: 'gltf-extras' },
    };
    const input = file(
      'app-export.csv',
      exportDocumentCsv(snapshot, { includeHidden: false, frame, modelDiagonal: 2 }),
    );
    const out = join(dir, 'app-export-vector.csv');
    const r = cli('vectorize', '--model', model(), '--in', input, '--out', out);
    expect(r.status).toBe(0);
    expect(r.stderr).toBe(`warning: ${input}: stroke "curve:drawn" has no freehand rows and is left out\n`);
    const written = parseStrokesCsv(readFileSync(out, 'utf8'), out).strokes;
    expect([...written.keys()]).toEqual(['stroke:arc', 'stroke:ring']);
    const a = written.get('stroke:arc')!;
    expect(a.radius).toBe(0.03);
    expect(a.layer).toBe('Outcrop, north face');
    expect(a.color).toBe('#ff8000');
    const k = a.vector!.keys;
    expect(Math.abs(a.vector!.keyWorld![1] - (-k[2] + ORIGIN[1]))).toBeLessThan(1e-3);
  });

  it('leaves world coordinates off the vector rows, with a warning, when they are not a translation', () => {
    // Axes swapped: neither a Y-up nor a Z-up file.
    const strokes = withWorld((x, y, z) => [y + ORIGIN[0], x + ORIGIN[1], z + ORIGIN[2]]);
    const input = file('rotated-in.csv', writeStrokesCsv(strokes, { decimals: 6, columns: columnsWithData(strokes) }));
    const out = join(dir, 'rotated-out.csv');
    const r = cli('vectorize', '--model', model(), '--in', input, '--out', out);
    expect(r.status).toBe(0);
    const warning = r.stderr.split(`${input}: `);
    expect(warning[0]).toBe('warning: ');
    expect(warning[1]).toMatch(
      /^world_x, world_y, world_z are not x, y, z plus one translation \(Y-up or Z-up\) within 0\.001: at stroke "(arc|ring)" freehand point \d+ they are [\d.]+ off; the vector rows are written without world_x, world_y, world_z\n$/,
    );
    const written = parseStrokesCsv(readFileSync(out, 'utf8'), out).strokes;
    const given = parseStrokesCsv(readFileSync(input, 'utf8')).strokes;
    for (const id of ['arc', 'ring']) {
      expect(written.get(id)!.freehand!.world).toEqual(given.get(id)!.freehand!.world);
      expect(written.get(id)!.vector!.keyWorld).toBeNull();
      expect(written.get(id)!.vector!.curveWorld).toBeNull();
    }
  });
});

describe('draw2vector: a real Draco scan', () => {
  it('vectorizes a stroke on the Smithsonian USNM 1145291 scan (Draco GLB, textures skipped)', async (ctx) => {
    const path = requireSharedModel(ctx, 'smithsonian-usnm-1145291/USNM_1145291-150k-2048-medium-100k-2048_draco.glb');
    const { model, diagonal } = await loadModelFile(path);
    expect(model.triangleCount).toBe(100_000);
    const surface = BvhSurfaceQuery.fromModel(model);
    // A stroke drawn by casting rays from above the model along its middle, as a pointer would.
    const { min, max } = model.bounds;
    const n = 40;
    const points: number[] = [];
    const hit = createSurfacePoint();
    for (let i = 0; i < n; i++) {
      const x = min[0] + (max[0] - min[0]) * (0.3 + (0.4 * i) / (n - 1));
      const y = (min[1] + max[1]) / 2;
      if (surface.raycast(x, y, max[2] + 1, 0, 0, -1, Infinity, hit)) points.push(hit.x, hit.y, hit.z);
    }
    expect(points.length / 3).toBeGreaterThan(20);
    const stroke: CsvStroke = {
      id: 'scan-1',
      color: null,
      layer: null,
      radius: null,
      freehand: {
        points: Float64Array.from(points),
        normals: null,
        uvs: null,
        rayOrigins: null,
        rayDirections: null,
        t: null,
        pressure: null,
        world: null,
      },
      vector: null,
    };
    const input = file('scan.csv', writeStrokesCsv([stroke], { decimals: 7 }));
    const out = join(dir, 'scan-vector.csv');
    const r = cli('vectorize', '--model', resolve(path), '--in', input, '--out', out);
    // No texture is decoded, so nothing is logged.
    expect(r.stderr).toBe('');
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/^scan-1 +\d+ +\d+ +\d+ +no /m);
    const curve = parseStrokesCsv(readFileSync(out, 'utf8')).strokes.get('scan-1')!.vector!.curve;
    for (let i = 0; i < curve.length; i += 3) {
      surface.closestPoint(curve[i], curve[i + 1], curve[i + 2], Infinity, hit);
      expect(Math.hypot(hit.x - curve[i], hit.y - curve[i + 1], hit.z - curve[i + 2])).toBeLessThan(
        1e-6 * diagonal * 10,
      );
    }
  });
});

function escapeRegExp(text: string): string {
  return text.replace(/[.*+?^${}()|[\]\\]/g, '\\$&');
}
