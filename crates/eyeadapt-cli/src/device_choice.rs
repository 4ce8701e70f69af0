//! `--device`: whether the model runs on the CPU or on a GPU (`eyeadapt-gpu`), decided once per command and per
//! frame size, and the adapters for `info --devices`.
//!
//! `--device cpu` never touches a GPU. `--device gpu` takes the best adapter, software ones included (Mesa's
//! lavapipe), and refuses, before anything is written, options the GPU path does not do and the absence of an
//! adapter. `--device auto` (the default) takes a hardware GPU for frames of at least [`AUTO_MIN_PIXELS`] with
//! options the GPU path does; anything else, a missing or failing driver included, runs on the CPU silently (`-v`
//! says which and why). Both paths agree to a step of 8-bit sRGB at the 99th percentile (docs/gpu.md).

use crate::args::{DeviceArg, FilterArg};
use crate::usage::Usage;
use eyeadapt_gpu::{Gpu, GpuAdapter};
use eyeadapt_model::adapter::PreAdaptation;
use eyeadapt_model::filter::AdaptationFilter;
use eyeadapt_model::local::AdaptationMaps;
use eyeadapt_model::temporal::TimeCourse;
use eyeadapt_model::{Adapter, Frame, StaticOperator};

/// Pixels from which `--device auto` takes a hardware GPU: below about a megapixel, opening the device and
/// compiling its passes (a few hundred milliseconds) costs more than the CPU path's whole frame on a few cores.
pub const AUTO_MIN_PIXELS: usize = 1 << 20;

/// Mesa's Vulkan device-selection layer asks the display server for the default GPU and, where no session runs (no
/// `XDG_RUNTIME_DIR`: CI, servers, containers), prints an error on stderr for every Vulkan instance. Without a
/// session it has nothing to select by, so there it is switched off by its documented variable, `NODEVICE_SELECT`,
/// before the first instance: stderr keeps eyeadapt's own messages only. Called before any thread that reads the
/// environment is started by this program.
fn quiet_headless_vulkan() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() && std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// The device decision of one command.
pub struct Devices {
    arg: DeviceArg,
    verbose: bool,
    /// Why the GPU path cannot run this command's options, if it cannot.
    unsupported: Option<String>,
    /// The GPU once opened (or why it could not be).
    opened: Option<Result<Gpu, String>>,
    /// The GPU being opened on a thread of its own ([`Devices::prepare`]).
    opening: Option<std::thread::JoinHandle<Result<Gpu, String>>>,
    /// What was said with `-v` already.
    said: Option<String>,
}

impl Drop for Devices {
    /// A GPU still being opened is waited for: no thread is left inside the Vulkan driver when the process exits.
    fn drop(&mut self) {
        if let Some(opening) = self.opening.take() {
            let _ = opening.join();
        }
    }
}

impl Devices {
    /// The decision for `op` with `--filter filter` and `extra`, what else the command asks that only the CPU
    /// does (e.g. `--save-adaptation`). `--device gpu` refuses what the GPU path does not do: a usage error.
    pub fn new(
        arg: DeviceArg,
        op: &StaticOperator,
        filter: FilterArg,
        extra: Option<&str>,
        verbose: u8,
    ) -> Result<Self, Usage> {
        let unsupported = if filter == FilterArg::Exact {
            Some("the GPU path runs the bilateral grid; --filter exact runs on the CPU (use --device cpu)".to_string())
        } else {
            extra.map(str::to_string).or_else(|| eyeadapt_gpu::unsupported(op))
        };
        if let (DeviceArg::Gpu, Some(why)) = (arg, &unsupported) {
            return Err(Usage(format!("--device gpu: {why}")));
        }
        Ok(Self { arg, verbose: verbose > 0, unsupported, opened: None, opening: None, said: None })
    }

    /// A frame of `pixels` is about to be read (its size from the header): where `--device auto` will look for a
    /// GPU for it, the GPU is opened meanwhile on a thread of its own, so that the driver's start (tens of
    /// milliseconds, even where it finds only a software adapter) overlaps the reading.
    pub fn prepare(&mut self, pixels: usize) {
        let looks = self.arg == DeviceArg::Auto && self.unsupported.is_none() && pixels >= AUTO_MIN_PIXELS;
        if looks && self.opened.is_none() && self.opening.is_none() {
            quiet_headless_vulkan();
            self.opening = Some(std::thread::spawn(|| Gpu::open_hardware().map_err(|e| e.to_string())));
        }
    }

    fn open(&mut self) -> Result<Gpu, String> {
        if let Some(opening) = self.opening.take() {
            let opened = opening.join().unwrap_or_else(|_| Err("the GPU failed to open (internal error)".into()));
            self.opened = Some(opened);
        }
        let hardware = self.arg == DeviceArg::Auto;
        quiet_headless_vulkan();
        let open = || if hardware { Gpu::open_hardware() } else { Gpu::open() };
        self.opened.get_or_insert_with(|| open().map_err(|e| e.to_string())).clone()
    }

    /// Whether a failure of the GPU path is to be met by running on the CPU (`--device auto`).
    pub fn falls_back(&self) -> bool {
        self.arg == DeviceArg::Auto
    }

    /// Say `what` with `-v` (once, until something else is said).
    pub fn say(&mut self, what: String) {
        if self.verbose && self.said.as_ref() != Some(&what) {
            eprintln!("device: {what}");
            self.said = Some(what);
        }
    }

    /// The GPU for a frame of `pixels`, or `None` for the CPU. `--device gpu` without a usable GPU is a usage
    /// error; `--device auto` falls back to the CPU.
    pub fn gpu_for(&mut self, pixels: usize) -> Result<Option<Gpu>, Usage> {
        let choice = match self.arg {
            DeviceArg::Cpu => Err("--device cpu".to_string()),
            DeviceArg::Gpu => match self.open() {
                Ok(gpu) => Ok(gpu),
                Err(e) => return Err(Usage(format!("--device gpu: {e}"))),
            },
            DeviceArg::Auto => match (&self.unsupported, pixels >= AUTO_MIN_PIXELS) {
                // The advice to `--device gpu` users is no news to `auto`, which has taken the CPU.
                (Some(why), _) => Err(format!("auto: {}", why.trim_end_matches(" (use --device cpu)"))),
                (None, false) => Err(format!("auto: below {AUTO_MIN_PIXELS} pixels")),
                (None, true) => match self.open() {
                    // A frame takes 12 bytes a pixel on the device, the adapter's state 16 in each of its buffers.
                    Ok(gpu) if 16 * pixels as u64 > gpu.max_binding() => {
                        Err(format!("auto: the frame exceeds the GPU's largest buffer, {} bytes", gpu.max_binding()))
                    }
                    other => other.map_err(|e| format!("auto: {e}")),
                },
            },
        };
        match choice {
            Ok(gpu) => {
                self.say(format!("GPU {}", gpu.info().describe()));
                Ok(Some(gpu))
            }
            Err(why) => {
                self.say(format!("CPU ({why})"));
                Ok(None)
            }
        }
    }
}

/// The static operator on the device chosen, frame by frame: the device decision and, once a frame has taken the
/// GPU, its operator (kept for the frames after it).
pub struct Mapper {
    devices: Devices,
    gpu: Option<eyeadapt_gpu::GpuOperator>,
}

impl Mapper {
    /// A frame of `pixels` is about to be read ([`Devices::prepare`]).
    pub fn prepare(&mut self, pixels: usize) {
        self.devices.prepare(pixels);
    }

    /// A mapper by the decision `devices`.
    pub fn new(devices: Devices) -> Self {
        Self { devices, gpu: None }
    }

    /// The display frame of `frame` and, on the CPU, its adaptation maps; the name of the filter that ran.
    pub fn map(
        &mut self,
        op: &StaticOperator,
        filter: &dyn AdaptationFilter,
        frame: Frame,
    ) -> anyhow::Result<(Frame, Option<AdaptationMaps>, &'static str)> {
        let Some(gpu) = self.devices.gpu_for(frame.width() * frame.height())? else {
            let m = op.map_owned(frame, filter)?;
            return Ok((m.display, Some(m.adaptation), filter.name()));
        };
        let on_gpu = match &mut self.gpu {
            Some(g) => g,
            none => none.insert(eyeadapt_gpu::GpuOperator::new(gpu, *op)?),
        };
        match on_gpu.map(&frame) {
            Ok(display) => {
                let filter = if on_gpu.filtered().iter().all(Option::is_some) { "grid (GPU)" } else { "exact (GPU)" };
                Ok((display, None, filter))
            }
            // A grid past the device's buffers, a failing driver: with --device auto, the CPU maps the frame.
            Err(e) if self.devices.falls_back() => {
                self.devices.say(format!("CPU (auto: {e})"));
                let m = op.map_owned(frame, filter)?;
                Ok((m.display, Some(m.adaptation), filter.name()))
            }
            Err(e) => Err(e.into()),
        }
    }
}

/// The time-dependent operator on the device chosen: the CPU's [`Adapter`] or the GPU's [`GpuAdapter`].
pub enum AnyAdapter<'f> {
    /// On the CPU.
    Cpu(Adapter<'f>),
    /// On the GPU.
    Gpu(Box<GpuAdapter>),
}

impl<'f> AnyAdapter<'f> {
    /// An adapter on `gpu` if given, else on the CPU with `filter`.
    pub fn new(
        gpu: Option<Gpu>,
        op: StaticOperator,
        filter: &'f dyn eyeadapt_model::filter::AdaptationFilter,
        course: TimeCourse,
    ) -> anyhow::Result<Self> {
        Ok(match gpu {
            Some(gpu) => Self::Gpu(Box::new(GpuAdapter::new(gpu, op, course)?)),
            None => Self::Cpu(Adapter::new(op, filter, course)?),
        })
    }

    /// As [`Adapter::pre_adapt`].
    pub fn pre_adapt(&mut self, before: PreAdaptation<'_>, duration: f64, t0: f64) -> anyhow::Result<()> {
        match self {
            Self::Cpu(a) => a.pre_adapt(before, duration, t0)?,
            Self::Gpu(a) => a.pre_adapt(before, duration, t0)?,
        }
        Ok(())
    }

    /// Frames overlapped: start `scene` seen at `t` and return a frame done, in order: on the CPU this one, on the
    /// GPU the one started before it (its output read while this one runs); [`AnyAdapter::finish`] takes the last.
    pub fn submit_owned(&mut self, scene: Frame, t: f64) -> anyhow::Result<Option<Frame>> {
        Ok(match self {
            Self::Cpu(a) => Some(a.process_owned(scene, t)?.display),
            Self::Gpu(a) => match a.submit(&scene, t, eyeadapt_gpu::Readback::Display)? {
                Some(eyeadapt_gpu::Picture::Display(f)) => Some(f),
                Some(eyeadapt_gpu::Picture::Sdr8(_)) => unreachable!("display frames are submitted"),
                None => None,
            },
        })
    }

    /// The frame still running after [`AnyAdapter::submit_owned`], if any.
    pub fn finish(&mut self) -> anyhow::Result<Option<Frame>> {
        Ok(match self {
            Self::Cpu(_) => None,
            Self::Gpu(a) => match a.finish()? {
                Some(eyeadapt_gpu::Picture::Display(f)) => Some(f),
                Some(eyeadapt_gpu::Picture::Sdr8(_)) => unreachable!("display frames are submitted"),
                None => None,
            },
        })
    }

    /// The display frame for `scene` seen at time `t` (s), updating the state (the adapter's `process`).
    pub fn process(&mut self, scene: &Frame, t: f64) -> anyhow::Result<Frame> {
        Ok(match self {
            Self::Cpu(a) => a.process(scene, t)?.display,
            Self::Gpu(a) => a.process(scene, t)?,
        })
    }
}

/// `info --devices`: the adapters wgpu finds, best first, and what each `--device` takes.
pub fn list() -> String {
    quiet_headless_vulkan();
    let found = eyeadapt_gpu::adapters();
    if found.is_empty() {
        return format!("{}\n", eyeadapt_gpu::GpuError::NoAdapter);
    }
    let mut out =
        String::from("GPU adapters, best first (--device gpu takes the first; --device auto a hardware GPU):\n");
    for (i, a) in found.iter().enumerate() {
        out.push_str(&format!("  {}. {}\n", i + 1, a.describe()));
    }
    out
}
