// What both viewer pages share (viewer.html: the capture's fixed view; viewer_mesh.html: the mesh
// from any camera), one copy: the BRDF shader code — refshare-core's lobes, the paper's (u, v, w)
// and the RBF evaluated as refshare_rbf::Evaluator does, in f32 (docs/viewer.md) — which both
// fragment shaders insert after their own uniforms (`px` is the texel of the lobe parameters),
// and the script that loads the model's textures and uniforms for it.
"use strict";
// Texels per row of the centre textures (view.rs's ROW).
const ROW = 1024;
// Most RBFs, one a region (gpu_form.rs's MAX_REGIONS).
const MAX_REGIONS = 8;
const BRDF_GLSL = `
uniform sampler2D uC0, uC1, uS0, uS1;
uniform highp sampler2DArray uLobe;
// The model's RBFs (one, or one a region of a regions model): per RBF its first centre, its
// count and 8 vec4 of parameters (view.rs's centre_textures); gRegion picks one (main() sets it).
uniform vec4 uRbfPar[8 * ${MAX_REGIONS}];
uniform int uRbfStart[${MAX_REGIONS}], uRbfN[${MAX_REGIONS}];
uniform float uSPoly[18], uSMetric[5], uSShift[5];
uniform int uDim, uSN, uFamily, uLobes;
// The programs the pages' shaders switch uProgram on (gpu_form.rs's one table, filled in by page.rs).
/*REFSHARE_PROGRAMS*/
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
    ivec2 at = ivec2(k % ${ROW}, k / ${ROW});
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
`;

const TONES = { srgb: 0, reinhard: 1, linear: 2 };

// ---- lights and intensities in render's --light / --intensity syntax ----
const fmt = (v) => v.map((c) => +c.toFixed(5)).join(",");
function unit(v) { const l = Math.hypot(v[0], v[1], v[2]); return l > 0 && Number.isFinite(l) ? v.map((c) => c / l) : null; }
// `point:x,y,z`, `dir:x,y,z` or `x,y,z` (a direction towards the light, normalized).
function parseLight(text) {
  const point = text.startsWith("point:"), body = text.replace(/^(point|dir):/, "");
  const v = body.split(",").map(Number);
  if (v.length !== 3 || !v.every(Number.isFinite)) throw new Error("#light: expected point:x,y,z, dir:x,y,z or x,y,z");
  if (point) return { point: true, p: v };
  const d = unit(v);
  if (!d) throw new Error("#light: a direction must not be zero");
  return { point: false, p: d };
}
const lightText = (L) => (L.point ? "point:" : "dir:") + fmt(L.p);
// One number or r,g,b, each >= 0.
function parseIntensity(text) {
  const v = text.split(",").map(Number);
  if (!((v.length === 1 || v.length === 3) && v.every((c) => Number.isFinite(c) && c >= 0))) throw new Error("#intensity: expected r,g,b or one number, each >= 0");
  return v.length === 1 ? [v[0], v[0], v[0]] : v;
}

// The f32 values of a base64 string (little-endian, as view.rs writes them).
function floats(b64) {
  const bin = atob(b64), bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

// A linked program of two shader sources; a compile or link error is thrown with its log.
function linkProgram(gl, vs, fs) {
  const p = gl.createProgram();
  for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src); gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
    gl.attachShader(p, s);
  }
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
  return p;
}

// A float texture on `unit`, looked up texel by texel (nearest, no wrap-around).
function floatTexture(gl, unit, w, h, data, format) {
  const t = gl.createTexture();
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D, t);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  gl.texImage2D(gl.TEXTURE_2D, 0, format || gl.RGBA32F, w, h, 0, format === gl.R32F ? gl.RED : gl.RGBA, gl.FLOAT, data);
  for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D, p, gl.NEAREST);
  for (const p of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T]) gl.texParameteri(gl.TEXTURE_2D, p, gl.CLAMP_TO_EDGE);
  return t;
}

// An RBF's inputs for `prog` (in use), from view.rs's centre_textures: the centres on units `unit`,
// `unit + 1`; `tag` "" for the model's RBFs (uRbfPar, uRbfStart, uRbfN: one a region), "S" for the
// dichromatic specular one (its parameters as uSPoly, uSMetric, uSShift, uSN).
function loadRbf(gl, prog, rbf, tag, unit) {
  const U = (n) => gl.getUniformLocation(prog, n);
  const counts = rbf ? rbf.n : [], total = counts.reduce((a, b) => a + b, 0);
  const rows = Math.max(1, Math.ceil(total / ROW));
  floatTexture(gl, unit, ROW, rows, rbf ? floats(rbf.c0) : new Float32Array(4 * ROW));
  floatTexture(gl, unit + 1, ROW, rows, rbf ? floats(rbf.c1) : new Float32Array(4 * ROW));
  const texName = tag ? "u" + tag : "uC";
  gl.uniform1i(U(texName + "0"), unit); gl.uniform1i(U(texName + "1"), unit + 1);
  const params = new Float32Array(32 * MAX_REGIONS);
  if (rbf) params.set(rbf.params);
  const ints = (a) => { const o = new Int32Array(MAX_REGIONS); o.set(a); return o; };
  if (tag) {
    gl.uniform1fv(U("u" + tag + "Poly"), params.subarray(0, 18));
    gl.uniform1fv(U("u" + tag + "Metric"), params.subarray(20, 25));
    gl.uniform1fv(U("u" + tag + "Shift"), params.subarray(25, 30));
    gl.uniform1i(U("u" + tag + "N"), total);
  } else {
    gl.uniform4fv(U("uRbfPar"), params);
    gl.uniform1iv(U("uRbfStart"), ints(rbf ? rbf.start : []));
    gl.uniform1iv(U("uRbfN"), ints(counts));
  }
}

// BRDF_GLSL's inputs for `prog` (in use): the RBF's centres on units `unit`, `unit + 1` and its
// polynomial, metric and shift; the lobe's parameters (`w x h` texels a layer) on `unit + 2`.
function loadBrdf(gl, prog, rbf, lobe, unit, w, h) {
  const U = (n) => gl.getUniformLocation(prog, n);
  loadRbf(gl, prog, rbf, "", unit);
  gl.uniform1i(U("uDim"), rbf ? rbf.dim : 0);
  const layers = lobe ? lobe.layers : 1;
  gl.activeTexture(gl.TEXTURE0 + unit + 2);
  gl.bindTexture(gl.TEXTURE_2D_ARRAY, gl.createTexture());
  gl.texImage3D(gl.TEXTURE_2D_ARRAY, 0, gl.RGBA32F, w, h, layers, 0, gl.RGBA, gl.FLOAT,
    lobe ? floats(lobe.params) : new Float32Array(4 * w * h));
  for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D_ARRAY, p, gl.NEAREST);
  gl.uniform1i(U("uLobe"), unit + 2);
  gl.uniform1i(U("uFamily"), lobe ? lobe.family : 0);
  gl.uniform1i(U("uLobes"), lobe ? lobe.lobes : 0);
}

// The whole-number scale the canvas is shown at: `#scale=N`, else the largest (up to 8) at which
// a w x h canvas fits the window beside the panel. The drawn pixels stay the page's own (one per
// capture pixel, or the mesh page's --size); the browser only enlarges them, nearest-pixel.
function displayScale(w, h) {
  const asked = Number(new URLSearchParams(location.hash.slice(1)).get("scale"));
  if (Number.isInteger(asked) && asked >= 1) return asked;
  const fit = Math.floor(Math.min((window.innerWidth - 320) / w, (window.innerHeight - 16) / h));
  return Math.max(1, Math.min(fit, 8));
}

function showCanvas(canvas, w, h) {
  const z = displayScale(w, h);
  canvas.style.width = w * z + "px";
  canvas.style.height = h * z + "px";
}
