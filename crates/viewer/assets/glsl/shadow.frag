#version 300 es
// The depth pass's key: distance to a point light, or depth along a directional one.
precision highp float;
in vec3 vPos; uniform vec3 uLight; uniform float uLightReach; uniform int uPointLight; out vec4 key;
void main() { key = vec4(uPointLight == 1 ? length(uLight - vPos) : uLightReach - dot(uLight, vPos)); }
