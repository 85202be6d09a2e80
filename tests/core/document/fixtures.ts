import { DrawingDocument, type NewCurve, type NewStroke } from '../../../src/core/document/DrawingDocument';
import { createIdFactory, type LayerId } from '../../../src/core/document/ids';
import { S, SampleBuffer } from '../../../src/core/document/samples';
import { createRandom, type Random } from '../../../src/core/math/random';

/** ms epoch of the test clock's first tick. */
export const T0 = 1_765_000_000_000;

/** A document with ids `layer:t00000001`, … and a clock that ticks 1 ms per stroke (T0 + 1, T0 + 2, …). */
export function testDocument(): DrawingDocument {
  let now = T0;
  return new DrawingDocument({ ids: createIdFactory('t'), now: () => ++now });
}

/**
 * Compact samples of a short random path near (1, 2, 3) model units, through a SampleBuffer as the tool makes
 * them. `noUv` writes NaN texture coordinates (a mesh without UVs).
 */
export function makeSamples(count: number, random: Random = createRandom(1), noUv = false): Float64Array {
  const buffer = new SampleBuffer(4);
  for (let i = 0; i < count; i++) {
    const b = buffer.appendSlot();
    const d = buffer.raw;
    d[b + S.px] = 1 + i * 0.01 + random() * 1e-3;
    d[b + S.py] = 2 + random() * 1e-3;
    d[b + S.pz] = 3;
    d[b + S.nx] = 0;
    d[b + S.ny] = 0;
    d[b + S.nz] = 1;
    d[b + S.u] = noUv ? Number.NaN : random();
    d[b + S.v] = noUv ? Number.NaN : random();
    d[b + S.ox] = d[b + S.px];
    d[b + S.oy] = d[b + S.py];
    d[b + S.oz] = 10;
    d[b + S.dx] = 0;
    d[b + S.dy] = 0;
    d[b + S.dz] = -1;
    d[b + S.t] = i * 16;
    d[b + S.pressure] = 0.5;
    d[b + S.mesh] = 0;
    d[b + S.face] = Math.floor(random() * 1000);
    d[b + S.filled] = 0;
  }
  return buffer.toArray();
}

/** A valid new stroke on `layerId` (red, 1 cm, spraycan, mouse, 3 samples) with overrides. */
export function strokeInput(layerId: LayerId, overrides: Partial<NewStroke> = {}): NewStroke {
  return {
    layerId,
    color: [1, 0, 0],
    radius: 0.01,
    projection: 'spraycan',
    device: 'mouse',
    samples: makeSamples(3),
    ...overrides,
  };
}

/** Keys (stride 8) and a matching polyline of a straight curve on the plane z = 3, `keyCount` keys 1 cm apart. */
export function makeCurveGeometry(
  keyCount: number,
  random: Random = createRandom(1),
): { keys: Float64Array; points: Float64Array; keyIndex: Int32Array } {
  const keys = new Float64Array(keyCount * 8);
  const points = new Float64Array(Math.max(1, 2 * keyCount - 1) * 3);
  const keyIndex = new Int32Array(keyCount);
  for (let k = 0; k < keyCount; k++) {
    const x = 1 + k * 0.01;
    const y = 2 + random() * 1e-3;
    keys.set([x, y, 3, 0, 0, 1, 0, Math.floor(random() * 1000)], k * 8);
    points.set([x, y, 3], 2 * k * 3);
    if (k > 0) points.set([x - 0.005, y, 3], (2 * k - 1) * 3);
    keyIndex[k] = 2 * k;
  }
  return { keys, points, keyIndex };
}

/** A valid new open curve on `layerId` (green, 3 px, Catmull-Rom, 4 keys) with overrides. */
export function curveInput(
  layerId: LayerId,
  overrides: Partial<NewCurve> = {},
  random: Random = createRandom(1),
): NewCurve {
  return {
    layerId,
    color: [0, 0.8, 0.2],
    width: 3,
    closed: false,
    smoothing: 'catmull-rom',
    ...makeCurveGeometry(4, random),
    ...overrides,
  };
}
