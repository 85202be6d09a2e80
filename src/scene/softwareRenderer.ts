/**
 * Whether the browser draws WebGL in software (SwiftShader, llvmpipe: a VM, a remote desktop, a machine without a
 * GPU driver). There every pixel is shaded by the CPU, and 4× multisampling roughly doubles a frame: an emulated
 * XR frame of the default rock takes 173 ms with it and 91 ms without (640 × 400, 2 cores). So the view turns it
 * off there; `?antialias=on|off` overrides the choice.
 */

const SOFTWARE_RENDERERS = /swiftshader|llvmpipe|softpipe|software rasterizer|basic render driver/i;

export interface AntialiasChoice {
  antialias: boolean;
  /** The WebGL renderer's name as the probe read it ('' when none could be read). */
  rendererName: string;
  software: boolean;
}

/** Decides MSAA for the view before its context exists (a canvas's context attributes are fixed at creation). */
export function chooseAntialias(search: string): AntialiasChoice {
  const asked = new URLSearchParams(search).get('antialias');
  const rendererName = probeRendererName();
  const software = SOFTWARE_RENDERERS.test(rendererName);
  const antialias = asked === 'on' || asked === 'off' ? asked === 'on' : !software;
  return { antialias, rendererName, software };
}

/** The unmasked renderer string of a throwaway WebGL context, released at once. */
function probeRendererName(): string {
  const canvas = document.createElement('canvas');
  const gl = (canvas.getContext('webgl2') ?? canvas.getContext('webgl')) as WebGLRenderingContext | null;
  if (!gl) return '';
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? '');
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return name;
}
