// Draws a mesh into its own texture: each vertex goes to its UV position in clip space, and the
// fragment receives the surface point (mesh-local, re-centred for float precision) and normal.
uniform vec3 localCenter;
varying vec3 vLocalPos;
varying vec3 vLocalNormal;

void main() {
  vLocalPos = position - localCenter;
  vLocalNormal = normal;
  gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
}
