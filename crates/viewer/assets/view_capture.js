// The capture's fixed view (viewer_page.js's view module for single-view captures): one pixel a
// capture pixel, orthographic, shaded by capture.frag over a full-window triangle; dragging on the
// object turns the light.
"use strict";
function makeView(D, canvas, gl, state, changed) {
  const W = D.width, H = D.height;
  const prog = linkProgram(gl, SHADERS.capture_vert, SHADERS.capture_frag);
  gl.useProgram(prog);
  const buf = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, buf);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
  const loc = gl.getAttribLocation(prog, "p");
  gl.enableVertexAttribArray(loc);
  gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);

  const texture = (unit, name, data) => {
    floatTexture(gl, unit, W, H, data);
    gl.uniform1i(gl.getUniformLocation(prog, name), unit);
  };
  const zeros = () => new Float32Array(4 * W * H);
  texture(0, "uGeo", floats(D.geometry));
  texture(1, "uSurf", floats(D.surface));
  texture(2, "uPix", D.perPixel ? floats(D.perPixel) : zeros());
  texture(3, "uAmb", D.ambient ? floats(D.ambient) : zeros());
  loadBrdf(gl, prog, D.rbf, D.lobe, 4, W, H);
  loadRbf(gl, prog, D.specular, "S", 8);
  texture(7, "uHeight", D.shadows ? floats(D.shadows.heights) : zeros());
  texture(10, "uPos", floats(D.position));
  texture(11, "uRegion", D.regions ? floats(D.regions) : zeros());
  const U = (n) => gl.getUniformLocation(prog, n);
  gl.uniform1i(U("uProgram"), D.program);
  gl.uniform1i(U("uH"), H);
  gl.uniform1i(U("uW"), W);
  gl.uniform1i(U("uShadows"), D.shadows ? 1 : 0);
  if (D.shadows) {
    const S = D.shadows;
    gl.uniform1f(U("uTop"), S.top); gl.uniform1f(U("uOutside"), S.outside);
    gl.uniform1f(U("uStart"), S.start); gl.uniform1f(U("uStep"), S.step);
    gl.uniform1f(U("uMargin"), S.margin); gl.uniform1f(U("uMinHorizontal"), S.minHorizontal);
  }
  gl.uniform3fv(U("uView"), D.view);

  const probe = new Uint8Array(4);
  function draw() {
    gl.uniform3fv(U("uLight"), state.light.p);
    gl.uniform1i(U("uPoint"), state.light.point ? 1 : 0);
    gl.uniform3fv(U("uE"), state.intensity);
    gl.uniform1f(U("uExposure"), state.exposure);
    gl.uniform1i(U("uTone"), TONES[state.tone]);
    gl.viewport(0, 0, W, H);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    // Reading a pixel back waits for the draw (gl.finish() alone need not).
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, probe);
  }

  // The direction under the pointer on a sphere facing the viewer: a point light moves on its
  // sphere about the object's centre, a directional one turns.
  let dragging = false;
  function dragTo(ev) {
    const r = canvas.getBoundingClientRect();
    const a = 2 * (ev.clientX - r.left) / r.width - 1, b = 1 - 2 * (ev.clientY - r.top) / r.height;
    const z2 = 1 - a * a - b * b;
    const dir = unit([a, b, z2 > 0 ? Math.sqrt(z2) : 0]);
    if (!dir) return;
    if (state.light.point) {
      const r = Math.hypot(...sub(state.light.p, D.centre));
      state.light = { point: true, p: add(D.centre, scale(dir, r)) };
    } else state.light = { point: false, p: dir };
    changed();
  }
  canvas.addEventListener("pointerdown", (ev) => { dragging = true; canvas.setPointerCapture(ev.pointerId); dragTo(ev); });
  canvas.addEventListener("pointermove", (ev) => { if (dragging) dragTo(ev); });
  canvas.addEventListener("pointerup", () => { dragging = false; });

  return {
    size: () => [W, H],
    draw,
    hashIn: () => {},
    hashOut: () => ["", ""],
    cameraText: () => "",
    help: "Drag on the object to move the light.",
    url: "#light=dir:x,y,z|point:x,y,z&intensity=r,g,b&exposure=e&tone=srgb&scale=n",
  };
}
