/**
 * Why the 0.5%-of-D max-deviation target (issue 4) cannot be met on the seeded corpus by any curve whose
 * vertices lie on the surface, and that ours comes within the sampling step of what is possible there.
 *
 * On Nefertiti stroke sim-0010 the closest-point projection of the trembling hand makes a sample jump back
 * along the stroke, and the freehand chords around it cross a ridge. A bottleneck path search over the
 * surface (tests/helpers/deviationFloor.ts) finds the least possible "largest distance to the freehand
 * polyline" of any surface path from the stroke's first point to its last. The corpus is the quality test's
 * (tests/helpers/qualityCorpus.ts).
 */

import { Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { loadModelFile } from '../../../src/cli/loadModelFile';
import { evaluateVectorizer } from '../../../src/core/corpus/evaluateVectorizer';
import { BvhSurfaceQuery, surfaceEntriesOf } from '../../../src/scene/surface/BvhSurfaceQuery';
import { deviationFloor } from '../../helpers/deviationFloor';
import { qualityCorpusOf } from '../../helpers/qualityCorpus';
import { requireSharedModel } from '../../helpers/sharedModels';

const FILE = 'nefertiti-lowres/nefertiti-lowres.obj';
const STROKE = 'sim-0010';
/** Sampling step and reach of the search, fractions of D. */
const STEP = 0.0002;
const REACH = 0.0065;

describe('the max-deviation floor of the quality corpus', () => {
  it(`no surface path between the ends of Nefertiti ${STROKE} stays within 0.5% of D of its freehand polyline`, async (ctx) => {
    const { model, diagonal: D } = await loadModelFile(requireSharedModel(ctx, FILE));
    const surface = BvhSurfaceQuery.fromModel(model);
    const corpus = qualityCorpusOf({ name: FILE, surface, bounds: model.bounds, diagonal: D, triangleCount: 0 });
    const stroke = corpus.find((s) => s.id === STROKE);
    expect(stroke?.closed).toBe(false);
    const polyline = stroke!.freehand.points;
    const n = polyline.length / 3;

    const floor = deviationFloor({
      triangles: modelTriangles(model),
      polyline,
      closed: false,
      from: [polyline[0], polyline[1], polyline[2]],
      to: [polyline[n * 3 - 3], polyline[n * 3 - 2], polyline[n * 3 - 1]],
      step: STEP * D,
      reach: REACH * D,
    });
    expect(floor).not.toBeNull();
    const pct = (x: number) => (x / D) * 100;
    // Every continuous surface path between the ends passes farther than 0.5% of D from the polyline…
    expect(pct(floor!.lowerBound)).toBeGreaterThan(0.5);
    // …and our curve is within the sampling step of the best sampled path.
    const ours = evaluateVectorizer([stroke!], surface, D).perStroke[0].deviation.curveToFreehand.maxPctD;
    expect(ours).toBeLessThanOrEqual(pct(floor!.sampledFloor) + STEP * 100);
    expect(ours).toBeGreaterThanOrEqual(pct(floor!.lowerBound));
    if (process.env.D2V_PRINT_QUALITY)
      console.log(JSON.stringify({ samples: floor!.samples, floorPctD: pct(floor!.sampledFloor), ours }));
  }, 600_000);
});

/** Every triangle of the model in model space, 9 numbers each. */
function modelTriangles(model: Parameters<typeof surfaceEntriesOf>[0]): Float64Array {
  const out: number[] = [];
  const v = new Vector3();
  for (const entry of surfaceEntriesOf(model)) {
    const position = entry.geometry.getAttribute('position');
    const index = entry.geometry.getIndex();
    const count = index ? index.count : position.count;
    for (let i = 0; i < count; i++) {
      v.fromBufferAttribute(position, index ? index.getX(i) : i).applyMatrix4(entry.matrix);
      out.push(v.x, v.y, v.z);
    }
  }
  return new Float64Array(out);
}
