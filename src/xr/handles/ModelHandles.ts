/**
 * Handles for placing the model in XR: a grab bar under the model's footprint (hold to move and turn it) and
 * four scale handles at the top corners of its box, all operable with a ray + select alone (HoloLens 2 air
 * tap). Jointed hands and controllers may also grab the model directly, and scale it with both hands.
 *
 * The target is the placement Group holding the model: its position, quaternion and uniform scale are the
 * placement. Handles live in their own `object` (add it to the scene, under an identity transform), so they
 * keep a usable world size at any model scale. Drags write the target's transform, refresh its world
 * matrices (children included: picking reads them) and call `onChange`; nothing is allocated per frame.
 *
 * Ray grab: the model moves as if held at the grab point's distance along the ray, and turns about the world
 * vertical with the ray's yaw, so it stays upright. Ray scale: about the box centre, by the ratio of the
 * distances centre → ray point (at the initial hit distance along the ray) now and at the start. Direct grab:
 * the target follows the grip rigidly. Two direct grabs: scale by the ratio of the grips' distance, follow their
 * midpoint, turn with the vector between them about the vertical.
 */
import {
  Box3,
  BoxGeometry,
  CapsuleGeometry,
  Group,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  type Object3D,
  Quaternion,
  type Ray,
  Vector3,
} from 'three';

export type HandleKind = 'grab' | 'scale';

export interface HandleHit {
  kind: HandleKind;
  /** 0: the grab bar; 1–4: the scale handles. */
  handle: number;
  /** World distance along the ray. */
  distance: number;
  /** The point on the ray nearest the handle (world). */
  point: Vector3;
}

export function createHandleHit(): HandleHit {
  return { kind: 'grab', handle: -1, distance: 0, point: new Vector3() };
}

export interface ModelHandlesOptions {
  /** The grab bar: length of its straight part, and radius (metres, world). */
  barLength?: number;
  barRadius?: number;
  /** Clearance between the box's bottom and the bar. */
  barGap?: number;
  /** Edge of the cube scale handles. */
  handleSize?: number;
  /** Angular pick margin, radians: a ray this close to a handle (seen from its origin) hits it. */
  pickAngle?: number;
  /** 'local' (default): `getBox` gives the box in the target's frame; handles turn with the model. 'world': an AABB. */
  boxSpace?: 'local' | 'world';
  /** World units per target unit allowed by scaling (ray scale and two-hand scale). */
  minScale?: number;
  maxScale?: number;
  /** Direct one-hand grab keeps the model upright (yaw only) instead of following the grip's full rotation. */
  uprightDirectGrab?: boolean;
}

/** Idle bar and handles, hovered, dragged: bright on an additive display. */
export const HANDLE_COLORS = { grab: 0x9fc8ff, scale: 0xf2f6ff, hover: 0x00ffff, drag: 0xffe600 } as const;
const UP = new Vector3(0, 1, 0);
const HANDLES = 5;

type Mode = 'none' | 'ray-grab' | 'ray-scale' | 'direct';

/** Per-source drag state, preallocated. */
interface Drag {
  key: number;
  mode: Mode;
  handle: number;
  /** Ray drags: distance along the ray of the held point. */
  depth: number;
  /** Ray grab: the held ray end at the start; ray scale: the box centre. */
  anchor: Vector3;
  /** Ray scale: centre → ray point distance at the start. */
  radius0: number;
  /** Ray grab: accumulated yaw since the start and the last ray yaw. */
  yaw: number;
  lastYaw: number;
  /** Direct grab: the grip now and at the start. */
  grip: Vector3;
  gripQuat: Quaternion;
  grip0: Vector3;
  gripQuat0: Quaternion;
  /** The target's world placement at the start (or at the last change of mode). */
  p0: Vector3;
  q0: Quaternion;
  s0: number;
}

function makeDrag(): Drag {
  return {
    key: -1,
    mode: 'none',
    handle: -1,
    depth: 0,
    anchor: new Vector3(),
    radius0: 0,
    yaw: 0,
    lastYaw: 0,
    grip: new Vector3(),
    gripQuat: new Quaternion(),
    grip0: new Vector3(),
    gripQuat0: new Quaternion(),
    p0: new Vector3(),
    q0: new Quaternion(),
    s0: 1,
  };
}

/** Yaw of a direction about +Y (0 along +Z); NaN for a vertical one. */
function yawOf(x: number, z: number): number {
  return x * x + z * z < 1e-12 ? Number.NaN : Math.atan2(x, z);
}

function wrapAngle(a: number): number {
  return a - 2 * Math.PI * Math.round(a / (2 * Math.PI));
}

const _box = new Box3();
const _v = new Vector3();
const _w = new Vector3();
const _end = new Vector3();
const _p = new Vector3();
const _s = new Vector3();
const _q = new Quaternion();
const _yawQ = new Quaternion();
const _m = new Matrix4();
const _parentInverse = new Matrix4();
const _w0 = new Vector3();
const _toCapsuleX = new Quaternion().setFromAxisAngle(new Vector3(0, 0, 1), Math.PI / 2);

export interface RaySegmentApproach {
  /** Ray parameter of the closest approach (≥ 0). */
  t: number;
  distanceSq: number;
}

/** Results go in an object's fields: module variables would box each double. */
const _closest: RaySegmentApproach = { t: 0.5, distanceSq: 0.5 };

/**
 * Closest approach of a ray (unit direction) and the segment centre ± axis·half (unit axis): the ray parameter
 * t ≥ 0 and the squared distance. Ours rather than Ray.distanceSqToSegment, which boxed a number per call in
 * tests/xr/xrWidgetsAllocation.test.ts.
 */
export function closestRaySegment(
  ray: Ray,
  centre: Vector3,
  axis: Vector3,
  half: number,
  out: RaySegmentApproach,
): void {
  const w = _w0.copy(ray.origin).sub(centre);
  const b = ray.direction.dot(axis);
  const dw = ray.direction.dot(w);
  const aw = axis.dot(w);
  const det = 1 - b * b;
  // Unclamped closest points of the two lines (parallel lines: any s, take the centre's).
  let s = det > 1e-9 ? (aw - b * dw) / det : 0;
  s = Math.min(half, Math.max(-half, s));
  // Best t for that s on the ray, then the best s for that t on the segment.
  const t = Math.max(0, s * b - dw);
  s = Math.min(half, Math.max(-half, aw + t * b));
  const x = w.x + t * ray.direction.x - s * axis.x;
  const y = w.y + t * ray.direction.y - s * axis.y;
  const z = w.z + t * ray.direction.z - s * axis.z;
  out.t = t;
  out.distanceSq = x * x + y * y + z * z;
}

export class ModelHandles {
  /** Add this to the scene (identity parent transform). */
  readonly object = new Group();
  /** Called after every change the handles make to the target. */
  onChange: () => void = () => {};
  /** World units per target unit that scaling may reach; set them per model (e.g. from its initial placement). */
  minScale: number;
  maxScale: number;

  private readonly meshes: Mesh[] = [];
  private readonly materials: MeshBasicMaterial[] = [];
  private readonly geometries: (CapsuleGeometry | BoxGeometry)[];
  /** World centres of the handles (0: bar, 1–4: corners), and the bar's world axis. */
  private readonly centres = Array.from({ length: HANDLES }, () => new Vector3());
  private readonly barAxis = new Vector3(1, 0, 0);
  private readonly drags = [makeDrag(), makeDrag()];
  private readonly hover = new Map<number, number>();
  /** How many sources hover each handle (kept with `hover`, so recolouring needs no iteration). */
  private readonly hoverCount = new Array<number>(HANDLES).fill(0);
  private readonly twoHand = {
    active: false,
    mid0: new Vector3(),
    dist0: 1,
    yaw: 0,
    lastYaw: 0,
    p0: new Vector3(),
    q0: new Quaternion(),
    s0: 1,
  };
  private readonly o: Required<
    Pick<ModelHandlesOptions, 'barLength' | 'barRadius' | 'barGap' | 'handleSize' | 'pickAngle' | 'boxSpace'>
  > & { uprightDirectGrab: boolean };

  constructor(
    private readonly target: Object3D,
    /** The model's box: in the target's frame ('local', default) or the world ('world'). Fills and returns `out`. */
    private readonly getBox: (out: Box3) => Box3,
    options: ModelHandlesOptions = {},
  ) {
    this.o = {
      barLength: options.barLength ?? 0.12,
      barRadius: options.barRadius ?? 0.012,
      barGap: options.barGap ?? 0.03,
      handleSize: options.handleSize ?? 0.03,
      pickAngle: options.pickAngle ?? 0.025,
      boxSpace: options.boxSpace ?? 'local',
      uprightDirectGrab: options.uprightDirectGrab ?? false,
    };
    this.minScale = options.minScale ?? 1e-6;
    this.maxScale = options.maxScale ?? 100;
    const bar = new CapsuleGeometry(this.o.barRadius, this.o.barLength, 6, 16);
    const cube = new BoxGeometry(this.o.handleSize, this.o.handleSize, this.o.handleSize);
    this.geometries = [bar, cube];
    for (let i = 0; i < HANDLES; i++) {
      // Drawn over the model (no depth test): a handle under or behind the model must stay reachable.
      const material = new MeshBasicMaterial({
        color: i === 0 ? HANDLE_COLORS.grab : HANDLE_COLORS.scale,
        depthTest: false,
        depthWrite: false,
        toneMapped: false,
      });
      const mesh = new Mesh(i === 0 ? bar : cube, material);
      mesh.renderOrder = 30;
      mesh.name = i === 0 ? 'xr-grab-bar' : `xr-scale-handle-${i}`;
      mesh.raycast = () => {};
      this.materials.push(material);
      this.meshes.push(mesh);
      this.object.add(mesh);
    }
    this.object.name = 'xr-model-handles';
    this.updateLayout();
  }

  /** Re-places the handles around the model (after the target moved or scaled, or the model changed). */
  updateLayout(): void {
    this.target.updateWorldMatrix(true, false);
    this.getBox(_box);
    if (_box.isEmpty()) {
      for (const m of this.meshes) m.visible = false;
      return;
    }
    const local = this.o.boxSpace === 'local';
    const world = this.target.matrixWorld;
    if (local) world.decompose(_p, _q, _s);
    else _q.identity();
    const { min, max } = _box;
    // Bar: under the centre of the footprint, along the model's x.
    const bar = this.centres[0].set((min.x + max.x) / 2, min.y, (min.z + max.z) / 2);
    if (local) bar.applyMatrix4(world);
    bar.y -= this.o.barGap + this.o.barRadius;
    this.barAxis.set(1, 0, 0).applyQuaternion(_q);
    // Scale handles: the four top corners.
    for (let i = 0; i < 4; i++) {
      const c = this.centres[i + 1].set(i & 1 ? max.x : min.x, max.y, i & 2 ? max.z : min.z);
      if (local) c.applyMatrix4(world);
    }
    for (let i = 0; i < HANDLES; i++) {
      const mesh = this.meshes[i];
      mesh.visible = true;
      mesh.position.copy(this.centres[i]);
      if (i === 0) mesh.quaternion.copy(_q).multiply(_toCapsuleX);
      else mesh.quaternion.copy(_q);
    }
  }

  /** The nearest handle along a world ray (angular margin included); allocation-free. */
  hitTest(ray: Ray, out: HandleHit): boolean {
    if (!this.object.visible || !this.meshes[0].visible) return false;
    let best = Number.POSITIVE_INFINITY;
    const tan = Math.tan(this.o.pickAngle);
    // Grab bar: distance from the ray to the bar's axis segment.
    closestRaySegment(ray, this.centres[0], this.barAxis, this.o.barLength / 2, _closest);
    const tBar = _closest.t;
    const rBar = Math.max(this.o.barRadius * 1.25, tBar * tan);
    if (tBar > 0 && _closest.distanceSq <= rBar * rBar) {
      best = tBar;
      out.kind = 'grab';
      out.handle = 0;
    }
    // Scale handles: distance from the ray to the cube's centre (a sphere round the cube).
    const rCube = this.o.handleSize * 0.7;
    for (let i = 1; i < HANDLES; i++) {
      const c = this.centres[i];
      const t = _v.copy(c).sub(ray.origin).dot(ray.direction);
      if (t <= 0 || t >= best) continue;
      const r = Math.max(rCube, t * tan);
      if (ray.distanceSqToPoint(c) <= r * r) {
        best = t;
        out.kind = 'scale';
        out.handle = i;
      }
    }
    if (best === Number.POSITIVE_INFINITY) return false;
    out.distance = best;
    ray.at(best, out.point);
    return true;
  }

  /** The handle under `sourceKey`'s ray (from a hit), or -1/null for none. Cheap when unchanged. */
  setHover(sourceKey: number, handle: number | null): void {
    const h = handle ?? -1;
    const before = this.hover.get(sourceKey) ?? -1;
    if (before === h) return;
    // No hover: forget the key (sources come and go; Vision Pro makes a new one per pinch).
    if (h < 0) this.hover.delete(sourceKey);
    else this.hover.set(sourceKey, h);
    if (before >= 0 && before < HANDLES) this.hoverCount[before]--;
    if (h >= 0 && h < HANDLES) this.hoverCount[h]++;
    this.refreshColors();
  }

  /** True while `sourceKey` (or, without a key, any source) drags. */
  isDragging(sourceKey?: number): boolean {
    for (const d of this.drags) if (d.mode !== 'none' && (sourceKey === undefined || d.key === sourceKey)) return true;
    return false;
  }

  /**
   * Starts a ray drag at a handle hit. Refused (false) while another drag runs. `rayDirection` is a unit vector.
   */
  beginRayDrag(
    sourceKey: number,
    kind: HandleKind,
    rayOrigin: Vector3,
    rayDirection: Vector3,
    hitPoint: Vector3,
  ): boolean {
    if (this.isDragging()) return false;
    const d = this.drags[0];
    d.key = sourceKey;
    d.mode = kind === 'grab' ? 'ray-grab' : 'ray-scale';
    d.handle = kind === 'grab' ? 0 : this.nearestCorner(hitPoint);
    d.depth = Math.max(_v.copy(hitPoint).sub(rayOrigin).dot(rayDirection), 1e-3);
    this.readPlacement(d.p0, d.q0);
    d.s0 = _s.x;
    _end.copy(rayOrigin).addScaledVector(rayDirection, d.depth);
    if (d.mode === 'ray-grab') {
      d.anchor.copy(_end);
      d.yaw = 0;
      d.lastYaw = yawOf(rayDirection.x, rayDirection.z);
    } else {
      this.boxCentre(d.anchor);
      d.radius0 = _end.distanceTo(d.anchor);
      if (d.radius0 < 1e-6) {
        d.mode = 'none';
        return false;
      }
    }
    this.refreshColors();
    return true;
  }

  updateRayDrag(sourceKey: number, rayOrigin: Vector3, rayDirection: Vector3): void {
    const d = this.drags[0];
    if (d.key !== sourceKey || (d.mode !== 'ray-grab' && d.mode !== 'ray-scale')) return;
    _end.copy(rayOrigin).addScaledVector(rayDirection, d.depth);
    if (d.mode === 'ray-grab') {
      const yaw = yawOf(rayDirection.x, rayDirection.z);
      if (!Number.isNaN(yaw) && !Number.isNaN(d.lastYaw)) d.yaw += wrapAngle(yaw - d.lastYaw);
      if (!Number.isNaN(yaw)) d.lastYaw = yaw;
      // Turn about the held point and carry it to the ray's end: p = end + R (p0 − anchor).
      _yawQ.setFromAxisAngle(UP, d.yaw);
      _p.copy(d.p0).sub(d.anchor).applyQuaternion(_yawQ).add(_end);
      _q.copy(_yawQ).multiply(d.q0);
      this.applyPlacement(_p, _q, d.s0);
    } else {
      const s = this.clampScale((d.s0 * _end.distanceTo(d.anchor)) / d.radius0);
      // About the centre: p = c + k (p0 − c).
      _p.copy(d.p0)
        .sub(d.anchor)
        .multiplyScalar(s / d.s0)
        .add(d.anchor);
      this.applyPlacement(_p, d.q0, s);
    }
  }

  /**
   * Starts a direct grab (jointed hand or controller grip, world pose). A second direct grab makes it
   * two-handed. Refused (false) during a ray drag or when two hands already hold.
   */
  beginDirectGrab(sourceKey: number, gripPositionWorld: Vector3, gripQuaternionWorld: Quaternion): boolean {
    if (this.drags.some((d) => d.mode === 'ray-grab' || d.mode === 'ray-scale' || d.key === sourceKey)) return false;
    const free = this.drags.find((d) => d.mode === 'none');
    if (!free) return false;
    free.key = sourceKey;
    free.mode = 'direct';
    free.handle = -1;
    free.grip.copy(gripPositionWorld);
    free.gripQuat.copy(gripQuaternionWorld);
    this.rebaseDirect();
    this.refreshColors();
    return true;
  }

  updateDirectGrab(sourceKey: number, gripPositionWorld: Vector3, gripQuaternionWorld: Quaternion): void {
    const d = this.drags[0].key === sourceKey ? this.drags[0] : this.drags[1].key === sourceKey ? this.drags[1] : null;
    if (d?.mode !== 'direct') return;
    d.grip.copy(gripPositionWorld);
    d.gripQuat.copy(gripQuaternionWorld);
    if (this.twoHand.active) this.applyTwoHand();
    else this.applyOneHand(d);
  }

  /** Ends `sourceKey`'s drag of any kind; the other hand of a two-hand grab carries on alone. */
  endDrag(sourceKey: number): void {
    let ended = false;
    for (const d of this.drags) {
      if (d.key !== sourceKey || d.mode === 'none') continue;
      d.mode = 'none';
      d.key = -1;
      d.handle = -1;
      ended = true;
    }
    if (!ended) return;
    this.rebaseDirect();
    this.refreshColors();
  }

  /** Ends every drag (the model changed, the session ended): the next press may start a new one. */
  endAll(): void {
    for (const d of this.drags) {
      d.mode = 'none';
      d.key = -1;
      d.handle = -1;
    }
    this.rebaseDirect();
    this.refreshColors();
  }

  /** QA: handle kinds and world centres. Allocates. */
  handles(): { kind: HandleKind; position: [number, number, number] }[] {
    return this.centres.map((c, i) => ({ kind: i === 0 ? 'grab' : 'scale', position: [c.x, c.y, c.z] }));
  }

  setVisible(visible: boolean): void {
    this.object.visible = visible;
  }

  dispose(): void {
    for (const g of this.geometries) g.dispose();
    for (const m of this.materials) m.dispose();
    this.object.removeFromParent();
  }

  // ——— internals ———

  /** Direct grabs restart from the current placement whenever the set of holding hands changes. */
  private rebaseDirect(): void {
    const held = this.drags.filter((d) => d.mode === 'direct');
    this.twoHand.active = held.length === 2;
    if (held.length === 1) {
      const d = held[0];
      this.readPlacement(d.p0, d.q0);
      d.s0 = _s.x;
      d.grip0.copy(d.grip);
      d.gripQuat0.copy(d.gripQuat);
    } else if (held.length === 2) {
      const t = this.twoHand;
      const [a, b] = held;
      this.readPlacement(t.p0, t.q0);
      t.s0 = _s.x;
      t.mid0.copy(a.grip).add(b.grip).multiplyScalar(0.5);
      t.dist0 = Math.max(a.grip.distanceTo(b.grip), 1e-4);
      // Order the pair by slot so the vector's sign is stable.
      _v.copy(this.drags[1].grip).sub(this.drags[0].grip);
      t.lastYaw = yawOf(_v.x, _v.z);
      t.yaw = 0;
    }
  }

  private applyOneHand(d: Drag): void {
    // Rigid: the grip's motion since the start, applied to the target. R = q · q0⁻¹.
    _yawQ.copy(d.gripQuat).multiply(_q.copy(d.gripQuat0).invert());
    if (this.o.uprightDirectGrab) {
      // Keep only the turn about the vertical: the yaw of the rotated forward vector.
      _v.set(0, 0, 1).applyQuaternion(_yawQ);
      const yaw = yawOf(_v.x, _v.z);
      _yawQ.setFromAxisAngle(UP, Number.isNaN(yaw) ? 0 : yaw);
    }
    _p.copy(d.p0).sub(d.grip0).applyQuaternion(_yawQ).add(d.grip);
    _q.copy(_yawQ).multiply(d.q0);
    this.applyPlacement(_p, _q, d.s0);
  }

  private applyTwoHand(): void {
    const t = this.twoHand;
    const a = this.drags[0];
    const b = this.drags[1];
    const s = this.clampScale((t.s0 * Math.max(a.grip.distanceTo(b.grip), 1e-4)) / t.dist0);
    _v.copy(b.grip).sub(a.grip);
    const yaw = yawOf(_v.x, _v.z);
    if (!Number.isNaN(yaw) && !Number.isNaN(t.lastYaw)) t.yaw += wrapAngle(yaw - t.lastYaw);
    if (!Number.isNaN(yaw)) t.lastYaw = yaw;
    _yawQ.setFromAxisAngle(UP, t.yaw);
    // p = mid + R k (p0 − mid0)
    _w.copy(a.grip).add(b.grip).multiplyScalar(0.5);
    _p.copy(t.p0)
      .sub(t.mid0)
      .multiplyScalar(s / t.s0)
      .applyQuaternion(_yawQ)
      .add(_w);
    _q.copy(_yawQ).multiply(t.q0);
    this.applyPlacement(_p, _q, s);
  }

  private clampScale(s: number): number {
    return Math.min(this.maxScale, Math.max(this.minScale, s));
  }

  /** The target's world position and rotation into p, q; its uniform scale into `_s.x`. */
  private readPlacement(p: Vector3, q: Quaternion): void {
    this.target.updateWorldMatrix(true, false);
    this.target.matrixWorld.decompose(p, q, _s);
  }

  /** Writes a world placement into the target (through its parent's frame if any), then refreshes and reports. */
  private applyPlacement(p: Vector3, q: Quaternion, s: number): void {
    const t = this.target;
    const parent = t.parent;
    if (parent) {
      // World → the parent's frame.
      parent.updateWorldMatrix(true, false);
      _m.compose(p, q, _s.set(s, s, s)).premultiply(_parentInverse.copy(parent.matrixWorld).invert());
      _m.decompose(t.position, t.quaternion, t.scale);
    } else {
      t.position.copy(p);
      t.quaternion.copy(q);
      t.scale.setScalar(s);
    }
    t.updateMatrixWorld(true);
    this.updateLayout();
    this.onChange();
  }

  private boxCentre(out: Vector3): void {
    this.target.updateWorldMatrix(true, false);
    this.getBox(_box).getCenter(out);
    if (this.o.boxSpace === 'local') out.applyMatrix4(this.target.matrixWorld);
  }

  private nearestCorner(point: Vector3): number {
    let best = 1;
    let bestD = Number.POSITIVE_INFINITY;
    for (let i = 1; i < HANDLES; i++) {
      const d = this.centres[i].distanceToSquared(point);
      if (d < bestD) {
        bestD = d;
        best = i;
      }
    }
    return best;
  }

  private refreshColors(): void {
    for (let i = 0; i < HANDLES; i++) {
      let color: number = i === 0 ? HANDLE_COLORS.grab : HANDLE_COLORS.scale;
      if (this.hoverCount[i] > 0) color = HANDLE_COLORS.hover;
      for (let k = 0; k < this.drags.length; k++) {
        const d = this.drags[k];
        if (d.mode !== 'none' && d.handle === i) color = HANDLE_COLORS.drag;
        // A direct grab holds the whole model: the bar shows it.
        if (d.mode === 'direct' && i === 0) color = HANDLE_COLORS.drag;
      }
      this.materials[i].color.set(color);
    }
  }
}
