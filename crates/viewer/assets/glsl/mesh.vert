#version 300 es
// The mesh as a texture: triangle corner k is texels 2k (position, normal x) and 2k + 1 (normal y,
// z, surface uv); the vertex shaders draw corner gl_VertexID, the fragment shader reads its whole
// triangle back. MESH_ROW: page.rs's constants.
uniform highp sampler2D uMesh;
uniform mat3 uR; uniform vec3 uT; uniform vec4 uK; uniform vec2 uSize, uDepth;
flat out int vTri;
// The pinhole of docs/multiview.md §2: x_cam = R x + t, (u, v) = (fx x/z + cx, fy y/z + cy) with
// v down; as clip coordinates (w = z) the rasteriser's pixel centres are the rays' (j+0.5, i+0.5).
void main() {
  vec3 p = texelFetch(uMesh, ivec2((2 * gl_VertexID) % MESH_ROW, (2 * gl_VertexID) / MESH_ROW), 0).xyz;
  vec3 c = uR * p + uT;
  float uz = uK.x * c.x + uK.z * c.z, vz = uK.y * c.y + uK.w * c.z;
  float n = uDepth.x, f = uDepth.y;
  gl_Position = vec4(2.0 * uz / uSize.x - c.z, c.z - 2.0 * vz / uSize.y, (f + n) / (f - n) * c.z - 2.0 * f * n / (f - n), c.z);
  vTri = gl_VertexID / 3;
}
