// Draws a mesh into its own texture: each vertex goes to its UV position in clip space, and the
// fragment receives the surface point and normal in model units, relative to the mesh centre
// (float precision far from the origin). Working in model space, not mesh-local space, keeps the
// brush a sphere even when the mesh's transform scales its axes differently (quantized glTF).
uniform vec3 localCenter;
uniform mat3 localToModel;
uniform mat3 normalToModel;
varying vec3 vLocalPos;
varying vec3 vLocalNormal;

void main() {
  vLocalPos = localToModel * (position - localCenter);
  vLocalNormal = normalToModel * normal;
  gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
}
