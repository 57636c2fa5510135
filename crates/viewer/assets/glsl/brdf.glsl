// The BRDF code both fragment shaders include after their own uniforms (`#pragma
// refshare_brdf`, replaced by page.rs): refshare-core's lobes, the paper's (u, v, w) and the RBF
// evaluated as refshare_rbf::Evaluator does, in f32 (docs/viewer.md). `px` is the texel of the
// lobe parameters. ROW and MAX_REGIONS come from page.rs's constants, the PROGRAM_ constants from
// refshare::gpu's table (the pragma below).
uniform sampler2D uC0, uC1, uS0, uS1;
uniform highp sampler2DArray uLobe;
// The model's RBFs (one, or one a region of a regions model): per RBF its first centre, its
// count and 8 vec4 of parameters (view.rs's centre_textures); gRegion picks one (main() sets it).
uniform vec4 uRbfPar[8 * MAX_REGIONS];
uniform int uRbfStart[MAX_REGIONS], uRbfN[MAX_REGIONS];
uniform float uSPoly[18], uSMetric[5], uSShift[5];
uniform int uDim, uSN, uFamily, uLobes;
// The programs the pages' shaders switch uProgram on (gpu_form.rs's one table, filled in by page.rs).
#pragma refshare_programs
int gRegion = 0;
const float PI = 3.14159265358979, INV_PI = 0.318309886183791;
// Parameter k of the pixel's lobe (gpu_form.rs's natural layout, 4 a layer).
float par(ivec2 px, int k) {
  vec4 t = texelFetch(uLobe, ivec3(px, k >> 2), 0);
  int c = k & 3;
  return c == 0 ? t.x : c == 1 ? t.y : c == 2 ? t.z : t.w;
}
vec3 par3(ivec2 px, int k) { return vec3(par(px, k), par(px, k + 1), par(px, k + 2)); }
// refshare-core's Ward, Cook-Torrance and Lafortune (crates/core/src/models/) without a local
// frame: lz = n.l, vz = n.v, tangential parts by cross products (no cancellation near the peak).
vec3 lobe(ivec2 px, vec3 n, vec3 l, vec3 v) {
  float lz = dot(n, l), vz = dot(n, v);
  vec3 f = par3(px, 0) * INV_PI;
  if (uFamily == 0) {
    vec3 h = l + v, c = cross(n, h);
    float al = par(px, 6), a2 = max(al * al, 1e-12), hz = dot(n, h), hz2 = max(hz * hz, 1e-30);
    float t = dot(c, c) / hz2;
    float s = t > 700.0 * a2 ? 0.0 : (1.0 + t) / (PI * a2 * hz2) * exp(-t / a2);
    f += par3(px, 3) * s;
  } else if (uFamily == 1) {
    vec3 h = l + v;
    h = h / sqrt(dot(h, h));
    vec3 c = cross(n, h);
    float nh = dot(n, h), vh = dot(v, h), m = par(px, 6), m2 = max(m * m, 1e-12), f0 = par(px, 7);
    float nh2 = nh * nh, e = -dot(c, c) / (nh2 * m2), s = 0.0;
    if (e >= -700.0) {
      float d = exp(e) / (PI * m2 * nh2 * nh2);
      float g = min(min(1.0 / (lz * vz), 2.0 * nh / (vh * lz)), 2.0 * nh / (vh * vz));
      float x = max(1.0 - vh, 0.0);
      s = d * (f0 + (1.0 - f0) * (x * x * x * x * x)) * g / 4.0;
    }
    f += par3(px, 3) * s;
  } else {
    float txy = dot(l - lz * n, v - vz * n);
    for (int j = 0; j < uLobes; j++) {
      int k = 3 + 6 * j;
      float base = par(px, k) * txy + par(px, k + 1) * lz * vz;
      if (base > 0.0) f += par3(px, k + 3) * exp2(par(px, k + 2) * log2(base));
    }
  }
  return f;
}
vec3 uvw(vec3 n, vec3 l, vec3 v) {
  vec3 h = normalize(l + v);
  float ch = dot(n, h);
  vec3 b = cross(n, h);
  float sh = length(b);
  vec3 t = h * ch - n;
  float dx = dot(l, t), dy = dot(l, b), r2 = dx * dx + dy * dy;
  float c2 = 1.0, s2 = 0.0;
  if (r2 > 1e-20) { c2 = (dx * dx - dy * dy) / r2; s2 = 2.0 * dx * dy / r2; }
  float td = atan(length(l - v), length(l + v));
  return vec3(sh * c2, sh * s2, td / 1.5707963267948966);
}
// An RBF (its n centres from index start on c0t, c1t) as refshare_rbf::Evaluator sums it.
vec3 rbfOf(float q[5], sampler2D c0t, sampler2D c1t, int start, int n, float poly[18], float metric[5], float shift[5]) {
  vec3 f = vec3(poly[0], poly[1], poly[2]);
  for (int j = 0; j < 5; j++) if (j < uDim) f += q[j] * vec3(poly[3 + 3 * j], poly[4 + 3 * j], poly[5 + 3 * j]);
  vec4 s = vec4(0.0); float s4 = 0.0;
  for (int j = 0; j < 4; j++) if (j < uDim) s[j] = q[j] * metric[j] - shift[j];
  if (uDim > 4) s4 = q[4] * metric[4] - shift[4];
  // Blocks of 128 centres in f32, blocks added with compensation (the CPU adds them in f64).
  vec3 sum = vec3(0.0), carry = vec3(0.0), block = vec3(0.0);
  for (int i = 0; i < n; i++) {
    int k = start + i;
    ivec2 at = ivec2(k % ROW, k / ROW);
    vec4 c0 = texelFetch(c0t, at, 0), c1 = texelFetch(c1t, at, 0);
    vec4 d = s - c0; float d4 = s4 - c1.x;
    block += c1.yzw * sqrt(dot(d, d) + d4 * d4);
    if ((i & 127) == 127 || i == n - 1) {
      vec3 y = block - carry, t = sum + y;
      carry = (t - sum) - y; sum = t; block = vec3(0.0);
    }
  }
  return f + sum;
}
float rbfPar(int k) {
  vec4 t = uRbfPar[8 * gRegion + (k >> 2)];
  int c = k & 3;
  return c == 0 ? t.x : c == 1 ? t.y : c == 2 ? t.z : t.w;
}
vec3 rbf(float q[5]) {
  float p[18], m[5], s[5];
  for (int k = 0; k < 18; k++) p[k] = rbfPar(k);
  for (int k = 0; k < 5; k++) { m[k] = rbfPar(20 + k); s[k] = rbfPar(25 + k); }
  return rbfOf(q, uC0, uC1, uRbfStart[gRegion], uRbfN[gRegion], p, m, s);
}
// The RBF's query at surface point xy under the angles a = uvw(): (x, y, u, v, w) for 5-D RBFs,
// (x, y, u, v) for the single-image model's 4-D one (rbfOf reads uDim coordinates), (u, v, w).
void rbfQuery(vec2 xy, vec3 a, out float q[5]) {
  if (uDim == 3) { q[0] = a.x; q[1] = a.y; q[2] = a.z; q[3] = 0.0; q[4] = 0.0; }
  else { q[0] = xy.x; q[1] = xy.y; q[2] = a.x; q[3] = a.y; q[4] = a.z; }
}
// The dichromatic model's one-channel specular RBF (handed over in the first of three channels).
float specular(float q[5]) { return rbfOf(q, uS0, uS1, 0, uSN, uSPoly, uSMetric, uSShift).x; }
float srgb(float c) {
  c = clamp(c, 0.0, 1.0);
  return c <= 0.0031308 ? c * 12.92 : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}
