/**
 * Feature following (issue 13) in Node on the generated rock as the app loads it, textured: rock-slab-hd
 * (1M triangles, 2048² texture) and the default rock-slab (96k triangles, 1024²).
 * - Speed: ms to follow a 1 m hand-drawn stroke along the fault at texel resolution (`followStroke`, what the
 *   vectorize worker runs; the worker adds only message passing), and ms per live-preview update of a Tapline
 *   segment (`buildCurve` with smoothing `follow` and two keys ~15–20 cm apart on the fault, the far key moving
 *   along the trace: each update lays the surface line between the keys and follows it, pinned).
 * - Quality (a sweep that measures, not asserts): the seeded follow corpus (tests/helpers/followCorpus.ts) —
 *   fault strokes, every other one over the front-to-top edge, and contact strokes — scored against the
 *   generator's true traces for ours (`followStroke`), the unfollowed vectorizer (`vectorizeStroke`) and a
 *   Compass-style baseline (core/follow/vertexPathBaseline.ts: the least-cost path over the mesh's welded
 *   vertices between the vertices nearest the stroke's first and last samples, the same measure read at each
 *   vertex and normalized 5–95 % over all of the mesh's vertices, no corridor). The table goes to the log
 *   and the entry's meta, with pass/fail against the issue's targets; the entry's value is our mean.
 */
import { buildCurve } from '../../src/core/curves/buildCurve';
import { followPath } from '../../src/core/follow/followPath';
import { corridorHalfWidth, type FollowMeasures } from '../../src/core/follow/followSettings';
import { type FollowContext, followStroke } from '../../src/core/follow/followStroke';
import {
  nearestVertex,
  normalizeRobust,
  type VertexGraph,
  vertexColourGradient,
  vertexGraph,
  vertexLeastCostPath,
  vertexPathPoints,
} from '../../src/core/follow/vertexPathBaseline';
import { ROCK_FAULT_NORMAL, type TruthTrace } from '../../src/core/model/rockSlabTruth';
import { curveOrientation } from '../../src/core/orientation/curveOrientation';
import { orientationOfNormal, Y_UP_AXES } from '../../src/core/orientation/planeFit';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { KEY_STRIDE, writeKey } from '../../src/core/vectorize/types';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import {
  FOLLOW_SEED,
  type FollowCase,
  type FollowScore,
  followCases,
  polylineLength,
  ROCK_SLAB,
  ROCK_SLAB_HD,
  scoreCurve,
  type TexturedRock,
  texturedRock,
} from '../helpers/followCorpus';
import { type BenchEntry, type BenchOptions, collectGarbage, median, once } from './bench';

/** The issue's targets. */
const TARGET_MEAN_PCT_D = 0.1;
const TARGET_MAX_PCT_D = 0.5;
const TARGET_COVERAGE = 0.9;
const TARGET_ORIENTATION_DEG = 2;

/** The Tapline preview: the far key moves from this far along the trace from the near one to that far (m). */
const TAPLINE_FROM_M = 0.15;
const TAPLINE_TO_M = 0.2;
const TAPLINE_UPDATES = 30;

type Method = 'ours' | 'vectorizer' | 'vertex path';
const METHODS: readonly Method[] = ['ours', 'vectorizer', 'vertex path'];
const METHOD_LABELS: Record<Method, string> = {
  ours: 'ours (followStroke)',
  vectorizer: 'vectorizer, no follow (vectorizeStroke)',
  'vertex path': 'Compass-style vertex path (Dijkstra over vertices)',
};

interface StrokeResult {
  id: string;
  kind: FollowCase['kind'];
  edgeCrossing: boolean;
  /** Null when the method gave no curve (the vertex path found none). */
  score: FollowScore | null;
  followed: boolean;
  ms: number;
  /** Edge-crossing fault strokes: angle between the curve's plane and the true stretch's / the nominal plane. */
  toTruthDeg?: number;
  toNominalDeg?: number;
  /** The true stretch's own plane from the nominal (the fault's waviness), the floor of `toNominalDeg`. */
  truthToNominalDeg?: number;
}

interface Row {
  model: string;
  method: Method;
  kind: 'fault' | 'contact' | 'all';
  strokes: number;
  followed: number;
  /** Mean over strokes of the per-stroke mean distance, and the largest per-stroke max (% of D). */
  meanPctD: number;
  maxPctD: number;
  /** Mean and least over strokes of the fraction of the stretch within 0.5 % of D; mean within 0.1 % of D. */
  coverage: number;
  minCoverage: number;
  coverageTight: number;
  /** Edge-crossing fault strokes: the worst plane angle (° ; NaN when none or undefined). */
  worstToTruthDeg: number;
  worstToNominalDeg: number;
  msPerStroke: number;
  targets: Record<string, { pass: boolean; strokes: string }>;
}

export function entries(options: BenchOptions): BenchEntry[] {
  const repetitions = options.quick ? 3 : 9;
  const taplinePasses = options.quick ? 1 : 3;
  const load = {
    'rock-slab': once(() => loadRock('rock-slab', ROCK_SLAB, options)),
    'rock-slab-hd': once(() => loadRock('rock-slab-hd', ROCK_SLAB_HD, options)),
  } as const;
  type Name = keyof typeof load;

  const strokeEntry = (name: Name): BenchEntry => ({
    name: `node: follow a 1 m stroke along the fault at texel resolution (followStroke), ${name}`,
    unit: 'ms/stroke',
    meta: {},
    async run() {
      const rock = await load[name]();
      const [c] = followCases(rock, 1, 0, FOLLOW_SEED, { faultLengthM: 1 });
      if (!c) throw new Error(`${name}: no 1 m fault stroke could be drawn`);
      const context = contextOf(rock, c);
      const follow = () => followStroke(c.freehand, rock.surface, {}, rock.diagonal, context);
      // The first Follow of a fresh worker runs cold (unoptimized code); then a warm-up, as a worker that
      // has followed a few strokes.
      const cold = performance.now();
      const first = follow();
      this.meta.coldMs = round(performance.now() - cold, 1);
      for (let w = 0; w < 5; w++) follow();
      const score = scoreCurve(first.curve.curve, c, rock.diagonal);
      Object.assign(this.meta, {
        triangles: rock.model.triangleCount,
        stretchM: round(polylineLength(c.truth), 3),
        edgeCrossing: c.edgeCrossing,
        samples: c.freehand.points.length / 3,
        followed: first.outcome.followed,
        nodes: first.outcome.nodes,
        spacingMm: round(first.outcome.spacing * 1000, 3),
        halfWidthMm: round(context.halfWidth * 1000, 1),
        meanPctD: round(score.meanPctD, 4),
        maxPctD: round(score.maxPctD, 3),
      });
      const samples: number[] = [];
      for (let r = 0; r < repetitions; r++) {
        collectGarbage();
        const t0 = performance.now();
        follow();
        samples.push(performance.now() - t0);
      }
      return samples;
    },
  });

  const taplineEntry = (name: Name): BenchEntry => ({
    name: `node: follow, Tapline segment live preview (2 keys ${TAPLINE_FROM_M * 100}–${TAPLINE_TO_M * 100} cm apart), ${name}`,
    unit: 'ms/update',
    meta: {},
    async run() {
      const rock = await load[name]();
      const updates = taplineKeys(rock);
      const settings = { measures: { darkness: 1 }, corridor: null } as const;
      const follow: FollowContext = {
        settings,
        appearance: rock.appearance,
        halfWidth: corridorHalfWidth(settings, rock.diagonal),
      };
      const update = (keys: Float64Array) => buildCurve(keys, false, 'follow', rock.surface, rock.diagonal, { follow });
      // What each update's span search was (outside the timing): laySpan's guide is the 'none' line.
      let found = 0;
      const nodes: number[] = [];
      let spacing = 0;
      for (const keys of updates) {
        const guide = buildCurve(keys, false, 'none', rock.surface, rock.diagonal).points;
        const path = followPath(
          { guide, pinned: true, settings, halfWidth: follow.halfWidth, modelDiagonal: rock.diagonal },
          rock.surface,
          rock.appearance,
        );
        if (path.found) found++;
        nodes.push(path.stations * path.lanes);
        spacing = path.spacing;
      }
      Object.assign(this.meta, {
        updates: updates.length,
        followed: found,
        nodes: median(nodes),
        spacingMm: round(spacing * 1000, 3),
        halfWidthMm: round(follow.halfWidth * 1000, 1),
      });
      for (const keys of updates) update(keys); // warm-up pass
      const samples: number[] = [];
      for (let p = 0; p < taplinePasses; p++) {
        collectGarbage();
        for (const keys of updates) {
          const t0 = performance.now();
          update(keys);
          samples.push(performance.now() - t0);
        }
      }
      return samples;
    },
  });

  const qualityEntry = (name: Name): BenchEntry => ({
    name: `node: follow quality sweep (ours, vectorizer, Compass-style vertex path), ${name}`,
    unit: '% of D (ours, mean)',
    meta: {},
    async run() {
      const rock = await load[name]();
      const cases = followCases(rock, options.quick ? 4 : 12, options.quick ? 2 : 8);
      const baseline = vertexBaseline(rock, options);
      const results: Record<Method, StrokeResult[]> = { ours: [], vectorizer: [], 'vertex path': [] };
      const nominal = orientationOfNormal(ROCK_FAULT_NORMAL, Y_UP_AXES);
      const D = rock.diagonal;
      for (const c of cases) {
        const truthPlane = c.edgeCrossing ? curveOrientation(c.truth, Y_UP_AXES) : null;
        const record = (method: Method, curve: Float64Array | null, followed: boolean, ms: number) => {
          const result: StrokeResult = {
            id: c.id,
            kind: c.kind,
            edgeCrossing: c.edgeCrossing,
            score: curve ? scoreCurve(curve, c, D) : null,
            followed,
            ms,
          };
          if (truthPlane && curve) {
            const o = curveOrientation(curve, Y_UP_AXES);
            const defined = o.undefinedReason === undefined && truthPlane.undefinedReason === undefined;
            result.toTruthDeg = defined ? planeAngle(o, truthPlane) : Number.NaN;
            result.toNominalDeg = o.undefinedReason === undefined ? planeAngle(o, nominal) : Number.NaN;
            result.truthToNominalDeg =
              truthPlane.undefinedReason === undefined ? planeAngle(truthPlane, nominal) : Number.NaN;
          }
          results[method].push(result);
        };
        let t0 = performance.now();
        const ours = followStroke(c.freehand, rock.surface, {}, D, contextOf(rock, c));
        record('ours', ours.curve.curve, ours.outcome.followed, performance.now() - t0);
        t0 = performance.now();
        const plain = vectorizeStroke(c.freehand, rock.surface, {}, D);
        record('vectorizer', plain.curve, false, performance.now() - t0);
        t0 = performance.now();
        const path = baseline.path(c);
        record('vertex path', path, path !== null, performance.now() - t0);
      }
      const rows: Row[] = [];
      for (const method of METHODS)
        for (const kind of ['fault', 'contact', 'all'] as const) {
          const strokes = results[method].filter((r) => kind === 'all' || r.kind === kind);
          if (strokes.length > 0) rows.push(summarize(name, method, kind, strokes));
        }
      options.log(
        `${name}: ${cases.length} strokes (${cases.filter((c) => c.kind === 'fault').length} fault, ${cases.filter((c) => c.edgeCrossing).length} of them over the edge); D = ${D.toFixed(3)} m; vertex graph ${baseline.vertices.toLocaleString('en-US')} welded vertices`,
      );
      options.log(
        'method · strokes · followed · mean %D · max %D · coverage 0.5 %D (mean, least) · coverage 0.1 %D · plane vs true / nominal (worst °) · ms/stroke',
      );
      for (const r of rows) {
        options.log(
          `${METHOD_LABELS[r.method]} · ${r.kind} · ${r.strokes} · ${r.followed} · ${r.meanPctD.toFixed(3)} · ${r.maxPctD.toFixed(3)} · ${pct(r.coverage)} %, ${pct(r.minCoverage)} % · ${pct(r.coverageTight)} % · ${deg(r.worstToTruthDeg)} / ${deg(r.worstToNominalDeg)} · ${r.msPerStroke.toFixed(1)}`,
        );
        if (r.kind === 'all')
          options.log(
            `  targets: ${Object.entries(r.targets)
              .map(([t, v]) => `${t} ${v.pass ? 'PASS' : 'FAIL'} (${v.strokes})`)
              .join(' · ')}`,
          );
      }
      for (const method of METHODS)
        for (const r of results[method])
          if (r.toTruthDeg !== undefined)
            options.log(
              `  ${method} ${r.id}: plane ${deg(r.toTruthDeg)}° from the true stretch's, ${deg(r.toNominalDeg ?? Number.NaN)}° from the nominal (the true stretch's ${deg(r.truthToNominalDeg ?? Number.NaN)}°)`,
            );
      Object.assign(this.meta, {
        triangles: rock.model.triangleCount,
        strokes: cases.length,
        vertices: baseline.vertices,
        vertexCostNormalization: 'over all vertices',
        rows,
        perStroke: results,
      });
      const ours = rows.find((r) => r.method === 'ours' && r.kind === 'all');
      return [ours?.meanPctD ?? Number.NaN];
    },
  });

  // --quick: the speed entries on both rocks (the target is rock-slab-hd's), the sweep on the default rock.
  return [
    strokeEntry('rock-slab-hd'),
    strokeEntry('rock-slab'),
    taplineEntry('rock-slab-hd'),
    taplineEntry('rock-slab'),
    ...(options.quick ? [] : [qualityEntry('rock-slab-hd')]),
    qualityEntry('rock-slab'),
  ];
}

async function loadRock(
  name: string,
  options: typeof ROCK_SLAB,
  bench: Pick<BenchOptions, 'log'>,
): Promise<TexturedRock> {
  const t0 = performance.now();
  const rock = await texturedRock(name, options);
  bench.log(
    `${name}: ${rock.model.triangleCount.toLocaleString('en-US')} triangles, textured, loaded in ${Math.round(performance.now() - t0)} ms`,
  );
  return rock;
}

function contextOf(rock: TexturedRock, c: FollowCase): FollowContext {
  return {
    settings: c.settings,
    appearance: rock.appearance,
    halfWidth: corridorHalfWidth(c.settings, rock.diagonal),
  };
}

/**
 * The Tapline preview's key pairs: the near key on the fault trace at a seeded place, the far key at
 * TAPLINE_FROM_M … TAPLINE_TO_M along the trace from it, in TAPLINE_UPDATES steps; both on the mesh.
 */
function taplineKeys(rock: TexturedRock): Float64Array[] {
  const fault = longestFault(rock.traces);
  const p = fault.points;
  const n = p.length / 3 - (fault.closed ? 1 : 0);
  // A seeded place on the front face, clear of the trace's ends.
  let start = Math.floor(((FOLLOW_SEED % 9973) / 9973) * n);
  const hit = createSurfacePoint();
  for (let tries = 0; tries < n; tries++, start = (start + 97) % n) {
    if (!fault.closed && start + 1000 >= n) continue;
    rock.surface.closestPoint(p[start * 3], p[start * 3 + 1], p[start * 3 + 2], Infinity, hit);
    if (hit.nz > 0.8) break;
  }
  const near = createSurfacePoint();
  rock.surface.closestPoint(p[start * 3], p[start * 3 + 1], p[start * 3 + 2], Infinity, near);
  const out: Float64Array[] = [];
  let along = 0;
  let i = start;
  for (let u = 0; u < TAPLINE_UPDATES; u++) {
    const target = TAPLINE_FROM_M + ((TAPLINE_TO_M - TAPLINE_FROM_M) * u) / (TAPLINE_UPDATES - 1);
    while (along < target) {
      const j = (i + 1) % n;
      along += Math.hypot(p[j * 3] - p[i * 3], p[j * 3 + 1] - p[i * 3 + 1], p[j * 3 + 2] - p[i * 3 + 2]);
      i = j;
    }
    rock.surface.closestPoint(p[i * 3], p[i * 3 + 1], p[i * 3 + 2], Infinity, hit);
    const keys = new Float64Array(2 * KEY_STRIDE);
    writeKey(keys, 0, near);
    writeKey(keys, 1, hit);
    out.push(keys);
  }
  return out;
}

function longestFault(traces: readonly TruthTrace[]): TruthTrace {
  const fault = traces.filter((t) => t.kind === 'fault').sort((a, b) => b.points.length - a.points.length)[0];
  if (!fault) throw new Error('the rock has no fault trace');
  return fault;
}

/**
 * The Compass-style baseline on one rock: its vertex graph (vertices welded across chart seams), each
 * vertex's colour read from the model's look with one of its triangles, and per measure mix the cost,
 * normalized over all vertices. `path` runs it for a stroke: nearest vertices to its first and last sample.
 */
function vertexBaseline(rock: TexturedRock, options: Pick<BenchOptions, 'log'>) {
  const t0 = performance.now();
  const { positions, index, triangleMesh, triangleFace } = modelTriangles(rock);
  const graph = vertexGraph(positions, index);
  const n = graph.positions.length / 3;
  // One triangle per welded vertex: the first that uses it.
  const meshOf = new Int32Array(n).fill(-1);
  const faceOf = new Int32Array(n);
  for (let t = 0; t < index.length / 3; t++)
    for (let k = 0; k < 3; k++) {
      const w = graph.weldedOf[index[3 * t + k]];
      if (meshOf[w] >= 0) continue;
      meshOf[w] = triangleMesh[t];
      faceOf[w] = triangleFace[t];
    }
  const colours = new Float64Array(n * 3).fill(Number.NaN);
  const p = createSurfacePoint();
  const rgb = new Float64Array(3);
  for (let v = 0; v < n; v++) {
    p.x = graph.positions[3 * v];
    p.y = graph.positions[3 * v + 1];
    p.z = graph.positions[3 * v + 2];
    p.mesh = meshOf[v];
    p.face = faceOf[v];
    if (meshOf[v] >= 0 && rock.appearance.colourAt(p, rgb)) colours.set(rgb, 3 * v);
  }
  options.log(
    `${rock.name}: vertex graph of ${n.toLocaleString('en-US')} welded vertices (${(index.length / 3).toLocaleString('en-US')} triangles) and their colours in ${Math.round(performance.now() - t0)} ms`,
  );
  const normalized = new Map<string, Float64Array>();
  const measureCost = (measure: string): Float64Array => {
    let cost = normalized.get(measure);
    if (cost) return cost;
    cost = rawVertexMeasure(measure, graph, colours);
    normalizeRobust(cost);
    normalized.set(measure, cost);
    return cost;
  };
  const mixedCost = (measures: FollowMeasures): Float64Array => {
    const out = new Float64Array(n);
    let weights = 0;
    for (const [measure, weight] of Object.entries(measures)) {
      if (weight === undefined) continue;
      const cost = measureCost(measure);
      for (let v = 0; v < n; v++) out[v] += weight * cost[v];
      weights += weight;
    }
    for (let v = 0; v < n; v++) out[v] /= weights;
    return out;
  };
  const costs = new Map<string, Float64Array>();
  return {
    vertices: n,
    path(c: FollowCase): Float64Array | null {
      const key = JSON.stringify(c.settings.measures);
      let cost = costs.get(key);
      if (!cost) {
        cost = mixedCost(c.settings.measures);
        costs.set(key, cost);
      }
      const s = c.freehand.points;
      const last = s.length - 3;
      const from = nearestVertex(graph, s[0], s[1], s[2]);
      const to = nearestVertex(graph, s[last], s[last + 1], s[last + 2]);
      const path = vertexLeastCostPath(graph, cost, from, to);
      return path ? vertexPathPoints(graph, path.vertices) : null;
    },
  };
}

/** The measures the corpus uses, read at each vertex as featureCost.ts reads them at a node (low = feature). */
function rawVertexMeasure(measure: string, graph: VertexGraph, colours: Float64Array): Float64Array {
  const n = graph.positions.length / 3;
  const out = new Float64Array(n);
  if (measure === 'gradient') {
    const gradient = vertexColourGradient(graph, colours);
    for (let v = 0; v < n; v++) out[v] = -gradient[v];
    return out;
  }
  if (measure !== 'darkness' && measure !== 'lightness')
    throw new Error(`vertex baseline: measure ${measure} is not used by the corpus`);
  const sign = measure === 'darkness' ? 1 : -1;
  for (let v = 0; v < n; v++)
    out[v] = sign * (0.2126 * colours[3 * v] + 0.7152 * colours[3 * v + 1] + 0.0722 * colours[3 * v + 2]);
  return out;
}

/**
 * Every mesh's vertices in model space (numbered mesh after mesh) and triangles in the surface's face order,
 * read through the surface query, with each triangle's mesh and face for the look.
 */
function modelTriangles(rock: TexturedRock) {
  const counts = rock.model.meshes.map((m) => m.geometry.getAttribute('position').count);
  const faces = rock.model.meshes.map(
    (m) => (m.geometry.index?.count ?? m.geometry.getAttribute('position').count) / 3,
  );
  const total = faces.reduce((a, b) => a + b, 0);
  const positions = new Float64Array(counts.reduce((a, b) => a + b, 0) * 3);
  const index = new Uint32Array(total * 3);
  const triangleMesh = new Int32Array(total);
  const triangleFace = new Int32Array(total);
  const ids = new Int32Array(3);
  const corners = new Float64Array(9);
  let offset = 0;
  let t = 0;
  for (let mesh = 0; mesh < counts.length; mesh++) {
    for (let face = 0; face < faces[mesh]; face++) {
      if (!rock.surface.triangle(mesh, face, ids, corners)) throw new Error(`no face ${face} of mesh ${mesh}`);
      for (let k = 0; k < 3; k++) {
        const v = offset + ids[k];
        positions.set(corners.subarray(3 * k, 3 * k + 3), 3 * v);
        index[3 * t + k] = v;
      }
      triangleMesh[t] = mesh;
      triangleFace[t] = face;
      t++;
    }
    offset += counts[mesh];
  }
  return { positions, index, triangleMesh, triangleFace };
}

function summarize(model: string, method: Method, kind: Row['kind'], strokes: readonly StrokeResult[]): Row {
  const scored = strokes.filter((s) => s.score !== null).map((s) => s.score as FollowScore);
  const count = (test: (s: FollowScore) => boolean) => scored.filter(test).length;
  const mean = (values: number[]) => values.reduce((a, b) => a + b, 0) / Math.max(1, values.length);
  const crossing = strokes.filter((s) => s.toTruthDeg !== undefined);
  const worst = (values: number[]) => (values.length === 0 ? Number.NaN : Math.max(...values));
  const toTruth = crossing.map((s) => s.toTruthDeg ?? Number.NaN);
  const toNominal = crossing.map((s) => s.toNominalDeg ?? Number.NaN);
  const of = (k: number, total: number) => `${k}/${total}`;
  const targets: Row['targets'] = {
    [`mean ≤ ${TARGET_MEAN_PCT_D} % D`]: {
      pass: false,
      strokes: of(
        count((s) => s.meanPctD <= TARGET_MEAN_PCT_D),
        strokes.length,
      ),
    },
    [`max ≤ ${TARGET_MAX_PCT_D} % D`]: {
      pass: false,
      strokes: of(
        count((s) => s.maxPctD <= TARGET_MAX_PCT_D),
        strokes.length,
      ),
    },
    [`coverage ≥ ${TARGET_COVERAGE * 100} %`]: {
      pass: false,
      strokes: of(
        count((s) => s.coverage >= TARGET_COVERAGE),
        strokes.length,
      ),
    },
  };
  if (crossing.length > 0) {
    const within = (values: number[]) => values.filter((d) => d <= TARGET_ORIENTATION_DEG).length;
    targets[`plane ≤ ${TARGET_ORIENTATION_DEG}° from the true stretch's`] = {
      pass: false,
      strokes: of(within(toTruth), crossing.length),
    };
    targets[`plane ≤ ${TARGET_ORIENTATION_DEG}° from the nominal`] = {
      pass: false,
      strokes: of(within(toNominal), crossing.length),
    };
  }
  // A target passes when every stroke meets it (as the unit test asks of every stroke).
  for (const t of Object.values(targets)) {
    const [k, total] = t.strokes.split('/').map(Number);
    t.pass = k === total;
  }
  return {
    model,
    method,
    kind,
    strokes: strokes.length,
    followed: strokes.filter((s) => s.followed).length,
    meanPctD: mean(scored.map((s) => s.meanPctD)),
    maxPctD: worst(scored.map((s) => s.maxPctD)),
    coverage: mean(scored.map((s) => s.coverage)),
    minCoverage: scored.length === 0 ? Number.NaN : Math.min(...scored.map((s) => s.coverage)),
    coverageTight: mean(scored.map((s) => s.coverageTight)),
    worstToTruthDeg: toTruth.some(Number.isNaN) ? Number.NaN : worst(toTruth),
    worstToNominalDeg: toNominal.some(Number.isNaN) ? Number.NaN : worst(toNominal),
    msPerStroke: mean(strokes.map((s) => s.ms)),
    targets,
  };
}

/** The angle between two planes given by dip and dip direction (between their poles), degrees. */
function planeAngle(a: { dip: number; dipDirection: number }, b: { dip: number; dipDirection: number }): number {
  const pole = (o: { dip: number; dipDirection: number }) => {
    const dip = (o.dip * Math.PI) / 180;
    const direction = (o.dipDirection * Math.PI) / 180;
    return [Math.sin(dip) * Math.sin(direction), Math.sin(dip) * Math.cos(direction), Math.cos(dip)];
  };
  const pa = pole(a);
  const pb = pole(b);
  const cos = Math.abs(pa[0] * pb[0] + pa[1] * pb[1] + pa[2] * pb[2]);
  return (Math.acos(Math.min(1, cos)) * 180) / Math.PI;
}

function round(x: number, digits: number): number {
  const f = 10 ** digits;
  return Math.round(x * f) / f;
}

function pct(fraction: number): string {
  return (100 * fraction).toFixed(1);
}

function deg(x: number): string {
  return Number.isNaN(x) ? '—' : x.toFixed(2);
}
