//! The eye-adaptation model of `eyeadapt-model` executed on a GPU: the same operator and the same time course,
//! as WGSL compute passes through wgpu (Vulkan, Metal, DX12). Not a second model: every constant the shaders use is
//! generated from the model crate ([`wgsl_constants`]), the grid is laid out by the model's
//! [`eyeadapt_model::filter::BilateralGrid::plan`], and the output matches the CPU path's to within a step of
//! 8-bit sRGB at the 99th percentile (docs/gpu.md).
//!
//! | paper | pass (`src/shaders/`) |
//! |---|---|
//! | Eq. (6), (7): photopic and scotopic luminance | `luminance` (operator.wgsl) |
//! | Eq. (8)-(10): the bilateral grid | `splat`, `resolve`, `blur_x`, `blur_y`, `blur_z`, `slice`; `exact` where cheaper |
//! | Eq. (1)-(5), (11)-(13), the SDR shoulder, sRGB | `respond_display`, `respond_sdr8` |
//! | Eq. (14)-(17): the time course, state on the device | `adapt_display`, `adapt_sdr8` (temporal.wgsl) |
//!
//! ```no_run
//! use eyeadapt_gpu::{Gpu, GpuOperator};
//! use eyeadapt_model::{Frame, StaticOperator};
//!
//! let gpu = Gpu::open()?;
//! println!("on {}", gpu.info().describe());
//! let mut op = GpuOperator::new(gpu, StaticOperator::default())?;
//! let scene = Frame::filled(1920, 1080, [40.0; 3]).unwrap();
//! let display = op.map(&scene)?; // display luminance, cd/m²
//! # Ok::<(), eyeadapt_gpu::GpuError>(())
//! ```

mod adaptation_passes;
mod adapter;
mod gpu;
mod operator;
mod uniforms;
pub mod wgsl_constants;

pub use adaptation_passes::{unsupported, Filtered, MAX_SIGMA_G_RELATIVE};
pub use adapter::GpuAdapter;
pub use gpu::{adapters, DeviceInfo, DeviceKind, Gpu, GpuError, Profile};
pub use operator::{GpuOperator, Picture, Readback, Timings};
