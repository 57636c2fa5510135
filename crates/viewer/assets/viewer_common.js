// What the page's script (viewer_page.js) and both view modules (view_capture.js: the capture's
// fixed view; view_mesh.js: the mesh from any camera) use: the constants and the shaders page.rs
// fills in, vectors, the lights' syntax, and the loading of the model's textures and uniforms for
// the BRDF shader code (assets/glsl/brdf.glsl).
"use strict";
// The constants the pages and their shaders share (page.rs's one table: ROW, MAX_REGIONS,
// MESH_ROW, SHADOW_SIDE, FACE_SIDE), and the shaders (assets/glsl/, assembled by page.rs).
/*REFSHARE_CONSTANTS*/
const SHADERS = /*REFSHARE_SHADERS*/;

const TONES = { srgb: 0, reinhard: 1, linear: 2 };

// ---- 3-vectors ----
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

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
