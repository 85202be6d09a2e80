import { Group, type Object3D, Vector3 } from 'three';

/** The smallest display scale the app produces: the 323 m Mars terrain at a 1.5 m XR placement (about 1 : 215). */
export const MARS_SCALE = 0.005;

/** A model shown at a display scale: world = T + R · scale · model, as the viewer's pivot and the XR placement do. */
export interface Placement {
  readonly scale: number;
  readonly pivot: Group;
  /** A model-space point in world space (a new vector). */
  toWorld(x: number, y: number, z: number): Vector3;
  /** A model-space direction in world space, unit length (a new vector). */
  directionToWorld(x: number, y: number, z: number): Vector3;
  /** Takes the root out of the pivot again, back at its own transform. */
  restore(): void;
}

/**
 * Puts `root` under a pivot scaled by `scale`, turned and about 1.2 m in front of an XR head, so that world,
 * model and every length between them differ by the display scale. Matrices are updated.
 */
export function placeAt(root: Object3D, scale: number): Placement {
  const pivot = new Group();
  pivot.scale.setScalar(scale);
  pivot.rotation.set(0.2, 0.6, -0.1);
  pivot.position.set(0.1, 1.3, -1.2);
  pivot.add(root);
  pivot.updateMatrixWorld(true);
  return {
    scale,
    pivot,
    toWorld: (x, y, z) => new Vector3(x, y, z).applyMatrix4(root.matrixWorld),
    directionToWorld: (x, y, z) => new Vector3(x, y, z).transformDirection(root.matrixWorld),
    restore: () => {
      pivot.remove(root);
      root.updateMatrixWorld(true);
    },
  };
}
