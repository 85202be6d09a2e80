/** Small model files written by the tests themselves, one per loader path and per bad input. */

/** A unit cube as 8 corners and 12 triangles, CCW from outside. */
export const CUBE_CORNERS: [number, number, number][] = [
  [0, 0, 0],
  [1, 0, 0],
  [1, 1, 0],
  [0, 1, 0],
  [0, 0, 1],
  [1, 0, 1],
  [1, 1, 1],
  [0, 1, 1],
];
export const CUBE_TRIANGLES: [number, number, number][] = [
  [0, 2, 1],
  [0, 3, 2],
  [4, 5, 6],
  [4, 6, 7],
  [0, 1, 5],
  [0, 5, 4],
  [2, 3, 7],
  [2, 7, 6],
  [1, 2, 6],
  [1, 6, 5],
  [0, 4, 7],
  [0, 7, 3],
];

export function cubeObj(options: { mtllib?: string; scale?: number; extraLines?: string[] } = {}): string {
  const s = options.scale ?? 1;
  const lines = ['# cube fixture'];
  if (options.mtllib) lines.push(`mtllib ${options.mtllib}`, 'usemtl rock');
  for (const [x, y, z] of CUBE_CORNERS) lines.push(`v ${x * s} ${y * s} ${z * s}`);
  if (options.mtllib) lines.push('vt 0 0', 'vt 1 0', 'vt 1 1');
  for (const [a, b, c] of CUBE_TRIANGLES) {
    lines.push(options.mtllib ? `f ${a + 1}/1 ${b + 1}/2 ${c + 1}/3` : `f ${a + 1} ${b + 1} ${c + 1}`);
  }
  lines.push(...(options.extraLines ?? []));
  return `${lines.join('\n')}\n`;
}

export function cubePlyAscii(
  options: { colors?: boolean; faces?: [number, number, number][]; corners?: (number | string)[][] } = {},
): string {
  const corners = options.corners ?? CUBE_CORNERS;
  const faces = options.faces ?? CUBE_TRIANGLES;
  const header = [
    'ply',
    'format ascii 1.0',
    `element vertex ${corners.length}`,
    'property float x',
    'property float y',
    'property float z',
  ];
  if (options.colors) header.push('property uchar red', 'property uchar green', 'property uchar blue');
  header.push(`element face ${faces.length}`, 'property list uchar int vertex_indices', 'end_header');
  const body = corners.map((c, i) => (options.colors ? `${c.join(' ')} ${(i * 30) % 256} 128 64` : c.join(' ')));
  return [...header, ...body, ...faces.map((f) => `3 ${f.join(' ')}`)].join('\n') + '\n';
}

export function cubePlyBinary(): ArrayBuffer {
  const header = [
    'ply',
    'format binary_little_endian 1.0',
    `element vertex ${CUBE_CORNERS.length}`,
    'property float x',
    'property float y',
    'property float z',
    'property uchar red',
    'property uchar green',
    'property uchar blue',
    `element face ${CUBE_TRIANGLES.length}`,
    'property list uchar int vertex_indices',
    'end_header',
    '',
  ].join('\n');
  const headerBytes = new TextEncoder().encode(header);
  const size = headerBytes.length + CUBE_CORNERS.length * 15 + CUBE_TRIANGLES.length * 13;
  const out = new ArrayBuffer(size);
  new Uint8Array(out).set(headerBytes);
  const view = new DataView(out);
  let o = headerBytes.length;
  for (const [x, y, z] of CUBE_CORNERS) {
    view.setFloat32(o, x, true);
    view.setFloat32(o + 4, y, true);
    view.setFloat32(o + 8, z, true);
    view.setUint8(o + 12, 200);
    view.setUint8(o + 13, 100);
    view.setUint8(o + 14, 50);
    o += 15;
  }
  for (const [a, b, c] of CUBE_TRIANGLES) {
    view.setUint8(o, 3);
    view.setInt32(o + 1, a, true);
    view.setInt32(o + 5, b, true);
    view.setInt32(o + 9, c, true);
    o += 13;
  }
  return out;
}

export function cubeArrays(): { positions: Float32Array; index: Uint32Array } {
  return { positions: new Float32Array(CUBE_CORNERS.flat()), index: new Uint32Array(CUBE_TRIANGLES.flat()) };
}

export function bytesOf(text: string): ArrayBuffer {
  return new TextEncoder().encode(text).buffer as ArrayBuffer;
}
