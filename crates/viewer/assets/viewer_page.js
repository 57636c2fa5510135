// The page around either view module (view_capture.js, view_mesh.js; page.rs puts one in): the
// light, intensity, exposure and tone controls, the URL hash, the text lines, the nearest photo.
// The module draws, reads and writes its own URL keys (camera, size, shadows) and moves the light
// or camera on drags, calling changed().
//
// A view module defines makeView(D, canvas, gl, state, changed), returning { size(): [w, h],
// draw(), hashIn(args, attempt), hashOut(): [before, after], cameraText(), help, url }.
"use strict";
const D = JSON.parse(document.getElementById("refshare-data").textContent);
const canvas = document.getElementById("view");
document.getElementById("title").textContent = D.title;
const gl = canvas.getContext("webgl2", { antialias: false, preserveDrawingBuffer: true });
if (!gl) throw new Error(document.getElementById("error").textContent = "this browser has no WebGL2");

const state = { light: parseLight(D.light), intensity: D.intensity, exposure: D.exposure, tone: "srgb" };
const view = makeView(D, canvas, gl, state, changed);
document.getElementById("help").textContent = view.help;
document.getElementById("url").textContent = view.url;
const expo = document.getElementById("exposure");
if (!D.photos) document.getElementById("photo").hidden = true;

function draw() {
  const [W, H] = view.size();
  if (canvas.width !== W || canvas.height !== H) {
    canvas.width = W; canvas.height = H;
    showCanvas(canvas, W, H);
  }
  const t0 = performance.now();
  view.draw();
  document.getElementById("frameTime").textContent = "frame " + (performance.now() - t0).toFixed(1) + " ms";
  document.getElementById("cameraText").textContent = view.cameraText();
  document.getElementById("lightText").textContent = "light " + lightText(state.light) + ", intensity " + fmt(state.intensity);
  document.getElementById("exposureText").textContent = state.exposure.toPrecision(3);
  expo.value = Math.log2(state.exposure / D.exposure);
  document.getElementById("tone").value = state.tone;
  nearestPhoto();
}

// The photograph whose light is nearest the current one (from the object's centre for a point
// light), beside the render.
function nearestPhoto() {
  if (!D.photos) return;
  const L = state.light;
  const l = (L.point ? unit(sub(L.p, D.centre)) : L.p) || [0, 0, 1];
  let best = -2, pick = null;
  for (const p of D.photos) {
    const d = dot(p.light, l);
    if (d > best) { best = d; pick = p; }
  }
  if (!pick) return;
  const img = document.getElementById("photoImg");
  if (img.dataset.name !== pick.name) {
    img.src = "data:image/png;base64," + pick.png;
    img.dataset.name = pick.name;
  }
  document.getElementById("photoName").textContent = "nearest photo: " + pick.name;
}

// The URL hash: the view's keys, then the light (as render's --light; a light given without an
// intensity has intensity 1, as render's --intensity), exposure and tone. Errors are listed.
function fromHash() {
  const args = new URLSearchParams(location.hash.slice(1));
  const errors = [];
  const attempt = (f) => { try { f(); } catch (e) { errors.push(e.message); } };
  view.hashIn(args, attempt);
  if (args.has("light")) attempt(() => { state.light = parseLight(args.get("light")); });
  if (args.has("intensity")) attempt(() => { state.intensity = parseIntensity(args.get("intensity")); });
  else if (args.has("light")) state.intensity = [1, 1, 1];
  if (args.has("exposure")) attempt(() => {
    const e = Number(args.get("exposure"));
    if (!(e > 0 && Number.isFinite(e))) throw new Error("#exposure: expected a number > 0");
    state.exposure = e;
  });
  if (args.has("tone") && args.get("tone") in TONES) state.tone = args.get("tone");
  document.getElementById("error").textContent = errors.join("; ");
}

function setHash() {
  const [before, after] = view.hashOut();
  history.replaceState(null, "", "#" + before + "light=" + lightText(state.light) + "&intensity=" + fmt(state.intensity) +
    "&exposure=" + state.exposure.toPrecision(4) + "&tone=" + state.tone + after);
}

function changed() { setHash(); draw(); }

expo.addEventListener("input", () => { state.exposure = D.exposure * Math.pow(2, Number(expo.value)); changed(); });
document.getElementById("tone").addEventListener("change", (ev) => { state.tone = ev.target.value; changed(); });
window.addEventListener("hashchange", () => { fromHash(); draw(); showCanvas(canvas, ...view.size()); });
window.addEventListener("resize", () => showCanvas(canvas, ...view.size()));
fromHash();
draw();
