// Marks the texels that the mesh's UV islands cover (drawn once per mesh with uvSpace.vert).
void main() {
  gl_FragColor = vec4(1.0);
}
