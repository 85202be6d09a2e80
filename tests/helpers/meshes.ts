/** Generated test meshes: indexed triangle meshes as plain arrays, and OBJ text of them. */

export interface IndexedMesh {
  positions: Float32Array;
  index: Uint32Array;
}

/**
 * A sphere made by subdividing an icosahedron `level` times (20·4^level triangles, CCW from
 * outside), its radius varied by a smooth bump so that it is not perfectly round.
 */
export function icosphere(level: number, radius = 1, bump = 0.15): IndexedMesh {
  const t = (1 + Math.sqrt(5)) / 2;
  const points: number[][] = [
    [-1, t, 0],
    [1, t, 0],
    [-1, -t, 0],
    [1, -t, 0],
    [0, -1, t],
    [0, 1, t],
    [0, -1, -t],
    [0, 1, -t],
    [t, 0, -1],
    [t, 0, 1],
    [-t, 0, -1],
    [-t, 0, 1],
  ].map(normalize);
  let faces = [
    [0, 11, 5],
    [0, 5, 1],
    [0, 1, 7],
    [0, 7, 10],
    [0, 10, 11],
    [1, 5, 9],
    [5, 11, 4],
    [11, 10, 2],
    [10, 7, 6],
    [7, 1, 8],
    [3, 9, 4],
    [3, 4, 2],
    [3, 2, 6],
    [3, 6, 8],
    [3, 8, 9],
    [4, 9, 5],
    [2, 4, 11],
    [6, 2, 10],
    [8, 6, 7],
    [9, 8, 1],
  ];
  for (let l = 0; l < level; l++) {
    const midpoints = new Map<string, number>();
    const mid = (a: number, b: number) => {
      const key = a < b ? `${a},${b}` : `${b},${a}`;
      let m = midpoints.get(key);
      if (m === undefined) {
        m = points.length;
        points.push(normalize(points[a].map((x, i) => (x + points[b][i]) / 2)));
        midpoints.set(key, m);
      }
      return m;
    };
    const next: number[][] = [];
    for (const [a, b, c] of faces) {
      const ab = mid(a, b);
      const bc = mid(b, c);
      const ca = mid(c, a);
      next.push([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]);
    }
    faces = next;
  }
  const positions = new Float32Array(points.length * 3);
  points.forEach(([x, y, z], i) => {
    const r = radius * (1 + bump * Math.sin(3 * x) * Math.cos(2 * y + z));
    positions.set([x * r, y * r, z * r], 3 * i);
  });
  return { positions, index: Uint32Array.from(faces.flat()) };
}

function normalize(p: number[]): number[] {
  const l = Math.hypot(p[0], p[1], p[2]);
  return p.map((x) => x / l);
}

/**
 * The mesh with zero-area triangles mixed in (as real scans have them): repeated corners, a
 * corner on the opposite edge's line, and a vertex duplicated at the same position. Returns the
 * new mesh and which triangles are degenerate.
 */
export function withDegenerateTriangles(mesh: IndexedMesh, every = 37): IndexedMesh & { degenerate: Set<number> } {
  const positions = Array.from(mesh.positions);
  const faces: number[] = [];
  const degenerate = new Set<number>();
  const triangleCount = mesh.index.length / 3;
  for (let t = 0; t < triangleCount; t++) {
    const [a, b, c] = mesh.index.subarray(3 * t, 3 * t + 3);
    faces.push(a, b, c);
    if (t % every !== 0) continue;
    const kind = (t / every) % 3;
    degenerate.add(faces.length / 3);
    if (kind === 0) {
      faces.push(a, a, b);
    } else if (kind === 1) {
      // Three new vertices on one line near a (dyadic coordinates: exactly collinear in float32).
      const v = positions.length / 3;
      const q = [0, 1, 2].map((i) => Math.round(positions[3 * a + i] * 1024) / 1024);
      for (let k = 0; k < 3; k++) positions.push(q[0] + k / 256, q[1] + k / 256, q[2]);
      faces.push(v, v + 1, v + 2);
    } else {
      const v = positions.length / 3;
      positions.push(positions[3 * c], positions[3 * c + 1], positions[3 * c + 2]);
      faces.push(c, v, a);
    }
  }
  return { positions: new Float32Array(positions), index: Uint32Array.from(faces), degenerate };
}

/** OBJ text with only `v` and `f` lines (no texture coordinates, no normals). */
export function meshToObj(mesh: IndexedMesh): string {
  const lines = ['# generated mesh, no UVs'];
  for (let i = 0; i < mesh.positions.length; i += 3)
    lines.push(`v ${mesh.positions[i]} ${mesh.positions[i + 1]} ${mesh.positions[i + 2]}`);
  for (let i = 0; i < mesh.index.length; i += 3)
    lines.push(`f ${mesh.index[i] + 1} ${mesh.index[i + 1] + 1} ${mesh.index[i + 2] + 1}`);
  return `${lines.join('\n')}\n`;
}
