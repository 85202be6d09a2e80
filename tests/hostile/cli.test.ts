/**
 * Hostile models through the real `draw2vector` entry (src/cli/draw2vector.ts, built here to a folder of its
 * own and run by Node in a child process): a model may make the CLI read companion files only from its own
 * folder and below. Every refusal exits with status 1 and one line on stderr that names the model and the
 * reference, without a stack trace; then a good model in the same folder still vectorizes.
 */
import { spawn, spawnSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { CsvStroke } from '../../src/core/csv/strokesCsvFormat';
import { writeStrokesCsv } from '../../src/core/csv/writeStrokesCsv';
import { cubeObj } from '../helpers/fixtures';
import { encodePng } from '../helpers/png';
import { cubeGltf, hostileModelCases } from './hostileModels';

const ROOT = fileURLToPath(new URL('../..', import.meta.url));
// Inside node_modules, so that the build's bare imports (three, draco3dgltf) resolve as they do from dist-cli/.
const BUILT_DIR = join(ROOT, 'node_modules', '.cache', `d2v-hostile-cli-${process.pid}`);
const ENTRY = join(BUILT_DIR, 'draw2vector.mjs');
const outside = mkdtempSync(join(tmpdir(), 'd2v-hostile-cli-'));
const dir = join(outside, 'model');

beforeAll(() => {
  const vite = join(ROOT, 'node_modules', 'vite', 'bin', 'vite.js');
  const build = spawnSync(
    process.execPath,
    [vite, 'build', '--config', 'vite.cli.config.ts', '--outDir', BUILT_DIR, '--emptyOutDir'],
    { cwd: ROOT, encoding: 'utf8' },
  );
  if (build.status !== 0) throw new Error(`building the CLI failed:\n${build.stdout}\n${build.stderr}`);
  mkdirSync(dir);
  // What a hostile model would like to read: beside its folder, and elsewhere on the machine.
  writeFileSync(join(outside, 'x.bin'), cubeGltf().bin);
  writeFileSync(join(outside, 'evil.mtl'), 'newmtl Rock\nKd 1 0 0\n');
  writeFileSync(join(outside, 'secret.png'), encodePng(2, 2, new Uint8Array(16).fill(9)));
  writeFileSync(join(dir, 'strokes.csv'), writeStrokesCsv([faceStroke()], { decimals: 6 }));
}, 60_000);
afterAll(() => {
  rmSync(outside, { recursive: true, force: true });
  rmSync(BUILT_DIR, { recursive: true, force: true });
});

/** A stroke across the cube's top face (z = 1), drawn from above. */
function faceStroke(): CsvStroke {
  const n = 12;
  const points = new Float64Array(3 * n);
  const rayOrigins = new Float64Array(3 * n);
  const rayDirections = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    const x = 0.1 + (0.8 * i) / (n - 1);
    points.set([x, 0.5 + 0.05 * Math.sin(i), 1], 3 * i);
    rayOrigins.set([x, 0.5, 3], 3 * i);
    rayDirections.set([0, 0, -1], 3 * i);
  }
  const t = Float64Array.from({ length: n }, (_, i) => i * 16.7);
  return {
    id: 's1',
    color: '#ff0000',
    layer: null,
    radius: null,
    freehand: { points, normals: null, uvs: null, rayOrigins, rayDirections, t, pressure: null, world: null },
    vector: null,
  };
}

interface Run {
  status: number | null;
  stderr: string;
}

/** `draw2vector vectorize --model <model> …` in a child process (two at a time: the machine has two cores). */
function vectorize(model: string, ...flags: string[]): Promise<Run> {
  return new Promise((resolve) => {
    const child = spawn(
      process.execPath,
      [ENTRY, 'vectorize', '--model', model, '--in', join(dir, 'strokes.csv'), '--out', join(dir, 'out.csv'), ...flags],
      { cwd: dir },
    );
    let stderr = '';
    child.stderr.on('data', (d) => {
      stderr += d;
    });
    child.on('close', (status) => resolve({ status, stderr }));
  });
}

async function inPairs<T, R>(items: T[], run: (item: T) => Promise<R>): Promise<R[]> {
  const out: R[] = [];
  for (let i = 0; i < items.length; i += 2) out.push(...(await Promise.all(items.slice(i, i + 2).map(run))));
  return out;
}

function gltfWithBuffer(name: string, uri: string): string {
  const { json } = cubeGltf();
  json.buffers[0].uri = uri;
  writeFileSync(join(dir, name), JSON.stringify(json));
  return join(dir, name);
}

function gltfWithImage(name: string, uri: string): string {
  const { json, bin } = cubeGltf();
  json.buffers[0].uri = `data:application/octet-stream;base64,${Buffer.from(bin).toString('base64')}`;
  json.images = [{ uri }];
  json.textures = [{ source: 0 }];
  json.materials = [{ name: 'Rock', pbrMetallicRoughness: { baseColorTexture: { index: 0 } } }];
  json.meshes[0].primitives[0].material = 0;
  writeFileSync(join(dir, name), JSON.stringify(json));
  return join(dir, name);
}

function objWithMtl(name: string, mtllib: string, mtl?: string): string {
  writeFileSync(join(dir, name), cubeObj({ mtllib }));
  if (mtl !== undefined) writeFileSync(join(dir, mtllib), mtl);
  return join(dir, name);
}

const esc = (s: string) => s.replace(/[.*+?^${}()|[\]\\]/g, '\\$&');

describe('hostile models through the draw2vector CLI', () => {
  it('refuses every companion outside the model folder with one line and exit status 1', async () => {
    symlinkSync(join(outside, 'x.bin'), join(dir, 'link.bin'));
    const cases: [string, string, string[], RegExp][] = [
      [
        'buffer ../x.bin',
        gltfWithBuffer('up.gltf', '../x.bin'),
        [],
        /its buffer is "\.\.\/x\.bin", outside the model's folder/,
      ],
      [
        'buffer /etc/passwd',
        gltfWithBuffer('abs.gltf', '/etc/passwd'),
        [],
        /its buffer is "\/etc\/passwd", an absolute path/,
      ],
      [
        'buffer C:\\secret.bin',
        gltfWithBuffer('drive.gltf', 'C:\\secret.bin'),
        [],
        /its buffer is "C:\\secret\.bin", an absolute path/,
      ],
      [
        'buffer file:///etc/passwd',
        gltfWithBuffer('file.gltf', 'file:///etc/passwd'),
        [],
        /its buffer is "file:\/\/\/etc\/passwd", a URL \(file:\)/,
      ],
      [
        'buffer http://127.0.0.1:1/x',
        gltfWithBuffer('http.gltf', 'http://127.0.0.1:1/x'),
        [],
        /its buffer is "http:\/\/127\.0\.0\.1:1\/x", a URL \(http:\)/,
      ],
      [
        'buffer ..%2fx.bin',
        gltfWithBuffer('encoded.gltf', '..%2fx.bin'),
        [],
        /its buffer is "\.\.%2fx\.bin", outside the model's folder/,
      ],
      [
        'buffer ..\\x.bin',
        gltfWithBuffer('backslash.gltf', '..\\x.bin'),
        [],
        /its buffer is "\.\.\\x\.bin", outside the model's folder/,
      ],
      [
        'buffer through a symlink out of the folder',
        gltfWithBuffer('link.gltf', 'link.bin'),
        [],
        /its buffer is "link\.bin", a link to .*x\.bin, outside the model's folder/,
      ],
      [
        'buffer %zz (a bad escape)',
        gltfWithBuffer('escape.gltf', '%zz.bin'),
        [],
        /its buffer is "%zz\.bin", which is not a valid URI \(bad % escape\)$/,
      ],
      [
        'texture http://127.0.0.1:1/x.png',
        gltfWithImage('web-texture.gltf', 'http://127.0.0.1:1/x.png'),
        ['--follow', 'darkness'],
        /the texture of material "Rock" is "http:\/\/127\.0\.0\.1:1\/x\.png", a URL \(http:\)/,
      ],
      [
        'texture ../secret.png',
        gltfWithImage('up-texture.gltf', '../secret.png'),
        ['--follow', 'darkness'],
        /the texture of material "Rock" is "\.\.\/secret\.png", outside the model's folder/,
      ],
      [
        'OBJ mtllib ../evil.mtl',
        objWithMtl('evil.obj', '../evil.mtl'),
        ['--follow', 'darkness'],
        /its material library is "\.\.\/evil\.mtl", outside the model's folder/,
      ],
      [
        'MTL map_Kd /etc/passwd',
        objWithMtl('passwd.obj', 'passwd.mtl', 'newmtl Rock\nKd 1 1 1\nmap_Kd /etc/passwd\n'),
        ['--follow', 'darkness'],
        /the texture of material "Rock" is "\/etc\/passwd", an absolute path/,
      ],
    ];
    const runs = await inPairs(cases, ([, model, flags]) => vectorize(model, ...flags));
    cases.forEach(([what, model, , message], i) => {
      const { status, stderr } = runs[i];
      expect(status, `${what}: ${stderr}`).toBe(1);
      // A refusal says where files may come from; a reference that is no URI at all says only that.
      const confined = message.source.endsWith('$')
        ? ''
        : ": only files in the model's folder \\(.+\\) and below are read";
      expect(stderr, what).toMatch(new RegExp(`^${esc(model)}: ${message.source.replace(/\$$/, '')}${confined}\\n$`));
      expect(stderr, what).not.toMatch(/\n\s+at /);
    });
  }, 60_000);

  it('refuses hostile parse cases from the corpus with the loader message', async () => {
    const picked = [
      'GLB: bad magic',
      'glTF: accessor count 2^31',
      'glTF: node cycle A → B → A',
      'PLY: 2^31 faces declared',
    ];
    const cases = hostileModelCases().filter((c) => picked.includes(c.name));
    expect(cases).toHaveLength(picked.length);
    const runs = await inPairs(cases, (c) => {
      writeFileSync(join(dir, c.files[0].name), c.files[0].bytes);
      return vectorize(join(dir, c.files[0].name));
    });
    cases.forEach((c, i) => {
      const { status, stderr } = runs[i];
      expect(status, c.name).toBe(1);
      if (!('error' in c.expect)) throw new Error(`${c.name} is not a refusal`);
      expect(stderr).toMatch(new RegExp(`^${esc(join(dir, c.files[0].name))}: `));
      expect(stderr).toMatch(c.expect.error);
      expect(stderr.trimEnd().split('\n')).toHaveLength(1);
    });
  }, 60_000);

  it('still vectorizes a good model in the same folder, its buffer beside it', async () => {
    const { json, bin } = cubeGltf();
    json.buffers[0].uri = 'cube.bin';
    writeFileSync(join(dir, 'cube.bin'), bin);
    writeFileSync(join(dir, 'cube.gltf'), JSON.stringify(json));
    const [gltf] = await inPairs([join(dir, 'cube.gltf')], (m) => vectorize(m));
    expect(gltf.stderr).toBe('');
    expect(gltf.status).toBe(0);
  }, 60_000);
});
