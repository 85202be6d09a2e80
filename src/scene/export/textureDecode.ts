import {
  BufferGeometry,
  Color,
  Float32BufferAttribute,
  LinearFilter,
  Matrix3,
  Mesh,
  NoBlending,
  OrthographicCamera,
  RGBAFormat,
  ShaderMaterial,
  type Texture,
  UnsignedByteType,
  type WebGLRenderer,
  WebGLRenderTarget,
} from 'three';

/**
 * Reads a texture back as RGBA8 pixels by drawing it on the GPU: the only way to get at compressed (KTX2)
 * texels, and the one that samples every texture exactly as the model's material does (its colour space,
 * flipY, wrapping and UV transform), whatever its source (image, bitmap, data, compressed).
 */

export interface DecodeOptions {
  /** Multiplies the sampled colour (linear), as a material's `color` does its `map`. Default white. */
  color?: Color;
  /**
   * sRGB-encode the result: for colour data, since the texture was sampled into linear light. False for data
   * textures (normal, roughness maps), which are copied as they are sampled.
   */
  encodeSrgb: boolean;
  /**
   * Sample at the texture's UV transform applied to the target's UVs (offset, repeat, rotation), giving the
   * image in the mesh's UV layout: the layout of its paint. Default false: the texture's own layout.
   */
  applyTransform?: boolean;
}

const VERTEX = /* glsl */ `
varying vec2 vUv;
void main() {
  vUv = uv;
  gl_Position = vec4(position.xy, 0.0, 1.0);
}`;

const FRAGMENT = /* glsl */ `
uniform sampler2D map;
uniform mat3 uvTransform;
uniform vec3 color;
uniform bool encodeSrgb;
varying vec2 vUv;
vec3 toSrgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}
void main() {
  vec4 texel = texture2D(map, (uvTransform * vec3(vUv, 1.0)).xy);
  vec3 rgb = texel.rgb * color;
  gl_FragColor = vec4(encodeSrgb ? toSrgb(rgb) : rgb, texel.a);
}`;

/**
 * Draws `texture` over a `width × height` target and reads it back: RGBA8 rows from v = 0 (row k holds the
 * texture sampled at v = (k + 0.5) / height), straight alpha. Leaves the renderer's target, XR and clear
 * state as it found them. Throws when the WebGL context is lost.
 */
export function decodeTexture(
  renderer: WebGLRenderer,
  texture: Texture,
  width: number,
  height: number,
  options: DecodeOptions,
): Uint8Array {
  if (renderer.getContext().isContextLost())
    throw new Error(`texture "${texture.name || texture.uuid}": the WebGL context is lost, it cannot be read`);
  const target = new WebGLRenderTarget(width, height, {
    format: RGBAFormat,
    type: UnsignedByteType,
    minFilter: LinearFilter,
    magFilter: LinearFilter,
    generateMipmaps: false,
    depthBuffer: false,
  });
  const uvTransform = new Matrix3();
  if (options.applyTransform) {
    if (texture.matrixAutoUpdate) texture.updateMatrix();
    uvTransform.copy(texture.matrix);
  }
  const material = new ShaderMaterial({
    vertexShader: VERTEX,
    fragmentShader: FRAGMENT,
    uniforms: {
      map: { value: texture },
      uvTransform: { value: uvTransform },
      color: { value: options.color ?? new Color(1, 1, 1) },
      encodeSrgb: { value: options.encodeSrgb },
    },
    blending: NoBlending,
    depthTest: false,
    depthWrite: false,
  });
  // Three's full-screen triangle: UVs run 0..1 across the target.
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new Float32BufferAttribute([-1, 3, 0, -1, -1, 0, 3, -1, 0], 3));
  geometry.setAttribute('uv', new Float32BufferAttribute([0, 2, 0, 0, 2, 0], 2));
  const quad = new Mesh(geometry, material);
  quad.frustumCulled = false;
  const previousTarget = renderer.getRenderTarget();
  const previousXr = renderer.xr.enabled;
  const previousAutoClear = renderer.autoClear;
  const pixels = new Uint8Array(width * height * 4);
  try {
    // While presenting, render() would draw once per eye (as three's Reflector avoids too).
    renderer.xr.enabled = false;
    renderer.autoClear = false;
    renderer.setRenderTarget(target);
    renderer.render(quad, new OrthographicCamera());
    renderer.readRenderTargetPixels(target, 0, 0, width, height, pixels);
  } finally {
    renderer.setRenderTarget(previousTarget);
    renderer.xr.enabled = previousXr;
    renderer.autoClear = previousAutoClear;
    target.dispose();
    material.dispose();
    geometry.dispose();
  }
  return pixels;
}

/** Width and height of a texture's image (its first mip level), or null when it has none yet. */
export function textureSize(texture: Texture): { width: number; height: number } | null {
  const image = texture.image as { width?: number; height?: number } | null | undefined;
  const mip = (texture as { mipmaps?: { width?: number; height?: number }[] }).mipmaps?.[0];
  const width = image?.width ?? mip?.width ?? 0;
  const height = image?.height ?? mip?.height ?? 0;
  return width > 0 && height > 0 ? { width, height } : null;
}
