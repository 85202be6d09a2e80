/**
 * A {@link SurfaceAppearance} over triangle meshes: the colour at a surface point from its face's texture
 * coordinates and the mesh's base-colour image (bilinear, so the cost varies smoothly between texels and the
 * followed line lands between them), or from its vertex colours. Plain arrays only: it runs on the main
 * thread, in the vectorize worker and in the CLI alike.
 */
import type { SurfaceAppearance } from './SurfaceAppearance';
import type { SurfacePoint } from './SurfaceQuery';
import type { UvImage } from './UvImage';

/** Where a mesh's triangles are: what the surface adapter (BvhSurfaceQuery) knows of its faces. */
export interface TriangleSource {
  /**
   * Triangle `face` of mesh `mesh` (the face numbering of the SurfacePoints it returns): its three vertex
   * indices into `ids` and its corners in model space into `corners` (xyz × 3). False for an unknown face.
   */
  triangle(mesh: number, face: number, ids: Int32Array, corners: Float64Array): boolean;
}

/** One mesh's look. Null entries (or all-null fields) have no colour. */
export interface MeshLook {
  /** Per-vertex UVs, stride 2 (glTF convention: v = 0 at the image's first row, see {@link UvImage}). */
  uvs: Float32Array | null;
  image: UvImage | null;
  /** Per-vertex colours 0..1 (sRGB), stride `colorSize`; used when there is no image. */
  colors: Float32Array | null;
  colorSize?: 3 | 4;
  /** The material's base-colour factor (sRGB 0..1) multiplying the image or vertex colour. */
  factor?: readonly [number, number, number];
}

export function meshAppearance(triangles: TriangleSource, looks: readonly (MeshLook | null)[]): SurfaceAppearance {
  return new MeshAppearance(triangles, looks);
}

class MeshAppearance implements SurfaceAppearance {
  private readonly ids = new Int32Array(3);
  private readonly corners = new Float64Array(9);
  private readonly weights = new Float64Array(3);

  constructor(
    private readonly triangles: TriangleSource,
    private readonly looks: readonly (MeshLook | null)[],
  ) {}

  colourAt(p: SurfacePoint, out: Float64Array): boolean {
    const look = this.looks[p.mesh];
    if (!look || p.face < 0) return false;
    const textured = look.image !== null && look.uvs !== null;
    if (!textured && !look.colors) return false;
    if (!this.triangles.triangle(p.mesh, p.face, this.ids, this.corners)) return false;
    barycentric(this.corners, p.x, p.y, p.z, this.weights);
    const w = this.weights;
    const ids = this.ids;
    if (textured) {
      const uvs = look.uvs as Float32Array;
      const u = w[0] * uvs[2 * ids[0]] + w[1] * uvs[2 * ids[1]] + w[2] * uvs[2 * ids[2]];
      const v = w[0] * uvs[2 * ids[0] + 1] + w[1] * uvs[2 * ids[1] + 1] + w[2] * uvs[2 * ids[2] + 1];
      sampleBilinear(look.image as UvImage, u, v, out);
    } else {
      const colors = look.colors as Float32Array;
      const size = look.colorSize ?? 3;
      for (let c = 0; c < 3; c++)
        out[c] = w[0] * colors[size * ids[0] + c] + w[1] * colors[size * ids[1] + c] + w[2] * colors[size * ids[2] + c];
    }
    const f = look.factor;
    if (f) for (let c = 0; c < 3; c++) out[c] *= f[c];
    return true;
  }

  detailAt(p: SurfacePoint): number {
    const look = this.looks[p.mesh];
    if (!look || p.face < 0) return Number.NaN;
    const textured = look.image !== null && look.uvs !== null;
    if (!textured && !look.colors) return Number.NaN;
    if (!this.triangles.triangle(p.mesh, p.face, this.ids, this.corners)) return Number.NaN;
    const v = this.corners;
    const ax = v[3] - v[0];
    const ay = v[4] - v[1];
    const az = v[5] - v[2];
    const bx = v[6] - v[0];
    const by = v[7] - v[1];
    const bz = v[8] - v[2];
    const area = 0.5 * Math.hypot(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx);
    if (!textured) return Math.sqrt(2 * area);
    // A texel's edge on the surface: √(world area / texel area covered by the face).
    const uvs = look.uvs as Float32Array;
    const image = look.image as UvImage;
    const ids = this.ids;
    const u0 = uvs[2 * ids[0]] * image.width;
    const v0 = uvs[2 * ids[0] + 1] * image.height;
    const uvArea =
      0.5 *
      Math.abs(
        (uvs[2 * ids[1]] * image.width - u0) * (uvs[2 * ids[2] + 1] * image.height - v0) -
          (uvs[2 * ids[2]] * image.width - u0) * (uvs[2 * ids[1] + 1] * image.height - v0),
      );
    return uvArea > 0 ? Math.sqrt(area / uvArea) : Number.NaN;
  }
}

/** Barycentric weights of (x, y, z) (projected onto the triangle's plane); a degenerate triangle weighs corner 0. */
function barycentric(v: Float64Array, x: number, y: number, z: number, out: Float64Array): void {
  const e1x = v[3] - v[0];
  const e1y = v[4] - v[1];
  const e1z = v[5] - v[2];
  const e2x = v[6] - v[0];
  const e2y = v[7] - v[1];
  const e2z = v[8] - v[2];
  const px = x - v[0];
  const py = y - v[1];
  const pz = z - v[2];
  const d00 = e1x * e1x + e1y * e1y + e1z * e1z;
  const d01 = e1x * e2x + e1y * e2y + e1z * e2z;
  const d11 = e2x * e2x + e2y * e2y + e2z * e2z;
  const d20 = px * e1x + py * e1y + pz * e1z;
  const d21 = px * e2x + py * e2y + pz * e2z;
  const denom = d00 * d11 - d01 * d01;
  if (!(denom > 1e-20 * d00 * d11)) {
    out[0] = 1;
    out[1] = 0;
    out[2] = 0;
    return;
  }
  const b = (d11 * d20 - d01 * d21) / denom;
  const c = (d00 * d21 - d01 * d20) / denom;
  out[0] = 1 - b - c;
  out[1] = b;
  out[2] = c;
}

/** The image's colour at (u, v), bilinear between texel centres, repeat wrapping; sRGB 0..1 into out. */
export function sampleBilinear(image: UvImage, u: number, v: number, out: Float64Array): void {
  const { width, height, data } = image;
  const x = u * width - 0.5;
  const y = v * height - 0.5;
  const x0 = Math.floor(x);
  const y0 = Math.floor(y);
  const tx = x - x0;
  const ty = y - y0;
  const xa = wrap(x0, width);
  const xb = wrap(x0 + 1, width);
  const ya = wrap(y0, height) * width;
  const yb = wrap(y0 + 1, height) * width;
  const k00 = (ya + xa) * 4;
  const k10 = (ya + xb) * 4;
  const k01 = (yb + xa) * 4;
  const k11 = (yb + xb) * 4;
  const w00 = (1 - tx) * (1 - ty);
  const w10 = tx * (1 - ty);
  const w01 = (1 - tx) * ty;
  const w11 = tx * ty;
  for (let c = 0; c < 3; c++)
    out[c] = (w00 * data[k00 + c] + w10 * data[k10 + c] + w01 * data[k01 + c] + w11 * data[k11 + c]) / 255;
}

function wrap(i: number, n: number): number {
  const m = i % n;
  return m < 0 ? m + n : m;
}
