// Blends one paint layer (premultiplied) over the composite, bottom layer first.
uniform sampler2D layer;
varying vec2 vUv;
void main() {
  gl_FragColor = texture2D(layer, vUv);
}
