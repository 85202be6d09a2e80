import { Group, Vector2, type WebGLRenderer } from 'three';
import { Line2 } from 'three/addons/lines/Line2.js';
import { LineGeometry } from 'three/addons/lines/LineGeometry.js';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { S, SAMPLE_STRIDE } from '../../core/document/samples';

/** A bright cyan, unlike any brush or curve default (red paint, green curves), in CSS pixels' width. */
const OUTLINE_COLOR = 0x3ff0ff;
const OUTLINE_WIDTH = 5;

/**
 * Outlines one freehand stroke's paint: a bright screen-space line along its samples, drawn over everything
 * (the Analysis panel's selected stroke, which may be hidden under its curve or behind relief). Model space:
 * the group is a child of the model's root, with positions relative to `origin` (the model's centre) before
 * they become float32, as CurveViews does.
 */
export class StrokeOutline {
  readonly group = new Group();
  private readonly material: LineMaterial;
  private line: Line2 | null = null;
  private readonly bufferSize = new Vector2();
  /** The stroke outlined, or null. */
  strokeId: string | null = null;

  constructor(
    private readonly origin: readonly [number, number, number],
    private readonly requestRender: () => void,
  ) {
    this.group.name = 'stroke-outline';
    this.group.position.set(origin[0], origin[1], origin[2]);
    this.material = new LineMaterial({
      color: OUTLINE_COLOR,
      linewidth: OUTLINE_WIDTH,
      depthTest: false,
      depthWrite: false,
    });
  }

  /** Outlines the stroke with these samples (stride {@link SAMPLE_STRIDE}, model space), or nothing with null. */
  show(strokeId: string | null, samples: Float32Array | Float64Array | null): void {
    this.clearLine();
    this.strokeId = null;
    const n = samples ? samples.length / SAMPLE_STRIDE : 0;
    if (strokeId && samples && n >= 1) {
      // One sample still shows: a zero-length segment draws as a dot of the line's width.
      const positions = new Float32Array(3 * Math.max(2, n));
      for (let i = 0; i < n; i++) {
        const b = i * SAMPLE_STRIDE;
        for (let k = 0; k < 3; k++) positions[3 * i + k] = samples[b + S.px + k] - this.origin[k];
      }
      if (n === 1) positions.copyWithin(3, 0, 3);
      const geometry = new LineGeometry();
      geometry.setPositions(positions);
      const line = new Line2(geometry, this.material);
      line.name = `outline:${strokeId}`;
      line.renderOrder = 10;
      line.frustumCulled = false;
      // LineMaterial's widths are in pixels of the drawing buffer it is told; read it as each frame draws.
      line.onBeforeRender = (renderer: WebGLRenderer) => {
        renderer.getDrawingBufferSize(this.bufferSize);
        this.material.resolution.copy(this.bufferSize);
      };
      this.line = line;
      this.group.add(line);
      this.strokeId = strokeId;
    }
    this.requestRender();
  }

  dispose(): void {
    this.clearLine();
    this.material.dispose();
    this.group.removeFromParent();
  }

  private clearLine(): void {
    if (!this.line) return;
    this.group.remove(this.line);
    this.line.geometry.dispose();
    this.line = null;
  }
}
