// Brush stamps in UV space. Each stamp is a capsule (segment a→b with a radius) in model units
// relative to the mesh centre, so a stroke has the same width in the world whatever the UV
// stretch. Output is premultiplied colour and the stamps' combined coverage; the blend state
// decides what it does to the layer: paint blends it "over" (ONE, ONE_MINUS_SRC_ALPHA), erase
// scales the layer by 1 − coverage (ZERO, ONE_MINUS_SRC_ALPHA) and ignores the colour.
#define MAX_STAMPS 16
uniform int stampCount;
// Four vec4 per stamp (one upload per draw): a.xyz + radius, b.xyz + feather width (soft edge),
// linear rgb + opacity, surface normal (no painting through thin walls) + unused.
uniform vec4 stamps[MAX_STAMPS * 4];
varying vec3 vLocalPos;
varying vec3 vLocalNormal;

void main() {
  vec3 colour = vec3(0.0);
  float alpha = 0.0;
  vec3 n = normalize(vLocalNormal);
  for (int i = 0; i < MAX_STAMPS; i++) {
    if (i >= stampCount) break;
    vec4 sa = stamps[4 * i];
    vec4 sb = stamps[4 * i + 1];
    vec4 sc = stamps[4 * i + 2];
    vec3 a = sa.xyz;
    vec3 ab = sb.xyz - a;
    float h = clamp(dot(vLocalPos - a, ab) / max(dot(ab, ab), 1e-20), 0.0, 1.0);
    float d = length(vLocalPos - a - ab * h);
    float coverage = 1.0 - smoothstep(sa.w - sb.w, sa.w, d);
    // Faces turned away from the brush (the far side of a thin slab) stay clean.
    coverage *= step(0.0, dot(n, stamps[4 * i + 3].xyz) + 0.35);
    float a_i = coverage * sc.a;
    colour = colour * (1.0 - a_i) + sc.rgb * a_i;
    alpha = alpha + a_i * (1.0 - alpha);
  }
  if (alpha <= 0.0) discard;
  gl_FragColor = vec4(colour, alpha);
}
