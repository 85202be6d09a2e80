// Seam dilation: texels inside a UV island keep the composite; texels just outside (up to two
// texels) copy their nearest in-island texel, so bilinear and mipmapped sampling at island borders
// never pulls in unpainted background (no gaps) and paint never spreads inside another island
// (no bleeding). The nearest texel, not an average: an average with unpainted neighbours would
// fade the stroke at every seam.
uniform sampler2D composite;
uniform sampler2D islandMask;
uniform vec2 texel;
varying vec2 vUv;
void main() {
  if (texture2D(islandMask, vUv).r > 0.5) {
    gl_FragColor = texture2D(composite, vUv);
    return;
  }
  vec4 nearest = vec4(0.0);
  float best = 1e9;
  for (int y = -2; y <= 2; y++) {
    for (int x = -2; x <= 2; x++) {
      vec2 offset = vec2(float(x), float(y));
      vec2 q = vUv + offset * texel;
      float d = dot(offset, offset);
      if (d < best && texture2D(islandMask, q).r > 0.5) {
        best = d;
        nearest = texture2D(composite, q);
      }
    }
  }
  gl_FragColor = nearest;
}
