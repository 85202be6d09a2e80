import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { parseVectorizeArgs } from '../../src/cli/args';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { run } from '../../src/cli/main';
import { METRICS_USAGE, VECTORIZE_USAGE } from '../../src/cli/usage';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import type { CsvStroke } from '../../src/core/csv/strokesCsvFormat';
import { columnsWithData, writeStrokesCsv } from '../../src/core/csv/writeStrokesCsv';
import { FOLLOW_MEASURES } from '../../src/core/follow/followSettings';
import { distancesToPolyline } from '../../src/core/metrics/polylineDistance';
import type { MetricsReport } from '../../src/core/metrics/report';
import { ROCK_FAULT_NORMAL, rockSlabTruthTraces } from '../../src/core/model/rockSlabTruth';
import { orientationOfNormal, Y_UP_AXES } from '../../src/core/orientation/planeFit';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { buildGlb } from '../helpers/glb';

/**
 * `draw2vector vectorize --follow` (issue 13) on the built-in rock-slab-lite, scored against the generator's
 * true fault trace (core/model/rockSlabTruth.ts), a texture the CLI cannot read, and the orientation flags
 * --up / --north of both commands. In-process (`run`, what the built CLI calls), on the sources.
 */
const dir = mkdtempSync(join(tmpdir(), 'd2v-cli-follow-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

/** public/library.json's rock-slab-lite (the truth depends on its shape and seed only). */
const LITE = { cellSizeM: 0.025, textureSize: 1024 };
/** The stretch of the fault trace drawn along (0.5 mm apart: 55 cm from the front face over the edge onto the top). */
const FROM = 2400;
const TO = 3500;

async function cli(...args: string[]): Promise<{ status: number; stdout: string; stderr: string }> {
  const out: string[] = [];
  const err: string[] = [];
  const status = await run(args, { out: (t) => out.push(t), err: (t) => err.push(t) });
  return { status, stdout: out.map((t) => `${t}\n`).join(''), stderr: err.map((t) => `${t}\n`).join('') };
}

function freehandStroke(id: string, points: number[], rays: number[]): CsvStroke {
  const n = points.length / 3;
  return {
    id,
    color: '#ff0000',
    layer: null,
    radius: null,
    freehand: {
      points: Float64Array.from(points),
      normals: null,
      uvs: null,
      rayOrigins: null,
      rayDirections: Float64Array.from(rays),
      t: Float64Array.from({ length: n }, (_, i) => i * 16.7),
      pressure: null,
      world: null,
    },
    vector: null,
  };
}

function writeStrokes(name: string, strokes: CsvStroke[]): string {
  const path = join(dir, name);
  writeFileSync(path, writeStrokesCsv(strokes, { decimals: 6, columns: columnsWithData(strokes) }));
  return path;
}

/**
 * The true fault trace laid on the lite mesh: the mesh is up to ~7 mm off the generator's exact surface (2.5 cm
 * cells over the relief), which is no error of the following, so distances are measured on the mesh.
 */
let fault: Float64Array;
let input: string;

/**
 * A stroke along the fault's stretch, every 5 mm, pushed sideways on the surface by a ±1 cm wobble and laid
 * back on the mesh; rays come in along the surface normal.
 */
beforeAll(async () => {
  const exact = rockSlabTruthTraces(LITE).find((t) => t.kind === 'fault')!.points;
  const { model } = await loadModelFile('rock-slab-lite');
  const surface = BvhSurfaceQuery.fromModel(model);
  const hit = createSurfacePoint();
  fault = new Float64Array(exact.length);
  for (let i = 0; i < exact.length; i += 3) {
    surface.closestPoint(exact[i], exact[i + 1], exact[i + 2], Infinity, hit);
    fault.set([hit.x, hit.y, hit.z], i);
  }
  const points: number[] = [];
  const rays: number[] = [];
  for (let i = FROM, k = 0; i <= TO; i += 10, k++) {
    const [a, b] = [(i - 10) * 3, (i + 10) * 3];
    const t = [fault[b] - fault[a], fault[b + 1] - fault[a + 1], fault[b + 2] - fault[a + 2]];
    surface.closestPoint(fault[i * 3], fault[i * 3 + 1], fault[i * 3 + 2], Infinity, hit);
    // Across the trace, in the surface.
    const side = [t[1] * hit.nz - t[2] * hit.ny, t[2] * hit.nx - t[0] * hit.nz, t[0] * hit.ny - t[1] * hit.nx];
    const w = (0.01 * Math.sin((2 * Math.PI * k) / 24 + 0.5)) / Math.hypot(side[0], side[1], side[2]);
    const [x, y, z] = [hit.x + w * side[0], hit.y + w * side[1], hit.z + w * side[2]];
    expect(surface.closestPoint(x, y, z, Infinity, hit)).toBe(true);
    points.push(hit.x, hit.y, hit.z);
    rays.push(-hit.nx, -hit.ny, -hit.nz);
  }
  input = writeStrokes('fault-strokes.csv', [freehandStroke('fault', points, rays)]);
}, 120_000);

function writtenStroke(path: string): CsvStroke {
  return parseStrokesCsv(readFileSync(path, 'utf8'), path).strokes.get('fault')!;
}

/** Mean and largest distance (m) of a written curve from the true fault trace. */
function distanceToFault(path: string): { mean: number; max: number } {
  const d = distancesToPolyline(writtenStroke(path).vector!.curve, fault, true);
  return { mean: d.reduce((a, b) => a + b, 0) / d.length, max: Math.max(...d) };
}

/** Dip and dip direction of the printed orientation row of `stroke`. */
function printedOrientation(stdout: string, stroke: string): { dip: number; direction: number } {
  const m = new RegExp(`^${stroke} .* dip (\\d+)° → (\\d{3})°$`, 'm').exec(stdout);
  if (!m) throw new Error(`no orientation of ${stroke} in:\n${stdout}`);
  return { dip: Number(m[1]), direction: Number(m[2]) };
}

/** The smallest difference between two angles in degrees. */
function angleBetween(a: number, b: number): number {
  const d = (((a - b) % 360) + 360) % 360;
  return Math.min(d, 360 - d);
}

const vectorize = (out: string, ...flags: string[]) =>
  cli('vectorize', '--model', 'rock-slab-lite', '--in', input, '--out', join(dir, out), ...flags);

describe('draw2vector vectorize --follow', () => {
  let followedOut: string;
  let followedStdout: string;

  beforeAll(async () => {
    const r = await vectorize('followed.csv', '--follow', 'darkness');
    expect(r.stderr).toBe('');
    expect(r.status).toBe(0);
    followedOut = join(dir, 'followed.csv');
    followedStdout = r.stdout;
  }, 120_000);

  it('puts a wobbly stroke along the fault on the true trace, far nearer than without --follow', async () => {
    const plain = await vectorize('plain.csv');
    expect(plain.stderr).toBe('');
    expect(plain.status).toBe(0);
    const without = distanceToFault(join(dir, 'plain.csv'));
    const withFollow = distanceToFault(followedOut);
    // The hand's ±1 cm wobble stays partly in the vectorized curve (tolerance 0.28 % of D = 6.7 mm) …
    expect(without.mean).toBeGreaterThan(0.002);
    // … and is gone from the followed one: on the trace to a fraction of its 12 mm width.
    expect(withFollow.mean).toBeLessThan(0.001);
    expect(withFollow.max).toBeLessThan(0.003);
    expect(withFollow.mean).toBeLessThan(without.mean / 4);
  });

  it('says the stroke was followed, and prints the corridor and the orientation', () => {
    expect(followedStdout).toMatch(/^Follow darkness: corridor ±0\.047\d* m \(the default: 0\.02 D or 0\.03 m/m);
    expect(followedStdout).toMatch(/^Followed 1 of 1 strokes/m);
    expect(followedStdout).toMatch(/^fault +yes +0\.9\d* +darkness$/m);
    expect(followedStdout).toMatch(
      /^Orientation: best-fit plane of each curve, dip → dip direction clockwise from north \(up \+Y, north −Z\)$/m,
    );
    // Over the rounded edge the trace picks out the fault plane: dip 60.1°, dip direction 97.9°.
    const nominal = orientationOfNormal(ROCK_FAULT_NORMAL, Y_UP_AXES);
    const printed = printedOrientation(followedStdout, 'fault');
    expect(Math.abs(printed.dip - nominal.dip)).toBeLessThan(3);
    expect(angleBetween(printed.direction, nominal.dipDirection)).toBeLessThan(3);
  });

  it('writes the followed curve as freehand, key and curve rows like any curve', () => {
    const input_ = writtenStroke(input);
    const written = writtenStroke(followedOut);
    expect([...written.freehand!.points]).toEqual([...input_.freehand!.points]);
    expect([...written.freehand!.rayDirections!]).toEqual([...input_.freehand!.rayDirections!]);
    const v = written.vector!;
    expect(v.keys.length / 3).toBeGreaterThanOrEqual(2);
    expect(v.curve.length / 3).toBeGreaterThan(v.keys.length / 3);
    expect(v.closed).toBe(false);
    // Keys are points of the curve (to the written decimals).
    expect(Math.max(...distancesToPolyline(v.keys, v.curve, false))).toBeLessThan(1e-5);
  });

  it('--corridor sets the half-width; a weighted mix is accepted and printed as given', async () => {
    const r = await vectorize('mix.csv', '--follow', 'darkness:0.7,gradient:0.3', '--corridor', '0.01');
    expect(r.stderr).toBe('');
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/^Follow darkness:0\.7,gradient:0\.3: corridor ±0\.0237\d* m \(0\.01 D\)$/m);
    expect(r.stdout).toMatch(/^fault +(yes|no) +[\d.]+ +darkness, gradient/m);
  });

  it('--up and --north turn the printed dip direction: north +X instead of −Z takes 90° off', async () => {
    const r = await vectorize('turned.csv', '--follow', 'darkness', '--up', '0,1,0', '--north', '1,0,0');
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/dip direction clockwise from north \(up \+Y, north \+X, from --up and --north\)$/m);
    const before = printedOrientation(followedStdout, 'fault');
    const after = printedOrientation(r.stdout, 'fault');
    expect(after.dip).toBe(before.dip);
    // Whole degrees, each rounded: 90 ± 1.
    expect(angleBetween(before.direction - 90, after.direction)).toBeLessThanOrEqual(1);
  });

  it('metrics --up/--north: the same turn in the report, north made horizontal against up', async () => {
    const metrics = (...flags: string[]) =>
      cli('metrics', '--freehand', followedOut, '--vector', followedOut, '--model', 'rock-slab-lite', ...flags);
    const json = async (...flags: string[]) => {
      const r = await metrics('--json', ...flags);
      expect(r.stderr).toBe('');
      expect(r.status).toBe(0);
      return JSON.parse(r.stdout) as MetricsReport;
    };
    const own = await json();
    // North (1, 1, 0) leans up: only its horizontal part, +X, counts.
    const turned = await json('--up', '0,2,0', '--north', '1,1,0');
    expect(turned.orientationAxes).toEqual({ up: [0, 1, 0], north: [1, 0, 0] });
    const a = own.strokes[0].orientation;
    const b = turned.strokes[0].orientation;
    expect(a.dipDeg).not.toBeNull();
    expect(b.dipDeg).toBeCloseTo(a.dipDeg!, 9);
    expect((((a.dipDirectionDeg! - b.dipDirectionDeg! - 90) % 360) + 360) % 360).toBeCloseTo(0, 6);

    const tables = await metrics('--up', '0,1,0', '--north', '1,0,0');
    expect(tables.status).toBe(0);
    expect(tables.stdout).toMatch(/\(up \+Y, north \+X, from --up and --north\)$/m);
    expect(printedOrientation(tables.stdout, 'fault').direction).toBe(Math.round(b.dipDirectionDeg!) % 360);
  });
});

describe('draw2vector: bad --follow, --corridor, --up and --north', () => {
  const cases: [string, string[], string][] = [
    [
      'an unknown measure',
      ['--follow', 'blueness'],
      'draw2vector: --follow: unknown measure "blueness" (use darkness, lightness, similarity, gradient, valley, ridge)',
    ],
    [
      'a bad weight',
      ['--follow', 'darkness:0,gradient:1'],
      'draw2vector: --follow: the weight of darkness must be a number > 0 (got "darkness:0")',
    ],
    ['an empty --follow', ['--follow', ','], 'draw2vector: --follow: name a measure'],
    [
      'a corridor too wide',
      ['--follow', 'darkness', '--corridor', '0.3'],
      'draw2vector: --corridor must be a half-width as a fraction of the diagonal, above 0 and at most 0.25 (e.g. 0.02), not 0.3',
    ],
    ['a zero corridor', ['--follow', 'darkness', '--corridor', '0'], 'draw2vector: --corridor must be a half-width'],
    [
      'a corridor in words',
      ['--follow', 'darkness', '--corridor', 'wide'],
      'draw2vector: --corridor must be a number, not "wide"',
    ],
    [
      '--corridor alone',
      ['--corridor', '0.02'],
      'draw2vector: --corridor is the corridor of --follow: give --follow too',
    ],
    [
      'an up of two numbers',
      ['--up', '0,1', '--north', '1,0,0'],
      'draw2vector: --up must be a direction x,y,z (three numbers, e.g. 0,1,0), not "0,1"',
    ],
    ['an up in words', ['--up', 'up', '--north', '1,0,0'], 'draw2vector: --up must be a direction x,y,z'],
    ['an infinite north', ['--up', '0,1,0', '--north', '1e999,0,0'], 'draw2vector: --north must be a direction x,y,z'],
    [
      'a zero up',
      ['--up', '0,0,0', '--north', '1,0,0'],
      'draw2vector: --up must be a direction, not the zero vector "0,0,0"',
    ],
    [
      'north parallel to up',
      ['--up', '0,1,0', '--north', '0,-3,0.001'],
      'draw2vector: --north 0,-3,0.001 is parallel to --up 0,1,0: north must point across up',
    ],
    ['up without north', ['--up', '0,0,1'], 'draw2vector: --up and --north go together: give both'],
  ];
  it.each(cases)('refuses %s with a clear message and exit status 2', async (_name, flags, message) => {
    const r = await cli('vectorize', '--model', 'rock-slab-lite', '--in', 'a.csv', '--out', 'b.csv', ...flags);
    expect(r.status).toBe(2);
    expect(r.stdout).toBe('');
    expect(r.stderr.split('\n')[0].startsWith(message), r.stderr.split('\n')[0]).toBe(true);
    expect(r.stderr).toMatch(/Usage: draw2vector vectorize/);
  });

  it('the usage documents the flags, every measure and an example', () => {
    for (const flag of ['--follow <measures>', '--corridor <f>', '--up <x,y,z>', '--north <x,y,z>'])
      expect(VECTORIZE_USAGE).toContain(`\n  ${flag} `);
    const followHelp = VECTORIZE_USAGE.slice(
      VECTORIZE_USAGE.indexOf('--follow <measures>'),
      VECTORIZE_USAGE.indexOf('--corridor <f>'),
    );
    for (const measure of FOLLOW_MEASURES) expect(followHelp).toMatch(new RegExp(`\\b${measure}\\b`));
    expect(VECTORIZE_USAGE).toMatch(/^ {2}draw2vector vectorize .* --follow darkness:0\.7,gradient:0\.3$/m);
    expect(METRICS_USAGE).toContain('\n  --up <x,y,z> ');
    expect(METRICS_USAGE).toMatch(/^ {2}draw2vector metrics .* --up 0,0,1 --north 1,0,0$/m);
  });

  it('metrics checks --up and --north the same way', async () => {
    const r = await cli('metrics', '--freehand', 'a.csv', '--vector', 'a.csv', '--north', '0,0,-1');
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/^draw2vector: --up and --north go together/);
    expect(r.stderr).toMatch(/Usage: draw2vector metrics/);
  });

  it('accepts the widest corridor and any up with a north across it, normalized', () => {
    const args = parseVectorizeArgs([
      ...['--model', 'm.glb', '--in', 'a.csv', '--out', 'b.csv'],
      ...['--follow', 'valley', '--corridor', '0.25', '--up', '0,0,5', '--north', '0,2,2'],
    ]);
    expect(args.follow).toEqual({ measures: { valley: 1 }, corridor: 0.25 });
    expect(args.orientationAxes).toEqual({ up: [0, 0, 1], north: [0, 1, 0] });
    const plain = parseVectorizeArgs(['--model', 'm.glb', '--in', 'a.csv', '--out', 'b.csv']);
    expect(plain.follow).toBeNull();
    expect(plain.orientationAxes).toBeNull();
  });
});

describe('draw2vector vectorize --follow on a texture the CLI cannot read (KTX2)', () => {
  let model: string;
  let strokes: string;

  beforeAll(() => {
    // A 1 m quad in z = 0 whose only texture is KTX2; a stroke across it, rays from +z.
    model = join(dir, 'ktx2-quad.glb');
    const glb = buildGlb([
      {
        positions: new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]),
        index: new Uint32Array([0, 1, 2, 0, 2, 3]),
        uvs: new Float32Array([0, 0, 1, 0, 1, 1, 0, 1]),
        texture: { mimeType: 'image/ktx2', bytes: new Uint8Array(16) },
      },
    ]);
    writeFileSync(model, new Uint8Array(glb));
    const points: number[] = [];
    const rays: number[] = [];
    for (let i = 0; i < 40; i++) {
      points.push(0.1 + (0.8 * i) / 39, 0.5 + 0.02 * Math.sin(i / 4), 0);
      rays.push(0, 0, -1);
    }
    strokes = writeStrokes('quad-strokes.csv', [freehandStroke('across', points, rays)]);
  });

  const follow = (measures: string) =>
    cli('vectorize', '--model', model, '--in', strokes, '--out', join(dir, 'quad-out.csv'), '--follow', measures);

  it('colour only: warns, has nothing to follow, keeps the vectorized curve and says so', async () => {
    const r = await follow('darkness');
    expect(r.status).toBe(0);
    expect(r.stderr).toMatch(
      /^warning: .*ktx2-quad\.glb: texture ".*" of material ".*" is KTX2 \(KHR_texture_basisu\): not supported .*; nothing to follow by colour \(darkness\): the strokes keep their vectorized curve$/m,
    );
    expect(r.stdout).toMatch(/^Followed 0 of 1 strokes/m);
    expect(r.stdout).toMatch(
      /^across +no +0 +– +nothing to follow: darkness: the model has no colour here \(no texture or vertex colours\): the vectorized curve is kept$/m,
    );
    const written = parseStrokesCsv(readFileSync(join(dir, 'quad-out.csv'), 'utf8'), 'quad-out.csv');
    expect(written.strokes.get('across')!.vector!.keys.length / 3).toBeGreaterThanOrEqual(2);
  });

  it('a model without any colour: warns once, and the stroke keeps its vectorized curve', async () => {
    const obj = join(dir, 'plain-quad.obj');
    writeFileSync(obj, 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n');
    const r = await cli(
      'vectorize',
      '--model',
      obj,
      '--in',
      strokes,
      '--out',
      join(dir, 'obj-out.csv'),
      '--follow',
      'lightness',
    );
    expect(r.status).toBe(0);
    expect(r.stderr).toBe(
      `warning: ${obj}: has no colour (no texture, no vertex colours); nothing to follow by colour (lightness): the strokes keep their vectorized curve\n`,
    );
    expect(r.stdout).toMatch(/^across +no +0 +– +nothing to follow: lightness: .*: the vectorized curve is kept$/m);
  });

  it('with a shape measure in the mix: follows by shape only, naming the colour measure it skipped', async () => {
    const r = await follow('darkness,valley');
    expect(r.status).toBe(0);
    expect(r.stderr).toMatch(/KTX2 .*; following by shape only \(valley\)$/m);
    // A flat quad has no crease: the curve is the vectorized one, and the note says why.
    expect(r.stdout).toMatch(
      /^across +no +[\d.]+ +valley +no feature in the corridor: the cost is flat: the vectorized curve is kept; darkness skipped: the model has no colour here/m,
    );
  });
});
