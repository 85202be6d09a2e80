import {
  type BufferAttribute,
  BufferGeometry,
  type InterleavedBufferAttribute,
  type Material,
  Mesh,
  MeshBasicMaterial,
  type Object3D,
  OrthographicCamera,
  type Texture,
  type WebGLRenderer,
  WebGLRenderTarget,
} from 'three';
import { phaseTimes } from '../core/perf/phaseTimes';
import { yieldToMain } from './scheduling';

/**
 * Uploads a model's vertex and index buffers and its textures to the GPU one per task, before the model
 * is shown. Otherwise the first draw of the model uploads them all in one task: a 1M-triangle mesh's
 * 44 MB of buffers blocked the main thread for ~0.2 s under software WebGL (Chromium copies every
 * bufferData through its command buffer to the GPU process).
 *
 * three.js uploads a geometry's attributes when it first renders an object with that geometry and keeps
 * the GL buffer per attribute object, so each attribute (and the index) is drawn once on its own, with
 * nothing to draw, into a 1×1 target: the canvas is untouched, and the model's own draws then find their
 * buffers made. Textures go through `initTexture`. Returns false, having stopped, when `isCurrent` turns
 * false at a step (the load was superseded; the caller frees the model, and with it what was uploaded).
 */
export async function uploadInSteps(
  renderer: WebGLRenderer,
  root: Object3D,
  isCurrent: () => boolean,
): Promise<boolean> {
  const parts: (() => void)[] = [];
  const target = new WebGLRenderTarget(1, 1, { depthBuffer: false });
  const camera = new OrthographicCamera();
  const material = new MeshBasicMaterial();
  const stage = new Mesh(new BufferGeometry(), material);
  stage.frustumCulled = false;
  const drawAlone = (attach: (g: BufferGeometry) => void, detach: (g: BufferGeometry) => void) => () => {
    const geometry = new BufferGeometry();
    attach(geometry);
    geometry.setDrawRange(0, 0);
    stage.geometry = geometry;
    const previous = renderer.getRenderTarget();
    const xr = renderer.xr.enabled;
    renderer.xr.enabled = false;
    renderer.setRenderTarget(target);
    renderer.render(stage, camera);
    renderer.setRenderTarget(previous);
    renderer.xr.enabled = xr;
    // Forget the stage geometry without freeing its buffers: they belong to the model's attributes.
    detach(geometry);
    geometry.dispose();
  };

  const seen = new Set<unknown>();
  root.traverse((o) => {
    const mesh = o as Mesh;
    if (!mesh.isMesh) return;
    const g = mesh.geometry;
    for (const [name, attribute] of Object.entries(g.attributes) as [
      string,
      BufferAttribute | InterleavedBufferAttribute,
    ][]) {
      const key = (attribute as InterleavedBufferAttribute).isInterleavedBufferAttribute
        ? (attribute as InterleavedBufferAttribute).data
        : attribute;
      if (seen.has(key)) continue;
      seen.add(key);
      parts.push(
        drawAlone(
          (s) => s.setAttribute(name, attribute),
          (s) => s.deleteAttribute(name),
        ),
      );
    }
    const index = g.index;
    if (index && !seen.has(index)) {
      seen.add(index);
      parts.push(
        drawAlone(
          (s) => s.setIndex(index),
          (s) => s.setIndex(null),
        ),
      );
    }
    for (const m of (Array.isArray(mesh.material) ? mesh.material : [mesh.material]) as Material[]) {
      for (const value of Object.values(m)) {
        const texture = value as Texture | null;
        if (!texture?.isTexture || seen.has(texture)) continue;
        seen.add(texture);
        parts.push(() => renderer.initTexture(texture));
      }
    }
  });
  try {
    for (const upload of parts) {
      await yieldToMain();
      if (!isCurrent()) return false;
      const started = phaseTimes.start('modelUpload');
      upload();
      phaseTimes.end('modelUpload', started);
    }
    await yieldToMain();
    return isCurrent();
  } finally {
    stage.geometry.dispose();
    material.dispose();
    target.dispose();
  }
}
