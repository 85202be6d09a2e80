import {
  Box3,
  CanvasTexture,
  Group,
  type Material,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  type PerspectiveCamera,
  SphereGeometry,
  Sprite,
  SpriteMaterial,
  SRGBColorSpace,
  Vector2,
  Vector3,
  type WebGLRenderer,
} from 'three';
import type { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { Line2 } from 'three/addons/lines/Line2.js';
import { LineGeometry } from 'three/addons/lines/LineGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { boundsCenter, boundsSize } from '../../core/model/inspectMesh';
import { withLineDepthBias } from '../curves/CurveViews';
import type { LoadedModel } from '../loading/loadModel';

/** The reference line: thick, as the paper's "thick line represents a fault". CSS pixels. */
const REFERENCE_WIDTH = 5;
const REFERENCE_COLOR = 0xffd23a;
/** The faint overlay on the drawable copy. */
const OVERLAY_OPACITY = 0.35;
const DOT_COLOR = 0xffd23a;
/** The copy stands this many model widths (along the view's right axis) beside the drawable model. */
export const COPY_SPACING = 1.1;
const BUFFER_SIZE = new Vector2();

/**
 * The study's scene (issue 14, after the paper): a second instance of the model beside the drawable one, showing
 * the task's reference curve, which the participant replicates on the drawable copy; optionally the same curve
 * faint on the drawable copy; and the training task's numbered dots on the drawable copy.
 *
 * The copy is meshes sharing the model's geometry and textures, under the model's root (it moves and scales
 * with the model, on the desktop and in XR). Its materials are plain clones of the model's: the model's own
 * carry the paint layer (PaintEngine), and the participant's strokes must not appear on the reference. The copy
 * is not in `model.meshes`, so the projector and the picker never see it: it cannot be drawn on.
 */
export class ReferenceView {
  readonly group = new Group();
  private readonly copy = new Group();
  private readonly onDrawable = new Group();
  private readonly materials: Material[] = [];
  private readonly lineMaterials: LineMaterial[] = [];
  private readonly origin: [number, number, number];
  private readonly dotGeometry = new SphereGeometry(1, 16, 12);
  private readonly textures: CanvasTexture[] = [];
  /** Made on first use and kept for every later dot set (δ or the task changes often): one per number. */
  private dotMaterial: MeshBasicMaterial | null = null;
  private readonly labelMaterials: SpriteMaterial[] = [];
  /** Model-space offset of the copy from the drawable model. */
  readonly offset = new Vector3();

  constructor(
    private readonly model: LoadedModel,
    rightAxisModel: Vector3,
  ) {
    this.group.name = 'study';
    this.copy.name = 'study-reference-copy';
    this.onDrawable.name = 'study-on-drawable';
    this.origin = boundsCenter(model.bounds);
    const root = model.root;
    root.updateMatrixWorld(true);
    const toRoot = new Matrix4().copy(root.matrixWorld).invert();
    const local = new Matrix4();
    for (const mesh of model.meshes) {
      const material = Array.isArray(mesh.material) ? mesh.material.map((m) => m.clone()) : mesh.material.clone();
      this.materials.push(...(Array.isArray(material) ? material : [material]));
      const clone = new Mesh(mesh.geometry, material);
      local.multiplyMatrices(toRoot, mesh.matrixWorld);
      local.decompose(clone.position, clone.quaternion, clone.scale);
      clone.name = `${mesh.name || 'mesh'}:reference`;
      this.copy.add(clone);
    }
    // Beside the model along the view's right axis, by its width along that axis; to the left (the reference is
    // read first, then drawn on the right).
    const axis = rightAxisModel.clone().normalize();
    const [sx, sy, sz] = boundsSize(model.bounds);
    const width = Math.abs(axis.x) * sx + Math.abs(axis.y) * sy + Math.abs(axis.z) * sz;
    this.offset.copy(axis).multiplyScalar(-COPY_SPACING * width);
    this.copy.position.copy(this.offset);
    this.group.add(this.copy, this.onDrawable);
    root.add(this.group);
  }

  /** The reference curve on the copy (and faint on the drawable copy with `faint`); null clears it. */
  setReference(points: Float64Array | null, closed: boolean, faint: boolean): void {
    this.clearLines();
    if (!points || points.length < 6) return;
    const positions = this.relative(points, closed);
    const strong = this.line(positions, 1);
    strong.position.set(this.origin[0], this.origin[1], this.origin[2]);
    this.copy.add(strong);
    if (faint) {
      const weak = this.line(positions, OVERLAY_OPACITY);
      weak.position.set(this.origin[0], this.origin[1], this.origin[2]);
      this.onDrawable.add(weak);
    }
  }

  /** The training dots, numbered 1…n, on the drawable copy (radius: δ, where a stroke must pass); null clears. */
  setDots(dots: Float64Array | null, radius: number): void {
    for (const child of [...this.onDrawable.children]) if (child.userData.studyDot) this.onDrawable.remove(child);
    if (!dots) return;
    if (!this.dotMaterial) {
      this.dotMaterial = new MeshBasicMaterial({ color: DOT_COLOR, transparent: true, opacity: 0.85 });
      this.materials.push(this.dotMaterial);
    }
    const material = this.dotMaterial;
    for (let i = 0; i < dots.length / 3; i++) {
      const dot = new Mesh(this.dotGeometry, material);
      dot.position.set(dots[3 * i], dots[3 * i + 1], dots[3 * i + 2]);
      dot.scale.setScalar(radius);
      dot.userData.studyDot = true;
      dot.name = `study-dot-${i + 1}`;
      dot.renderOrder = 2;
      this.labelMaterials[i] ??= this.labelMaterial(String(i + 1));
      const label = new Sprite(this.labelMaterials[i]);
      label.position.set(dots[3 * i], dots[3 * i + 1] + 2.6 * radius, dots[3 * i + 2] + radius);
      label.scale.setScalar(3.2 * radius);
      label.userData.studyDot = true;
      label.renderOrder = 3;
      this.onDrawable.add(dot, label);
    }
  }

  /** Points the desktop camera at both copies along its current view direction, fitting them on screen. */
  frameBoth(camera: PerspectiveCamera, controls: OrbitControls): void {
    const box = new Box3();
    this.model.root.updateMatrixWorld(true);
    for (const mesh of this.model.meshes) box.expandByObject(mesh);
    box.expandByObject(this.copy);
    const centre = box.getCenter(new Vector3());
    const half = box.getSize(new Vector3()).multiplyScalar(0.5);
    const view = new Vector3().subVectors(camera.position, controls.target).normalize();
    if (!(view.lengthSq() > 0)) view.set(0, 0.3, 1).normalize();
    const right = new Vector3().crossVectors(camera.up, view).normalize();
    const up = new Vector3().crossVectors(view, right);
    const tanV = Math.tan((camera.fov * Math.PI) / 360);
    const tanH = tanV * camera.aspect;
    let distance = 0;
    const corner = new Vector3();
    for (let i = 0; i < 8; i++) {
      corner.set(i & 1 ? half.x : -half.x, i & 2 ? half.y : -half.y, i & 4 ? half.z : -half.z);
      const along = corner.dot(view);
      distance = Math.max(
        distance,
        along + Math.abs(corner.dot(right)) / tanH,
        along + Math.abs(corner.dot(up)) / tanV,
      );
    }
    distance *= 1.08;
    const radius = half.length();
    camera.position.copy(centre).addScaledVector(view, distance);
    camera.near = Math.max(radius / 200, 1e-6);
    camera.far = distance + radius * 20;
    camera.updateProjectionMatrix();
    controls.target.copy(centre);
    controls.maxDistance = Math.max(controls.maxDistance, distance * 4);
    controls.update();
  }

  dispose(): void {
    this.group.removeFromParent();
    this.clearLines();
    for (const child of [...this.onDrawable.children]) this.onDrawable.remove(child);
    for (const m of this.materials) m.dispose();
    for (const t of this.textures) t.dispose();
    this.dotGeometry.dispose();
    // The copy's geometry is the model's: it is the model's to dispose.
  }

  private clearLines(): void {
    for (const parent of [this.copy, this.onDrawable]) {
      for (const child of [...parent.children]) {
        if (!(child instanceof Line2)) continue;
        parent.remove(child);
        child.geometry.dispose();
      }
    }
    for (const m of this.lineMaterials) m.dispose();
    this.lineMaterials.length = 0;
  }

  private line(positions: Float32Array, opacity: number): Line2 {
    const material = new LineMaterial({
      color: REFERENCE_COLOR,
      linewidth: REFERENCE_WIDTH,
      worldUnits: false,
      transparent: opacity < 1,
      opacity,
    });
    withLineDepthBias(material);
    this.lineMaterials.push(material);
    const geometry = new LineGeometry();
    geometry.setPositions(positions);
    const line = new Line2(geometry, material);
    line.name = 'study-reference';
    line.renderOrder = 1;
    // Pixel widths need the drawing buffer's size: read at each draw (desktop canvas or XR layer), no allocation.
    line.onBeforeRender = (renderer: WebGLRenderer) => {
      renderer.getDrawingBufferSize(BUFFER_SIZE);
      material.resolution.copy(BUFFER_SIZE);
    };
    return line;
  }

  /** Points relative to the model's centre (float32 on the GPU), the first repeated at the end when closed. */
  private relative(points: Float64Array, closed: boolean): Float32Array {
    const n = points.length / 3;
    const out = new Float32Array(3 * (closed ? n + 1 : n));
    for (let i = 0; i < out.length / 3; i++) {
      const j = 3 * (i % n);
      out[3 * i] = points[j] - this.origin[0];
      out[3 * i + 1] = points[j + 1] - this.origin[1];
      out[3 * i + 2] = points[j + 2] - this.origin[2];
    }
    return out;
  }

  private labelMaterial(text: string): SpriteMaterial {
    const canvas = document.createElement('canvas');
    canvas.width = 64;
    canvas.height = 64;
    const g = canvas.getContext('2d');
    if (g) {
      g.fillStyle = '#14171ccc';
      g.beginPath();
      g.arc(32, 32, 28, 0, Math.PI * 2);
      g.fill();
      g.fillStyle = '#ffd23a';
      g.font = 'bold 36px system-ui, sans-serif';
      g.textAlign = 'center';
      g.textBaseline = 'middle';
      g.fillText(text, 32, 34);
    }
    const texture = new CanvasTexture(canvas);
    texture.colorSpace = SRGBColorSpace;
    this.textures.push(texture);
    const material = new SpriteMaterial({ map: texture, depthTest: false, transparent: true });
    this.materials.push(material);
    return material;
  }
}
