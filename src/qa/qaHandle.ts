import { type CompressedTexture, type Mesh, Ray, type Texture, Vector3 } from 'three';
import { boundsSize } from '../core/model/inspectMesh';
import type { CursorView } from '../scene/CursorView';
import { SurfaceHit } from '../scene/picking/SurfacePicker';
import type { Viewer } from '../scene/Viewer';
import type { AppShell, ShellMessage } from '../ui/AppShell';
import type { ModelController } from '../ui/ModelController';

/** A surface hit as plain JSON. Points and normals are in model space (the file's coordinates). */
export interface QAHit {
  point: [number, number, number];
  normal: [number, number, number];
  meshIndex: number;
  faceIndex: number;
  uv: [number, number] | null;
  distance: number;
}

export interface QAModelState {
  name: string;
  source: string;
  format: string;
  meshCount: number;
  triangleCount: number;
  vertexCount: number;
  degenerateTriangleCount: number;
  bboxMin: [number, number, number];
  bboxMax: [number, number, number];
  bboxSize: [number, number, number];
  units: 'm' | null;
  bvhReady: boolean;
  /** Textures bound to the model's materials, and how many of them are GPU-compressed (KTX2). */
  textureCount: number;
  compressedTextureCount: number;
}

export interface QAState {
  /** True once the first load (default, ?model= or fallback) has finished, successfully or not. */
  ready: boolean;
  loading: boolean;
  /** Successful loads so far; wait for it to grow after opening a file. */
  loadCount: number;
  model: QAModelState | null;
  mode: 'freehand';
  cursor: { visible: boolean; color: string; point: [number, number, number] | null };
  messages: ShellMessage[];
  frameCount: number;
}

/**
 * `window.draw2vector`: the documented automation handle for QA (Playwright, also against a
 * production build). It observes and aims; it never changes the document: tests drive the UI.
 */
export interface Draw2VectorHandle {
  readonly version: string;
  state(): QAState;
  /** Client (CSS pixel) position of a model-space point; `inView` false when off screen or behind. */
  modelToScreen(point: [number, number, number]): { x: number; y: number; inView: boolean } | null;
  /** The surface hit under a client (CSS pixel) position, or null. */
  screenToSurface(x: number, y: number): QAHit | null;
  /** Renders a frame and reads the canvas pixel under a client position: [r, g, b, a] 0..255. */
  readPixel(x: number, y: number): [number, number, number, number];
  /** Fraction of canvas pixels that differ from the background colour (a render smoke test). */
  coverage(): number;
  /** Stops and resumes rendering (benchmarks measure loading without software-GL frames). */
  setRenderingPaused(paused: boolean): void;
}

declare global {
  interface Window {
    draw2vector?: Draw2VectorHandle;
  }
}

function countTextures(meshes: readonly Mesh[]): { textureCount: number; compressedTextureCount: number } {
  const textures = new Set<Texture>();
  for (const mesh of meshes) {
    for (const material of Array.isArray(mesh.material) ? mesh.material : [mesh.material]) {
      for (const value of Object.values(material)) if ((value as Texture)?.isTexture) textures.add(value as Texture);
    }
  }
  const compressed = [...textures].filter((t) => (t as CompressedTexture).isCompressedTexture).length;
  return { textureCount: textures.size, compressedTextureCount: compressed };
}

export function installQAHandle(deps: {
  version: string;
  viewer: Viewer;
  shell: AppShell;
  models: ModelController;
  cursor: CursorView;
  isReady: () => boolean;
}): Draw2VectorHandle {
  const { viewer, shell, models, cursor } = deps;
  const ray = new Ray();
  const hit = new SurfaceHit();
  const world = new Vector3();
  const modelToWorld = (p: [number, number, number]) => {
    const m = models.model;
    if (!m) return null;
    return world.set(p[0], p[1], p[2]).applyMatrix4(m.root.matrixWorld);
  };
  const readCanvas = (x0: number, y0: number, w: number, h: number) => {
    // Render and read in the same task: no preserveDrawingBuffer needed.
    viewer.renderNow();
    const gl = viewer.renderer.getContext();
    const out = new Uint8Array(w * h * 4);
    gl.readPixels(x0, y0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, out);
    return out;
  };
  const handle: Draw2VectorHandle = {
    version: deps.version,
    state() {
      const m = models.model;
      const cursorPoint =
        cursor.visible && m
          ? world.copy(cursor.object.position).applyMatrix4(m.root.matrixWorld.clone().invert())
          : null;
      return {
        ready: deps.isReady(),
        loading: models.loading,
        loadCount: models.loadCount,
        model: m
          ? {
              name: m.name,
              source: m.sourceLabel,
              format: m.format,
              meshCount: m.meshes.length,
              triangleCount: m.triangleCount,
              vertexCount: m.vertexCount,
              degenerateTriangleCount: m.degenerateTriangleCount,
              bboxMin: [...m.bounds.min],
              bboxMax: [...m.bounds.max],
              bboxSize: boundsSize(m.bounds),
              units: m.units,
              bvhReady: m.meshes.every((mesh) => Boolean(mesh.geometry.boundsTree)),
              ...countTextures(m.meshes),
            }
          : null,
        mode: 'freehand',
        cursor: {
          visible: cursor.visible,
          color: cursor.mode === 'freehand' ? 'red' : 'green',
          point: cursorPoint ? [cursorPoint.x, cursorPoint.y, cursorPoint.z] : null,
        },
        messages: shell.log.slice(-20),
        frameCount: viewer.frameCount,
      };
    },
    modelToScreen(p) {
      const w = modelToWorld(p);
      return w ? viewer.clientFromWorld(w) : null;
    },
    screenToSurface(x, y) {
      if (!models.picker) return null;
      viewer.camera.updateMatrixWorld();
      if (!models.picker.pick(viewer.rayFromClient(x, y, ray), hit)) return null;
      return {
        point: hit.pointModel.toArray() as [number, number, number],
        normal: hit.normalModel.toArray() as [number, number, number],
        meshIndex: hit.meshIndex,
        faceIndex: hit.faceIndex,
        uv: hit.hasUV ? [hit.uv.x, hit.uv.y] : null,
        distance: hit.distance,
      };
    },
    readPixel(x, y) {
      const rect = viewer.canvas.getBoundingClientRect();
      const ratio = viewer.renderer.getPixelRatio();
      const px = Math.floor((x - rect.left) * ratio);
      const py = Math.floor((rect.bottom - y) * ratio);
      const p = readCanvas(px, py, 1, 1);
      return [p[0], p[1], p[2], p[3]];
    },
    coverage() {
      const gl = viewer.renderer.getContext();
      const w = gl.drawingBufferWidth;
      const h = gl.drawingBufferHeight;
      const pixels = readCanvas(0, 0, w, h);
      const [br, bg, bb] = [pixels[0], pixels[1], pixels[2]];
      let differing = 0;
      for (let i = 0; i < pixels.length; i += 4) {
        if (Math.abs(pixels[i] - br) + Math.abs(pixels[i + 1] - bg) + Math.abs(pixels[i + 2] - bb) > 12) differing++;
      }
      return differing / (w * h);
    },
    setRenderingPaused(paused) {
      viewer.setPaused(paused);
    },
  };
  window.draw2vector = handle;
  return handle;
}
