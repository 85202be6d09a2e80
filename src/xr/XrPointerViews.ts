import {
  BoxGeometry,
  CylinderGeometry,
  Group,
  Mesh,
  MeshBasicMaterial,
  type Quaternion,
  type Ray,
  SphereGeometry,
  Vector3,
} from 'three';
import { CURSOR_COLORS, type CursorMode, CursorView } from '../scene/CursorView';
import type { SurfaceHit } from '../scene/picking/SurfacePicker';

/** How far a ray is drawn when it hits nothing, metres. */
const RAY_LENGTH_M = 2.5;
const _up = new Vector3(0, 1, 0);
const _dir = new Vector3();

/**
 * What one XR input source shows: its ray (a thin cylinder up to what it hits), the surface cursor where the ray
 * meets the model (red freehand, green vector, white eraser, as on the desktop), a pen-tip dot, and for
 * controllers a small body. Hands and controllers are drawn with primitives: three's hand and controller models
 * load from a CDN. All objects are made once per source and only moved per frame.
 */
export class XrPointerView {
  readonly object = new Group();
  readonly cursor = new CursorView();
  private readonly rayMaterial = new MeshBasicMaterial({ color: 0xd8e6ff, transparent: true, opacity: 0.55 });
  private readonly ray: Mesh;
  private readonly tip: Mesh;
  private readonly body: Mesh;

  constructor() {
    // A unit-length cylinder along +Y from 0 to 1: scaled along y to the ray's length.
    const rayGeometry = new CylinderGeometry(0.0012, 0.0012, 1, 6, 1, true).translate(0, 0.5, 0);
    this.ray = new Mesh(rayGeometry, this.rayMaterial);
    this.tip = new Mesh(new SphereGeometry(0.004, 12, 8), new MeshBasicMaterial({ color: 0xfff2a8 }));
    this.body = new Mesh(new BoxGeometry(0.03, 0.025, 0.09), new MeshBasicMaterial({ color: 0x8fa6c8 }));
    this.object.add(this.ray, this.tip, this.body, this.cursor.object);
    this.object.name = 'xr-pointer';
  }

  setMode(mode: CursorMode): void {
    if (this.cursor.mode !== mode) this.cursor.setMode(mode);
    this.rayMaterial.color.setHex(mode === 'eraser' ? 0xf4f4f4 : CURSOR_COLORS[mode]);
  }

  /** The ray from its origin to `length` metres (the first hit), or hidden. */
  showRay(ray: Ray | null, length = RAY_LENGTH_M): void {
    if (!ray) {
      this.ray.visible = false;
      return;
    }
    this.ray.visible = true;
    this.ray.position.copy(ray.origin);
    this.ray.quaternion.setFromUnitVectors(_up, _dir.copy(ray.direction));
    this.ray.scale.set(1, Math.max(1e-4, length), 1);
  }

  showCursor(hit: SurfaceHit | null, radiusWorld: number): void {
    if (!hit) {
      this.cursor.hide();
      return;
    }
    this.cursor.setRadius(radiusWorld);
    this.cursor.showAt(hit);
  }

  showTip(position: Vector3 | null): void {
    this.tip.visible = !!position;
    if (position) this.tip.position.copy(position);
  }

  showBody(position: Vector3 | null, quaternion?: Quaternion): void {
    this.body.visible = !!position;
    if (position) {
      this.body.position.copy(position);
      if (quaternion) this.body.quaternion.copy(quaternion);
    }
  }

  hideAll(): void {
    this.ray.visible = false;
    this.tip.visible = false;
    this.body.visible = false;
    this.cursor.hide();
  }

  dispose(): void {
    this.object.traverse((o) => {
      const mesh = o as Mesh;
      if (!mesh.isMesh) return;
      mesh.geometry.dispose();
      (mesh.material as MeshBasicMaterial).dispose();
    });
  }
}
