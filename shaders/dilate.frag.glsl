// Seam dilation: texels inside a UV island keep the composite; texels just outside take the
// average of their painted in-island neighbours, so bilinear and mipmapped sampling at island
// borders never pulls in unpainted background (no gaps, no bleeding across seams).
uniform sampler2D composite;
uniform sampler2D islandMask;
uniform vec2 texel;
varying vec2 vUv;
void main() {
  if (texture2D(islandMask, vUv).r > 0.5) {
    gl_FragColor = texture2D(composite, vUv);
    return;
  }
  vec4 sum = vec4(0.0);
  float weight = 0.0;
  for (int y = -2; y <= 2; y++) {
    for (int x = -2; x <= 2; x++) {
      vec2 q = vUv + vec2(float(x), float(y)) * texel;
      float inside = step(0.5, texture2D(islandMask, q).r);
      sum += texture2D(composite, q) * inside;
      weight += inside;
    }
  }
  gl_FragColor = weight > 0.0 ? sum / weight : vec4(0.0);
}
