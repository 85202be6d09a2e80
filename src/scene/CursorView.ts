import { Group, Mesh, MeshBasicMaterial, RingGeometry, SphereGeometry, Vector3 } from 'three';
import type { SurfaceHit } from './picking/SurfacePicker';

/** Cursor colours by mode, as in the paper: red for freehand, green for vector ("Tapline"); white for the eraser. */
export const CURSOR_COLORS = { freehand: 0xff2a2a, vector: 0x22dd55, eraser: 0xf4f4f4 } as const;
export type CursorMode = keyof typeof CURSOR_COLORS;

const _up = new Vector3(0, 0, 1);

/**
 * The surface cursor: a small sphere at the hit point and a flat ring lying on the surface that
 * outlines the brush (so the hit normal and the brush size are both visible); drawn over the
 * surface (no depth test on the ring) so relief never swallows it.
 */
export class CursorView {
  readonly object = new Group();
  private readonly sphereMaterial = new MeshBasicMaterial({ color: CURSOR_COLORS.freehand });
  private readonly ringMaterial = new MeshBasicMaterial({
    color: CURSOR_COLORS.freehand,
    depthTest: false,
    transparent: true,
    opacity: 0.85,
  });
  private readonly ring: Mesh;
  private currentMode: CursorMode = 'freehand';

  constructor() {
    // Unit brush radius: the ring outlines the brush footprint, the sphere marks its centre.
    const sphere = new Mesh(new SphereGeometry(0.3, 20, 12), this.sphereMaterial);
    this.ring = new Mesh(new RingGeometry(0.9, 1, 48), this.ringMaterial);
    this.ring.renderOrder = 10;
    this.object.add(sphere, this.ring);
    this.object.visible = false;
    this.object.name = 'surface-cursor';
  }

  get mode(): CursorMode {
    return this.currentMode;
  }

  get visible(): boolean {
    return this.object.visible;
  }

  setMode(mode: CursorMode): void {
    this.currentMode = mode;
    this.sphereMaterial.color.setHex(CURSOR_COLORS[mode]);
    this.ringMaterial.color.setHex(CURSOR_COLORS[mode]);
  }

  /** Brush radius in world units: the ring's outer radius. */
  setRadius(radius: number): void {
    this.object.scale.setScalar(radius);
  }

  /** Places the cursor on a hit (world space), oriented to the hit normal. */
  showAt(hit: SurfaceHit): void {
    this.object.position.copy(hit.pointWorld);
    this.object.quaternion.setFromUnitVectors(_up, hit.normalWorld);
    this.object.visible = true;
  }

  hide(): void {
    this.object.visible = false;
  }
}
