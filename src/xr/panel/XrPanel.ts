/**
 * The in-scene XR panel: rows of buttons drawn into a canvas texture on a plane, a banner strip and a
 * round menu button that summons and dismisses the body. Operated by a ray + select (HoloLens 2 air tap)
 * through {@link XrPanel.hitTest} and {@link XrPanel.press}, and by poking with a jointed fingertip through
 * {@link XrPanel.pokeTest} (with {@link PokeGate} for the hysteresis).
 *
 * Frame: `object` is the panel's root; its local x is right, y up, and the face looks along local +z. The
 * body's top edge is at y = 0 and it hangs below; banner and menu button sit above it. Lengths are metres
 * (options below); the lead places and orients `object` in the world (it may be moved, rotated, scaled).
 *
 * Drawing happens only when something changed: state changes mark the texture dirty and {@link XrPanel.update}
 * redraws at most once per call; a press redraws at once so its highlight shows in the frame of the press.
 * Without a canvas (Node) nothing is drawn but layout, state and hit testing all work.
 */
import {
  CanvasTexture,
  CircleGeometry,
  Color,
  FrontSide,
  Group,
  Matrix3,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  type Object3D,
  PlaneGeometry,
  type Ray,
  SRGBColorSpace,
  Vector3,
} from 'three';
import {
  type CanvasFactory,
  defaultCanvasFactory,
  drawBanner,
  drawBody,
  drawMenuButton,
  type PanelCanvas,
  type PanelContext,
  THEME,
} from './draw';
import {
  DEFAULT_LAYOUT,
  type ItemSlot,
  inRect,
  layoutPanel,
  type PanelLayout,
  type PanelLayoutOptions,
  type PanelRow,
  slotAt,
} from './layout';

export type { PanelItem, PanelItemKind, PanelRow } from './layout';

/** The id the menu button reports (hit tests, hover, press, onPress). */
export const MENU_BUTTON_ID = 'xr-menu';

/**
 * Poke zone, metres, measured from the panel face to the fingertip joint's centre along the face normal:
 * a poke touches from {@link POKE_FRONT_M} in front (about the fingertip's radius: the skin meets the face) to
 * {@link POKE_BEHIND_M} behind (a quick jab moves ~2 cm in a 60 Hz frame and must not skip the zone).
 */
export const POKE_FRONT_M = 0.008;
export const POKE_BEHIND_M = 0.025;
/** A poke re-arms only once the fingertip is this far in front again, or off the panel. */
export const POKE_REARM_M = 0.02;

export type PanelPart = 'body' | 'banner' | 'menu';

export interface PanelHit {
  /** The item under the ray or fingertip; null between items, on labels, on the banner. */
  itemId: string | null;
  /** Ray hits: world distance along the ray. Poke tests: signed world distance to the face (+ in front). */
  distance: number;
  /** World point on the panel face. */
  point: Vector3;
  part: PanelPart | null;
}

export function createPanelHit(): PanelHit {
  return { itemId: null, distance: 0, point: new Vector3(), part: null };
}

export interface ItemState {
  active?: boolean;
  disabled?: boolean;
  label?: string;
}

export interface XrPanelOptions extends Partial<PanelLayoutOptions> {
  /**
   * Texture density, texels per metre. 3000 (0.33 mm a texel: ~1.5 HoloLens 2 display pixels at 0.6 m,
   * where a display pixel is ~0.22 mm) keeps 20–32 px type crisp; a 0.34 m panel is 1020 texels wide.
   */
  texelsPerMetre?: number;
  /** Item text size in canvas pixels (row labels are 80 %, never under 20). */
  fontPx?: number;
  /** How long the yellow press flash lasts, ms. */
  pressFlashMs?: number;
  /** Extra angular pick radius of the small menu button, radians (it grows with distance). */
  pickAngle?: number;
  renderOrder?: number;
  createCanvas?: CanvasFactory;
}

interface Surface {
  canvas: PanelCanvas | null;
  ctx: PanelContext | null;
  texture: CanvasTexture<PanelCanvas> | null;
  material: MeshBasicMaterial;
}

const _inverse = new Matrix4();
const _normalMatrix = new Matrix3();
const _normal = new Vector3();
const _origin = new Vector3();
const _point = new Vector3();
const _local = new Vector3();

export class XrPanel {
  /** Add this to the scene; move, rotate or scale it to place the panel. */
  readonly object = new Group();
  /** Called after a press was accepted (an enabled, pressable item; the menu button after it toggled). */
  onPress: (itemId: string) => void = () => {};

  private layout: PanelLayout;
  private slotById = new Map<string, ItemSlot>();
  private readonly layoutOptions: PanelLayoutOptions;
  private readonly texelsPerMetre: number;
  private readonly fontPx: number;
  private readonly pressFlashMs: number;
  private readonly pickAngle: number;
  private readonly createCanvas: CanvasFactory;

  private readonly body: Mesh;
  private readonly banner: Mesh;
  private readonly menu: Mesh;
  private readonly geometries = { plane: new PlaneGeometry(1, 1), circle: new CircleGeometry(1, 48) };
  private bodySurface: Surface;
  private readonly bannerSurface: Surface;
  private readonly menuSurface: Surface;
  private static readonly MENU_TEXELS = 128;

  private open = true;
  private bannerText = '';
  private bannerColor: string = THEME.text;
  private readonly hover = new Map<number, string | null>();
  private pressedId: string | null = null;
  private pressedUntil = 0;
  private bodyDirty = true;
  private bannerDirty = true;
  private menuDirty = true;
  private bodyRedraws = 0;
  private readonly drawState = { isHovered: (id: string) => this.isHovered(id), pressedId: null as string | null };

  constructor(rows: PanelRow[], options: XrPanelOptions = {}) {
    const { texelsPerMetre, fontPx, pressFlashMs, pickAngle, renderOrder, createCanvas, ...layout } = options;
    this.layoutOptions = { ...DEFAULT_LAYOUT, ...layout };
    this.texelsPerMetre = texelsPerMetre ?? 3000;
    this.fontPx = Math.max(20, fontPx ?? 30);
    this.pressFlashMs = pressFlashMs ?? 180;
    this.pickAngle = pickAngle ?? 0.02;
    this.createCanvas = createCanvas ?? defaultCanvasFactory;
    this.layout = layoutPanel(rows, this.layoutOptions);
    this.indexSlots();

    const o = this.layoutOptions;
    const order = renderOrder ?? 20;
    this.bodySurface = this.makeSurface(this.bodyPixels().w, this.bodyPixels().h, THEME.background);
    this.bannerSurface = this.makeSurface(
      Math.round(o.width * this.texelsPerMetre),
      Math.round(o.bannerHeight * this.texelsPerMetre),
      THEME.banner,
    );
    this.menuSurface = this.makeSurface(XrPanel.MENU_TEXELS, XrPanel.MENU_TEXELS, THEME.button);
    this.body = this.makeMesh(this.geometries.plane, this.bodySurface, order, 'xr-panel-body');
    this.banner = this.makeMesh(this.geometries.plane, this.bannerSurface, order, 'xr-panel-banner');
    this.menu = this.makeMesh(this.geometries.circle, this.menuSurface, order + 1, 'xr-panel-menu');
    this.object.name = 'xr-panel';
    this.object.add(this.body, this.banner, this.menu);
    this.placeMeshes();
  }

  get isOpen(): boolean {
    return this.open;
  }

  /** Body repaints so far (also counted without a canvas), for tests and diagnostics. */
  get redrawCount(): number {
    return this.bodyRedraws;
  }

  /**
   * Replaces the rows (the layer rows change). Allocates; not per frame. Items whose id persists keep their
   * active/disabled state; labels come from the new rows.
   */
  setRows(rows: PanelRow[]): void {
    this.layout = layoutPanel(rows, this.layoutOptions, this.slotById);
    this.indexSlots();
    const { w, h } = this.bodyPixels();
    const canvas = this.bodySurface.canvas;
    if (canvas && (canvas.width !== w || canvas.height !== h)) {
      // A texture's GPU storage has a fixed size: a new size needs a new texture.
      this.bodySurface.texture?.dispose();
      const next = this.makeSurface(w, h, THEME.background);
      this.bodySurface.material.dispose();
      this.bodySurface = next;
      this.body.material = next.material;
    }
    this.placeMeshes();
    this.bodyDirty = true;
  }

  setItemState(id: string, state: ItemState): void {
    const slot = this.slotById.get(id);
    if (!slot) return;
    let changed = false;
    if (state.active !== undefined && state.active !== slot.active) {
      slot.active = state.active;
      changed = true;
    }
    if (state.disabled !== undefined && state.disabled !== slot.disabled) {
      slot.disabled = state.disabled;
      changed = true;
    }
    if (state.label !== undefined && state.label !== slot.label) {
      slot.label = state.label;
      changed = true;
    }
    if (changed) this.bodyDirty = true;
  }

  /** The banner: current mode and brush, in the mode's colour (the cursor's red / green / white). */
  setBanner(text: string, colorCss: string): void {
    if (text === this.bannerText && colorCss === this.bannerColor) return;
    this.bannerText = text;
    this.bannerColor = colorCss;
    this.bannerDirty = true;
  }

  /** What `sourceKey`'s ray (or fingertip) is over; null for nothing. Cheap when unchanged (call every frame). */
  setHover(sourceKey: number, itemId: string | null): void {
    const before = this.hover.get(sourceKey) ?? null;
    if (before === itemId) return;
    // No hover: forget the key (sources come and go; Vision Pro makes a new one per pinch).
    if (itemId === null) this.hover.delete(sourceKey);
    else this.hover.set(sourceKey, itemId);
    if (before === MENU_BUTTON_ID || itemId === MENU_BUTTON_ID) this.menuDirty = true;
    if ((before !== null && before !== MENU_BUTTON_ID) || (itemId !== null && itemId !== MENU_BUTTON_ID))
      this.bodyDirty = true;
  }

  /**
   * Presses an item: draws its yellow flash now (so it shows in this frame's render) and calls onPress.
   * The menu button toggles the body first (onPress then gets MENU_BUTTON_ID: don't toggle again). Returns
   * false (and does nothing) for disabled, read-only, unknown or hidden items. `nowMs` is on update()'s clock.
   */
  press(itemId: string, nowMs: number = performance.now()): boolean {
    if (itemId === MENU_BUTTON_ID) {
      this.setOpen(!this.open);
      this.flash(itemId, nowMs);
      this.redrawMenu();
      // Summoned: the body shows its current state in this frame too.
      if (this.open && this.bodyDirty) this.redrawBody();
      this.onPress(itemId);
      return true;
    }
    const slot = this.slotById.get(itemId);
    if (!slot || !this.open || slot.disabled || slot.kind === 'label') return false;
    this.flash(itemId, nowMs);
    this.redrawBody();
    this.onPress(itemId);
    return true;
  }

  /** Once per frame: ends an expired press flash and redraws what changed (at most once each). */
  update(nowMs: number = performance.now()): void {
    if (this.pressedId !== null && nowMs >= this.pressedUntil) {
      if (this.pressedId === MENU_BUTTON_ID) this.menuDirty = true;
      else this.bodyDirty = true;
      this.pressedId = null;
    }
    // A dismissed body waits: it redraws when summoned (setOpen marks it).
    if (this.bodyDirty && this.open) this.redrawBody();
    if (this.bannerDirty) this.redrawBanner();
    if (this.menuDirty) this.redrawMenu();
  }

  /** Summons or dismisses the body. Dismissed, it is invisible and not hit-testable; banner and menu stay. */
  setOpen(open: boolean): void {
    if (open === this.open) return;
    this.open = open;
    this.body.visible = open;
    this.menuDirty = true;
    if (open) this.bodyDirty = true;
  }

  /**
   * A world ray against the body (when open) and the banner, from the front only. True when the ray meets
   * them inside their rectangles (a ray on the panel must block strokes); `out.itemId` is the pressable item
   * there, or null. Allocation-free. The menu button has its own {@link hitTestMenuButton}.
   */
  hitTest(ray: Ray, out: PanelHit): boolean {
    if (!this.object.visible || !this.intersectFace(ray, out)) return false;
    const l = this.layout;
    if (this.open && inRect(l.body, _local.x, _local.y)) {
      out.part = 'body';
      out.itemId = this.pressableAt(_local.x, _local.y);
      return true;
    }
    if (inRect(l.banner, _local.x, _local.y)) {
      out.part = 'banner';
      out.itemId = null;
      return true;
    }
    return false;
  }

  /** A world ray against the round menu button (with a small angular margin); `out.itemId` is MENU_BUTTON_ID. */
  hitTestMenuButton(ray: Ray, out: PanelHit): boolean {
    if (!this.object.visible || !this.intersectFace(ray, out)) return false;
    const m = this.layout.menu;
    const dx = _local.x - m.x;
    const dy = _local.y - m.y;
    // The margin is angular (in world units), the radius is in panel units: compare in panel units.
    const r = m.r + (out.distance * Math.tan(this.pickAngle)) / this.worldPerPanelUnit();
    if (dx * dx + dy * dy > r * r) return false;
    out.part = 'menu';
    out.itemId = MENU_BUTTON_ID;
    return true;
  }

  /**
   * A jointed fingertip (world) against the body's items and the menu button. Stateless: true when the fingertip
   * is over a pressable item (or the menu button) and between {@link POKE_FRONT_M} in front of the face and
   * {@link POKE_BEHIND_M} behind it. Even when false, `out` holds the signed distance and the item laterally under
   * the fingertip (part null when off the panel), which is what {@link PokeGate}'s hysteresis needs.
   */
  pokeTest(fingertipWorld: Vector3, out: PanelHit): boolean {
    out.itemId = null;
    out.part = null;
    if (!this.object.visible) return false;
    this.refreshFrame();
    const d = _point.copy(fingertipWorld).sub(_origin).dot(_normal);
    out.distance = d;
    out.point.copy(fingertipWorld).addScaledVector(_normal, -d);
    _local.copy(fingertipWorld).applyMatrix4(_inverse);
    const l = this.layout;
    const m = l.menu;
    const dx = _local.x - m.x;
    const dy = _local.y - m.y;
    if (dx * dx + dy * dy <= m.r * m.r) {
      out.part = 'menu';
      out.itemId = MENU_BUTTON_ID;
    } else if (this.open && inRect(l.body, _local.x, _local.y)) {
      out.part = 'body';
      out.itemId = this.pressableAt(_local.x, _local.y);
    } else if (inRect(l.banner, _local.x, _local.y)) {
      out.part = 'banner';
    }
    return out.itemId !== null && d <= POKE_FRONT_M && d >= -POKE_BEHIND_M;
  }

  /** QA: every item with its world centre. Allocates. */
  items(): {
    id: string;
    label: string;
    position: [number, number, number];
    active: boolean;
    disabled: boolean;
    visible: boolean;
  }[] {
    this.object.updateWorldMatrix(true, false);
    const visible = this.open && this.isShown();
    return this.layout.slots.map((s) => {
      const p = new Vector3((s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, 0).applyMatrix4(this.object.matrixWorld);
      return { id: s.id, label: s.label, position: [p.x, p.y, p.z], active: s.active, disabled: s.disabled, visible };
    });
  }

  /** QA: the menu button's world centre. */
  menuButtonPosition(): [number, number, number] {
    this.object.updateWorldMatrix(true, false);
    const m = this.layout.menu;
    const p = new Vector3(m.x, m.y, 0).applyMatrix4(this.object.matrixWorld);
    return [p.x, p.y, p.z];
  }

  /** Panel size in its own metres: the body (changes with the rows) and the overall width with the menu button. */
  size(): { width: number; bodyHeight: number } {
    const l = this.layout;
    return { width: l.body.x1 - l.menu.x + l.menu.r, bodyHeight: l.body.y1 - l.body.y0 };
  }

  dispose(): void {
    for (const s of [this.bodySurface, this.bannerSurface, this.menuSurface]) {
      s.texture?.dispose();
      s.material.dispose();
    }
    this.geometries.plane.dispose();
    this.geometries.circle.dispose();
    this.object.removeFromParent();
  }

  // ——— internals ———

  private indexSlots(): void {
    this.slotById = new Map(this.layout.slots.map((s) => [s.id, s]));
    if (this.pressedId !== null && this.pressedId !== MENU_BUTTON_ID && !this.slotById.has(this.pressedId))
      this.pressedId = null;
  }

  private bodyPixels(): { w: number; h: number } {
    const b = this.layout.body;
    return {
      w: Math.max(1, Math.round((b.x1 - b.x0) * this.texelsPerMetre)),
      h: Math.max(1, Math.round((b.y1 - b.y0) * this.texelsPerMetre)),
    };
  }

  private makeSurface(width: number, height: number, fallback: string): Surface {
    const canvas = this.createCanvas(width, height);
    const ctx = (canvas?.getContext('2d') ?? null) as PanelContext | null;
    let texture: CanvasTexture<PanelCanvas> | null = null;
    if (canvas && ctx) {
      texture = new CanvasTexture(canvas);
      texture.colorSpace = SRGBColorSpace;
      texture.anisotropy = 4;
    }
    const material = new MeshBasicMaterial({
      map: texture,
      // Without a canvas the plane still shows the panel's tint.
      color: texture ? new Color(0xffffff) : new Color(fallback),
      side: FrontSide,
      toneMapped: false,
      depthTest: true,
      depthWrite: true,
      // Pulled towards the viewer so it never z-fights with a model surface it touches.
      polygonOffset: true,
      polygonOffsetFactor: -2,
      polygonOffsetUnits: -4,
    });
    return { canvas: texture ? canvas : null, ctx: texture ? ctx : null, texture, material };
  }

  private makeMesh(geometry: PlaneGeometry | CircleGeometry, surface: Surface, order: number, name: string): Mesh {
    const mesh = new Mesh(geometry, surface.material);
    // Drawn after the model (renderOrder) with depth test on: the model may hide it, never half of it.
    mesh.renderOrder = order;
    mesh.name = name;
    // Panel hits go through hitTest, not the scene raycaster.
    mesh.raycast = () => {};
    return mesh;
  }

  private placeMeshes(): void {
    const { body, banner, menu } = this.layout;
    this.body.scale.set(body.x1 - body.x0, body.y1 - body.y0, 1);
    this.body.position.set((body.x0 + body.x1) / 2, (body.y0 + body.y1) / 2, 0);
    this.banner.scale.set(banner.x1 - banner.x0, banner.y1 - banner.y0, 1);
    this.banner.position.set((banner.x0 + banner.x1) / 2, (banner.y0 + banner.y1) / 2, 0);
    this.menu.scale.setScalar(menu.r);
    this.menu.position.set(menu.x, menu.y, 0);
  }

  private isShown(): boolean {
    for (let o: Object3D | null = this.object; o; o = o.parent) if (!o.visible) return false;
    return true;
  }

  private isHovered(id: string): boolean {
    for (const v of this.hover.values()) if (v === id) return true;
    return false;
  }

  private pressableAt(x: number, y: number): string | null {
    const slot = slotAt(this.layout, x, y);
    return slot && slot.kind !== 'label' ? slot.id : null;
  }

  private flash(itemId: string, nowMs: number): void {
    // A flash still showing elsewhere ends now.
    const before = this.pressedId;
    if (before === MENU_BUTTON_ID && itemId !== MENU_BUTTON_ID) this.menuDirty = true;
    else if (before !== null && before !== MENU_BUTTON_ID && before !== itemId) this.bodyDirty = true;
    this.pressedId = itemId;
    this.pressedUntil = nowMs + this.pressFlashMs;
  }

  /** World plane of the face and the inverse of the panel's world matrix; allocation-free. */
  private refreshFrame(): void {
    this.object.updateWorldMatrix(true, false);
    const m = this.object.matrixWorld;
    _inverse.copy(m).invert();
    _normal.set(0, 0, 1).applyMatrix3(_normalMatrix.getNormalMatrix(m)).normalize();
    _origin.setFromMatrixPosition(m);
  }

  /** Ray against the face plane from the front; sets out.distance, out.point and `_local` (panel units). */
  private intersectFace(ray: Ray, out: PanelHit): boolean {
    this.refreshFrame();
    const denom = _normal.dot(ray.direction);
    if (denom > -1e-9) return false; // parallel, or from behind
    const t = _point.copy(_origin).sub(ray.origin).dot(_normal) / denom;
    if (t < 0) return false;
    ray.at(t, out.point);
    out.distance = t;
    _local.copy(out.point).applyMatrix4(_inverse);
    return true;
  }

  private worldPerPanelUnit(): number {
    // Uniform scale assumed for the margin; the x column's length is the scale.
    const e = this.object.matrixWorld.elements;
    return Math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) || 1;
  }

  private redrawBody(): void {
    this.bodyDirty = false;
    this.bodyRedraws++;
    const s = this.bodySurface;
    if (!s.ctx || !s.canvas || !s.texture) return;
    const b = this.layout.body;
    this.drawState.pressedId = this.pressedId;
    drawBody(
      s.ctx,
      this.layout,
      { sx: s.canvas.width / (b.x1 - b.x0), sy: s.canvas.height / (b.y1 - b.y0), fontPx: this.fontPx },
      this.drawState,
    );
    s.texture.needsUpdate = true;
  }

  private redrawBanner(): void {
    this.bannerDirty = false;
    const s = this.bannerSurface;
    if (!s.ctx || !s.canvas || !s.texture) return;
    drawBanner(s.ctx, s.canvas.width, s.canvas.height, this.bannerText, this.bannerColor);
    s.texture.needsUpdate = true;
  }

  private redrawMenu(): void {
    this.menuDirty = false;
    const s = this.menuSurface;
    if (!s.ctx || !s.canvas || !s.texture) return;
    drawMenuButton(s.ctx, s.canvas.width, this.open, this.isHovered(MENU_BUTTON_ID), this.pressedId === MENU_BUTTON_ID);
    s.texture.needsUpdate = true;
  }
}

/**
 * Poke hysteresis per input source over {@link XrPanel.pokeTest}: a fingertip presses once when it enters the
 * poke zone over an item, and presses again only after it has been {@link POKE_REARM_M} in front of the face or
 * off the panel. Sliding along the face, or pushing through it and back, presses nothing more.
 */
export class PokeGate {
  private readonly armed = new Map<number, boolean>();

  /** Runs the poke test and returns the item to press this frame, or null. The caller presses it (and pulses). */
  update(sourceKey: number, panel: XrPanel, fingertipWorld: Vector3, out: PanelHit): string | null {
    const touching = panel.pokeTest(fingertipWorld, out);
    if (out.part === null || out.distance > POKE_REARM_M) {
      this.armed.set(sourceKey, true);
      return null;
    }
    if (touching && this.armed.get(sourceKey) === true) {
      this.armed.set(sourceKey, false);
      return out.itemId;
    }
    return null;
  }

  /** The source went away (hand lost): it must approach from the front again. */
  reset(sourceKey: number): void {
    this.armed.delete(sourceKey);
  }
}
