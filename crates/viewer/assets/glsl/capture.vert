#version 300 es
// A full-window quad: the fragment shader shades every pixel of the capture's view.
in vec2 p; void main() { gl_Position = vec4(p, 0.0, 1.0); }
