import { describe, expect, it } from 'vitest';
import { type ModelFrame, plainFrame } from '../../../src/core/georef/modelFrame';
import {
  type CurveOrientation,
  curveOrientation,
  formatOrientation,
  meanKeyNormal,
  orientationAxesOf,
  orientationFields,
  orientationJson,
  orientationLabel,
} from '../../../src/core/orientation/curveOrientation';
import { Y_UP_AXES, Z_UP_AXES } from '../../../src/core/orientation/planeFit';
import { K, KEY_STRIDE } from '../../../src/core/vectorize/types';

type Xyz = [number, number, number];
const rad = (deg: number) => (deg * Math.PI) / 180;
/** |a − b| on the circle, degrees. */
const azimuthDifference = (a: number, b: number) => Math.abs(((a - b + 540) % 360) - 180);

/** Upward unit normal of a plane dipping `dip` towards `dipDirection`, east-north-up. */
function enuNormal(dip: number, dipDirection: number): Xyz {
  return [
    Math.sin(rad(dip)) * Math.sin(rad(dipDirection)),
    Math.sin(rad(dip)) * Math.cos(rad(dipDirection)),
    Math.cos(rad(dip)),
  ];
}

/** East-north-up → glTF model axes (east +X, up +Y, north −Z). */
const enuToYUp = ([e, n, u]: Xyz): Xyz => [e, u, -n];

/**
 * The trace of the plane through `centre` with normal `n` on the vertical cylinder of radius `r` about `centre`
 * (east-north-up), from azimuth `from` to `to` (degrees, counter-clockwise from east), with the cylinder's
 * outward normals: what a dipping bed leaves on a round pillar.
 */
function cylinderSection(centre: Xyz, r: number, n: Xyz, from: number, to: number, count: number) {
  const points: Xyz[] = [];
  const normals: Xyz[] = [];
  for (let i = 0; i < count; i++) {
    const a = rad(from + ((to - from) * i) / (count - 1));
    const x = r * Math.cos(a);
    const y = r * Math.sin(a);
    points.push([centre[0] + x, centre[1] + y, centre[2] - (n[0] * x + n[1] * y) / n[2]]);
    normals.push([Math.cos(a), Math.sin(a), 0]);
  }
  return { points, normals };
}

/** A circle arc of radius `r` in the plane through `centre` with normal `n`, from angle 0 to `sweep` degrees. */
function arcInPlane(centre: Xyz, n: Xyz, r: number, sweep: number, count: number): Xyz[] {
  const u = normalize(cross(n, Math.abs(n[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0]));
  const v = cross(n, u);
  return Array.from({ length: count }, (_, i) => {
    const a = rad((sweep * i) / (count - 1));
    return [0, 1, 2].map((k) => centre[k] + r * (Math.cos(a) * u[k] + Math.sin(a) * v[k])) as Xyz;
  });
}

const flat = (points: Xyz[]) => Float64Array.from(points.flat());

/** Key records with these positions and normals (mesh 0, face = index). */
function keyRecords(points: Xyz[], normals: Xyz[]): Float64Array {
  const keys = new Float64Array(points.length * KEY_STRIDE);
  points.forEach((p, i) => {
    keys.set(p, i * KEY_STRIDE + K.x);
    keys.set(normals[i], i * KEY_STRIDE + K.nx);
    keys[i * KEY_STRIDE + K.face] = i;
  });
  return keys;
}

function expectOrientation(o: CurveOrientation, dip: number, dipDirection: number, digits = 9) {
  expect(o.undefinedReason).toBeUndefined();
  if (o.undefinedReason !== undefined) return;
  expect(o.dip).toBeCloseTo(dip, digits);
  expect(azimuthDifference(o.dipDirection, dipDirection)).toBeLessThan(10 ** -digits);
}

describe('curveOrientation', () => {
  for (const [dip, dipDirection] of [
    [60, 98],
    [25, 330],
    [80, 180],
  ] as const) {
    it(`finds dip ${dip}° → ${dipDirection}° from a bed's trace on a round pillar (glTF and Z-up axes)`, () => {
      const n = enuNormal(dip, dipDirection);
      const { points, normals } = cylinderSection([3, -2, 10], 1.5, n, 10, 130, 80);
      const keys = keyRecords(points.map(enuToYUp), normals.map(enuToYUp));
      const yUp = curveOrientation(flat(points.map(enuToYUp)), Y_UP_AXES, meanKeyNormal(keys));
      expectOrientation(yUp, dip, dipDirection);
      expect(yUp.pointCount).toBe(80);
      // An exact plane: λ3 is rounding, however flat the arc (planarity says how much it bends).
      expect(yUp.strength).toBeGreaterThan(10);
      expect(yUp.planarity).toBeGreaterThan(0);
      expectOrientation(curveOrientation(flat(points), Z_UP_AXES), dip, dipDirection);
    });
  }

  it('finds the plane of a circle arc on an inclined face, drawn on a curved surface', () => {
    const n = enuNormal(35, 225);
    const arc = arcInPlane([0.2, 0.4, 1], n, 0.8, 150, 60);
    expectOrientation(curveOrientation(flat(arc), Z_UP_AXES), 35, 225);
  });

  it("counts a closed curve's repeated end point once", () => {
    const n = enuNormal(60, 98);
    const { points } = cylinderSection([0, 0, 0], 1, n, 0, 360 - 360 / 40, 40);
    const open = curveOrientation(flat(points), Z_UP_AXES);
    const closed = curveOrientation(flat([...points, points[0]]), Z_UP_AXES);
    expect(closed.pointCount).toBe(40);
    expect(closed).toEqual(open);
    expectOrientation(closed, 60, 98);
    // A loop around the whole pillar: its normals cancel, so nothing calls it the surface's own plane.
    const keys = keyRecords(
      points,
      points.map(([x, y]) => normalize([x, y, 0])),
    );
    expect(meanKeyNormal(keys)).toBeNull();
  });

  it('flags a straight curve, and one of fewer than three points', () => {
    const line = Array.from({ length: 50 }, (_, i): Xyz => [0.02 * i, 1 + 0.01 * i, -0.005 * i]);
    const straight = curveOrientation(flat(line), Y_UP_AXES);
    expect(straight.undefinedReason).toMatch(/nearly straight/);
    expect(straight.linearity).toBeGreaterThan(0.99);
    expect(formatOrientation(straight)).toBe(straight.undefinedReason);
    expect(orientationLabel(straight)).toBeNull();
    const two = curveOrientation(flat(line.slice(0, 2)), Y_UP_AXES);
    expect(two).toEqual({
      undefinedReason: 'the trace has 2 points: a plane needs at least 3',
      planarity: 0,
      linearity: 1,
      strength: 0,
      pointCount: 2,
    });
    expect(curveOrientation(new Float64Array(0), Y_UP_AXES).pointCount).toBe(0);
    // A closed curve of two distinct points is two points.
    expect(curveOrientation(flat([line[0], line[1], line[0]]), Y_UP_AXES).pointCount).toBe(2);
  });

  it("flags a trace in the flat face it was drawn on, with the face's mean key normal", () => {
    const face = enuNormal(50, 140);
    const n = face;
    const helper = normalize(cross(n, [0, 0, 1]));
    const other = cross(n, helper);
    const wavy = Array.from({ length: 60 }, (_, i): Xyz => {
      const a = -1 + (2 * i) / 59;
      const b = 0.3 * Math.sin(3 * a);
      return [0, 1, 2].map((k) => a * helper[k] + b * other[k]) as Xyz;
    });
    // Scan normals are a little noisy; they still agree on one face.
    const noisy = wavy.map(
      (_, i): Xyz => normalize([face[0] + 0.03 * Math.sin(i), face[1], face[2] + 0.03 * Math.cos(i)]),
    );
    const keys = keyRecords(wavy, noisy);
    const onFace = curveOrientation(flat(wavy), Z_UP_AXES, meanKeyNormal(keys));
    expect(onFace.undefinedReason).toMatch(/surface's own plane/);
    expect(orientationFields(onFace).orientation_note).toBe(onFace.undefinedReason);
    // Without the surface it would give the face's dip.
    expectOrientation(curveOrientation(flat(wavy), Z_UP_AXES), 50, 140);
  });
});

describe('meanKeyNormal', () => {
  it('averages unit normals, skips keys without one, and refuses normals that are not one face', () => {
    const at: Xyz[] = [
      [0, 0, 0],
      [1, 0, 0],
      [2, 0, 0],
    ];
    const mean = meanKeyNormal(
      keyRecords(at, [
        [0, 0, 2],
        [0, 0, 0],
        [0.1, 0, 1],
      ]),
    )!;
    expect(Math.hypot(...mean)).toBeCloseTo(1, 12);
    expect(mean[0]).toBeGreaterThan(0);
    expect(mean[2]).toBeGreaterThan(0.99);
    // CSV keys without nx, ny, nz: (0, 0, 0).
    expect(
      meanKeyNormal(
        keyRecords(at, [
          [0, 0, 0],
          [0, 0, 0],
          [0, 0, 0],
        ]),
      ),
    ).toBeNull();
    // 0° and 60° apart: a bend, not a face.
    expect(
      meanKeyNormal(
        keyRecords(at.slice(0, 2), [
          [0, 0, 1],
          [Math.sin(rad(60)), 0, Math.cos(rad(60))],
        ]),
      ),
    ).toBeNull();
    expect(meanKeyNormal(new Float64Array(0))).toBeNull();
  });
});

describe('orientationAxesOf', () => {
  const plain = (up: 'y' | 'z'): ModelFrame => ({ offset: [0, 0, 0], up, georeference: null });

  it('is Y-up/north −Z for glTF, Z-up/north +Y for Z-up files; the offset turns nothing; the user wins', () => {
    expect(orientationAxesOf(plain('y'))).toEqual(Y_UP_AXES);
    expect(orientationAxesOf(plain('z'))).toEqual(Z_UP_AXES);
    expect(orientationAxesOf({ offset: [512_000, 5_401_000, 250], up: 'z', georeference: null })).toEqual(Z_UP_AXES);
    const user = { up: [0, 0, 1] as const, north: [1, 0, 0] as const };
    expect(orientationAxesOf(plain('y'), user)).toBe(user);
  });

  it('gives a georeferenced Z-up scan the same dip and dip direction as the same rock in glTF axes', () => {
    const n = enuNormal(60, 98);
    const { points } = cylinderSection([0, 0, 0], 2, n, -30, 100, 50);
    // UTM 33N, re-centred by the loader: model = file − offset, file = world − origin; axes are east-north-up.
    const utm: ModelFrame = {
      offset: [500_000, 5_000_000, 0],
      up: 'z',
      georeference: { origin: [0, 0, 300], epsg: 32633, source: 'user' },
    };
    const zUp = curveOrientation(flat(points), orientationAxesOf(utm));
    const gltf = curveOrientation(flat(points.map(enuToYUp)), orientationAxesOf(plain('y')));
    expectOrientation(zUp, 60, 98);
    if (zUp.undefinedReason !== undefined || gltf.undefinedReason !== undefined) throw new Error('no plane');
    expect(gltf.dip).toBeCloseTo(zUp.dip, 9);
    expect(azimuthDifference(gltf.dipDirection, zUp.dipDirection)).toBeLessThan(1e-9);
  });

  it('uses the local up and north of an Earth-centred (EPSG:4978) georeference', () => {
    // A CESIUM_RTC glTF near Zürich: world = (x, −z, y) + origin, in Earth-centred axes.
    const lat = rad(47.37);
    const lon = rad(8.54);
    const a = 6378137;
    const e2 = (1 / 298.257223563) * (2 - 1 / 298.257223563);
    const N = a / Math.sqrt(1 - e2 * Math.sin(lat) ** 2);
    const h = 420;
    const origin: Xyz = [
      (N + h) * Math.cos(lat) * Math.cos(lon),
      (N + h) * Math.cos(lat) * Math.sin(lon),
      (N * (1 - e2) + h) * Math.sin(lat),
    ];
    const east: Xyz = [-Math.sin(lon), Math.cos(lon), 0];
    const north: Xyz = [-Math.sin(lat) * Math.cos(lon), -Math.sin(lat) * Math.sin(lon), Math.cos(lat)];
    const up: Xyz = [Math.cos(lat) * Math.cos(lon), Math.cos(lat) * Math.sin(lon), Math.sin(lat)];
    const frame: ModelFrame = {
      offset: [0, 0, 0],
      up: 'y',
      georeference: { origin, epsg: 4978, source: 'cesium-rtc' },
    };
    const { points } = cylinderSection([0, 0, 0], 5, enuNormal(42, 305), 0, 140, 40);
    const model = points.map(([e, n, u]): Xyz => {
      const w = [0, 1, 2].map((k) => e * east[k] + n * north[k] + u * up[k]);
      return [w[0], w[2], -w[1]]; // Z-up world → Y-up file
    });
    expectOrientation(curveOrientation(flat(model), orientationAxesOf(frame)), 42, 305);
    // Read as if it were east-north-up, the same trace would be off by tens of degrees.
    const naive = curveOrientation(flat(model), orientationAxesOf(plain('y')));
    expect(naive.undefinedReason === undefined && Math.abs(naive.dip - 42) > 5).toBe(true);
  });
});

describe('formatOrientation, orientationLabel, orientationFields, orientationJson', () => {
  const quality = { planarity: 0.41234567, linearity: 0.5, strength: 3.25, pointCount: 9 };

  it('rounds to whole degrees with a three-digit dip direction, north as 000', () => {
    expect(formatOrientation({ dip: 60.2, dipDirection: 98.4, ...quality })).toBe('dip 60° → 098°');
    expect(orientationLabel({ dip: 60.2, dipDirection: 98.4, ...quality })).toBe('60/098');
    expect(formatOrientation({ dip: 59.6, dipDirection: 359.7, ...quality })).toBe('dip 60° → 000°');
    expect(orientationLabel({ dip: 5, dipDirection: 270, ...quality })).toBe('05/270');
    expect(formatOrientation({ dip: 0.3, dipDirection: 123, ...quality })).toBe('dip 0° (horizontal)');
    expect(orientationLabel({ dip: 0.3, dipDirection: 123, ...quality })).toBe('00/000');
  });

  it('writes the CSV/XDATA fields and the JSON extras', () => {
    expect(orientationFields({ dip: 60.123456, dipDirection: 359.999, ...quality })).toEqual({
      dip_deg: '60.12',
      dip_direction_deg: '0',
      planarity: '0.4123',
      linearity: '0.5',
      plane_strength: '3.25',
      orientation_note: '',
    });
    const reason = { undefinedReason: 'the trace is nearly straight', ...quality };
    expect(orientationFields(reason)).toMatchObject({ dip_deg: '', dip_direction_deg: '', linearity: '0.5' });
    expect(orientationJson({ dip: 60, dipDirection: 98, ...quality })).toEqual({
      dipDeg: 60,
      dipDirectionDeg: 98,
      planarity: 0.41234567,
      linearity: 0.5,
      strength: 3.25,
    });
    expect(orientationJson(reason)).toEqual({
      undefinedReason: 'the trace is nearly straight',
      planarity: 0.41234567,
      linearity: 0.5,
      strength: 3.25,
    });
  });
});

function cross(a: readonly number[], b: readonly number[]): Xyz {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}
function normalize(v: readonly number[]): Xyz {
  const l = Math.hypot(v[0], v[1], v[2]);
  return [v[0] / l, v[1] / l, v[2] / l];
}

describe('a north axis the user chose', () => {
  it('turns the dip direction: north +X instead of +Y on a Z-up scan moves it by 90°', () => {
    // A plane dipping 45° towards +X (east by the Z-up convention): z = −x, traced as an ellipse-like loop.
    const points: number[] = [];
    for (let i = 0; i < 40; i++) {
      const a = (i / 40) * 2 * Math.PI;
      const x = Math.cos(a);
      const y = 0.6 * Math.sin(a);
      points.push(x, y, -x);
    }
    const p = Float64Array.from(points);
    const conventional = curveOrientation(p, orientationAxesOf(plainFrame('z')));
    const turned = curveOrientation(p, orientationAxesOf({ ...plainFrame('z'), north: '+x' }));
    if (conventional.undefinedReason !== undefined || turned.undefinedReason !== undefined) throw new Error('no plane');
    expect(conventional.dip).toBeCloseTo(45, 6);
    expect(conventional.dipDirection).toBeCloseTo(90, 6);
    expect(turned.dip).toBeCloseTo(45, 6);
    expect(turned.dipDirection).toBeCloseTo(0, 6);
  });
});
