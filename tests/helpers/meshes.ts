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
export function meshToObj(mesh: IndexedMesh | Float64Mesh): string {
  const lines = ['# generated mesh, no UVs'];
  for (let i = 0; i < mesh.positions.length; i += 3)
    lines.push(`v ${mesh.positions[i]} ${mesh.positions[i + 1]} ${mesh.positions[i + 2]}`);
  for (let i = 0; i < mesh.index.length; i += 3)
    lines.push(`f ${mesh.index[i] + 1} ${mesh.index[i + 1] + 1} ${mesh.index[i + 2] + 1}`);
  return `${lines.join('\n')}\n`;
}

/** An indexed triangle mesh with float64 positions: coordinates as a file writes them, beyond float32. */
export interface Float64Mesh {
  positions: Float64Array;
  index: Uint32Array;
}

/**
 * A terrain patch as a georeferenced scan has it: a `cells` × `cells` grid (2·cells² triangles) spanning
 * `sizeM` metres east and north from `origin` (Z up), heights rolling by about a metre, every coordinate
 * rounded to the millimetre as scan exports write them.
 */
export function terrainGrid(origin: [number, number, number], sizeM = 20, cells = 12): Float64Mesh {
  const n = cells + 1;
  const positions = new Float64Array(n * n * 3);
  const mm = (v: number) => Math.round(v * 1000) / 1000;
  for (let j = 0; j < n; j++) {
    for (let i = 0; i < n; i++) {
      const x = (i / cells) * sizeM;
      const y = (j / cells) * sizeM;
      // Irregular sub-metre offsets so that the float32 rounding of each coordinate differs.
      const jitter = 0.137 * Math.sin(7.3 * i + 3.1 * j);
      const z = 0.8 * Math.sin(x / 4) * Math.cos(y / 5) + 0.05 * Math.cos(11 * i * j);
      positions.set([mm(origin[0] + x + jitter), mm(origin[1] + y - jitter), mm(origin[2] + z)], 3 * (j * n + i));
    }
  }
  const index: number[] = [];
  for (let j = 0; j < cells; j++) {
    for (let i = 0; i < cells; i++) {
      const a = j * n + i;
      index.push(a, a + 1, a + n + 1, a, a + n + 1, a + n);
    }
  }
  return { positions, index: Uint32Array.from(index) };
}

/** ASCII PLY text of the mesh, its positions declared `float` (as most scan tools write them) or `double`. */
export function meshToPlyAscii(mesh: Float64Mesh | IndexedMesh, positionType: 'float' | 'double' = 'float'): string {
  const vertexCount = mesh.positions.length / 3;
  const lines = [
    'ply',
    'format ascii 1.0',
    'comment generated mesh',
    `element vertex ${vertexCount}`,
    `property ${positionType} x`,
    `property ${positionType} y`,
    `property ${positionType} z`,
    `element face ${mesh.index.length / 3}`,
    'property list uchar int vertex_indices',
    'end_header',
  ];
  for (let i = 0; i < mesh.positions.length; i += 3)
    lines.push(`${mesh.positions[i]} ${mesh.positions[i + 1]} ${mesh.positions[i + 2]}`);
  for (let i = 0; i < mesh.index.length; i += 3)
    lines.push(`3 ${mesh.index[i]} ${mesh.index[i + 1]} ${mesh.index[i + 2]}`);
  return `${lines.join('\n')}\n`;
}

/** Binary little-endian PLY of the mesh with `double` positions (8 bytes per coordinate). */
export function meshToPlyBinaryDouble(mesh: Float64Mesh): ArrayBuffer {
  const vertexCount = mesh.positions.length / 3;
  const faceCount = mesh.index.length / 3;
  const header = new TextEncoder().encode(
    [
      'ply',
      'format binary_little_endian 1.0',
      `element vertex ${vertexCount}`,
      'property double x',
      'property double y',
      'property double z',
      `element face ${faceCount}`,
      'property list uchar int vertex_indices',
      'end_header',
      '',
    ].join('\n'),
  );
  const out = new ArrayBuffer(header.length + vertexCount * 24 + faceCount * 13);
  new Uint8Array(out).set(header);
  const view = new DataView(out);
  let o = header.length;
  for (const value of mesh.positions) {
    view.setFloat64(o, value, true);
    o += 8;
  }
  for (let i = 0; i < mesh.index.length; i += 3) {
    view.setUint8(o, 3);
    for (let k = 0; k < 3; k++) view.setInt32(o + 1 + 4 * k, mesh.index[i + k], true);
    o += 13;
  }
  return out;
}
