/**
 * Checks a triangle mesh before it is accepted into a document: real scans arrive with NaN
 * vertices, broken index buffers and many zero-area triangles, and only the first two are fatal.
 * Pure and allocation-light so that it runs in the surface worker on millions of triangles.
 */

export interface Bounds3 {
  min: [number, number, number];
  max: [number, number, number];
}

export interface MeshInspection {
  vertexCount: number;
  triangleCount: number;
  /** Vertices with a NaN or infinite coordinate, and the first one found (-1 if none). */
  nonFiniteVertexCount: number;
  firstNonFiniteVertex: number;
  /** Index values that point past the last vertex, and the first triangle holding one (-1 if none). */
  outOfRangeIndexCount: number;
  firstOutOfRangeTriangle: number;
  /** Triangles with (numerically) zero area: repeated indices or collinear corners. */
  degenerateTriangleCount: number;
  /** Bounds of the finite vertices, in the mesh's own coordinates; null when there are none. */
  bounds: Bounds3 | null;
}

/**
 * @param positions xyz triples, in the mesh's own coordinates and units.
 * @param index three vertex indices per triangle, or null for a non-indexed triangle soup.
 */
export function inspectTriangleMesh(positions: ArrayLike<number>, index: ArrayLike<number> | null): MeshInspection {
  const vertexCount = Math.floor(positions.length / 3);
  const cornerCount = index ? index.length : vertexCount;
  const triangleCount = Math.floor(cornerCount / 3);

  let nonFiniteVertexCount = 0;
  let firstNonFiniteVertex = -1;
  let minX = Infinity;
  let minY = Infinity;
  let minZ = Infinity;
  let maxX = -Infinity;
  let maxY = -Infinity;
  let maxZ = -Infinity;
  for (let v = 0; v < vertexCount; v++) {
    const x = positions[3 * v];
    const y = positions[3 * v + 1];
    const z = positions[3 * v + 2];
    if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z))) {
      if (firstNonFiniteVertex < 0) firstNonFiniteVertex = v;
      nonFiniteVertexCount++;
      continue;
    }
    if (x < minX) minX = x;
    if (y < minY) minY = y;
    if (z < minZ) minZ = z;
    if (x > maxX) maxX = x;
    if (y > maxY) maxY = y;
    if (z > maxZ) maxZ = z;
  }

  let outOfRangeIndexCount = 0;
  let firstOutOfRangeTriangle = -1;
  let degenerateTriangleCount = 0;
  for (let t = 0; t < triangleCount; t++) {
    const a = index ? index[3 * t] : 3 * t;
    const b = index ? index[3 * t + 1] : 3 * t + 1;
    const c = index ? index[3 * t + 2] : 3 * t + 2;
    if (a >= vertexCount || b >= vertexCount || c >= vertexCount || a < 0 || b < 0 || c < 0) {
      outOfRangeIndexCount += Number(a >= vertexCount || a < 0) + Number(b >= vertexCount || b < 0);
      outOfRangeIndexCount += Number(c >= vertexCount || c < 0);
      if (firstOutOfRangeTriangle < 0) firstOutOfRangeTriangle = t;
      continue;
    }
    if (isDegenerate(positions, a, b, c)) degenerateTriangleCount++;
  }

  return {
    vertexCount,
    triangleCount,
    nonFiniteVertexCount,
    firstNonFiniteVertex,
    outOfRangeIndexCount,
    firstOutOfRangeTriangle,
    degenerateTriangleCount,
    bounds:
      minX <= maxX
        ? {
            min: [minX, minY, minZ],
            max: [maxX, maxY, maxZ],
          }
        : null,
  };
}

/** Zero area relative to the triangle's own edge lengths, so the test is independent of units. */
function isDegenerate(p: ArrayLike<number>, a: number, b: number, c: number): boolean {
  if (a === b || b === c || a === c) return true;
  const e1x = p[3 * b] - p[3 * a];
  const e1y = p[3 * b + 1] - p[3 * a + 1];
  const e1z = p[3 * b + 2] - p[3 * a + 2];
  const e2x = p[3 * c] - p[3 * a];
  const e2y = p[3 * c + 1] - p[3 * a + 1];
  const e2z = p[3 * c + 2] - p[3 * a + 2];
  const cx = e1y * e2z - e1z * e2y;
  const cy = e1z * e2x - e1x * e2z;
  const cz = e1x * e2y - e1y * e2x;
  const cross2 = cx * cx + cy * cy + cz * cz;
  const scale = (e1x * e1x + e1y * e1y + e1z * e1z) * (e2x * e2x + e2y * e2y + e2z * e2z);
  // sin²(angle) below 1e-14: float32 input cannot resolve anything thinner.
  return cross2 <= 1e-14 * scale;
}

/** Union of two bounds (either may be null). */
export function unionBounds(a: Bounds3 | null, b: Bounds3 | null): Bounds3 | null {
  if (!a) return b ? { min: [...b.min], max: [...b.max] } : null;
  if (!b) return { min: [...a.min], max: [...a.max] };
  return {
    min: [Math.min(a.min[0], b.min[0]), Math.min(a.min[1], b.min[1]), Math.min(a.min[2], b.min[2])],
    max: [Math.max(a.max[0], b.max[0]), Math.max(a.max[1], b.max[1]), Math.max(a.max[2], b.max[2])],
  };
}

export function boundsCenter(b: Bounds3): [number, number, number] {
  return [(b.min[0] + b.max[0]) / 2, (b.min[1] + b.max[1]) / 2, (b.min[2] + b.max[2]) / 2];
}

export function boundsSize(b: Bounds3): [number, number, number] {
  return [b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]];
}

export function boundsDiagonal(b: Bounds3): number {
  const [x, y, z] = boundsSize(b);
  return Math.hypot(x, y, z);
}
