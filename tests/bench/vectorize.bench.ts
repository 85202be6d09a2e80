/**
 * The vectorizer in Node on the generated rock of about 1M triangles (the speed target), with
 * surface projection: ms per typical 300-point stroke, per 10,000-point stroke (a slow closed outline),
 * and ms per 1,000 points over a seeded corpus of simulated hand-drawn strokes. Then the quality
 * trade-off: data-size reduction against deviation over the tolerance setting, on the corpus (a quality
 * sweep, not a timing; its table goes to the log and the entry's meta).
 */
import { BufferAttribute, BufferGeometry, Matrix4 } from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { generateCorpus, type SimulatedStroke } from '../../src/core/corpus';
import { evaluateVectorizer } from '../../src/core/corpus/evaluateVectorizer';
import { boundsDiagonal, inspectTriangleMesh } from '../../src/core/model/inspectMesh';
import { DEFAULT_SETTINGS } from '../../src/core/vectorize/options';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { type BenchEntry, type BenchOptions, collectGarbage, median, once } from './bench';
import { rockFixture } from './fixtures';

const CORPUS_SEED = 4_004;
const TOLERANCES = [0.002, 0.0028, 0.004, 0.005, 0.006, 0.008, 0.01];

export function entries(options: BenchOptions): BenchEntry[] {
  // Timings on the 2-core VM vary by ±30% with other load: enough passes for a steady median.
  const passes = options.quick ? 2 : 9;
  const rock = rockFixture(1_000_000, options.log);
  const setup = once(async () => {
    const mesh = await rock.mesh();
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(mesh.positions, 3));
    geometry.setIndex(new BufferAttribute(mesh.index, 1));
    const t0 = performance.now();
    geometry.boundsTree = new MeshBVH(geometry);
    options.log(`BVH built in ${Math.round(performance.now() - t0)} ms`);
    const surface = new BvhSurfaceQuery([{ geometry, matrix: new Matrix4() }]);
    const t1 = performance.now();
    surface.prepareSectionWalk(); // once per model, as the BVH (else on the first section)
    options.log(`section adjacency built in ${Math.round(performance.now() - t1)} ms`);
    const bounds = inspectTriangleMesh(mesh.positions, mesh.index).bounds;
    if (!bounds) throw new Error('vectorize bench: the rock has no bounds');
    const diagonal = boundsDiagonal(bounds);
    const base = { seed: CORPUS_SEED, surface, bounds, modelDiagonal: diagonal };
    const corpus = generateCorpus({ ...base, count: options.quick ? 20 : 60 });
    // Slow outlines: ~10,000 samples at 60 Hz.
    const long = generateCorpus({ ...base, count: 12, closedFraction: 1, speedScale: 0.022, idPrefix: 'long-' });
    const tenK = long.reduce((best, s) => (Math.abs(points(s) - 10_000) < Math.abs(points(best) - 10_000) ? s : best));
    const typical = corpus.filter((s) => points(s) >= 250 && points(s) <= 350);
    options.log(
      `corpus: ${corpus.length} strokes, ${corpus.reduce((n, s) => n + points(s), 0)} points; ${typical.length} of 250–350 points; long stroke ${points(tenK)} points`,
    );
    return { surface, diagonal, corpus, typical, tenK };
  });

  const timePerStroke = (strokes: readonly SimulatedStroke[], surface: BvhSurfaceQuery, diagonal: number): number[] =>
    strokes.map((s) => {
      const t0 = performance.now();
      vectorizeStroke(s.freehand, surface, {}, diagonal);
      return performance.now() - t0;
    });

  return [
    {
      name: 'node: vectorize a typical stroke (250–350 points), rock 1M',
      unit: 'ms/stroke',
      meta: {},
      async run() {
        const { surface, diagonal, typical, corpus } = await setup();
        this.meta.strokes = typical.length;
        // Warm-up over the whole corpus, not just these 4 strokes: the timed passes then run optimized code,
        // as a worker does once it has vectorized a few strokes.
        timePerStroke(corpus, surface, diagonal);
        const samples: number[] = [];
        for (let p = 0; p < passes; p++) {
          collectGarbage();
          samples.push(median(timePerStroke(typical, surface, diagonal)));
        }
        return samples;
      },
    },
    {
      name: 'node: vectorize a 10,000-point stroke, rock 1M',
      unit: 'ms/stroke',
      meta: {},
      async run() {
        const { surface, diagonal, tenK } = await setup();
        this.meta.points = points(tenK);
        const curve = vectorizeStroke(tenK.freehand, surface, {}, diagonal);
        this.meta.keys = curve.keys.length / 8;
        const samples: number[] = [];
        for (let p = 0; p < passes; p++) {
          collectGarbage();
          samples.push(timePerStroke([tenK], surface, diagonal)[0]);
        }
        return samples;
      },
    },
    {
      name: 'node: vectorize corpus, rock 1M',
      unit: 'ms/1k points',
      meta: {},
      async run() {
        const { surface, diagonal, corpus } = await setup();
        const total = corpus.reduce((n, s) => n + points(s), 0);
        this.meta.strokes = corpus.length;
        this.meta.points = total;
        const before = { ...surface.sectionCounts };
        timePerStroke(corpus, surface, diagonal);
        // Sections decided by walking triangle edges vs by cutting the neighbourhood (see BvhSurfaceQuery).
        this.meta.sectionsWalked = surface.sectionCounts.walked - before.walked;
        this.meta.sectionsCut = surface.sectionCounts.cut - before.cut;
        const samples: number[] = [];
        for (let p = 0; p < passes; p++) {
          collectGarbage();
          const ms = timePerStroke(corpus, surface, diagonal).reduce((a, b) => a + b, 0);
          samples.push((ms / total) * 1000);
        }
        return samples;
      },
    },
    {
      name: 'node: vectorize quality trade-off over tolerance, rock 1M corpus',
      unit: '% reduction at default tolerance',
      meta: {},
      async run() {
        const { surface, diagonal, corpus } = await setup();
        const rows: Record<string, number>[] = [];
        options.log(
          'tolerance %D · reduction % · mean dev %D · max dev %D · mean per-stroke max %D · curve→intended / freehand→intended %D',
        );
        for (const tolerance of TOLERANCES) {
          const score = evaluateVectorizer(corpus, surface, diagonal, { tolerance });
          const dev = score.summary.deviation.curveToFreehand;
          const meanMax =
            score.perStroke.reduce((a, m) => a + m.deviation.curveToFreehand.maxPctD, 0) / score.strokeCount;
          const row = {
            tolerancePctD: tolerance * 100,
            reductionPct: score.summary.dataSize.reductionPct,
            meanPctD: dev.meanOfMeansPctD,
            maxPctD: dev.maxOfMaxPctD,
            meanMaxPctD: meanMax,
            curveToIntendedPctD: score.curveToIntendedPctD,
            freehandToIntendedPctD: score.freehandToIntendedPctD,
          };
          rows.push(row);
          options.log(
            Object.values(row)
              .map((v) => v.toFixed(3))
              .join(' · '),
          );
        }
        this.meta.tradeOff = rows;
        const atDefault = rows.find((r) => Math.abs(r.tolerancePctD - DEFAULT_SETTINGS.tolerance * 100) < 1e-9);
        return [atDefault?.reductionPct ?? Number.NaN];
      },
    },
  ];
}

function points(s: SimulatedStroke): number {
  return s.freehand.points.length / 3;
}
