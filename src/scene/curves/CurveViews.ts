import {
  BufferGeometry,
  Color,
  Float32BufferAttribute,
  Group,
  type Material,
  Points,
  PointsMaterial,
  type WebGLProgramParametersWithUniforms,
} from 'three';
import { Line2 } from 'three/addons/lines/Line2.js';
import { LineGeometry } from 'three/addons/lines/LineGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import type { DrawingDocument } from '../../core/document/DrawingDocument';
import type { CurveId } from '../../core/document/ids';
import type { CurveRecord } from '../../core/document/records';
import { KEY_STRIDE } from '../../core/vectorize/types';
import { type BatchedCurve, type CurveBatch, CurveBatches } from './CurveBatches';

/**
 * Vertices are pulled towards the camera by this fraction of their view distance: curves lie exactly on
 * the surface, and without a bias they would z-fight with it. Pulling along the view ray moves a point in
 * depth only (its screen position stays), and a fraction of the distance keeps the bias the same on screen
 * at every zoom and model scale.
 */
const LINE_DEPTH_BIAS = 0.003;
/** Handles sit a little in front of their line. */
const HANDLE_DEPTH_BIAS = 0.006;
/** A hovered curve is drawn this much wider, CSS pixels. */
const HOVER_EXTRA_WIDTH = 2.5;
/** A heat-map overlay is drawn this much wider, CSS pixels, so that its colours read over the stroke's paint. */
const OVERLAY_EXTRA_WIDTH = 1.5;
/** Handle diameter, CSS pixels. */
const HANDLE_SIZE = 11;
const SELECTED_KEY_COLOR = new Color(0xffd400);
const HANDLE_COLOR = new Color(0xffffff);
/** The Tapline being drawn: the vector cursor's green. */
const DRAFT_COLOR = 0x22dd55;

/** Curves for display, in model space (the group is a child of the model's root). */
interface CurveView extends BatchedCurve {
  /** Its own line, only while it is hovered or selected (it changes often then); else it is drawn in `batch`. */
  line: Line2 | null;
  material: LineMaterial | null;
  batch: CurveBatch | null;
}

/** A curve drawn with per-vertex colours (the tuning heat map) in place of its own line. */
interface CurveOverlay {
  line: Line2 | null;
  material: LineMaterial;
  /** sRGB 0..1, stride 3, one per vertex, as given (QA reads them back). */
  colors: Float32Array;
  /** A preview's points (model space); null: the curve's own, until the curve changes. */
  points: Float64Array | null;
}

/** sRGB → linear for vertex colours (three's colour management treats attributes as linear). */
const SCRATCH_COLOR = new Color();

function withViewDepthBias(
  material: Material,
  bias: number,
  inject: (shader: WebGLProgramParametersWithUniforms) => void,
): void {
  material.onBeforeCompile = inject;
  material.customProgramCacheKey = () => `d2v-depth-bias-${bias}`;
}

/**
 * Draws the document's curves with three.js's screen-space lines (LineMaterial): crisp at any zoom
 * and model scale, width in CSS pixels. Plain curves are merged per layer and drawn width into a few
 * LineSegments2 with per-vertex colours ({@link CurveBatches}: thousands of curves are a few dozen draw calls,
 * built over several tasks when they arrive at once); the hovered and the selected curve have a Line2 of their
 * own (the hovered one over its batch's line, the selected one out of its batch), so that hovering and dragging
 * keys rebuild no batch. The selected curve shows its key points as handles; a Tapline in
 * progress shows as a draft; live tuning's preview or heat map draws a curve with per-vertex colours in place of its
 * line ({@link CurveViews.setOverlay}). Follows the document through its change events; holds no state of its own
 * besides the view objects, the selection it is told, and the draft.
 *
 * Positions are stored relative to `origin` (the model's centre) before they become float32, so scans with
 * georeferenced coordinates far from zero keep sub-millimetre placement.
 */
export class CurveViews {
  readonly group = new Group();
  private readonly views = new Map<CurveId, CurveView>();
  private readonly handles: Points;
  private readonly handleMaterial: PointsMaterial;
  private readonly draftMaterial: LineMaterial;
  private draft: Line2 | null = null;
  private readonly draftHandles: Points;
  private selected: { id: CurveId; key: number | null } | null = null;
  private hovered: CurveId | null = null;
  /** The eraser preview's lines, and the curves they stand in for (hidden meanwhile). */
  private readonly previewLines: Line2[] = [];
  private readonly previewed = new Set<CurveId>();
  /** Curves hidden by the view alone (study mode's reference curve), the document unchanged. */
  private readonly hidden = new Set<CurveId>();
  private readonly overlays = new Map<CurveId, CurveOverlay>();
  private readonly previewMaterials: LineMaterial[] = [];
  private readonly batches: CurveBatches;
  private readonly unsubscribe: () => void;
  private width = 1;
  private height = 1;
  private pixelRatio = 1;

  constructor(
    private readonly doc: DrawingDocument,
    private readonly origin: readonly [number, number, number],
    private readonly requestRender: () => void,
  ) {
    this.group.name = 'curves';
    this.group.position.set(origin[0], origin[1], origin[2]);
    this.handleMaterial = handleMaterial();
    this.handles = new Points(new BufferGeometry(), this.handleMaterial);
    this.handles.renderOrder = 3;
    this.handles.frustumCulled = false;
    this.draftMaterial = lineMaterial(DRAFT_COLOR, 3);
    this.draftHandles = new Points(new BufferGeometry(), handleMaterial());
    this.draftHandles.renderOrder = 3;
    this.draftHandles.frustumCulled = false;
    this.group.add(this.handles, this.draftHandles);
    this.batches = new CurveBatches(
      this.views,
      origin,
      this.group,
      (material) => this.configure(material),
      requestRender,
      (id) => doc.getLayer(id)?.visible === true,
    );
    this.unsubscribe = doc.subscribe((diff) => {
      for (const id of Object.keys(diff.removed)) if (id.startsWith('curve:')) this.drop(id as CurveId);
      let layersChanged = false;
      for (const r of Object.values(diff.added)) if (r.typeName === 'curve') this.show(r);
      for (const [, to] of Object.values(diff.updated)) {
        if (to.typeName === 'curve') this.show(to);
        else if (to.typeName === 'layer') layersChanged = true;
      }
      if (layersChanged) this.batches.refreshLayers();
      if (layersChanged || Object.keys(diff.removed).length) this.refreshVisibility();
      this.refreshHandles();
    });
    for (const curve of doc.getCurves()) this.show(curve);
    this.refreshHandles();
  }

  /** The drawing buffer size in CSS pixels and its pixel ratio (LineMaterial needs it for pixel widths). */
  setViewport(width: number, height: number, pixelRatio: number): void {
    if (width === this.width && height === this.height && pixelRatio === this.pixelRatio) return;
    this.width = width;
    this.height = height;
    this.pixelRatio = pixelRatio;
    const materials = [
      ...[...this.views.values()].map((v) => v.material),
      ...[...this.overlays.values()].map((o) => o.material),
      ...[...this.batches.all()].map((b) => b.material),
      ...this.previewMaterials,
    ];
    for (const material of materials) material?.resolution.set(width * pixelRatio, height * pixelRatio);
    this.draftMaterial.resolution.set(width * pixelRatio, height * pixelRatio);
    this.handleMaterial.size = HANDLE_SIZE * pixelRatio;
    (this.draftHandles.material as PointsMaterial).size = HANDLE_SIZE * pixelRatio;
  }

  /** Shows the key points of `id` as handles (`key` highlighted), or none. */
  setSelection(id: CurveId | null, key: number | null = null): void {
    const previous = this.selected?.id ?? null;
    this.selected = id ? { id, key } : null;
    if (previous !== id) {
      this.restyle(previous);
      this.restyle(id);
    }
    this.refreshHandles();
  }

  /** Highlights the curve under the cursor (a tap would select it): drawn a little wider. */
  setHover(id: CurveId | null): void {
    if (id === this.hovered) return;
    const previous = this.hovered;
    this.hovered = id;
    this.restyle(previous);
    this.restyle(id);
    this.requestRender();
  }

  /** Highlights the curves selected together (Shift/Ctrl+tap): drawn wider, like the hovered one. */
  setGroup(ids: readonly CurveId[]): void {
    const before = [...this.grouped];
    this.grouped = new Set(ids);
    for (const id of before) this.restyle(id);
    for (const id of ids) this.restyle(id);
    this.requestRender();
  }

  private grouped = new Set<CurveId>();

  private restyle(id: CurveId | null): void {
    const view = id ? this.views.get(id) : undefined;
    if (view) this.place(view, false);
    const overlay = id ? this.overlays.get(id) : undefined;
    if (overlay && view) overlay.material.linewidth = this.widthOf(view.record) + OVERLAY_EXTRA_WIDTH;
  }

  /**
   * Draws curve `id` with per-vertex sRGB colours (0..1, stride 3, one per vertex) in place of its line: over
   * `points` (a preview, model space xyz), or with null over its own points until the curve changes. Null
   * `colors` removes the overlay. Colours are converted once here, never per frame.
   */
  setOverlay(id: CurveId, points: Float64Array | null, colors: Float32Array | null): void {
    this.dropOverlay(id);
    const view = this.views.get(id);
    if (!colors || !view) {
      this.refreshVisibility();
      return;
    }
    const source = points ?? view.record.points;
    const width = this.widthOf(view.record) + OVERLAY_EXTRA_WIDTH;
    const material = new LineMaterial({ color: 0xffffff, linewidth: width, vertexColors: true });
    this.configure(material);
    const overlay: CurveOverlay = { line: null, material, colors, points };
    const n = source.length / 3;
    if (n >= 2 && colors.length >= n * 3) {
      const linear = new Float32Array(n * 3);
      for (let i = 0; i < n; i++) {
        SCRATCH_COLOR.setRGB(colors[i * 3], colors[i * 3 + 1], colors[i * 3 + 2], 'srgb');
        linear[i * 3] = SCRATCH_COLOR.r;
        linear[i * 3 + 1] = SCRATCH_COLOR.g;
        linear[i * 3 + 2] = SCRATCH_COLOR.b;
      }
      const geometry = new LineGeometry();
      geometry.setPositions(this.relative(source, 3));
      geometry.setColors(linear);
      overlay.line = new Line2(geometry, material);
      overlay.line.renderOrder = 1;
      overlay.line.name = `${id}:overlay`;
      this.group.add(overlay.line);
    }
    this.overlays.set(id, overlay);
    this.refreshVisibility();
  }

  /** Removes every overlay: the curves show as the document has them. */
  clearOverlays(): void {
    for (const id of [...this.overlays.keys()]) this.dropOverlay(id);
    this.refreshVisibility();
  }

  /**
   * `count` colours sampled evenly along what curve `id` shows (sRGB 0..255): its overlay's vertex colours,
   * else its own colour; null when there is no such curve. For the QA handle.
   */
  sampledColors(id: CurveId, count = 5): [number, number, number][] | null {
    const view = this.views.get(id);
    if (!view) return null;
    const overlay = this.overlays.get(id);
    const byte = (c: number) => Math.round(Math.min(1, Math.max(0, c)) * 255);
    if (!overlay) return [[byte(view.record.color[0]), byte(view.record.color[1]), byte(view.record.color[2])]];
    const n = overlay.colors.length / 3;
    const m = Math.min(count, n);
    const out: [number, number, number][] = [];
    for (let s = 0; s < m; s++) {
      const i = m > 1 ? Math.round((s * (n - 1)) / (m - 1)) : 0;
      out.push([byte(overlay.colors[i * 3]), byte(overlay.colors[i * 3 + 1]), byte(overlay.colors[i * 3 + 2])]);
    }
    return out;
  }

  private dropOverlay(id: CurveId): void {
    const overlay = this.overlays.get(id);
    if (!overlay) return;
    if (overlay.line) {
      this.group.remove(overlay.line);
      overlay.line.geometry.dispose();
    }
    overlay.material.dispose();
    this.overlays.delete(id);
    this.requestRender();
  }

  private widthOf(record: CurveRecord): number {
    const wider = record.id === this.hovered || this.grouped.has(record.id);
    return record.width + (wider ? HOVER_EXTRA_WIDTH : 0);
  }

  /**
   * The vector eraser's live preview: each curve in `kept` shows only those polylines (model space, xyz)
   * in its own colour and width, instead of its line; null shows every curve as the document has it.
   */
  setErasePreview(kept: ReadonlyMap<CurveId, readonly Float64Array[]> | null): void {
    for (const line of this.previewLines) {
      this.group.remove(line);
      line.geometry.dispose();
    }
    this.previewLines.length = 0;
    for (const material of this.previewMaterials) material.dispose();
    this.previewMaterials.length = 0;
    this.previewed.clear();
    for (const [id, pieces] of kept ?? []) {
      const view = this.views.get(id);
      if (!view) continue;
      this.previewed.add(id);
      if (pieces.length === 0) continue;
      const material = this.curveMaterial(view.record);
      this.previewMaterials.push(material);
      for (const piece of pieces) {
        const geometry = new LineGeometry();
        geometry.setPositions(this.relative(piece, 3));
        const line = new Line2(geometry, material);
        line.renderOrder = 1;
        this.previewLines.push(line);
        this.group.add(line);
      }
    }
    this.refreshVisibility();
  }

  /** Whether the view keeps this curve out of sight ({@link setHidden}); the tools do not pick it either. */
  hides(id: CurveId): boolean {
    return this.hidden.has(id);
  }

  /** Hides these curves in the view (and shows the ones hidden before); the document is not changed. */
  setHidden(ids: readonly CurveId[]): void {
    this.hidden.clear();
    for (const id of ids) this.hidden.add(id);
    this.refreshVisibility();
  }

  /** The Tapline in progress: its on-surface points (model space, xyz) and keys, or null when none. */
  setDraft(points: Float64Array | null, keys: Float64Array | null): void {
    if (this.draft) {
      this.group.remove(this.draft);
      this.draft.geometry.dispose();
      this.draft = null;
    }
    if (points && points.length >= 6) {
      const geometry = new LineGeometry();
      geometry.setPositions(this.relative(points, 3));
      this.draft = new Line2(geometry, this.draftMaterial);
      this.draft.renderOrder = 2;
      this.group.add(this.draft);
    }
    setPoints(this.draftHandles, keys ? this.relative(keys, KEY_STRIDE) : new Float32Array(0), null);
    this.requestRender();
  }

  dispose(): void {
    this.unsubscribe();
    this.setErasePreview(null);
    this.clearOverlays();
    for (const id of [...this.views.keys()]) this.drop(id);
    this.batches.dispose();
    this.handles.geometry.dispose();
    this.handleMaterial.dispose();
    this.setDraft(null, null);
    this.draftMaterial.dispose();
    this.draftHandles.geometry.dispose();
    (this.draftHandles.material as Material).dispose();
    this.group.removeFromParent();
  }

  /** Rebuilds the merged lines that wait for it now (they are otherwise built after the current task). */
  flush(): void {
    this.batches.flush();
  }

  /** Draw objects the curves take now: merged lines, own lines and overlays (one draw call each). */
  drawObjects(): { batches: number; ownLines: number; overlays: number; pending: boolean } {
    let batches = 0;
    for (const b of this.batches.all()) if (b.line) batches++;
    let ownLines = 0;
    for (const v of this.views.values()) if (v.line) ownLines++;
    let overlays = 0;
    for (const o of this.overlays.values()) if (o.line) overlays++;
    return { batches, ownLines, overlays, pending: this.batches.pending };
  }

  private show(record: CurveRecord): void {
    let view = this.views.get(record.id);
    if (!view) {
      view = { record, line: null, material: null, batch: null, inBatch: false };
      this.views.set(record.id, view);
    }
    view.record = record;
    // Heat colours of the curve's own points are stale once it changes (a preview's stay until replaced).
    if (this.overlays.get(record.id)?.points === null) this.dropOverlay(record.id);
    this.place(view, true);
    this.requestRender();
  }

  /**
   * Puts the curve where it is drawn now: its own line (hovered or selected) or its layer's batch at its drawn
   * width; `changed`: its record is new, so whatever draws it is rebuilt.
   */
  private place(view: CurveView, changed: boolean): void {
    const { record } = view;
    const drawable = record.points.length >= 6;
    const own = drawable && (record.id === this.hovered || record.id === this.selected?.id);
    if (view.line && (!own || changed)) this.dropOwnLine(view);
    if (own && !view.line) {
      view.material = this.curveMaterial(record);
      const geometry = new LineGeometry();
      geometry.setPositions(this.relative(record.points, 3));
      view.line = new Line2(geometry, view.material);
      view.line.renderOrder = 1;
      view.line.name = record.id;
      this.group.add(view.line);
    } else if (own && view.material) {
      view.material.linewidth = this.widthOf(record);
    }
    // A one-point curve has no line; its key shows as a handle when selected. A hovered curve stays in its batch
    // (its own wider line draws over it): sweeping the pointer across dense curves rebuilds no batch.
    const width = record.width + (this.grouped.has(record.id) ? HOVER_EXTRA_WIDTH : 0);
    const batched = drawable && record.id !== this.selected?.id;
    const batch = view.batch;
    if (batch && (!batched || batch.layerId !== record.layerId || batch.width !== width)) {
      view.batch = null;
      this.batches.remove(batch, record.id);
    }
    if (batched && !view.batch) {
      view.batch = this.batches.batchFor(record.layerId, width);
      this.batches.add(view.batch, record.id);
    } else if (view.batch && changed) {
      this.batches.markDirty(view.batch);
    }
    this.applyVisibility(view);
  }

  private dropOwnLine(view: CurveView): void {
    if (view.line) {
      this.group.remove(view.line);
      view.line.geometry.dispose();
      view.line = null;
    }
    view.material?.dispose();
    view.material = null;
  }

  private drop(id: CurveId): void {
    const view = this.views.get(id);
    if (!view) return;
    this.dropOverlay(id);
    this.dropOwnLine(view);
    if (view.batch) this.batches.remove(view.batch, id);
    this.views.delete(id);
    this.requestRender();
  }

  private refreshVisibility(): void {
    for (const view of this.views.values()) this.applyVisibility(view);
    this.requestRender();
  }

  private applyVisibility(view: CurveView): void {
    const { record } = view;
    const overlay = this.overlays.get(record.id);
    const plain = !this.hidden.has(record.id) && !this.previewed.has(record.id) && !overlay;
    if (view.line) view.line.visible = this.doc.isShown(record) && plain;
    if (overlay?.line) overlay.line.visible = this.doc.isShown(record) && !this.hidden.has(record.id);
    // The layer's visibility is the batch's own; only the curve's own state changes the batch's content.
    const inBatch = view.batch !== null && record.visible && plain;
    if (inBatch !== view.inBatch) {
      view.inBatch = inBatch;
      if (view.batch) this.batches.markDirty(view.batch);
    }
  }

  private curveMaterial(record: CurveRecord): LineMaterial {
    const material = new LineMaterial({ color: 0xffffff, linewidth: this.widthOf(record), worldUnits: false });
    material.color.setRGB(record.color[0], record.color[1], record.color[2], 'srgb');
    this.configure(material);
    return material;
  }

  /** The curves' depth bias and the current resolution, on a new material. */
  private configure(material: LineMaterial): void {
    withLineDepthBias(material);
    material.resolution.set(this.width * this.pixelRatio, this.height * this.pixelRatio);
  }

  private refreshHandles(): void {
    const curve = this.selected ? this.doc.getCurve(this.selected.id) : undefined;
    if (!curve) {
      setPoints(this.handles, new Float32Array(0), null);
    } else {
      const n = curve.keys.length / KEY_STRIDE;
      const colors = new Float32Array(n * 3);
      for (let k = 0; k < n; k++) (k === this.selected?.key ? SELECTED_KEY_COLOR : HANDLE_COLOR).toArray(colors, k * 3);
      setPoints(this.handles, this.relative(curve.keys, KEY_STRIDE), colors);
    }
    this.requestRender();
  }

  /** xyz of every `stride`-th group, minus the origin, as float32. */
  private relative(values: Float64Array, stride: number): Float32Array {
    const n = Math.floor(values.length / stride);
    const out = new Float32Array(n * 3);
    for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) out[i * 3 + c] = values[i * stride + c] - this.origin[c];
    return out;
  }
}

function lineMaterial(color: number, width: number): LineMaterial {
  const material = new LineMaterial({ color, linewidth: width, worldUnits: false });
  withLineDepthBias(material);
  return material;
}

/** The curves' depth bias on a LineMaterial (see {@link LINE_DEPTH_BIAS}); also the study's reference lines. */
export function withLineDepthBias(material: LineMaterial): void {
  withViewDepthBias(material, LINE_DEPTH_BIAS, (shader) => {
    shader.vertexShader = shader.vertexShader.replace(
      'bool perspective = ( projectionMatrix[ 2 ][ 3 ] == - 1.0 ); // 4th entry in the 3rd column',
      `bool perspective = ( projectionMatrix[ 2 ][ 3 ] == - 1.0 );
      if ( perspective ) { start.xyz *= ${(1 - LINE_DEPTH_BIAS).toFixed(6)}; end.xyz *= ${(1 - LINE_DEPTH_BIAS).toFixed(6)}; }`,
    );
  });
}

function handleMaterial(): PointsMaterial {
  const material = new PointsMaterial({ size: HANDLE_SIZE, sizeAttenuation: false, vertexColors: true });
  withViewDepthBias(material, HANDLE_DEPTH_BIAS, (shader) => {
    shader.vertexShader = shader.vertexShader.replace(
      '#include <project_vertex>',
      `#include <project_vertex>
      mvPosition.xyz *= ${(1 - HANDLE_DEPTH_BIAS).toFixed(6)};
      gl_Position = projectionMatrix * mvPosition;`,
    );
    // Round handles with a dark rim, so they read on light and dark scans alike.
    shader.fragmentShader = shader.fragmentShader.replace(
      '#include <clipping_planes_fragment>',
      `#include <clipping_planes_fragment>
      float handleRadius = length( gl_PointCoord - vec2( 0.5 ) );
      if ( handleRadius > 0.5 ) discard;`,
    );
    shader.fragmentShader = shader.fragmentShader.replace(
      '#include <color_fragment>',
      `#include <color_fragment>
      if ( handleRadius > 0.36 ) diffuseColor.rgb = vec3( 0.05 );`,
    );
  });
  return material;
}

function setPoints(points: Points, positions: Float32Array, colors: Float32Array | null): void {
  const geometry = points.geometry;
  geometry.setAttribute('position', new Float32BufferAttribute(positions, 3));
  const n = positions.length / 3;
  const rgb = colors ?? new Float32Array(n * 3).fill(1);
  geometry.setAttribute('color', new Float32BufferAttribute(rgb, 3));
  geometry.computeBoundingSphere();
  points.visible = n > 0;
}
