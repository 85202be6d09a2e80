/**
 * The long-session bench's input: the generated rock as a GLB and, drawn on it by the hand model, a session file
 * of 5,000 strokes and ~1,000,000 points (src/core/corpus/longSession.ts), written by the app's own session writer.
 * The GLB is loaded in Node as the app loads it (the CLI's loader: same parse, same BVH build, so the same face
 * order and content hash), so the session opens on the served GLB as "the same model" with no re-projection.
 *
 * Generating the full session takes about half a minute; the session text is cached under
 * node_modules/.cache/draw2vector-bench/, keyed by the model's hash, the options and the generator's source.
 */
import { createHash } from 'node:crypto';
import { existsSync, readFileSync } from 'node:fs';
import { mkdir, readFile, rename, writeFile } from 'node:fs/promises';
import { join, resolve } from 'node:path';
import { createNodeServices } from '../../src/cli/nodeServices';
import {
  countStrokePoints,
  generateLongSessionDocument,
  LONG_SESSION_POINTS,
  LONG_SESSION_STROKES,
  longSessionFile,
} from '../../src/core/corpus/longSession';
import { boundsDiagonal } from '../../src/core/model/inspectMesh';
import { SESSION_EXTENSION, writeSessionFile } from '../../src/core/session/sessionFile';
import { loadModel } from '../../src/scene/loading/loadModel';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { bvhSignatureOf } from '../../src/scene/surface/bvhSignature';
import { surfaceUvReader } from '../../src/scene/surface/surfaceUv';
import { buildGlb } from '../helpers/glb';
import { rockFixture } from './fixtures';

export const LONG_SESSION_SEED = 20_261_215;

export interface LongSessionInput {
  /** The rock's GLB bytes (write them into the served build). */
  glb: Uint8Array;
  triangles: number;
  /** The session file's text and name. */
  sessionText: string;
  sessionName: string;
  strokes: number;
  points: number;
  /** Seconds spent generating (0 when read from the cache). */
  generatedS: number;
}

/** Source files whose change changes the session: part of the cache key. */
const GENERATOR_SOURCES = [
  'src/core/corpus/longSession.ts',
  'src/core/corpus/generateCorpus.ts',
  'src/core/corpus/handModel.ts',
  'src/core/corpus/truthCurves.ts',
  'src/core/document/serialize.ts',
  'src/core/session/sessionFile.ts',
];

/**
 * The rock GLB of about `targetTriangles` and the long session drawn on it. `modelPath` is where the bench serves the
 * GLB, relative to the app (the session's model reference names it; the app matches sessions by content hash).
 */
export async function longSessionInput(
  targetTriangles: number,
  modelPath: string,
  log: (message: string) => void,
  counts: { strokes?: number; points?: number } = {},
): Promise<LongSessionInput> {
  const strokes = counts.strokes ?? LONG_SESSION_STROKES;
  const targetPoints = counts.points ?? LONG_SESSION_POINTS;
  const fixture = rockFixture(targetTriangles, log);
  const rock = await fixture.mesh();
  const glb = new Uint8Array(
    buildGlb([{ positions: rock.positions, index: rock.index, normals: rock.normals, uvs: rock.uvs }]),
  );
  const root = process.cwd();
  const key = createHash('sha256').update(glb);
  key.update(JSON.stringify({ seed: LONG_SESSION_SEED, strokes, targetPoints, modelPath }));
  for (const file of GENERATOR_SOURCES) key.update(readFileSync(resolve(root, file)));
  const cacheDir = resolve(root, 'node_modules/.cache/draw2vector-bench');
  const cached = join(cacheDir, `long-session-${key.digest('hex').slice(0, 16)}${SESSION_EXTENSION}`);
  const sessionName = `rock-long-session${SESSION_EXTENSION}`;
  if (existsSync(cached)) {
    const sessionText = await readFile(cached, 'utf8');
    const stats = JSON.parse(await readFile(`${cached}.stats`, 'utf8')) as { strokes: number; points: number };
    log(`long session read from the cache (${stats.strokes} strokes, ${stats.points} points)`);
    return { glb, triangles: fixture.triangles, sessionText, sessionName, ...stats, generatedS: 0 };
  }

  const t0 = performance.now();
  const bytes = glb.buffer.slice(glb.byteOffset, glb.byteOffset + glb.byteLength) as ArrayBuffer;
  const name = modelPath.split('/').pop() ?? 'rock.glb';
  const model = await loadModel({ kind: 'bytes', name, bytes }, createNodeServices());
  const diagonal = boundsDiagonal(model.bounds);
  const document = generateLongSessionDocument({
    seed: LONG_SESSION_SEED,
    surface: BvhSurfaceQuery.fromModel(model),
    bounds: model.bounds,
    modelDiagonal: diagonal,
    strokeCount: strokes,
    targetPoints,
    uvAt: surfaceUvReader(model),
    onProgress: (done) => {
      if (done % 1000 === 0) log(`long session: ${done} of ${strokes} strokes`);
    },
  });
  const stats = countStrokePoints(document);
  const sessionText = writeSessionFile(
    longSessionFile(document, {
      model: {
        kind: 'url',
        url: modelPath,
        name: model.name,
        contentHash: model.contentHash,
        triangleCount: model.triangleCount,
        diagonal,
      },
      bvh: bvhSignatureOf(model),
      app: JSON.parse(readFileSync(resolve(root, 'package.json'), 'utf8')).version,
    }),
  );
  const generatedS = (performance.now() - t0) / 1000;
  log(
    `long session generated in ${generatedS.toFixed(1)} s: ${stats.strokes} strokes, ${stats.points} points, ` +
      `${(sessionText.length / 1024 ** 2).toFixed(0)} MiB of JSON`,
  );
  await mkdir(cacheDir, { recursive: true });
  await writeFile(`${cached}.stats`, JSON.stringify(stats));
  await writeFile(`${cached}.tmp`, sessionText);
  await rename(`${cached}.tmp`, cached);
  return { glb, triangles: fixture.triangles, sessionText, sessionName, ...stats, generatedS };
}
