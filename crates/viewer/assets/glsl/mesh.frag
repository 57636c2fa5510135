#version 300 es
// render.rs's shade_tile per fragment, with multiview.rs's cast shadows from a shadow map
// (SHADOW_SIDE, FACE_SIDE: page.rs's constants); the BRDF functions are brdf.glsl's.
precision highp float; precision highp int; precision highp sampler2D;
flat in int vTri;
uniform sampler2D uMesh, uTex, uAmbTex, uPoints, uShadow, uRegion;
uniform ivec2 uGrid;
uniform mat3 uRt; uniform vec4 uK; uniform vec2 uSize;
uniform vec3 uEye, uLight, uCentre, uE;
uniform mat4 uLightVP, uFaceVP[6];
uniform float uExposure, uTexelWorld, uLightReach;
uniform int uTone, uProgram, uPointLight, uSpherical, uHasAmb, uShadowMode, uShowMask, uLobeOnGrid;
out vec4 color;
#pragma refshare_brdf
// Grid::texel_of: col = clamp(floor(x W)), row = clamp(floor((1 - y) H)), row 0 at y = 1.
ivec2 texelOf(vec2 xy) {
  int col = clamp(int(floor(xy.x * float(uGrid.x))), 0, uGrid.x - 1);
  int row = clamp(int(floor((1.0 - xy.y) * float(uGrid.y))), 0, uGrid.y - 1);
  return ivec2(col, row);
}
// raycast.rs's spherical(): longitude about +y from +z towards +x, latitude, in [0, 1]^2.
vec2 spherical(vec3 d) {
  float lon = atan(d.x, d.z) / 6.283185307179586 + 0.5;
  float lat = asin(clamp(d.y / max(length(d), 1e-30), -1.0, 1.0)) / 3.14159265358979 + 0.5;
  return vec2(lon, lat);
}
// The texel holding the fitted point nearest to xy (PointMap::nearest's ring search, over texels
// of at most one point each): rings stop once every unseen texel is farther than the best point.
ivec2 nearestPoint(vec2 xy) {
  ivec2 c = texelOf(xy), at = ivec2(-1);
  float best = 1e30, cell = min(1.0 / float(uGrid.x), 1.0 / float(uGrid.y));
  for (int ring = 0; ring <= 64; ring++) {
    float reach = float(max(ring - 1, 0)) * cell;
    if (at.x >= 0 && reach * reach > best) break;
    for (int dy = -ring; dy <= ring; dy++) {
      for (int dx = -ring; dx <= ring; dx++) {
        if (abs(dx) != ring && abs(dy) != ring) continue;
        ivec2 t = c + ivec2(dx, dy);
        if (t.x < 0 || t.y < 0 || t.x >= uGrid.x || t.y >= uGrid.y) continue;
        vec4 q = texelFetch(uPoints, t, 0);
        vec2 d = q.xy - xy;
        float d2 = dot(d, d);
        if (q.z > 0.5 && d2 < best) { best = d2; at = t; }
      }
    }
  }
  return at;
}
// Distance of p towards the light as the shadow map stores it: from a point light's position, or
// along a directional light from the plane beyond the mesh.
float lightKey(vec3 p) { return uPointLight == 1 ? length(uLight - p) : uLightReach - dot(uLight, p); }
// A shadow ray from p towards the light is blocked: something nearer the light than p, by more
// than the bias: 1.5 texels, plus 3 texels of depth change on a surface at this slope to the light
// (chosen by counting shadow-edge disagreements with render on S3, docs/viewer.md).
bool castShadow(vec3 p, float cosI) {
  if (uShadowMode == 0) return false;
  float slope = min(sqrt(max(1.0 - cosI * cosI, 0.0)) / max(cosI, 1e-6), 8.0);
  if (uShadowMode == 2) {
    // The face whose axis is the largest component of p - light, as its frustum covers it.
    vec3 d = p - uLight, a = abs(d);
    int f = a.x >= a.y && a.x >= a.z ? (d.x > 0.0 ? 0 : 1) : a.y >= a.z ? (d.y > 0.0 ? 2 : 3) : (d.z > 0.0 ? 4 : 5);
    vec4 c = uFaceVP[f] * vec4(p, 1.0);
    vec2 st = clamp(c.xy / c.w * 0.5 + 0.5, 0.0, 1.0 - 1e-6);
    float stored = texelFetch(uShadow, ivec2(f % 3, f / 3) * FACE_SIDE + ivec2(st * float(FACE_SIDE)), 0).r;
    // A face texel is at most 2/FACE_SIDE of the distance wide (at the face's centre).
    float dist = length(d), texel = 2.0 * dist / float(FACE_SIDE);
    return stored < dist - texel * (1.5 + 3.0 * slope);
  }
  vec4 c = uLightVP * vec4(p, 1.0);
  vec2 st = c.xy / c.w * 0.5 + 0.5;
  if (any(lessThan(st, vec2(0.0))) || any(greaterThanEqual(st, vec2(1.0)))) return false;
  float stored = texelFetch(uShadow, ivec2(st * float(SHADOW_SIDE)), 0).r;
  float texel = uPointLight == 1 ? uTexelWorld * length(uLight - p) : uTexelWorld;
  return stored < lightKey(p) - texel * (1.5 + 3.0 * slope);
}
vec4 meshTexel(int k) { return texelFetch(uMesh, ivec2(k % MESH_ROW, k / MESH_ROW), 0); }
// What the CPU ray cast finds at this pixel (raycast.rs's surface_pixel): the ray through the
// pixel centre meets the rasterised triangle; position, normal and uv from its barycentric
// weights (the rasteriser's own interpolation snaps vertices to its sub-pixel grid, which on
// triangles smaller than a pixel moves the normal visibly).
struct Surface { vec3 p, n; vec2 uv; };
Surface castPixel() {
  vec2 px = vec2(gl_FragCoord.x, uSize.y - gl_FragCoord.y);
  vec3 dir = normalize(uRt * vec3((px.x - uK.z) / uK.x, (px.y - uK.w) / uK.y, 1.0));
  int k = 6 * vTri;
  vec4 a0 = meshTexel(k), a1 = meshTexel(k + 1), b0 = meshTexel(k + 2), b1 = meshTexel(k + 3);
  vec4 c0 = meshTexel(k + 4), c1 = meshTexel(k + 5);
  vec3 e1 = b0.xyz - a0.xyz, e2 = c0.xyz - a0.xyz, h = cross(dir, e2);
  float det = dot(e1, h);
  vec3 s = uEye - a0.xyz;
  float w1 = dot(s, h) / det;
  float w2 = dot(dir, cross(s, e1)) / det;
  float w0 = 1.0 - w1 - w2;
  Surface o;
  o.p = a0.xyz * w0 + b0.xyz * w1 + c0.xyz * w2;
  vec3 n = vec3(a0.w, a1.xy) * w0 + vec3(b0.w, b1.xy) * w1 + vec3(c0.w, c1.xy) * w2;
  vec3 face = cross(e1, e2);
  // A face seen from behind has its normal turned to the viewer.
  o.n = normalize(n) * (dot(face, uEye - o.p) < 0.0 ? -1.0 : 1.0);
  o.uv = a1.zw * w0 + b1.zw * w1 + c1.zw * w2;
  return o;
}
void main() {
  if (uShowMask == 1) { color = vec4(1.0); return; }
  Surface sf = castPixel();
  vec3 p = sf.p, n = sf.n;
  vec3 v = normalize(uEye - p), l = uLight;
  float s = 1.0;
  if (uPointLight == 1) { vec3 d = uLight - p; float d2 = max(dot(d, d), 1e-30); l = d / sqrt(d2); s = 1.0 / d2; }
  vec2 xy = uSpherical == 1 ? spherical(p - uCentre) : sf.uv;
  ivec2 tx = texelOf(xy);
  vec3 rad = uHasAmb == 1 ? uE * texelFetch(uAmbTex, tx, 0).rgb : vec3(0.0);
  float ci = dot(n, l);
  if (ci > 0.0 && dot(n, v) > 0.0 && !castShadow(p, ci)) {
    vec3 f;
    // A per-point model answers with its nearest fitted point: the texel holding it.
    ivec2 at = uProgram == PROGRAM_PER_PIXEL || uLobeOnGrid == 1 ? nearestPoint(xy) : ivec2(0);
    // A lobe with no fitted point at all is zero, as its parameters are (gpu_mesh.rs).
    vec3 lb = (uProgram == PROGRAM_LOBE || uProgram == PROGRAM_LOBE_PLUS_RBF) && at.x >= 0 ? max(lobe(at, n, l, v), 0.0) : vec3(0.0);
    if (uProgram == PROGRAM_PER_PIXEL) {
      f = at.x >= 0 ? texelFetch(uTex, at, 0).rgb : vec3(0.0);
    } else if (uProgram == PROGRAM_LOBE) {
      f = lb;
    } else {
      vec3 a = uvw(n, l, v);
      // A regions model: the RBF of the texel's region.
      gRegion = int(texelFetch(uRegion, tx, 0).r + 0.5);
      float q[5];
      rbfQuery(xy, a, q);
      // P in rgb; the scale S of the RBF term in P + S·rbf in alpha.
      vec4 tex = texelFetch(uTex, tx, 0);
      vec3 r = rbf(q), P = tex.rgb;
      f = uProgram == PROGRAM_RBF ? r : uProgram == PROGRAM_TIMES_RBF ? P * r : uProgram == PROGRAM_PLUS_RBF ? P + tex.a * r
        : uProgram == PROGRAM_LOBE_PLUS_RBF ? lb + (P + tex.a * r)
        : uProgram == PROGRAM_DICHROMATIC ? max(P * r, 0.0) + max(specular(q), 0.0) : P + max(r.x, 0.0);
      f = max(f, 0.0);
    }
    rad += uE * (s * ci) * f;
  }
  vec3 c = rad * uExposure;
  if (uTone == 1) c = c / (1.0 + c);
  if (uTone == 2) color = vec4(clamp(c, 0.0, 1.0), 1.0);
  else color = vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1.0);
}
