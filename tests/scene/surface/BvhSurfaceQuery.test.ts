import {
  BufferAttribute,
  BufferGeometry,
  Group,
  InterleavedBuffer,
  InterleavedBufferAttribute,
  Matrix4,
  Mesh,
  Quaternion,
  Ray,
  Triangle,
  Vector3,
} from 'three';
import { MeshBVH } from 'three-mesh-bvh';
import { describe, expect, it } from 'vitest';
import { createRandom, type Random } from '../../../src/core/math/random';
import { generateRockSlab } from '../../../src/core/model/rockSlab';
import { createSurfacePoint, type SurfacePoint } from '../../../src/core/surface/SurfaceQuery';
import { loadModel } from '../../../src/scene/loading/loadModel';
import {
  BvhSurfaceQuery,
  type SurfaceMeshEntry,
  serializeSurfaces,
  surfaceEntriesOf,
} from '../../../src/scene/surface/BvhSurfaceQuery';
import { buildGlb } from '../../helpers/glb';
import { type IndexedMesh, icosphere } from '../../helpers/meshes';
import { nodeServices } from '../../helpers/nodeServices';

// ── Fixtures ────────────────────────────────────────────────────────────────────────────────────────

/** A geometry with a BVH built the way the surface worker builds it (default options, index reordered). */
function bvhGeometry(mesh: IndexedMesh): BufferGeometry {
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new BufferAttribute(mesh.positions, 3));
  geometry.setIndex(new BufferAttribute(mesh.index, 1));
  geometry.boundsTree = new MeshBVH(geometry);
  return geometry;
}

function entry(mesh: IndexedMesh, matrix = new Matrix4()): SurfaceMeshEntry {
  return { geometry: bvhGeometry(mesh), matrix };
}

/** An icosphere whose vertices are pushed radially by seeded noise (a lumpy, irregular closed mesh). */
function noisySphere(seed: number, level = 3, amplitude = 0.08): IndexedMesh {
  const mesh = icosphere(level, 1, 0);
  const random = createRandom(seed);
  for (let i = 0; i < mesh.positions.length; i += 3) {
    const r = 1 + amplitude * (random() - 0.5);
    for (let k = 0; k < 3; k++) mesh.positions[i + k] *= r;
  }
  return mesh;
}

/**
 * A flat n × n grid on z = `z` over [x0, x0 + size]², two triangles per cell; `jitter` moves interior
 * vertices in the plane (fraction of a cell); `hole` drops the triangles of cells whose centre is in it.
 */
function grid(
  n: number,
  options: {
    z?: number;
    x0?: number;
    size?: number;
    jitter?: number;
    seed?: number;
    hole?: (x: number, y: number) => boolean;
  } = {},
): IndexedMesh {
  const { z = 0, x0 = 0, size = 1, jitter = 0, seed = 1, hole } = options;
  const random = createRandom(seed);
  const cell = size / n;
  const positions: number[] = [];
  for (let j = 0; j <= n; j++) {
    for (let i = 0; i <= n; i++) {
      const interior = i > 0 && j > 0 && i < n && j < n;
      const jx = interior ? (random() - 0.5) * jitter * cell : 0;
      const jy = interior ? (random() - 0.5) * jitter * cell : 0;
      positions.push(x0 + i * cell + jx, x0 + j * cell + jy, z);
    }
  }
  const index: number[] = [];
  for (let j = 0; j < n; j++) {
    for (let i = 0; i < n; i++) {
      if (hole?.(x0 + (i + 0.5) * cell, x0 + (j + 0.5) * cell)) continue;
      const a = j * (n + 1) + i;
      const b = a + 1;
      const c = a + n + 1;
      const d = c + 1;
      index.push(a, b, d, a, d, c);
    }
  }
  return { positions: new Float32Array(positions), index: Uint32Array.from(index) };
}

/** Every triangle of the entries in model space, for the brute-force oracles. */
function modelTriangles(entries: SurfaceMeshEntry[]): { mesh: number; face: number; triangle: Triangle }[] {
  const out: { mesh: number; face: number; triangle: Triangle }[] = [];
  entries.forEach((e, mesh) => {
    const position = e.geometry.getAttribute('position');
    const index = e.geometry.index!;
    for (let face = 0; face < index.count / 3; face++) {
      const corner = (k: number) =>
        new Vector3().fromBufferAttribute(position, index.getX(3 * face + k)).applyMatrix4(e.matrix);
      out.push({ mesh, face, triangle: new Triangle(corner(0), corner(1), corner(2)) });
    }
  });
  return out;
}

function bruteClosest(triangles: ReturnType<typeof modelTriangles>, p: Vector3) {
  let best = { distance: Infinity, point: new Vector3(), mesh: -1, face: -1 };
  const q = new Vector3();
  for (const t of triangles) {
    t.triangle.closestPointToPoint(p, q);
    const d = q.distanceTo(p);
    if (d < best.distance) best = { distance: d, point: q.clone(), mesh: t.mesh, face: t.face };
  }
  return best;
}

function bruteRay(triangles: ReturnType<typeof modelTriangles>, ray: Ray) {
  let best = { distance: Infinity, point: new Vector3(), mesh: -1, face: -1, normal: new Vector3() };
  const q = new Vector3();
  for (const t of triangles) {
    const { a, b, c } = t.triangle;
    if (!ray.intersectTriangle(a, b, c, false, q)) continue;
    const d = q.distanceTo(ray.origin);
    if (d < best.distance)
      best = { distance: d, point: q.clone(), mesh: t.mesh, face: t.face, normal: t.triangle.getNormal(new Vector3()) };
  }
  return best;
}

function randomUnit(random: Random): Vector3 {
  for (;;) {
    const v = new Vector3(2 * random() - 1, 2 * random() - 1, 2 * random() - 1);
    const l = v.length();
    if (l > 0.1 && l <= 1) return v.divideScalar(l);
  }
}

const pointOf = (p: SurfacePoint) => new Vector3(p.x, p.y, p.z);
const normalOf = (p: SurfacePoint) => new Vector3(p.nx, p.ny, p.nz);

function pointsOf(flat: number[]): Vector3[] {
  const out: Vector3[] = [];
  for (let i = 0; i < flat.length; i += 3) out.push(new Vector3(flat[i], flat[i + 1], flat[i + 2]));
  return out;
}

/** Closest surface point of `p`, failing the test when there is none. */
function surfacePoint(query: BvhSurfaceQuery, p: Vector3): SurfacePoint {
  const out = createSurfacePoint();
  expect(query.closestPoint(p.x, p.y, p.z, Infinity, out)).toBe(true);
  return out;
}

/** Unit normal of the plane through a and b that contains `inPlane` (and so b − a). */
function planeNormal(a: SurfacePoint, b: SurfacePoint, inPlane: Vector3): Vector3 {
  return pointOf(b).sub(pointOf(a)).cross(inPlane).normalize();
}

/**
 * The checks every section must pass: points in the plane (within `planeTol`: a vertex within the
 * positions' float32 rounding of the plane counts as on it) and on the surface, consecutive points no
 * farther apart than `maxStep`, and strictly advancing from a to b along b − a (`monotonic`).
 */
function expectValidSection(
  query: BvhSurfaceQuery,
  a: SurfacePoint,
  b: SurfacePoint,
  n: Vector3,
  points: Vector3[],
  maxStep: number,
  monotonic = true,
  planeTol = 1e-9,
): void {
  const pa = pointOf(a);
  const pb = pointOf(b);
  const u = pb.clone().sub(pa);
  const probe = createSurfacePoint();
  const chain = [pa, ...points, pb];
  for (const p of points) {
    expect(Math.abs(n.dot(p) - n.dot(pa))).toBeLessThan(planeTol);
    expect(query.closestPoint(p.x, p.y, p.z, Infinity, probe)).toBe(true);
    expect(pointOf(probe).distanceTo(p)).toBeLessThan(1e-6);
  }
  for (let i = 1; i < chain.length; i++) {
    expect(chain[i].distanceTo(chain[i - 1])).toBeLessThan(maxStep);
    expect(chain[i].distanceTo(chain[i - 1])).toBeGreaterThan(0);
    if (monotonic)
      expect(
        chain[i]
          .clone()
          .sub(chain[i - 1])
          .dot(u),
      ).toBeGreaterThan(0);
  }
}

function polylineLength(points: Vector3[]): number {
  let length = 0;
  for (let i = 1; i < points.length; i++) length += points[i].distanceTo(points[i - 1]);
  return length;
}

// ── closestPoint and raycast ────────────────────────────────────────────────────────────────────────

describe('BvhSurfaceQuery.closestPoint and raycast', () => {
  it.each([3, 4])('closestPoint matches brute force on a noisy sphere (seed %i)', (seed) => {
    const entries = [entry(noisySphere(seed))];
    const query = new BvhSurfaceQuery(entries);
    const triangles = modelTriangles(entries);
    const random = createRandom(seed * 17);
    const out = createSurfacePoint();
    for (let i = 0; i < 200; i++) {
      const p = randomUnit(random).multiplyScalar(0.3 + 1.4 * random());
      const expected = bruteClosest(triangles, p);
      expect(query.closestPoint(p.x, p.y, p.z, Infinity, out)).toBe(true);
      expect(pointOf(out).distanceTo(p)).toBeCloseTo(expected.distance, 9);
      expect(pointOf(out).distanceTo(expected.point)).toBeLessThan(1e-6);
      expect(out.mesh).toBe(0);
      // The face's own geometric normal, unit, winding orientation (outwards on this sphere).
      const own = triangles[out.face].triangle;
      expect(own.closestPointToPoint(p, new Vector3()).distanceTo(p)).toBeCloseTo(expected.distance, 9);
      expect(normalOf(out).length()).toBeCloseTo(1, 12);
      expect(normalOf(out).dot(own.getNormal(new Vector3()))).toBeCloseTo(1, 9);
      expect(normalOf(out).dot(pointOf(out))).toBeGreaterThan(0);
    }
  });

  it('closestPoint gives exactly three-mesh-bvh closestPointToPoint answers (point and face)', () => {
    const rock = generateRockSlab({ cellSizeM: 0.05, textureSize: 0 });
    const geometry = bvhGeometry({ positions: rock.positions, index: rock.index });
    const query = new BvhSurfaceQuery([{ geometry, matrix: new Matrix4() }]);
    const bvh = geometry.boundsTree as MeshBVH;
    const random = createRandom(404);
    const out = createSurfacePoint();
    const hit = { point: new Vector3(), distance: 0, faceIndex: 0 };
    for (let i = 0; i < 300; i++) {
      // Near the surface (as the vectorizer asks) and anywhere in the box.
      const p = new Vector3(2.4 * random() - 1.2, 1.3 * random() - 0.05, random() - 0.5);
      if (i % 2 === 0 && query.closestPoint(p.x, p.y, p.z, Infinity, out))
        p.copy(pointOf(out)).add(randomUnit(random).multiplyScalar(0.01 * random()));
      const max = i % 3 === 0 ? 0.02 : Infinity;
      const found = bvh.closestPointToPoint(p, hit, 0, max) !== null && hit.distance <= max;
      expect(query.closestPoint(p.x, p.y, p.z, max, out), `#${i}`).toBe(found);
      if (!found) continue;
      expect([out.x, out.y, out.z, out.face], `#${i}`).toEqual([hit.point.x, hit.point.y, hit.point.z, hit.faceIndex]);
    }
  });

  it('closestPoint honours maxDistance exactly', () => {
    const entries = [entry(noisySphere(5))];
    const query = new BvhSurfaceQuery(entries);
    const triangles = modelTriangles(entries);
    const random = createRandom(55);
    const out = createSurfacePoint();
    let inside = 0;
    for (let i = 0; i < 200; i++) {
      const p = randomUnit(random).multiplyScalar(1.1 + 0.4 * random());
      const limit = 0.2;
      const expected = bruteClosest(triangles, p);
      const found = query.closestPoint(p.x, p.y, p.z, limit, out);
      expect(found).toBe(expected.distance <= limit);
      if (found) inside++;
    }
    expect(inside).toBeGreaterThan(30);
    expect(inside).toBeLessThan(170);
    expect(query.closestPoint(Number.NaN, 0, 0, Infinity, out)).toBe(false);
    expect(query.closestPoint(0, 0, 0, -1, out)).toBe(false);
  });

  it('raycast matches brute force, both faces, normal against the ray, within far', () => {
    const entries = [entry(noisySphere(6))];
    const query = new BvhSurfaceQuery(entries);
    const triangles = modelTriangles(entries);
    const random = createRandom(66);
    const out = createSurfacePoint();
    let hits = 0;
    let inner = 0;
    for (let i = 0; i < 300; i++) {
      // Half the rays start inside the sphere: they hit back faces.
      const origin = randomUnit(random).multiplyScalar(i % 2 ? 3 : 0.5 * random());
      const direction = randomUnit(random).add(origin.clone().multiplyScalar(-0.2)).normalize();
      const ray = new Ray(origin, direction);
      const expected = bruteRay(triangles, ray);
      const far = i % 3 === 0 ? 2.5 : Infinity;
      const found = query.raycast(origin.x, origin.y, origin.z, direction.x, direction.y, direction.z, far, out);
      expect(found).toBe(expected.distance <= far && expected.distance < Infinity);
      if (!found) continue;
      hits++;
      if (i % 2 === 0) inner++;
      expect(pointOf(out).distanceTo(expected.point)).toBeLessThan(1e-6);
      expect(Math.abs(normalOf(out).dot(expected.normal))).toBeCloseTo(1, 9);
      expect(normalOf(out).dot(direction)).toBeLessThan(0);
      expect(out.mesh).toBe(0);
      const own = triangles[out.face].triangle;
      expect(own.closestPointToPoint(pointOf(out), new Vector3()).distanceTo(pointOf(out))).toBeLessThan(1e-9);
    }
    expect(hits).toBeGreaterThan(150);
    expect(inner).toBeGreaterThan(100);
    expect(query.raycast(0, 0, 0, 0, 0, 0, Infinity, out)).toBe(false);
  });

  it('answers in model space over several meshes with rotated, scaled and translated matrices', () => {
    const rotation = new Quaternion().setFromAxisAngle(new Vector3(1, 2, 3).normalize(), 0.7);
    const matrices = [
      new Matrix4().compose(new Vector3(0.4, -0.2, 0.1), rotation, new Vector3(0.8, 0.8, 0.8)),
      new Matrix4().compose(new Vector3(-1.3, 0.5, 0.2), new Quaternion(), new Vector3(1.5, 1.5, 1.5)),
      // Non-uniform: raycast stays exact, closestPoint is approximate (only compared on its own merits).
      new Matrix4().compose(new Vector3(2.5, 0, 0), rotation, new Vector3(0.5, 1, 2)),
    ];
    const entries = matrices.map((m, i) => entry(noisySphere(10 + i, 3), m));
    const query = new BvhSurfaceQuery(entries);
    const triangles = modelTriangles(entries);
    const uniformTriangles = triangles.filter((t) => t.mesh < 2);
    const random = createRandom(77);
    const out = createSurfacePoint();
    const meshesHit = new Set<number>();
    for (let i = 0; i < 300; i++) {
      const origin = new Vector3(4 * random() - 1.5, 4 * random() - 2, 4 * random() - 2);
      const target = new Vector3(4 * random() - 2, random() - 0.5, random() - 0.5);
      const direction = target.sub(origin).normalize();
      const expected = bruteRay(triangles, new Ray(origin, direction));
      const found = query.raycast(origin.x, origin.y, origin.z, direction.x, direction.y, direction.z, Infinity, out);
      expect(found).toBe(expected.distance < Infinity);
      if (!found) continue;
      meshesHit.add(out.mesh);
      expect(out.mesh).toBe(expected.mesh);
      expect(pointOf(out).distanceTo(expected.point)).toBeLessThan(1e-6);
      expect(Math.abs(normalOf(out).dot(expected.normal))).toBeCloseTo(1, 6);
      expect(normalOf(out).dot(direction)).toBeLessThan(0);
    }
    expect(meshesHit.size).toBe(3);

    // Closest points near the two uniformly scaled meshes are exact.
    const near = new BvhSurfaceQuery(entries.slice(0, 2));
    for (let i = 0; i < 200; i++) {
      const p = new Vector3(3 * random() - 2.5, 2 * random() - 0.8, 2 * random() - 1);
      const expected = bruteClosest(uniformTriangles, p);
      expect(near.closestPoint(p.x, p.y, p.z, Infinity, out)).toBe(true);
      expect(out.mesh).toBe(expected.mesh);
      expect(pointOf(out).distanceTo(expected.point)).toBeLessThan(1e-6);
      const own = triangles.find((t) => t.mesh === out.mesh && t.face === out.face)!.triangle;
      expect(normalOf(out).dot(own.getNormal(new Vector3()))).toBeCloseTo(1, 9);
    }
    // Near the non-uniform one: a real surface point of that mesh, never farther than the true nearest by much.
    for (let i = 0; i < 50; i++) {
      const p = new Vector3(2.5, 0, 0).add(randomUnit(random).multiplyScalar(2.5));
      expect(query.closestPoint(p.x, p.y, p.z, Infinity, out)).toBe(true);
      const expected = bruteClosest(triangles, p);
      const own = triangles.find((t) => t.mesh === out.mesh && t.face === out.face)!.triangle;
      expect(own.closestPointToPoint(pointOf(out), new Vector3()).distanceTo(pointOf(out))).toBeLessThan(1e-6);
      expect(pointOf(out).distanceTo(p)).toBeGreaterThanOrEqual(expected.distance - 1e-9);
      expect(pointOf(out).distanceTo(p)).toBeLessThan(expected.distance * 2 + 1e-6);
    }
  });

  it('fromModel uses mesh → root matrices: answers do not depend on where the root is displayed', async () => {
    const rock = generateRockSlab({ cellSizeM: 0.1, textureSize: 0 });
    const glb = buildGlb([
      { positions: rock.positions, index: rock.index, translation: [0, 0, 0], name: 'near' },
      { positions: rock.positions, index: rock.index, translation: [0, 0, -3], name: 'far' },
    ]);
    const model = await loadModel({ kind: 'bytes', name: 'two.glb', bytes: glb }, nodeServices());
    model.root.position.set(-2500, 7, 1.5);
    model.root.rotation.set(0.3, 0.2, 0.1);
    const query = BvhSurfaceQuery.fromModel(model);
    expect(query.meshCount).toBe(2);
    const out = createSurfacePoint();
    // A ray from between the rocks towards −z hits the far rock's front at z ≈ −3 + 0.225 (model space).
    expect(query.raycast(0.1, 0.5, -1.5, 0, 0, -1, Infinity, out)).toBe(true);
    expect(out.mesh).toBe(1);
    expect(out.z).toBeGreaterThan(-3 + 0.1);
    expect(out.z).toBeLessThan(-3 + 0.35);
    expect(out.nz).toBeGreaterThan(0.5);
    // Same answer from explicit entries built by hand.
    const manual = new BvhSurfaceQuery(
      model.meshes.map((m, i) => ({
        geometry: m.geometry,
        matrix: new Matrix4().makeTranslation(0, 0, i === 0 ? 0 : -3),
      })),
    );
    const check = createSurfacePoint();
    expect(manual.raycast(0.1, 0.5, -1.5, 0, 0, -1, Infinity, check)).toBe(true);
    expect(pointOf(check).distanceTo(pointOf(out))).toBeLessThan(1e-9);
  });

  it('fromModel composes nested rotated and scaled groups', () => {
    const root = new Group();
    root.position.set(100, 0, 0);
    const middle = new Group();
    middle.rotation.set(0.4, -0.3, 1.1);
    middle.scale.setScalar(2);
    const mesh = new Mesh(bvhGeometry(noisySphere(21, 2)));
    mesh.position.set(0.5, 0.25, 0);
    root.add(middle);
    middle.add(mesh);
    const query = BvhSurfaceQuery.fromModel({ root, meshes: [mesh] });
    const [e] = surfaceEntriesOf({ root, meshes: [mesh] });
    const expected = new Matrix4().multiplyMatrices(middle.matrix, mesh.matrix);
    expect(e.matrix.elements.every((v, i) => Math.abs(v - expected.elements[i]) < 1e-12)).toBe(true);
    const triangles = modelTriangles([{ geometry: mesh.geometry, matrix: expected }]);
    const out = createSurfacePoint();
    const random = createRandom(3);
    for (let i = 0; i < 50; i++) {
      const p = randomUnit(random).multiplyScalar(3);
      expect(query.closestPoint(p.x, p.y, p.z, Infinity, out)).toBe(true);
      expect(pointOf(out).distanceTo(bruteClosest(triangles, p).point)).toBeLessThan(1e-6);
    }
  });
});

// ── sectionPath ─────────────────────────────────────────────────────────────────────────────────────

describe('BvhSurfaceQuery.sectionPath', () => {
  // A round icosphere: 5120 triangles, edges about 0.06 long, vertices exactly on the unit sphere.
  const sphere = [entry(icosphere(4, 1, 0))];
  const sphereQuery = new BvhSurfaceQuery(sphere);
  const MAX_EDGE = 0.08;

  it('follows a great circle and small circles on a sphere, from a to b, on the surface', () => {
    const random = createRandom(123);
    let total = 0;
    for (let i = 0; i < 60; i++) {
      const a = surfacePoint(sphereQuery, randomUnit(random));
      const pa = pointOf(a);
      const step = randomUnit(random)
        .cross(pa)
        .normalize()
        .multiplyScalar(0.1 + 0.4 * random());
      const b = surfacePoint(sphereQuery, pa.clone().add(step));
      // Great circle (the plane holds the centre) or a small circle (tilted plane).
      const inPlane = i % 2 === 0 ? pa.clone().add(pointOf(b)) : pa.clone().add(randomUnit(random).multiplyScalar(0.4));
      const n = planeNormal(a, b, inPlane);
      const out: number[] = [];
      expect(sphereQuery.sectionPath(a, b, n.x, n.y, n.z, out)).toBe(true);
      const points = pointsOf(out);
      expectValidSection(sphereQuery, a, b, n, points, MAX_EDGE * 1.5);
      // On the polyhedron: between the inscribed and circumscribed spheres.
      for (const p of points) {
        expect(p.length()).toBeLessThanOrEqual(1 + 1e-6);
        expect(p.length()).toBeGreaterThan(0.99);
      }
      // The short way: about the chord for these short spans, never around the back.
      const length = polylineLength([pa, ...points, pointOf(b)]);
      expect(length).toBeLessThan(pa.distanceTo(pointOf(b)) * 1.1);
      // Each triangle crossed adds one point: at least chord / longest edge of them.
      expect(points.length).toBeGreaterThanOrEqual(Math.floor(pa.distanceTo(pointOf(b)) / MAX_EDGE));
      total += points.length;
    }
    expect(total).toBeGreaterThan(200);
  });

  it('takes the shorter way round a closed section loop, in both directions', () => {
    const wide = new BvhSurfaceQuery(sphere, { sectionSlack: 2 }); // the whole loop is in the neighbourhood
    const a = surfacePoint(wide, new Vector3(1, 0.1, 0.05).normalize());
    for (const angle of [1.2, 2.0, 2.8]) {
      const b = surfacePoint(wide, new Vector3(Math.cos(angle), Math.sin(angle), 0.05));
      const n = planeNormal(a, b, pointOf(a).add(pointOf(b)).normalize()); // a great circle
      for (const [from, to] of [
        [a, b],
        [b, a],
      ]) {
        const out: number[] = [];
        expect(wide.sectionPath(from, to, n.x, n.y, n.z, out)).toBe(true);
        const points = pointsOf(out);
        const arc = Math.acos(pointOf(from).normalize().dot(pointOf(to).normalize()));
        const length = polylineLength([pointOf(from), ...points, pointOf(to)]);
        expect(length).toBeGreaterThan(arc * 0.98);
        expect(length).toBeLessThan(arc * 1.02); // the long way is 2π − arc ≥ 3.4
        expectValidSection(wide, from, to, n, points, MAX_EDGE * 1.5, false);
      }
    }
  });

  it('lays a span on a flat jittered mesh as the straight segment, one point per crossed edge', () => {
    const mesh = grid(24, { jitter: 0.6, seed: 9 });
    const entries = [entry(mesh, new Matrix4().makeTranslation(0.2, -0.1, 3))];
    const query = new BvhSurfaceQuery(entries);
    // Unique edges in model space, for the oracle.
    const edges = new Map<string, [Vector3, Vector3]>();
    const v = (i: number) =>
      new Vector3(mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]).add(
        new Vector3(0.2, -0.1, 3),
      );
    for (let t = 0; t < mesh.index.length; t += 3) {
      for (let k = 0; k < 3; k++) {
        const i = mesh.index[t + k];
        const j = mesh.index[t + ((k + 1) % 3)];
        edges.set(i < j ? `${i},${j}` : `${j},${i}`, [v(i), v(j)]);
      }
    }
    const random = createRandom(99);
    for (let s = 0; s < 40; s++) {
      const a = surfacePoint(query, new Vector3(0.3 + 0.8 * random(), -0.05 + 0.8 * random(), 3));
      const b = surfacePoint(query, new Vector3(0.3 + 0.8 * random(), -0.05 + 0.8 * random(), 3));
      const n = planeNormal(a, b, new Vector3(0, 0, 1));
      const out: number[] = [];
      expect(query.sectionPath(a, b, n.x, n.y, n.z, out)).toBe(true);
      const points = pointsOf(out);
      const pa = pointOf(a);
      const pb = pointOf(b);
      expectValidSection(query, a, b, n, points, 0.2);
      for (const p of points) {
        expect(p.z).toBeCloseTo(3, 9);
        // On the segment ab.
        const t = p.clone().sub(pa).dot(pb.clone().sub(pa)) / pa.distanceToSquared(pb);
        expect(t).toBeGreaterThan(0);
        expect(t).toBeLessThan(1);
        expect(pa.clone().lerp(pb, t).distanceTo(p)).toBeLessThan(1e-9);
      }
      // The oracle: edges that the open segment ab crosses (2D segment intersection).
      let crossings = 0;
      for (const [p, q] of edges.values()) {
        const cross = (o: Vector3, x: Vector3, y: Vector3) => (x.x - o.x) * (y.y - o.y) - (x.y - o.y) * (y.x - o.x);
        if (cross(pa, pb, p) * cross(pa, pb, q) < 0 && cross(p, q, pa) * cross(p, q, pb) < 0) crossings++;
      }
      expect(points.length).toBe(crossings);
    }
  });

  it('runs along grid lines: the plane through vertices and along edges', () => {
    const query = new BvhSurfaceQuery([entry(grid(10))]);
    const cases: [Vector3, Vector3][] = [
      [new Vector3(0.05, 0.5, 0), new Vector3(0.95, 0.5, 0)], // along a row of edges, through vertices
      [new Vector3(0.3, 0.05, 0), new Vector3(0.3, 0.85, 0)], // along a column of edges
      [new Vector3(0.1, 0.1, 0), new Vector3(0.8, 0.8, 0)], // along the cell diagonals, vertex to vertex
      [new Vector3(0.1, 0.8, 0), new Vector3(0.8, 0.1, 0)], // across the diagonals, through vertices
    ];
    for (const [pa, pb] of cases) {
      for (const [from, to] of [
        [pa, pb],
        [pb, pa],
      ]) {
        const a = surfacePoint(query, from);
        const b = surfacePoint(query, to);
        const n = planeNormal(a, b, new Vector3(0, 0, 1));
        const out: number[] = [];
        expect(query.sectionPath(a, b, n.x, n.y, n.z, out)).toBe(true);
        const points = pointsOf(out);
        // Grid coordinates are float32 roundings of i / 10: vertices are on the plane within 2⁻²⁴.
        expectValidSection(query, a, b, n, points, 0.15, true, 1e-7);
        // Every grid vertex strictly between a and b on the line is on the path.
        const length = from.distanceTo(to);
        const expectedVertices: Vector3[] = [];
        for (let j = 0; j <= 10; j++) {
          for (let i = 0; i <= 10; i++) {
            const g = new Vector3(i / 10, j / 10, 0);
            const t = g.clone().sub(from).dot(to.clone().sub(from)) / (length * length);
            if (t > 1e-9 && t < 1 - 1e-9 && from.clone().lerp(to, t).distanceTo(g) < 1e-9) expectedVertices.push(g);
          }
        }
        expect(expectedVertices.length).toBeGreaterThan(3);
        for (const g of expectedVertices) expect(Math.min(...points.map((p) => p.distanceTo(g)))).toBeLessThan(1e-6);
      }
    }
  });

  it('returns true with nothing appended for a and b in the same triangle', () => {
    const a = surfacePoint(sphereQuery, new Vector3(0.3, 0.5, 0.8).normalize());
    const b = { ...a, x: a.x + 1e-4 * a.ny, y: a.y - 1e-4 * a.nx };
    const out = [42];
    expect(sphereQuery.sectionPath(a, b, a.nx, a.ny, a.nz, out)).toBe(true);
    expect(out).toEqual([42]);
  });

  it('returns false, out untouched, between two disconnected sheets', () => {
    const entries = [entry(grid(12)), entry(grid(12, { z: 0.1 }))];
    const query = new BvhSurfaceQuery(entries);
    const a = surfacePoint(query, new Vector3(0.3, 0.4, -0.01));
    const b = surfacePoint(query, new Vector3(0.6, 0.5, 0.11));
    expect([a.mesh, b.mesh]).toEqual([0, 1]);
    const n = planeNormal(a, b, new Vector3(0, 0, 1));
    const out = [1, 2, 3];
    expect(query.sectionPath(a, b, n.x, n.y, n.z, out)).toBe(false);
    expect(out).toEqual([1, 2, 3]);
    // The same sheets as one mesh with two components.
    const one = grid(12);
    const two = grid(12, { z: 0.1 });
    const merged: IndexedMesh = {
      positions: Float32Array.from([...one.positions, ...two.positions]),
      index: Uint32Array.from([...one.index, ...Array.from(two.index, (i) => i + one.positions.length / 3)]),
    };
    const single = new BvhSurfaceQuery([entry(merged)]);
    const a1 = surfacePoint(single, new Vector3(0.3, 0.4, -0.01));
    const b1 = surfacePoint(single, new Vector3(0.6, 0.5, 0.11));
    expect(single.sectionPath(a1, b1, n.x, n.y, n.z, out)).toBe(false);
    expect(out).toEqual([1, 2, 3]);
  });

  it('returns false across a hole, and when b lies beyond the step limit', () => {
    const holed = new BvhSurfaceQuery([entry(grid(20, { hole: (x, y) => Math.hypot(x - 0.5, y - 0.5) < 0.15 }))]);
    const a = surfacePoint(holed, new Vector3(0.2, 0.5, 0));
    const b = surfacePoint(holed, new Vector3(0.8, 0.52, 0));
    const n = planeNormal(a, b, new Vector3(0, 0, 1));
    const out: number[] = [];
    expect(holed.sectionPath(a, b, n.x, n.y, n.z, out)).toBe(false);
    expect(out).toEqual([]);
    // Beside the hole the same span works.
    const c = surfacePoint(holed, new Vector3(0.2, 0.1, 0));
    const d = surfacePoint(holed, new Vector3(0.8, 0.12, 0));
    const m = planeNormal(c, d, new Vector3(0, 0, 1));
    expect(holed.sectionPath(c, d, m.x, m.y, m.z, out)).toBe(true);
    expect(out.length).toBeGreaterThan(3 * 12);
    const limited = new BvhSurfaceQuery([entry(grid(20))], { maxSectionSteps: 5 });
    const kept = [7];
    expect(limited.sectionPath(c, d, m.x, m.y, m.z, kept)).toBe(false);
    expect(kept).toEqual([7]);
  });

  it('joins crossings across duplicated seam vertices and across touching meshes', () => {
    // Two meshes meeting at x = 1 (the second one's own vertices), and one of them rotated into place.
    const left = grid(8, { jitter: 0.3, seed: 4 });
    const right = grid(8, { jitter: 0.3, seed: 5 });
    const flip = new Matrix4().makeRotationZ(Math.PI).premultiply(new Matrix4().makeTranslation(2, 1, 0));
    const query = new BvhSurfaceQuery([entry(left), entry(right, flip)]);
    const a = surfacePoint(query, new Vector3(0.3, 0.3, 0));
    const b = surfacePoint(query, new Vector3(1.7, 0.65, 0));
    expect([a.mesh, b.mesh]).toEqual([0, 1]);
    const n = planeNormal(a, b, new Vector3(0, 0, 1));
    const out: number[] = [];
    expect(query.sectionPath(a, b, n.x, n.y, n.z, out)).toBe(true);
    const points = pointsOf(out);
    expectValidSection(query, a, b, n, points, 0.25);
    // The crossing of the border x = 1 is in the path once.
    expect(points.filter((p) => Math.abs(p.x - 1) < 1e-6)).toHaveLength(1);
  });

  it('walks the section across triangle edges to exactly the points that cutting and chaining finds', () => {
    // Left and right halves of a grid with their own vertices along x = 0.5: a UV seam inside one mesh.
    const left = grid(10, { jitter: 0.3, seed: 8, size: 0.5 });
    const right = grid(10, { jitter: 0.3, seed: 9, size: 0.5 });
    for (let i = 0; i < right.positions.length; i += 3) right.positions[i] += 0.5;
    const seamed: IndexedMesh = {
      positions: Float32Array.from([...left.positions, ...right.positions]),
      index: Uint32Array.from([...left.index, ...Array.from(right.index, (i) => i + left.positions.length / 3)]),
    };
    const rock = generateRockSlab({ cellSizeM: 0.05, textureSize: 0 });
    const cases: { name: string; mesh: IndexedMesh; span: number; box: [number, number, number] }[] = [
      { name: 'lumpy sphere', mesh: noisySphere(31, 4), span: 0.4, box: [2, 2, 2] },
      { name: 'seamed grid', mesh: seamed, span: 0.4, box: [1, 0.5, 0] },
      {
        name: 'holed grid',
        mesh: grid(24, { jitter: 0.4, hole: (x, y) => Math.hypot(x - 0.5, y - 0.5) < 0.2 }),
        span: 0.5,
        box: [1, 1, 0],
      },
      { name: 'rock slab', mesh: { positions: rock.positions, index: rock.index }, span: 0.15, box: [2.4, 1.3, 1] },
    ];
    for (const { name, mesh, span, box } of cases) {
      const entries = [entry(mesh)];
      const walking = new BvhSurfaceQuery(entries);
      const cutting = new BvhSurfaceQuery(entries, { sectionWalk: false });
      const random = createRandom(77);
      let found = 0;
      for (let i = 0; i < 120; i++) {
        const p = new Vector3(
          box[0] * random() - (name === 'lumpy sphere' ? 1 : name === 'rock slab' ? 1.2 : 0),
          box[1] * random() - (name === 'lumpy sphere' ? 1 : 0),
          box[2] * random() - box[2] / 2,
        );
        const a = surfacePoint(walking, p);
        const b = surfacePoint(walking, pointOf(a).add(randomUnit(random).multiplyScalar(span * (0.2 + random()))));
        const n = planeNormal(a, b, i % 2 === 0 ? normalOf(a).add(normalOf(b)) : randomUnit(random));
        const walked: number[] = [];
        const cut: number[] = [];
        const ok = walking.sectionPath(a, b, n.x, n.y, n.z, walked);
        expect(cutting.sectionPath(a, b, n.x, n.y, n.z, cut), `${name} #${i}`).toBe(ok);
        expect(walked, `${name} #${i}`).toEqual(cut);
        if (ok && walked.length > 0) found++;
      }
      expect(found, name).toBeGreaterThan(40);
      // The walk decided most neighbourhoods; the cut those where it met a border (the grids' edges, the hole).
      expect(walking.sectionCounts.walked, name).toBeGreaterThan(
        (name === 'holed grid' ? 0.5 : 3) * walking.sectionCounts.cut,
      );
      expect(cutting.sectionCounts.walked).toBe(0);
    }
  });

  it('sections between random nearby points on the generated rock slab stay on the surface', () => {
    const rock = generateRockSlab({ cellSizeM: 0.04, textureSize: 0 });
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(rock.positions, 3));
    geometry.setIndex(new BufferAttribute(rock.index, 1));
    geometry.boundsTree = new MeshBVH(geometry); // as surfaceJob.ts builds it
    const query = new BvhSurfaceQuery([{ geometry, matrix: new Matrix4() }]);
    const random = createRandom(2024);
    let attempted = 0;
    let succeeded = 0;
    let points = 0;
    const trials = 150;
    for (let i = 0; i < trials; i++) {
      const a = surfacePoint(query, new Vector3(2.4 * random() - 1.2, 1.3 * random() - 0.05, random() - 0.5));
      const offset = randomUnit(random).multiplyScalar(0.03 + 0.12 * random());
      const b = surfacePoint(query, pointOf(a).add(offset));
      if (a.face === b.face) continue;
      // The vectorizer's fallback normal: the span's mean surface normal lies in the plane.
      const n = planeNormal(a, b, normalOf(a).add(normalOf(b)));
      const out: number[] = [];
      attempted++;
      if (!query.sectionPath(a, b, n.x, n.y, n.z, out)) continue;
      succeeded++;
      points += out.length / 3;
      expectValidSection(query, a, b, n, pointsOf(out), 0.04 * 2, false);
    }
    // A closed surface, spans far shorter than its features: every section connects.
    expect(attempted).toBeGreaterThan(trials * 0.9);
    expect(succeeded).toBe(attempted);
    expect(points).toBeGreaterThan(trials * 2);
  });
});

// ── Worker transfer ─────────────────────────────────────────────────────────────────────────────────

describe('serializeSurfaces / BvhSurfaceQuery.fromSerialized', () => {
  /**
   * Runs the same rays, closest points and sections on both queries: identical answers when `tol` is 0,
   * else points within `tol`. Returns how many sections appended points.
   */
  function sameAnswers(x: BvhSurfaceQuery, y: BvhSurfaceQuery, seed: number, tol = 0): number {
    const random = createRandom(seed);
    const p = createSurfacePoint();
    const q = createSurfacePoint();
    const same = (u: SurfacePoint, v: SurfacePoint) => {
      if (tol === 0) expect(v).toEqual(u);
      else expect(pointOf(v).distanceTo(pointOf(u))).toBeLessThan(tol);
    };
    let sections = 0;
    for (let i = 0; i < 100; i++) {
      const o = randomUnit(random).multiplyScalar(3);
      const d = randomUnit(random).add(o.clone().multiplyScalar(-0.3)).normalize();
      const hitX = x.raycast(o.x, o.y, o.z, d.x, d.y, d.z, Infinity, p);
      expect(y.raycast(o.x, o.y, o.z, d.x, d.y, d.z, Infinity, q)).toBe(hitX);
      if (hitX) same(p, q);
      expect(x.closestPoint(o.x, o.y, o.z, Infinity, p)).toBe(true);
      expect(y.closestPoint(o.x, o.y, o.z, Infinity, q)).toBe(true);
      same(p, q);
      const b = createSurfacePoint();
      const side = randomUnit(random).cross(o).normalize().multiplyScalar(0.3);
      expect(x.closestPoint(p.x + side.x, p.y + side.y, p.z + side.z, Infinity, b)).toBe(true);
      const n = pointOf(b).sub(pointOf(p)).cross(normalOf(p)).normalize();
      const outX: number[] = [];
      const outY: number[] = [];
      const okX = x.sectionPath(p, b, n.x, n.y, n.z, outX);
      expect(y.sectionPath(p, b, n.x, n.y, n.z, outY)).toBe(okX);
      if (tol === 0) expect(outY).toEqual(outX);
      else {
        expect(outY.length).toBe(outX.length);
        for (let k = 0; k < outX.length; k++) expect(Math.abs(outY[k] - outX[k])).toBeLessThan(tol);
      }
      if (okX && outX.length > 0) sections++;
    }
    return sections;
  }

  it('gives a worker-side query with identical answers, and the main thread keeps its arrays', () => {
    const entries = [
      entry(noisySphere(31), new Matrix4().makeRotationY(0.4)),
      entry(noisySphere(32), new Matrix4().makeTranslation(1.2, 0.3, 0).scale(new Vector3(0.7, 0.7, 0.7))),
    ];
    const original = new BvhSurfaceQuery(entries);
    const { payload, transfer } = serializeSurfaces(entries);
    expect(transfer.length).toBeGreaterThanOrEqual(4);
    // What postMessage(payload, transfer) delivers: a structured clone, the listed buffers moved.
    const received = structuredClone(payload, { transfer });
    expect(payload.meshes[0].positions.byteLength).toBe(0); // moved: detached on this side
    expect(entries[0].geometry.getAttribute('position').array.byteLength).toBeGreaterThan(0);
    const worker = BvhSurfaceQuery.fromSerialized(received);
    expect(worker.meshCount).toBe(2);
    expect(sameAnswers(original, worker, 8)).toBeGreaterThan(80);
  });

  it('carries interleaved and normalized positions as plain Float32', () => {
    const mesh = noisySphere(41, 3);
    // Interleaved (x, y, z, pad) and int16-normalized copies of the same vertices, scaled back by the matrix.
    const count = mesh.positions.length / 3;
    const inter = new Float32Array(count * 4);
    const quantized = new Int16Array(count * 3);
    for (let i = 0; i < count; i++) {
      for (let k = 0; k < 3; k++) {
        inter[4 * i + k] = mesh.positions[3 * i + k];
        quantized[3 * i + k] = Math.round((mesh.positions[3 * i + k] / 1.1) * 32767);
      }
    }
    const interleaved = new BufferGeometry();
    interleaved.setAttribute('position', new InterleavedBufferAttribute(new InterleavedBuffer(inter, 4), 3, 0));
    interleaved.setIndex(new BufferAttribute(mesh.index.slice(), 1));
    interleaved.boundsTree = new MeshBVH(interleaved);
    const normalized = new BufferGeometry();
    normalized.setAttribute('position', new BufferAttribute(quantized, 3, true));
    normalized.setIndex(new BufferAttribute(mesh.index.slice(), 1));
    normalized.boundsTree = new MeshBVH(normalized);
    // Interleaved float32 crosses unchanged; int16 becomes float32 roundings of its values (≤ 2⁻²⁴ relative).
    for (const [geometry, matrix, tol] of [
      [interleaved, new Matrix4(), 0],
      [normalized, new Matrix4().makeScale(1.1, 1.1, 1.1), 1e-6],
    ] as const) {
      const entries = [{ geometry, matrix }];
      const { payload } = serializeSurfaces(entries);
      const positions = payload.meshes[0].positions;
      expect(positions).toBeInstanceOf(Float32Array);
      expect(positions.length).toBe(count * 3);
      const attribute = geometry.getAttribute('position');
      expect(positions[3 * 5 + 1]).toBe(Math.fround(attribute.getY(5)));
      const original = new BvhSurfaceQuery(entries);
      const worker = BvhSurfaceQuery.fromSerialized(structuredClone(payload));
      expect(sameAnswers(original, worker, 9, tol)).toBeGreaterThan(80);
    }
    // And the query reads those storages itself: same surface as the plain mesh, up to quantization.
    const plain = new BvhSurfaceQuery([entry(mesh)]);
    const fromInterleaved = new BvhSurfaceQuery([{ geometry: interleaved, matrix: new Matrix4() }]);
    const fromNormalized = new BvhSurfaceQuery([
      { geometry: normalized, matrix: new Matrix4().makeScale(1.1, 1.1, 1.1) },
    ]);
    const p = createSurfacePoint();
    const q = createSurfacePoint();
    const r = createSurfacePoint();
    expect(plain.closestPoint(0.2, 1.5, 0.3, Infinity, p)).toBe(true);
    expect(fromInterleaved.closestPoint(0.2, 1.5, 0.3, Infinity, q)).toBe(true);
    expect(fromNormalized.closestPoint(0.2, 1.5, 0.3, Infinity, r)).toBe(true);
    expect(pointOf(q).distanceTo(pointOf(p))).toBeLessThan(1e-9);
    expect(normalOf(q).dot(normalOf(p))).toBeCloseTo(1, 9);
    expect(pointOf(r).distanceTo(pointOf(p))).toBeLessThan(1e-3);
    expect(normalOf(r).dot(normalOf(p))).toBeGreaterThan(0.99);
  });

  it('refuses a geometry without a BVH', () => {
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(new Float32Array(9), 3));
    expect(() => new BvhSurfaceQuery([{ geometry, matrix: new Matrix4() }])).toThrow(/BvhSurfaceQuery: mesh 0/);
    expect(() => serializeSurfaces([{ geometry, matrix: new Matrix4() }])).toThrow(/BvhSurfaceQuery: mesh 0/);
  });
});
