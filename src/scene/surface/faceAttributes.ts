import {
  type BufferAttribute,
  type BufferGeometry,
  type InterleavedBufferAttribute,
  MathUtils,
  type Vector2,
  type Vector3,
} from 'three';

type Attribute = BufferAttribute | InterleavedBufferAttribute;

/**
 * Direct reads of a vertex attribute (plain or interleaved, normalized or not). The hot path reads
 * the typed array itself: BufferAttribute.getX & co. are shared by every attribute type, so V8 does
 * not inline them there and boxes each number they return (an allocation per read).
 */
export interface AttributeReader {
  /** The BufferAttribute or InterleavedBuffer whose `array` holds the data (read per call). */
  source: { array: ArrayLike<number> };
  stride: number;
  offset: number;
  /** Multiplier of normalized integer data (1 otherwise), and whether it is signed (clamped to −1). */
  scale: number;
  signed: boolean;
}

export function attributeReader(attribute: Attribute | undefined): AttributeReader | null {
  if (!attribute) return null;
  const interleaved = (attribute as InterleavedBufferAttribute).isInterleavedBufferAttribute === true;
  const source = interleaved ? (attribute as InterleavedBufferAttribute).data : (attribute as BufferAttribute);
  const array = source.array as ArrayLike<number>;
  const normalized = attribute.normalized && !(array instanceof Float32Array || array instanceof Float64Array);
  return {
    source: source as { array: ArrayLike<number> },
    stride: interleaved ? (attribute as InterleavedBufferAttribute).data.stride : attribute.itemSize,
    offset: interleaved ? (attribute as InterleavedBufferAttribute).offset : 0,
    scale: normalized ? MathUtils.denormalize(1, array as Int16Array) : 1,
    signed: normalized && (array instanceof Int8Array || array instanceof Int16Array || array instanceof Int32Array),
  };
}

/** Reads `width` components of vertices i0, i1, i2 into `out` (vertex-major). */
export function gather(r: AttributeReader, i0: number, i1: number, i2: number, width: number, out: Float64Array): void {
  const array = r.source.array;
  for (let v = 0; v < 3; v++) {
    const base = (v === 0 ? i0 : v === 1 ? i1 : i2) * r.stride + r.offset;
    for (let c = 0; c < width; c++) {
      let x = array[base + c];
      if (r.scale !== 1) {
        x *= r.scale;
        if (r.signed && x < -1) x = -1;
      }
      out[v * width + c] = x;
    }
  }
}

/** What {@link sampleFace} reads of a mesh: its index and vertex attributes. */
export interface FaceReaders {
  geometry: BufferGeometry;
  position: AttributeReader;
  uv: AttributeReader | null;
  /** Vertex normals, only used as the fallback normal of a degenerate triangle. */
  normal: AttributeReader | null;
}

export function faceReadersOf(geometry: BufferGeometry): FaceReaders {
  return {
    geometry,
    position: attributeReader(geometry.getAttribute('position') as Attribute)!,
    uv: attributeReader(geometry.getAttribute('uv') as Attribute | undefined),
    normal: attributeReader(geometry.getAttribute('normal') as Attribute | undefined),
  };
}

// Scratch (single-threaded; sampleFace does not re-enter).
const _tri = new Float64Array(9);
const _triUV = new Float64Array(6);

/**
 * Face `face` at the local point `p` (on it): its geometric normal (the winding's b − a × c − a,
 * local and not normalized; for a degenerate triangle vertex a's normal, or +z) into `normalOut`,
 * and the barycentric UV into `uvOut` ((0, 0) without UVs). Returns whether the mesh has UVs.
 */
export function sampleFace(r: FaceReaders, face: number, p: Vector3, normalOut: Vector3, uvOut: Vector2): boolean {
  const index = r.geometry.index;
  let ia = 3 * face;
  let ib = ia + 1;
  let ic = ia + 2;
  if (index) {
    const indices = index.array;
    ia = indices[ia];
    ib = indices[ib];
    ic = indices[ic];
  }
  const v = _tri;
  gather(r.position, ia, ib, ic, 3, v);
  const e1x = v[3] - v[0];
  const e1y = v[4] - v[1];
  const e1z = v[5] - v[2];
  const e2x = v[6] - v[0];
  const e2y = v[7] - v[1];
  const e2z = v[8] - v[2];
  const epx = p.x - v[0];
  const epy = p.y - v[1];
  const epz = p.z - v[2];
  const d00 = e1x * e1x + e1y * e1y + e1z * e1z;
  const d01 = e1x * e2x + e1y * e2y + e1z * e2z;
  const d11 = e2x * e2x + e2y * e2y + e2z * e2z;
  const d20 = epx * e1x + epy * e1y + epz * e1z;
  const d21 = epx * e2x + epy * e2y + epz * e2z;
  const denom = d00 * d11 - d01 * d01;
  // sin² of the triangle's angle at a below 1e-20: no usable plane, weights and normal from vertex a.
  const degenerate = !(denom > 1e-20 * d00 * d11);
  let wb = 0;
  let wc = 0;
  if (degenerate) {
    normalOut.set(0, 0, 1);
    if (r.normal) {
      gather(r.normal, ia, ia, ia, 3, v);
      if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 0) {
        normalOut.x = v[0];
        normalOut.y = v[1];
        normalOut.z = v[2];
      }
    }
  } else {
    wb = (d11 * d20 - d01 * d21) / denom;
    wc = (d00 * d21 - d01 * d20) / denom;
    normalOut.x = e1y * e2z - e1z * e2y;
    normalOut.y = e1z * e2x - e1x * e2z;
    normalOut.z = e1x * e2y - e1y * e2x;
  }
  if (!r.uv) {
    uvOut.set(0, 0);
    return false;
  }
  const wa = 1 - wb - wc;
  const w = _triUV;
  gather(r.uv, ia, ib, ic, 2, w);
  uvOut.x = wa * w[0] + wb * w[2] + wc * w[4];
  uvOut.y = wa * w[1] + wb * w[3] + wc * w[5];
  return true;
}

/** Scales v to unit length; a zero or non-finite vector becomes (0, 0, 1). */
export function normalizeInPlace(v: Vector3): void {
  const length = Math.sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
  if (length > 0 && length < Infinity) {
    v.x /= length;
    v.y /= length;
    v.z /= length;
  } else {
    v.set(0, 0, 1);
  }
}
