/**
 * Feature following on the generated rock at its high detail (rock-slab-hd: 1M triangles, 2048² texture),
 * scored against the generator's own fault trace (core/model/rockSlabTruth.ts): seeded hand-drawn strokes
 * (the quality corpus's hand model) land on the trace, and traces over the rounded edge give the fault plane.
 */
import { beforeAll, describe, expect, it } from 'vitest';
import { corridorHalfWidth } from '../../../src/core/follow/followSettings';
import { followStroke } from '../../../src/core/follow/followStroke';
import { ROCK_FAULT_NORMAL } from '../../../src/core/model/rockSlabTruth';
import { curveOrientation } from '../../../src/core/orientation/curveOrientation';
import { orientationOfNormal, Y_UP_AXES } from '../../../src/core/orientation/planeFit';
import { vectorizeStroke } from '../../../src/core/vectorize/vectorizeStroke';
import {
  type FollowCase,
  followCases,
  ROCK_SLAB_HD,
  scoreCurve,
  type TexturedRock,
  texturedRock,
} from '../../helpers/followCorpus';

let rock: TexturedRock;
let cases: FollowCase[];

beforeAll(async () => {
  rock = await texturedRock('rock-slab-hd', ROCK_SLAB_HD);
  cases = followCases(rock, 6, 0);
}, 120_000);

function follow(c: FollowCase) {
  const context = {
    settings: c.settings,
    appearance: rock.appearance,
    halfWidth: corridorHalfWidth(c.settings, rock.diagonal),
  };
  return followStroke(c.freehand, rock.surface, {}, rock.diagonal, context);
}

describe('Follow on rock-slab-hd', () => {
  it('wobbly strokes along the fault land on the generator’s trace, far nearer than the vectorized hand', () => {
    expect(cases.length).toBe(6);
    for (const c of cases) {
      const { curve, outcome } = follow(c);
      expect(outcome.followed, `${c.id}: ${outcome.reason}`).toBe(true);
      const followed = scoreCurve(curve.curve, c, rock.diagonal);
      const plain = scoreCurve(vectorizeStroke(c.freehand, rock.surface, {}, rock.diagonal).curve, c, rock.diagonal);
      // The targets: mean ≤ 0.1 % of D, max ≤ 0.5 % of D, ≥ 90 % of the stretch covered.
      expect(followed.meanPctD, c.id).toBeLessThan(0.1);
      expect(followed.maxPctD, c.id).toBeLessThan(0.5);
      expect(followed.coverage, c.id).toBeGreaterThanOrEqual(0.9);
      expect(followed.meanPctD, c.id).toBeLessThan(plain.meanPctD / 2);
    }
  });

  it('traces over the rounded edge from the front face onto the top recover the fault plane within 2°', () => {
    const nominal = orientationOfNormal(ROCK_FAULT_NORMAL, Y_UP_AXES);
    const crossing = cases.filter((c) => c.edgeCrossing);
    expect(crossing.length).toBeGreaterThanOrEqual(2);
    for (const c of crossing) {
      const { curve } = follow(c);
      const o = curveOrientation(curve.curve, Y_UP_AXES);
      expect(o.undefinedReason, c.id).toBeUndefined();
      if (o.undefinedReason !== undefined) continue;
      // The fault is slightly wavy (its wobble): compare with the plane of the true stretch, and the nominal one.
      const truth = curveOrientation(c.truth, Y_UP_AXES);
      if (truth.undefinedReason !== undefined) throw new Error(`${c.id}: the true stretch has no plane`);
      expect(Math.abs(o.dip - truth.dip), `${c.id} dip`).toBeLessThan(2);
      expect(Math.abs(o.dipDirection - truth.dipDirection), `${c.id} dip direction`).toBeLessThan(2);
      expect(Math.abs(o.dip - nominal.dip), `${c.id} dip vs nominal`).toBeLessThan(4);
      expect(Math.abs(o.dipDirection - nominal.dipDirection), `${c.id} direction vs nominal`).toBeLessThan(4);
    }
  });
});
