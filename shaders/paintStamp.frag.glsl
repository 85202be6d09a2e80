// Brush stamps in UV space. Each stamp is a capsule (segment a→b with a radius) in mesh-local
// units, so a stroke has the same width in the world whatever the UV stretch. Output is
// premultiplied colour, blended "over" the layer (ONE, ONE_MINUS_SRC_ALPHA).
#define MAX_STAMPS 16
uniform int stampCount;
uniform vec4 stampA[MAX_STAMPS];      // xyz = start (local, re-centred), w = radius
uniform vec4 stampB[MAX_STAMPS];      // xyz = end, w = feather width (soft edge)
uniform vec4 stampColor[MAX_STAMPS];  // rgb linear, a = opacity
uniform vec3 stampNormal[MAX_STAMPS]; // surface normal at the stamp: no painting through thin walls
varying vec3 vLocalPos;
varying vec3 vLocalNormal;

void main() {
  vec3 colour = vec3(0.0);
  float alpha = 0.0;
  vec3 n = normalize(vLocalNormal);
  for (int i = 0; i < MAX_STAMPS; i++) {
    if (i >= stampCount) break;
    vec3 a = stampA[i].xyz;
    vec3 ab = stampB[i].xyz - a;
    float h = clamp(dot(vLocalPos - a, ab) / max(dot(ab, ab), 1e-20), 0.0, 1.0);
    float d = length(vLocalPos - a - ab * h);
    float radius = stampA[i].w;
    float coverage = 1.0 - smoothstep(radius - stampB[i].w, radius, d);
    // Faces turned away from the brush (the far side of a thin slab) stay clean.
    coverage *= step(0.0, dot(n, stampNormal[i]) + 0.35);
    float a_i = coverage * stampColor[i].a;
    colour = colour * (1.0 - a_i) + stampColor[i].rgb * a_i;
    alpha = alpha + a_i * (1.0 - alpha);
  }
  if (alpha <= 0.0) discard;
  gl_FragColor = vec4(colour, alpha);
}
