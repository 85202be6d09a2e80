/**
 * The structural orientation drawn on the model, on request: a small translucent disc in each curve's
 * best-fit plane, centred on its points, with a tick pointing down-dip, as field geologists draw a strike and
 * dip symbol. One mesh per curve, in model space under the model's root, so it scales and moves with the
 * model (desktop and XR alike).
 */
import {
  BufferGeometry,
  CircleGeometry,
  DoubleSide,
  Float32BufferAttribute,
  Group,
  Line,
  LineBasicMaterial,
  Mesh,
  MeshBasicMaterial,
  Quaternion,
  Vector3,
} from 'three';
import type { CurveId } from '../../core/document/ids';

export interface OrientationDisc {
  id: CurveId;
  /** Model space. */
  centre: readonly [number, number, number];
  /** Unit normal of the plane, upward. */
  normal: readonly [number, number, number];
  /** Unit direction down the plane's steepest slope (its dip direction), in the plane. */
  downDip: readonly [number, number, number];
  radius: number;
  /** sRGB 0..1. */
  color: readonly [number, number, number];
}

const Z = new Vector3(0, 0, 1);

export class OrientationDiscs {
  readonly group = new Group();
  private readonly shown = new Map<CurveId, { key: string; mesh: Mesh; tick: Line }>();

  constructor() {
    this.group.name = 'orientation-discs';
  }

  /** Shows exactly these discs (others are removed); unchanged discs are kept as they are. */
  update(discs: readonly OrientationDisc[]): void {
    const keep = new Set<CurveId>();
    for (const d of discs) {
      keep.add(d.id);
      const key = JSON.stringify([d.centre, d.normal, d.downDip, d.radius, d.color]);
      const existing = this.shown.get(d.id);
      if (existing?.key === key) continue;
      if (existing) this.remove(d.id);
      this.shown.set(d.id, { key, ...this.build(d) });
    }
    for (const id of [...this.shown.keys()]) if (!keep.has(id)) this.remove(id);
  }

  get count(): number {
    return this.shown.size;
  }

  dispose(): void {
    for (const id of [...this.shown.keys()]) this.remove(id);
    this.group.removeFromParent();
  }

  private build(d: OrientationDisc): { mesh: Mesh; tick: Line } {
    const geometry = new CircleGeometry(d.radius, 48);
    const material = new MeshBasicMaterial({
      color: 0xffffff,
      transparent: true,
      opacity: 0.35,
      side: DoubleSide,
      depthWrite: false,
    });
    material.color.setRGB(d.color[0], d.color[1], d.color[2], 'srgb');
    const mesh = new Mesh(geometry, material);
    mesh.position.set(...d.centre);
    mesh.quaternion.copy(new Quaternion().setFromUnitVectors(Z, new Vector3(...d.normal)));
    mesh.renderOrder = 2;
    // The dip tick: from the centre to the rim, down-dip.
    const tickGeometry = new BufferGeometry();
    const [cx, cy, cz] = d.centre;
    const [dx, dy, dz] = d.downDip;
    tickGeometry.setAttribute(
      'position',
      new Float32BufferAttribute([cx, cy, cz, cx + dx * d.radius, cy + dy * d.radius, cz + dz * d.radius], 3),
    );
    const tick = new Line(tickGeometry, new LineBasicMaterial({ color: 0xffffff, depthTest: false }));
    tick.renderOrder = 3;
    mesh.name = `orientation-disc ${d.id}`;
    this.group.add(mesh, tick);
    return { mesh, tick };
  }

  private remove(id: CurveId): void {
    const entry = this.shown.get(id);
    if (!entry) return;
    for (const object of [entry.mesh, entry.tick]) {
      object.removeFromParent();
      object.geometry.dispose();
      (object.material as MeshBasicMaterial).dispose();
    }
    this.shown.delete(id);
  }
}
