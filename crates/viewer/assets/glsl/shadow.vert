#version 300 es
// The depth pass from the light: each texel keeps the key of the surface nearest the light.
uniform highp sampler2D uMesh; uniform mat4 uLightVP; out vec3 vPos;
void main() {
  vPos = texelFetch(uMesh, ivec2((2 * gl_VertexID) % MESH_ROW, (2 * gl_VertexID) / MESH_ROW), 0).xyz;
  gl_Position = uLightVP * vec4(vPos, 1.0);
}
