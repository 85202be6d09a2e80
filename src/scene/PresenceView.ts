import {
  BufferAttribute,
  BufferGeometry,
  CanvasTexture,
  ConeGeometry,
  Group,
  Line,
  LineBasicMaterial,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  type Object3D,
  SphereGeometry,
  Sprite,
  SpriteMaterial,
  SRGBColorSpace,
  Vector3,
} from 'three';
import { MAX_LIVE_POINTS, type PresenceState } from '../core/collab/presence';

/** Marker sizes as fractions of the model's diagonal D: they scale with the model like everything drawn on it. */
const CURSOR_RADIUS = 0.01;
const HEAD_LENGTH = 0.03;
/** Label height as a fraction of the view's height (constant on screen, readable at any zoom). */
const LABEL_HEIGHT = 0.045;
const LABEL_CANVAS = { width: 512, height: 64, font: '600 34px "Segoe UI", system-ui, sans-serif', padding: 14 };

/** Makes the canvas a label is drawn into; null where there is none (Node): labels then stay blank. */
export type LabelCanvasFactory = (width: number, height: number) => HTMLCanvasElement | OffscreenCanvas | null;

const defaultCanvasFactory: LabelCanvasFactory = (width, height) => {
  if (typeof document !== 'undefined') {
    const canvas = document.createElement('canvas');
    canvas.width = width;
    canvas.height = height;
    return canvas;
  }
  return typeof OffscreenCanvas !== 'undefined' ? new OffscreenCanvas(width, height) : null;
};

const _m = new Matrix4();
const _a = new Vector3();
const _b = new Vector3();
const _scale = new Vector3();

/** Everything one remote participant shows; made once, reused by the next participant after they leave. */
class ParticipantObjects {
  readonly group = new Group();
  readonly material = new MeshBasicMaterial({ depthTest: false, transparent: true, opacity: 0.9 });
  readonly lineMaterial = new LineBasicMaterial({ depthTest: false, transparent: true, opacity: 0.9 });
  readonly strokeMaterial = new LineBasicMaterial({ depthTest: false, transparent: true, opacity: 0.9 });
  readonly cursor: Mesh;
  readonly head: Mesh;
  readonly ray: Line;
  readonly stroke: Line;
  readonly label: Sprite;
  readonly labelMaterial = new SpriteMaterial({ depthTest: false, transparent: true });
  /** The label's name and colour as drawn (redrawn only when they change), and its width / height. */
  labelKey = '';
  labelAspect = 4;
  /** What the objects show (shown again when the model changes: sizes and centre follow it). */
  state: PresenceState | null = null;
  private readonly canvas: HTMLCanvasElement | OffscreenCanvas | null;
  private readonly texture: CanvasTexture<HTMLCanvasElement | OffscreenCanvas> | null;

  constructor(sphere: SphereGeometry, cone: ConeGeometry, canvasFactory: LabelCanvasFactory) {
    this.cursor = new Mesh(sphere, this.material);
    this.head = new Mesh(cone, this.material);
    const rayGeometry = new BufferGeometry();
    rayGeometry.setAttribute('position', new BufferAttribute(new Float32Array(6), 3));
    this.ray = new Line(rayGeometry, this.lineMaterial);
    const strokeGeometry = new BufferGeometry();
    strokeGeometry.setAttribute('position', new BufferAttribute(new Float32Array(3 * MAX_LIVE_POINTS), 3));
    this.stroke = new Line(strokeGeometry, this.strokeMaterial);
    // Moved every update: three's culling would use a stale bounding sphere.
    this.ray.frustumCulled = this.stroke.frustumCulled = false;
    this.canvas = canvasFactory(LABEL_CANVAS.width, LABEL_CANVAS.height);
    this.texture = this.canvas ? new CanvasTexture(this.canvas) : null;
    if (this.texture) this.texture.colorSpace = SRGBColorSpace;
    this.labelMaterial.map = this.texture;
    this.label = new Sprite(this.labelMaterial);
    // Anchored at its bottom centre, above the point it names; constant size on screen.
    this.label.center.set(0.5, -0.3);
    this.labelMaterial.sizeAttenuation = false;
    for (const o of [this.cursor, this.head, this.ray, this.stroke, this.label]) o.renderOrder = 12;
    this.group.add(this.cursor, this.head, this.ray, this.stroke, this.label);
  }

  /** Draws the name as text on the label's canvas (never markup): a dark pill with the colour as a bar. */
  drawLabel(name: string, colour: string): void {
    const key = `${colour} ${name}`;
    if (key === this.labelKey) return;
    this.labelKey = key;
    const ctx = this.canvas?.getContext('2d') as CanvasRenderingContext2D | OffscreenCanvasRenderingContext2D | null;
    if (!ctx || !this.texture) return;
    const { width, height, font, padding } = LABEL_CANVAS;
    ctx.clearRect(0, 0, width, height);
    ctx.font = font;
    const textWidth = Math.min(width - 2 * padding - 10, ctx.measureText(name).width);
    const w = textWidth + 2 * padding + 10;
    ctx.fillStyle = 'rgba(20, 24, 30, 0.82)';
    ctx.fillRect(0, 0, w, height);
    ctx.fillStyle = colour;
    ctx.fillRect(0, 0, 8, height);
    ctx.fillStyle = '#ffffff';
    ctx.textBaseline = 'middle';
    ctx.fillText(name, 8 + padding, height / 2 + 2, width - 2 * padding - 10);
    // Only the drawn part of the canvas shows: the sprite is as wide as the pill.
    this.texture.repeat.set(w / width, 1);
    this.texture.needsUpdate = true;
    this.labelAspect = w / height;
  }

  dispose(): void {
    this.ray.geometry.dispose();
    this.stroke.geometry.dispose();
    this.material.dispose();
    this.lineMaterial.dispose();
    this.strokeMaterial.dispose();
    this.labelMaterial.dispose();
    this.texture?.dispose();
  }
}

/**
 * The other participants in the scene: each one's cursor sphere, XR ray, head (a cone along their view) and name in
 * their colour, and their stroke in progress in its brush colour (what it will paint). Presence is in model space: the group stands where the model's root is (the
 * XR placement, the desktop scale), with its points relative to the model's centre (float32 on the GPU). Objects are
 * made once per participant and reused after one leaves; the scene renders on demand, so a change asks for a frame.
 */
export class PresenceView {
  readonly object = new Group();
  private readonly sphere = new SphereGeometry(1, 16, 10);
  private readonly cone = new ConeGeometry(0.35, 1, 12).rotateX(-Math.PI / 2).translate(0, 0, -0.5);
  private readonly shown = new Map<number, ParticipantObjects>();
  private readonly free: ParticipantObjects[] = [];
  private root: Object3D | null = null;
  private readonly origin = new Vector3();
  private diagonal = 1;
  private worldScale = Number.NaN;

  constructor(
    private readonly requestRender: () => void,
    private readonly canvasFactory: LabelCanvasFactory = defaultCanvasFactory,
  ) {
    this.object.name = 'presence';
    this.object.matrixAutoUpdate = false;
    this.object.visible = false;
  }

  /** How many participants show. */
  get count(): number {
    return this.shown.size;
  }

  /** The objects of one participant (QA and tests), or undefined. */
  participantObject(clientId: number): Group | undefined {
    return this.shown.get(clientId)?.group;
  }

  /**
   * The model presence is drawn on: its root (model space → world), centre and diagonal (marker sizes). Null: no
   * model, nothing shows. Call it again when another model opens; the participants' states are kept.
   */
  setModel(root: Object3D | null, centre: readonly [number, number, number] = [0, 0, 0], diagonal = 1): void {
    this.root = root;
    this.origin.fromArray(centre);
    this.diagonal = diagonal > 0 && Number.isFinite(diagonal) ? diagonal : 1;
    this.object.visible = !!root;
    this.worldScale = Number.NaN;
    for (const [id, p] of this.shown) if (p.state) this.show(id, p.state);
    this.requestRender();
  }

  /** Shows the participants that changed (a {@link RemotePresence} listener); those no longer in `participants` go. */
  update(participants: ReadonlyMap<number, PresenceState>, changed: Iterable<number>): void {
    let any = false;
    for (const id of changed) {
      const state = participants.get(id);
      if (state) this.show(id, state);
      else this.remove(id);
      any = true;
    }
    if (any) this.requestRender();
  }

  /**
   * Before each render (desktop and XR): follows the model's root, which moves with the XR placement, and keeps the
   * labels' size on screen whatever the model's scale.
   */
  frame(): void {
    const root = this.root;
    if (!root) return;
    root.updateWorldMatrix(true, false);
    this.object.matrix.multiplyMatrices(root.matrixWorld, _m.makeTranslation(this.origin));
    this.object.matrixWorldNeedsUpdate = true;
    const scale = _scale.setFromMatrixScale(this.object.matrix).x;
    if (scale === this.worldScale) return;
    this.worldScale = scale;
    for (const p of this.shown.values()) this.sizeLabel(p);
  }

  dispose(): void {
    for (const p of [...this.shown.values(), ...this.free]) p.dispose();
    this.shown.clear();
    this.free.length = 0;
    this.sphere.dispose();
    this.cone.dispose();
    this.object.removeFromParent();
    this.object.clear();
  }

  private remove(id: number): void {
    const p = this.shown.get(id);
    if (!p) return;
    this.shown.delete(id);
    this.object.remove(p.group);
    p.state = null;
    this.free.push(p);
  }

  private show(id: number, state: PresenceState): void {
    let p = this.shown.get(id);
    if (!p) {
      p = this.free.pop() ?? new ParticipantObjects(this.sphere, this.cone, this.canvasFactory);
      p.labelKey = ''; // a reused label is redrawn for its new participant
      this.shown.set(id, p);
      this.object.add(p.group);
    }
    p.state = state;
    const { user, cursor, ray, head, liveStroke } = state;
    p.material.color.set(user.colour);
    p.lineMaterial.color.set(user.colour);
    const d = this.diagonal;
    const o = this.origin;

    p.cursor.visible = !!cursor;
    if (cursor) {
      p.cursor.position.fromArray(cursor.point).sub(o);
      p.cursor.scale.setScalar(CURSOR_RADIUS * d);
    }

    p.head.visible = !!head;
    if (head) {
      p.head.position.fromArray(head.position).sub(o);
      p.head.quaternion.fromArray(head.orientation);
      p.head.scale.setScalar(HEAD_LENGTH * d);
    }

    p.ray.visible = !!ray;
    if (ray) {
      const positions = p.ray.geometry.getAttribute('position') as BufferAttribute;
      _a.fromArray(ray.origin).sub(o);
      _b.fromArray(ray.direction).multiplyScalar(ray.length).add(_a);
      positions.setXYZ(0, _a.x, _a.y, _a.z);
      positions.setXYZ(1, _b.x, _b.y, _b.z);
      positions.needsUpdate = true;
    }

    p.stroke.visible = !!liveStroke && liveStroke.points.length >= 6;
    if (liveStroke) {
      p.strokeMaterial.color.set(liveStroke.colour);
      const positions = p.stroke.geometry.getAttribute('position') as BufferAttribute;
      const pts = liveStroke.points;
      const n = Math.min(pts.length / 3, MAX_LIVE_POINTS);
      const array = positions.array as Float32Array;
      for (let i = 0; i < n; i++) {
        array[3 * i] = pts[3 * i] - o.x;
        array[3 * i + 1] = pts[3 * i + 1] - o.y;
        array[3 * i + 2] = pts[3 * i + 2] - o.z;
      }
      positions.clearUpdateRanges();
      positions.addUpdateRange(0, 3 * n);
      positions.needsUpdate = true;
      p.stroke.geometry.setDrawRange(0, n);
    }

    // The name stands over what they point at, else over their head; nowhere without either.
    const anchor = cursor ? p.cursor : head ? p.head : null;
    p.label.visible = !!anchor;
    if (anchor) p.label.position.copy(anchor.position);
    p.drawLabel(user.name, user.colour);
    this.sizeLabel(p);
  }

  /** Label size on screen: the sprite's world scale divided out (the model's scale is the group's). */
  private sizeLabel(p: ParticipantObjects): void {
    const s = Number.isFinite(this.worldScale) && this.worldScale > 0 ? this.worldScale : 1;
    p.label.scale.set((LABEL_HEIGHT * p.labelAspect) / s, LABEL_HEIGHT / s, 1);
  }
}
