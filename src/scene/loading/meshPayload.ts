import { BufferAttribute, BufferGeometry } from 'three';

/**
 * A mesh as plain typed arrays: what the parse worker sends back for OBJ and PLY files, so the
 * slow text parsing of big scans never runs on the main thread. Positions are in model space: the
 * file's own coordinates minus the file's offset (zero for almost every file; see ParsedMeshFile).
 */
export interface MeshPayload {
  name: string;
  positions: Float32Array;
  normals: Float32Array | null;
  uvs: Float32Array | null;
  /** RGB or RGBA per vertex, 0..1. */
  colors: Float32Array | null;
  colorSize: 3 | 4;
  index: Uint32Array | Uint16Array | null;
  groups: { start: number; count: number; materialIndex: number }[];
  /** OBJ `usemtl` names in group order; empty for PLY. */
  materialNames: string[];
}

export function payloadFromGeometry(name: string, g: BufferGeometry, materialNames: string[] = []): MeshPayload {
  // Component by component, so normalized (PLY uchar colours) and interleaved storage come out as plain floats.
  const array = (key: string): Float32Array | null => {
    const a = g.getAttribute(key);
    if (!a) return null;
    const out = new Float32Array(a.count * a.itemSize);
    for (let i = 0; i < a.count; i++)
      for (let k = 0; k < a.itemSize; k++) out[i * a.itemSize + k] = a.getComponent(i, k);
    return out;
  };
  const color = g.getAttribute('color');
  const index = g.getIndex();
  return {
    name,
    positions: array('position') ?? new Float32Array(0),
    normals: array('normal'),
    uvs: array('uv'),
    colors: array('color'),
    colorSize: color && color.itemSize === 4 ? 4 : 3,
    index: index ? (index.array instanceof Uint16Array ? index.array : new Uint32Array(index.array)) : null,
    groups: g.groups.map((x) => ({ start: x.start, count: x.count, materialIndex: x.materialIndex ?? 0 })),
    materialNames,
  };
}

export function geometryFromPayload(p: MeshPayload): BufferGeometry {
  const g = new BufferGeometry();
  g.setAttribute('position', new BufferAttribute(p.positions, 3));
  if (p.normals) g.setAttribute('normal', new BufferAttribute(p.normals, 3));
  if (p.uvs) g.setAttribute('uv', new BufferAttribute(p.uvs, 2));
  if (p.colors) g.setAttribute('color', new BufferAttribute(p.colors, p.colorSize));
  if (p.index) g.setIndex(new BufferAttribute(p.index, 1));
  for (const x of p.groups) g.addGroup(x.start, x.count, x.materialIndex);
  return g;
}

/** The buffers to transfer when posting payloads between threads. */
export function payloadTransferables(payloads: MeshPayload[]): ArrayBuffer[] {
  const out: ArrayBuffer[] = [];
  for (const p of payloads) {
    for (const a of [p.positions, p.normals, p.uvs, p.colors, p.index]) {
      if (a && a.buffer instanceof ArrayBuffer && !out.includes(a.buffer)) out.push(a.buffer);
    }
  }
  return out;
}
