//! refshare-viewer: a fitted model in the browser (docs/viewer.md).
//!
//! - [`gpu_form`]: what a fragment shader needs to reproduce the CPU render of a model at a
//!   single-view capture's pixels (baked per-pixel factors, RBF centres, lobe parameters, heights
//!   for cast shadows), and the program the shader runs for it.
//! - [`gpu_mesh`]: the same on a multi-view capture's texel grid, for a mesh rasterised from any
//!   camera.
//! - [`page`]: the self-contained HTML page (`assets/`: one page, its script, a view module per
//!   kind of capture, the GLSL shaders) filled with a form, the geometry and the photographs.
//!
//! It knows no model kind by name: each kind states its GPU form in its own file
//! ([`refshare::gpu`], a recipe of shader terms and the tensors that feed them), and the two
//! form builders bake any recipe. Nothing below it knows of the viewer.

pub mod gpu_form;
pub mod gpu_mesh;
pub mod page;
