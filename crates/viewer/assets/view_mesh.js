// A multi-view capture's mesh from any pinhole camera (viewer_page.js's view module for mesh
// captures): the mesh rasterised by mesh.vert and shaded by mesh.frag with the model's data on its
// texel grid, cast shadows from a shadow map drawn from the light (shadow.vert, shadow.frag);
// dragging moves the light, right or shift drag orbits the camera, the wheel zooms.
"use strict";
function makeView(D, canvas, gl, state, changed) {
  const M = D.mesh;
  document.getElementById("controls").innerHTML =
    '<label><input id="orbit" type="checkbox"> drag orbits the camera</label>' +
    '<label><input id="shadows" type="checkbox" checked> cast shadows (shadow map)</label>';

  // ---- cameras: render --camera's syntax and the pinhole of docs/multiview.md §2 ----
  // `look-at:EX,EY,EZ,TX,TY,TZ,UX,UY,UZ,FOV` as Pinhole::look_at builds it (the same arithmetic
  // in doubles), or `krt:FX,FY,CX,CY,R11..R33,T1,T2,T3`. Returns {pinhole, lookAt?} or throws.
  function parseCamera(text, w, h) {
    const at = text.indexOf(":");
    const kind = text.slice(0, at), v = text.slice(at + 1).split(",").map(Number);
    if (at < 0 || !v.every(Number.isFinite)) throw new Error("#camera: expected look-at:… or krt:… with numbers");
    if (kind === "look-at") {
      if (v.length !== 10) throw new Error("#camera look-at: " + v.length + " numbers, expected 10 (eye, target, up, fov)");
      const L = { eye: v.slice(0, 3), target: v.slice(3, 6), up: v.slice(6, 9), fov: v[9] };
      return { pinhole: lookAt(L, w, h), lookAt: L };
    }
    if (kind === "krt") {
      if (v.length !== 16) throw new Error("#camera krt: " + v.length + " numbers, expected 16 (fx, fy, cx, cy, R row by row, t)");
      const P = { fx: v[0], fy: v[1], cx: v[2], cy: v[3], r: [v.slice(4, 7), v.slice(7, 10), v.slice(10, 13)], t: v.slice(13, 16) };
      if (!(P.fx > 0 && P.fy > 0)) throw new Error("#camera krt: focal lengths must be > 0");
      return { pinhole: P, lookAt: null };
    }
    throw new Error("#camera " + kind + ": expected look-at or krt");
  }
  function lookAt(L, w, h) {
    if (!(L.fov > 0 && L.fov < 180)) throw new Error("#camera: field of view must be in (0, 180) degrees");
    const forward = unit(sub(L.target, L.eye));
    if (!forward) throw new Error("#camera: eye and target coincide");
    const right = unit(cross(forward, L.up));
    if (!right) throw new Error("#camera: up is zero or parallel to the view direction");
    const down = cross(forward, right), r = [right, down, forward];
    const t = r.map((row) => -dot(row, L.eye));
    const f = 0.5 * h / Math.tan(0.5 * L.fov * Math.PI / 180);
    return { fx: f, fy: f, cx: 0.5 * w, cy: 0.5 * h, r, t };
  }
  const centreOf = (P) => [0, 1, 2].map((j) => -(P.r[0][j] * P.t[0] + P.r[1][j] * P.t[1] + P.r[2][j] * P.t[2]));
  // A look-at equivalent of any pinhole (for orbiting a krt camera): its centre, looking along its
  // axis at the sphere's depth, its up, the vertical field of view of its fy over the height.
  function asLookAt(P, h) {
    const eye = centreOf(P), forward = P.r[2];
    const dist = Math.max(dot(sub(M.sphere, eye), forward), 1e-3 * M.radius);
    return { eye, target: add(eye, scale(forward, dist)), up: scale(P.r[1], -1), fov: 2 * Math.atan(0.5 * h / P.fy) * 180 / Math.PI };
  }
  const lookAtText = (L) => "look-at:" + fmt([...L.eye, ...L.target, ...L.up, L.fov]);


  // ---- WebGL ----
  const floatTargets = !!gl.getExtension("EXT_color_buffer_float");

  // The shaders are assets/glsl/mesh.vert, mesh.frag (with brdf.glsl), shadow.vert and shadow.frag.
  const meshProg = linkProgram(gl, SHADERS.mesh_vert, SHADERS.mesh_frag);
  const shadowProg = linkProgram(gl, SHADERS.shadow_vert, SHADERS.shadow_frag);

  // No vertex attributes: the shaders read the corners from the mesh texture.
  gl.bindVertexArray(gl.createVertexArray());

  const texture = (unit, w, h, data, format) => floatTexture(gl, unit, w, h, data, format);
  {
    // 8 floats a corner as 2 RGBA texels, rows of MESH_ROW texels, the last row padded.
    const corners = floats(M.vertices), texels = corners.length / 4, rows = Math.max(1, Math.ceil(texels / MESH_ROW));
    const data = new Float32Array(4 * MESH_ROW * rows);
    data.set(corners);
    texture(7, MESH_ROW, rows, data);
  }
  for (const p of [meshProg, shadowProg]) { gl.useProgram(p); gl.uniform1i(gl.getUniformLocation(p, "uMesh"), 7); }
  gl.useProgram(meshProg);
  const U = (n) => gl.getUniformLocation(meshProg, n);
  const GW = D.grid ? D.grid[0] : 1, GH = D.grid ? D.grid[1] : 1;
  const one = () => new Float32Array(4 * GW * GH);
  texture(0, GW, GH, D.texels ? floats(D.texels) : one()); gl.uniform1i(U("uTex"), 0);
  texture(1, GW, GH, D.ambient ? floats(D.ambient) : one()); gl.uniform1i(U("uAmbTex"), 1);
  texture(2, GW, GH, D.points ? floats(D.points) : one()); gl.uniform1i(U("uPoints"), 2);
  texture(10, GW, GH, D.regions ? floats(D.regions) : one()); gl.uniform1i(U("uRegion"), 10);
  // A homogeneous lobe: its one parameter set as a 1x1 texel array (lobe() reads texel 0); a
  // per-point lobe: the parameters of each texel's fitted point, on the grid.
  loadBrdf(gl, meshProg, D.rbf, D.lobe, 3, D.lobeOnGrid ? GW : 1, D.lobeOnGrid ? GH : 1);
  gl.uniform1i(U("uLobeOnGrid"), D.lobeOnGrid ? 1 : 0);
  loadRbf(gl, meshProg, D.specular, "S", 8);
  gl.uniform1i(U("uProgram"), D.program);
  gl.uniform2i(U("uGrid"), GW, GH);
  gl.uniform1i(U("uHasAmb"), D.ambient ? 1 : 0);
  gl.uniform1i(U("uSpherical"), M.spherical ? 1 : 0);
  gl.uniform3fv(U("uCentre"), M.boxCentre);

  // The shadow map: an R32F key texture with a depth buffer, drawn from the light.
  const shadowTex = texture(6, SHADOW_SIDE, SHADOW_SIDE, null, gl.R32F);
  const shadowFbo = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, shadowFbo);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, shadowTex, 0);
  const depthRb = gl.createRenderbuffer();
  gl.bindRenderbuffer(gl.RENDERBUFFER, depthRb);
  gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, SHADOW_SIDE, SHADOW_SIDE);
  gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depthRb);
  const shadowReady = floatTargets && gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE;
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.useProgram(meshProg);
  gl.uniform1i(U("uShadow"), 6);

  // Column-major 4x4 matrices for the light's view and projection (OpenGL conventions).
  function viewMatrix(eye, target) {
    const f = unit(sub(target, eye));
    const up = Math.abs(f[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0];
    const s = unit(cross(f, up)), u = cross(s, f);
    return [s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1];
  }
  function mul(a, b) {
    const o = new Array(16).fill(0);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) for (let k = 0; k < 4; k++) o[4 * c + r] += a[4 * k + r] * b[4 * c + k];
    return o;
  }
  // The light's frustum around the mesh's bounding sphere: perspective from a point light outside
  // it, orthographic along a directional light; six 90-degree faces from a point light inside it
  // (`faces`: their view-projections, +x, -x, +y, -y, +z, -z).
  function lightFrustum(light) {
    const R = M.radius * 1.01, C = M.sphere;
    if (light.point) {
      const d = Math.hypot(...sub(light.p, C));
      if (d <= R * 1.05) {
        const near = 1e-4 * R, far = d + R;
        const proj = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, 2 * far * near / (near - far), 0];
        const axes = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
        return { faces: axes.map((a) => mul(proj, viewMatrix(light.p, add(light.p, a)))), reach: 0 };
      }
      const half = Math.asin(R / d), near = d - R, far = d + R, f = 1 / Math.tan(half);
      const proj = [f, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, 2 * far * near / (near - far), 0];
      // World size of a texel per unit distance from the light.
      return { vp: mul(proj, viewMatrix(light.p, C)), texelWorld: 2 * Math.tan(half) / SHADOW_SIDE, reach: 0 };
    }
    // From 2R beyond the centre the sphere lies at view depths R..3R, mapped onto [-1, 1].
    const eye = add(C, scale(light.p, 2 * R));
    const proj = [1 / R, 0, 0, 0, 0, 1 / R, 0, 0, 0, 0, -1 / R, 0, 0, 0, -2, 1];
    return { vp: mul(proj, viewMatrix(eye, C)), texelWorld: 2 * R / SHADOW_SIDE, reach: dot(light.p, C) + 2 * R };
  }


  // ---- state, URL hash, drawing ----
  {
    const c = parseCamera(D.camera, D.size[0], D.size[1]);
    Object.assign(state, { camera: c.pinhole, lookAt: c.lookAt, size: D.size.slice(), shadows: true, mask: false });
  }

  function drawShadowMap(frustum) {
    gl.useProgram(shadowProg);
    const S = (n) => gl.getUniformLocation(shadowProg, n);
    if (frustum.vp) gl.uniformMatrix4fv(S("uLightVP"), false, new Float32Array(frustum.vp));
    gl.uniform3fv(S("uLight"), state.light.p);
    gl.uniform1f(S("uLightReach"), frustum.reach);
    gl.uniform1i(S("uPointLight"), state.light.point ? 1 : 0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, shadowFbo);
    gl.viewport(0, 0, SHADOW_SIDE, SHADOW_SIDE);
    gl.clearBufferfv(gl.COLOR, 0, [1e30, 0, 0, 0]);
    gl.clear(gl.DEPTH_BUFFER_BIT);
    if (frustum.faces) {
      // Each face in its own tile (the scissor keeps wide triangles' clipped parts in it).
      gl.enable(gl.SCISSOR_TEST);
      frustum.faces.forEach((vp, f) => {
        const x = (f % 3) * FACE_SIDE, y = Math.floor(f / 3) * FACE_SIDE;
        gl.viewport(x, y, FACE_SIDE, FACE_SIDE);
        gl.scissor(x, y, FACE_SIDE, FACE_SIDE);
        gl.uniformMatrix4fv(S("uLightVP"), false, new Float32Array(vp));
        gl.drawArrays(gl.TRIANGLES, 0, M.corners);
      });
      gl.disable(gl.SCISSOR_TEST);
    } else {
      gl.drawArrays(gl.TRIANGLES, 0, M.corners);
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  const probe = new Uint8Array(4);
  function draw() {
    const [W, H] = state.size, P = state.camera, eye = centreOf(P);
    gl.enable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);
    const frustum = shadowReady && state.shadows ? lightFrustum(state.light) : null;
    if (frustum) drawShadowMap(frustum);
    document.getElementById("shadows").checked = state.shadows;
    document.getElementById("shadowNote").textContent = frustum ? "" : !state.shadows ? "cast shadows are not drawn (turned off)" : !shadowReady
      ? "cast shadows are not drawn: this browser cannot render to float textures"
      : "";
    gl.useProgram(meshProg);
    // GLSL's mat3 is column-major: column j holds R[.][j].
    gl.uniformMatrix3fv(U("uR"), false, new Float32Array([0, 1, 2].flatMap((j) => [P.r[0][j], P.r[1][j], P.r[2][j]])));
    gl.uniform3fv(U("uT"), P.t);
    gl.uniformMatrix3fv(U("uRt"), false, new Float32Array(P.r.flat()));
    gl.uniform4f(U("uK"), P.fx, P.fy, P.cx, P.cy);
    gl.uniform2f(U("uSize"), W, H);
    // Depth range around the bounding sphere as the camera sees it (near kept in front of the eye).
    const depth = dot(sub(M.sphere, eye), P.r[2]);
    gl.uniform2f(U("uDepth"), Math.max(depth - 1.1 * M.radius, 1e-3 * M.radius), depth + 1.1 * M.radius);
    gl.uniform3fv(U("uEye"), eye);
    gl.uniform3fv(U("uLight"), state.light.p);
    gl.uniform1i(U("uPointLight"), state.light.point ? 1 : 0);
    gl.uniform1i(U("uShadowMode"), !frustum ? 0 : frustum.faces ? 2 : 1);
    if (frustum && frustum.faces) {
      gl.uniformMatrix4fv(U("uFaceVP"), false, new Float32Array(frustum.faces.flat()));
    } else if (frustum) {
      gl.uniformMatrix4fv(U("uLightVP"), false, new Float32Array(frustum.vp));
      gl.uniform1f(U("uTexelWorld"), frustum.texelWorld);
      gl.uniform1f(U("uLightReach"), frustum.reach);
    }
    gl.uniform1f(U("uExposure"), state.exposure);
    gl.uniform3fv(U("uE"), state.intensity);
    gl.uniform1i(U("uTone"), TONES[state.tone]);
    gl.uniform1i(U("uShowMask"), state.mask ? 1 : 0);
    gl.viewport(0, 0, W, H);
    gl.clearColor(0, 0, 0, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.drawArrays(gl.TRIANGLES, 0, M.corners);
    // Reading a pixel back waits for the draw (gl.finish() alone need not).
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, probe);
  }

  // The view's own URL keys, read before the page's: the size, then the camera at that size.
  function hashIn(args, attempt) {
    if (args.has("size")) attempt(() => {
      const s = args.get("size").split(",").map(Number);
      if (s.length !== 2 || !s.every((v) => Number.isInteger(v) && v > 0 && v <= 4096)) throw new Error("#size: expected w,h (1 to 4096)");
      state.size = s;
    });
    if (args.has("camera")) attempt(() => {
      const c = parseCamera(args.get("camera"), state.size[0], state.size[1]);
      state.camera = c.pinhole; state.lookAt = c.lookAt;
    });
    else if (state.lookAt) state.camera = lookAt(state.lookAt, state.size[0], state.size[1]);
    state.shadows = args.get("shadows") !== "off";
    state.mask = args.get("show") === "mask";
  }
  const cameraText = () => (state.lookAt ? lookAtText(state.lookAt) : D.camera);
  const hashOut = () => ["camera=" + cameraText() + "&size=" + state.size.join(",") + "&", state.shadows ? "" : "&shadows=off"];

  // Left drag: the light, as the direction under the pointer on a sphere facing the camera (a point
  // light keeps its distance from the mesh's centre). Orbit: the camera's eye about its target.
  let drag = null;
  function pointer(ev) {
    const r = canvas.getBoundingClientRect();
    return [2 * (ev.clientX - r.left) / r.width - 1, 1 - 2 * (ev.clientY - r.top) / r.height];
  }
  function moveLight(ev) {
    const [a, b] = pointer(ev), P = state.camera, z2 = 1 - a * a - b * b;
    const dir = unit(add(add(scale(P.r[0], a), scale(P.r[1], -b)), scale(P.r[2], -(z2 > 0 ? Math.sqrt(z2) : 0))));
    if (!dir) return;
    if (state.light.point) {
      const dist = Math.hypot(...sub(state.light.p, M.sphere));
      state.light = { point: true, p: add(M.sphere, scale(dir, dist)) };
    } else state.light = { point: false, p: dir };
  }
  function orbit(ev) {
    const [a, b] = pointer(ev);
    const L = drag.start, offset = sub(L.eye, L.target), up = unit(L.up);
    const turn = (v, axis, angle) => {
      const c = Math.cos(angle), s = Math.sin(angle);
      return add(add(scale(v, c), scale(cross(axis, v), s)), scale(axis, dot(axis, v) * (1 - c)));
    };
    let o = turn(offset, up, -Math.PI * (a - drag.at[0]));
    const right = unit(cross(o, up));
    const tilted = right ? turn(o, right, Math.PI / 2 * (b - drag.at[1])) : o;
    // Keep the eye off the up axis (look-at needs up not parallel to the view).
    if (Math.abs(dot(unit(tilted), up)) < 0.995) o = tilted;
    state.lookAt = { ...L, eye: add(L.target, o) };
    state.camera = lookAt(state.lookAt, state.size[0], state.size[1]);
  }
  function ensureLookAt() {
    if (!state.lookAt) state.lookAt = asLookAt(state.camera, state.size[1]);
  }
  canvas.addEventListener("contextmenu", (ev) => ev.preventDefault());
  canvas.addEventListener("pointerdown", (ev) => {
    canvas.setPointerCapture(ev.pointerId);
    const orbiting = ev.button === 2 || ev.shiftKey || document.getElementById("orbit").checked;
    if (orbiting) { ensureLookAt(); drag = { orbit: true, at: pointer(ev), start: state.lookAt }; }
    else { drag = { orbit: false }; moveLight(ev); changed(); }
  });
  canvas.addEventListener("pointermove", (ev) => {
    if (!drag) return;
    if (drag.orbit) orbit(ev); else moveLight(ev);
    changed();
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    ensureLookAt();
    const L = state.lookAt, k = Math.exp(0.001 * ev.deltaY);
    const offset = scale(sub(L.eye, L.target), k);
    if (Math.hypot(...offset) > 1e-3 * M.radius) state.lookAt = { ...L, eye: add(L.target, offset) };
    state.camera = lookAt(state.lookAt, state.size[0], state.size[1]);
    changed();
  }, { passive: false });
  document.getElementById("shadows").addEventListener("change", (ev) => { state.shadows = ev.target.checked; changed(); });

  return {
    size: () => state.size,
    draw,
    hashIn,
    hashOut,
    cameraText: () => "camera " + cameraText(),
    help: "Drag: move the light. Right button, shift-drag or the box above: orbit the camera. Wheel: zoom.",
    url: "#camera=look-at:ex,ey,ez,tx,ty,tz,ux,uy,uz,fov&size=w,h&light=point:x,y,z&intensity=r,g,b&exposure=e&tone=srgb&shadows=off&scale=n",
  };
}
