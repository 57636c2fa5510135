#version 300 es
// The renderer's arithmetic (crates/render/src/render.rs, gpu_form.rs) per pixel of the capture's
// fixed view, in f32; the BRDF functions are brdf.glsl's, shared with the mesh page.
precision highp float; precision highp int; precision highp sampler2D;
uniform sampler2D uGeo, uSurf, uPix, uAmb, uHeight, uPos, uRegion;
uniform vec3 uLight, uView, uE;
uniform float uExposure;
uniform int uTone, uProgram, uH, uW, uShadows, uPoint;
uniform float uTop, uOutside, uStart, uStep, uMargin, uMinHorizontal;
out vec4 color;
#pragma refshare_brdf
// The height-field shadow ray of crates/render/src/shadows.rs: nearest-pixel look-ups along
// the light's image direction, Rust's round() as floor(x + 0.5) with the border at -0.5.
bool occluded(ivec2 px, vec3 l) {
  float start = texelFetch(uHeight, px, 0).x, hor = sqrt(l.x * l.x + l.y * l.y);
  if (start <= uOutside || hor < uMinHorizontal) return false;
  float dc = l.x / hor, dr = -l.y / hor, rise = l.z / hor, t = uStart;
  for (int k = 0; k < 2 * (uW + uH) + 4; k++) {
    float ray = start + t * rise, x = float(px.x) + t * dc, y = float(px.y) + t * dr;
    if (ray > uTop || x <= -0.5 || y <= -0.5) return false;
    float c = floor(x + 0.5), r = floor(y + 0.5);
    if (c >= float(uW) || r >= float(uH)) return false;
    if (texelFetch(uHeight, ivec2(int(c), int(r)), 0).x > ray + uMargin) return true;
    t += uStep;
  }
  return false;
}
void main() {
  ivec2 px = ivec2(int(gl_FragCoord.x), uH - 1 - int(gl_FragCoord.y));
  vec4 g = texelFetch(uGeo, px, 0);
  if (g.w < 0.5) { color = vec4(0.0, 0.0, 0.0, 1.0); return; }
  vec3 n = normalize(g.xyz);
  vec3 rad = uE * texelFetch(uAmb, px, 0).rgb;
  // Light::towards: a direction, or towards a point light with the factor 1/d².
  vec3 l = uLight;
  float s = 1.0;
  if (uPoint == 1) {
    vec3 d = uLight - texelFetch(uPos, px, 0).xyz;
    float d2 = max(dot(d, d), 1e-30);
    l = d / sqrt(d2); s = 1.0 / d2;
  }
  float ci = dot(n, l);
  if (ci > 0.0 && dot(n, uView) > 0.0 && (uShadows == 0 || !occluded(px, l))) {
    // P in rgb; the scale S of the RBF term in P + S·rbf in alpha.
    vec4 pix = texelFetch(uPix, px, 0);
    vec3 p = pix.rgb, f;
    if (uProgram == PROGRAM_PER_PIXEL) {
      f = p;
    } else if (uProgram == PROGRAM_LOBE) {
      f = max(lobe(px, n, l, uView), 0.0);
    } else {
      vec3 a = uvw(n, l, uView);
      vec2 xy = texelFetch(uSurf, px, 0).xy;
      // A regions model: the RBF of the pixel's region.
      gRegion = int(texelFetch(uRegion, px, 0).r + 0.5);
      float q[5];
      rbfQuery(xy, a, q);
      vec3 r = rbf(q);
      f = uProgram == PROGRAM_RBF ? r : (uProgram == PROGRAM_TIMES_RBF || uProgram == PROGRAM_DICHROMATIC) ? p * r : p + pix.a * r;
      // The hybrid: its lobe clamped, then the diffuse-base part added before the one clamp.
      if (uProgram == PROGRAM_LOBE_PLUS_RBF) f = max(lobe(px, n, l, uView), 0.0) + f;
      // The dichromatic model: albedo times diffuse RBF clamped, plus the specular RBF clamped.
      if (uProgram == PROGRAM_DICHROMATIC) f = max(f, 0.0) + max(specular(q), 0.0);
      // The single-image model: a/pi plus its one-channel gloss RBF clamped.
      if (uProgram == PROGRAM_PLUS_GLOSS) f = p + max(r.x, 0.0);
      f = max(f, 0.0);
    }
    rad += uE * (s * ci) * f;
  }
  vec3 c = rad * uExposure;
  if (uTone == 1) c = c / (1.0 + c);
  if (uTone == 2) color = vec4(clamp(c, 0.0, 1.0), 1.0);
  else color = vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1.0);
}
