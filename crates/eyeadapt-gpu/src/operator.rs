//! The static operator on the GPU: [`eyeadapt_model::StaticOperator::map`] executed by the passes of
//! `shaders/operator.wgsl`.

use crate::adaptation_passes::AdaptationPasses;
use crate::gpu::{Gpu, GpuError, Pass};
use eyeadapt_model::{Frame, StaticOperator};
use wgpu::BufferUsages as U;

/// An output buffer and the staging buffer it is read back through, for one frame size.
pub(crate) struct OutputBuffers {
    pixels: usize,
    buffer: wgpu::Buffer,
    staging: wgpu::Buffer,
}

impl OutputBuffers {
    /// `slot`'s buffers for `pixels` pixels of `bytes` each, made anew if the size changed.
    pub fn ensure<'a>(
        slot: &'a mut Option<OutputBuffers>,
        gpu: &Gpu,
        what: &'static str,
        pixels: usize,
        bytes: u64,
    ) -> Result<&'a OutputBuffers, GpuError> {
        if slot.as_ref().is_none_or(|o| o.pixels != pixels) {
            *slot = None;
            let n = pixels as u64 * bytes;
            *slot = Some(OutputBuffers {
                pixels,
                buffer: gpu.storage(what, n, U::STORAGE | U::COPY_SRC)?,
                staging: gpu.staging(what, n)?,
            });
        }
        Ok(slot.as_ref().expect("made above"))
    }

    pub fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// Record the copy to the staging buffer.
    pub fn copy(&self, enc: &mut wgpu::CommandEncoder, bytes: u64) {
        enc.copy_buffer_to_buffer(&self.buffer, 0, &self.staging, 0, bytes);
    }

    pub fn staging(&self) -> &wgpu::Buffer {
        &self.staging
    }
}

/// What a frame is read back as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Readback {
    /// Display luminance, linear RGB in cd/m², 3 floats a pixel.
    Display,
    /// 8-bit sRGB codes of the SDR display (shoulder or clip), RGBA8 a pixel.
    Sdr8,
}

impl Readback {
    pub(crate) fn bytes_per_pixel(self) -> u64 {
        match self {
            Self::Display => 12,
            Self::Sdr8 => 4,
        }
    }
}

/// Read `out`'s staging buffer (copied to by a finished submission) as `kind`: a display frame, or RGB codes.
pub(crate) fn read_back(
    gpu: &Gpu,
    out: &OutputBuffers,
    kind: Readback,
    w: usize,
    h: usize,
) -> Result<Picture, GpuError> {
    Ok(match kind {
        Readback::Display => {
            let pixels: Vec<[f32; 3]> = gpu.read(out.staging(), w * h)?;
            Picture::Display(Frame::new(w, h, pixels)?)
        }
        Readback::Sdr8 => {
            let rgba: Vec<[u8; 4]> = gpu.read(out.staging(), w * h)?;
            Picture::Sdr8(rgba.iter().flat_map(|p| [p[0], p[1], p[2]]).collect())
        }
    })
}

/// Where the time of a timed frame went ([`GpuOperator::map_sdr8_timed`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Scene to the device.
    pub upload: std::time::Duration,
    /// The passes, to the output on the device.
    pub operator: std::time::Duration,
    /// Output to the host.
    pub download: std::time::Duration,
}

/// A frame read back.
#[derive(Clone, Debug, PartialEq)]
pub enum Picture {
    /// Display luminance, linear Rec. 709 RGB, cd/m².
    Display(Frame),
    /// 8-bit sRGB codes of the SDR display, RGB interleaved.
    Sdr8(Vec<u8>),
}

/// The static operator of Ledda et al. 2004, section 4, on the GPU: the same [`StaticOperator`] and the same
/// bilateral grid (its layout and its hand-over to the exact filter decided by the model's
/// [`eyeadapt_model::filter::BilateralGrid::plan`]), its equations executed as WGSL compute passes.
///
/// Within a step of 8-bit sRGB of the CPU path at the 99th percentile and two at most (the tests of
/// `tests/gpu_vs_cpu.rs`, on every still of the data).
pub struct GpuOperator {
    passes: AdaptationPasses,
    display: Option<OutputBuffers>,
    sdr8: Option<OutputBuffers>,
}

impl GpuOperator {
    /// The operator `op` on `gpu`: an error if `op` is invalid or asks for what the GPU path does not do
    /// ([`crate::unsupported`]).
    pub fn new(gpu: Gpu, op: StaticOperator) -> Result<Self, GpuError> {
        Ok(Self { passes: AdaptationPasses::new(gpu, op)?, display: None, sdr8: None })
    }

    /// The GPU it runs on.
    pub fn gpu(&self) -> &Gpu {
        &self.passes.gpu
    }

    /// How the last frame's planes were filtered: for cones and rods, the grid's cell count, or `None` where the
    /// exact filter ran (small images).
    pub fn filtered(&self) -> crate::Filtered {
        self.passes.filtered
    }

    fn run(&mut self, scene: &Frame, kind: Readback, mut timings: Option<&mut Timings>) -> Result<Picture, GpuError> {
        let (w, h) = (scene.width(), scene.height());
        let params = self.passes.params(w, h);
        let start = std::time::Instant::now();
        self.passes.upload(scene, &params)?;
        if let Some(t) = timings.as_deref_mut() {
            self.passes.finish()?;
            t.upload = start.elapsed();
        }
        let start = std::time::Instant::now();
        let mut enc = self.passes.adaptation()?;
        let gpu = &self.passes.gpu;
        let (slot, what, pass, binding) = match kind {
            Readback::Display => (&mut self.display, "the display frame", Pass::RespondDisplay, 14),
            Readback::Sdr8 => (&mut self.sdr8, "the SDR frame", Pass::RespondSdr8, 15),
        };
        let out = OutputBuffers::ensure(slot, gpu, what, w * h, kind.bytes_per_pixel())?;
        let (params, scene_buffer, ia_cone, ia_rod) = self.passes.buffers();
        let bindings = [(0, params), (2, scene_buffer), (12, ia_cone), (13, ia_rod), (binding, out.buffer())];
        gpu.dispatch(&mut enc, pass, &bindings, (w * h) as u32);
        if let Some(t) = timings.as_deref_mut() {
            gpu.submit_and_wait(enc)?;
            t.operator = start.elapsed();
            enc = gpu.device.create_command_encoder(&Default::default());
        }
        let start = std::time::Instant::now();
        out.copy(&mut enc, (w * h) as u64 * kind.bytes_per_pixel());
        gpu.submit_and_wait(enc)?;
        let mapped = read_back(gpu, out, kind, w, h)?;
        if let Some(t) = timings {
            t.download = start.elapsed();
        }
        Ok(mapped)
    }

    /// [`GpuOperator::map_sdr8`] with a wait after each phase, timed: the upload of the scene, the operator's
    /// passes (the bounds' read-back for the grid's layout included) and the download of the codes.
    pub fn map_sdr8_timed(&mut self, scene: &Frame) -> Result<(Vec<u8>, Timings), GpuError> {
        let mut t = Timings::default();
        match self.run(scene, Readback::Sdr8, Some(&mut t))? {
            Picture::Sdr8(codes) => Ok((codes, t)),
            Picture::Display(_) => unreachable!("an SDR read-back"),
        }
    }

    /// Map a scene (linear Rec. 709 RGB, cd/m²) to display luminance (cd/m²), as [`StaticOperator::map`].
    pub fn map(&mut self, scene: &Frame) -> Result<Frame, GpuError> {
        match self.run(scene, Readback::Display, None)? {
            Picture::Display(f) => Ok(f),
            Picture::Sdr8(_) => unreachable!("a display read-back"),
        }
    }

    /// Map a scene to the 8-bit sRGB codes of its SDR display, RGB interleaved: [`StaticOperator::map`], the
    /// display's [`eyeadapt_model::display::DisplayViewer::to_sdr`] and the sRGB encoding, all on the GPU (a quarter of
    /// the display frame's bytes to read back).
    pub fn map_sdr8(&mut self, scene: &Frame) -> Result<Vec<u8>, GpuError> {
        match self.run(scene, Readback::Sdr8, None)? {
            Picture::Sdr8(codes) => Ok(codes),
            Picture::Display(_) => unreachable!("an SDR read-back"),
        }
    }
}
