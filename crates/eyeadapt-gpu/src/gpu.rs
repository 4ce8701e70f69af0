//! Finding and opening a GPU: the adapters wgpu sees, the device and its queue, the compiled passes, and the
//! errors of this layer.

use crate::wgsl_constants;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What can go wrong on the GPU path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// No GPU adapter (Vulkan, Metal or DX12) is usable.
    #[error("no GPU adapter found (Vulkan, Metal or DX12); without one, use --device cpu")]
    NoAdapter,
    /// The driver refused or failed an operation.
    #[error("the GPU driver failed: {0}")]
    Driver(String),
    /// Only adapters that are not hardware GPUs were found ([`Gpu::open_hardware`]).
    #[error("no hardware GPU; the best adapter is {0}")]
    NoHardware(String),
    /// A buffer would exceed what the device allows.
    #[error("{what} needs {bytes} bytes, more than the GPU's limit of {limit} bytes per buffer (use --device cpu)")]
    TooLarge {
        /// The buffer.
        what: &'static str,
        /// Its size.
        bytes: u64,
        /// The device's limit.
        limit: u64,
    },
    /// A part of the model the GPU path does not execute.
    #[error("{0}")]
    Unsupported(String),
    /// Invalid parameters or frames, as the model reports them.
    #[error(transparent)]
    Model(#[from] eyeadapt_model::ModelError),
}

/// What kind of device an adapter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DeviceKind {
    /// A discrete GPU.
    Discrete,
    /// A GPU integrated with the CPU.
    Integrated,
    /// A virtual GPU (a VM's).
    Virtual,
    /// Software rendering on the CPU (e.g. Mesa's lavapipe): correct, and slower than the CPU path.
    Software,
    /// Unknown.
    Other,
}

/// An adapter as the user sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceInfo {
    /// The device's name (e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`).
    pub name: String,
    /// Its kind.
    pub kind: DeviceKind,
    /// The graphics API (Vulkan, Metal, DX12).
    pub backend: String,
    /// The driver and its version, where known.
    pub driver: String,
}

impl DeviceInfo {
    fn of(info: &wgpu::AdapterInfo) -> Self {
        let kind = match info.device_type {
            wgpu::DeviceType::DiscreteGpu => DeviceKind::Discrete,
            wgpu::DeviceType::IntegratedGpu => DeviceKind::Integrated,
            wgpu::DeviceType::VirtualGpu => DeviceKind::Virtual,
            wgpu::DeviceType::Cpu => DeviceKind::Software,
            wgpu::DeviceType::Other => DeviceKind::Other,
        };
        let driver = [info.driver.as_str(), info.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        Self { name: info.name.clone(), kind, backend: format!("{:?}", info.backend), driver }
    }

    /// A hardware GPU (not software rendering, not of unknown kind): what `--device auto` takes.
    pub fn is_hardware(&self) -> bool {
        matches!(self.kind, DeviceKind::Discrete | DeviceKind::Integrated | DeviceKind::Virtual)
    }

    /// One line: `NAME (KIND, BACKEND, DRIVER)`.
    pub fn describe(&self) -> String {
        let kind = match self.kind {
            DeviceKind::Discrete => "discrete GPU",
            DeviceKind::Integrated => "integrated GPU",
            DeviceKind::Virtual => "virtual GPU",
            DeviceKind::Software => "software rendering on the CPU",
            DeviceKind::Other => "device of unknown kind",
        };
        match self.driver.as_str() {
            "" => format!("{} ({kind}, {})", self.name, self.backend),
            d => format!("{} ({kind}, {}, {d})", self.name, self.backend),
        }
    }

    /// Preference when several adapters are present: hardware first, software last.
    fn rank(&self) -> u8 {
        match self.kind {
            DeviceKind::Discrete => 0,
            DeviceKind::Integrated => 1,
            DeviceKind::Virtual => 2,
            DeviceKind::Other => 3,
            DeviceKind::Software => 4,
        }
    }
}

/// The backends the GPU path uses: Vulkan, Metal, DX12.
const BACKENDS: wgpu::Backends = wgpu::Backends::PRIMARY;

fn instance() -> wgpu::Instance {
    let desc =
        wgpu::InstanceDescriptor { backends: BACKENDS, ..wgpu::InstanceDescriptor::new_without_display_handle() };
    wgpu::Instance::new(desc)
}

/// Every adapter wgpu finds, best first (the first is the one [`Gpu::open`] takes).
pub fn adapters() -> Vec<DeviceInfo> {
    let mut found: Vec<DeviceInfo> = pollster::block_on(instance().enumerate_adapters(BACKENDS))
        .iter()
        .map(|a| DeviceInfo::of(&a.get_info()))
        .collect();
    found.sort_by_key(DeviceInfo::rank);
    found
}

/// The passes, one compute pipeline each, in the order of [`PASSES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Pass {
    Luminance,
    Splat,
    Resolve,
    BlurX,
    BlurY,
    BlurZ,
    Slice,
    Exact,
    RespondDisplay,
    RespondSdr8,
    AdaptDisplay,
    AdaptSdr8,
    Settle,
}

/// The entry point of each pass.
const PASSES: [(Pass, &str); 13] = [
    (Pass::Luminance, "luminance"),
    (Pass::Splat, "splat"),
    (Pass::Resolve, "resolve"),
    (Pass::BlurX, "blur_x"),
    (Pass::BlurY, "blur_y"),
    (Pass::BlurZ, "blur_z"),
    (Pass::Slice, "slice"),
    (Pass::Exact, "exact"),
    (Pass::RespondDisplay, "respond_display"),
    (Pass::RespondSdr8, "respond_sdr8"),
    (Pass::AdaptDisplay, "adapt_display"),
    (Pass::AdaptSdr8, "adapt_sdr8"),
    (Pass::Settle, "settle"),
];

/// An opened GPU: device, queue, the compiled passes. A clone shares them.
#[derive(Clone)]
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: DeviceInfo,
    pub(crate) limits: wgpu::Limits,
    pipelines: Vec<wgpu::ComputePipeline>,
    /// The first error the driver reported outside an operation's own result (validation, out of memory, lost).
    failure: Arc<Mutex<Option<String>>>,
    /// With profiling on, each pass's time ([`Gpu::set_profiling`]).
    profile: Arc<Mutex<Option<Profile>>>,
}

/// Each pass's name and time, in the order they ran.
pub type Profile = Vec<(&'static str, Duration)>;

impl Gpu {
    /// Open the best adapter ([`adapters`]'s first) and compile the passes.
    pub fn open() -> Result<Self, GpuError> {
        Self::open_best(false)
    }

    /// Open the best adapter if it is a hardware GPU ([`DeviceInfo::is_hardware`]), else
    /// [`GpuError::NoHardware`] before any device is made.
    pub fn open_hardware() -> Result<Self, GpuError> {
        Self::open_best(true)
    }

    fn open_best(hardware: bool) -> Result<Self, GpuError> {
        let instance = instance();
        let mut all = pollster::block_on(instance.enumerate_adapters(BACKENDS));
        all.sort_by_key(|a| DeviceInfo::of(&a.get_info()).rank());
        let adapter = all.into_iter().next().ok_or(GpuError::NoAdapter)?;
        let info = DeviceInfo::of(&adapter.get_info());
        if hardware && !info.is_hardware() {
            return Err(GpuError::NoHardware(info.describe()));
        }
        // The adapter's own limits: frames and grids are large buffers.
        let limits = adapter.limits();
        let desc = wgpu::DeviceDescriptor {
            label: Some("eyeadapt"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| GpuError::Driver(format!("{}: {e}", info.name)))?;
        let failure = Arc::new(Mutex::new(None));
        let seen = failure.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut first = seen.lock().unwrap_or_else(|p| p.into_inner());
            first.get_or_insert_with(|| e.to_string());
        }));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("eyeadapt passes"),
            source: wgpu::ShaderSource::Wgsl(wgsl_constants::module_source().into()),
        });
        let pipelines = PASSES
            .iter()
            .map(|(_, entry)| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: None,
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            })
            .collect();
        if let Some(e) = pollster::block_on(scope.pop()) {
            // The description carries the compiler's message; the error's own Display only its kind.
            let why = match e {
                wgpu::Error::Validation { description, .. } => description,
                other => other.to_string(),
            };
            return Err(GpuError::Driver(format!("{}: the passes do not compile: {why}", info.name)));
        }
        Ok(Self { device, queue, info, limits, pipelines, failure, profile: Arc::new(Mutex::new(None)) })
    }

    /// The adapter in use.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// Profile the passes (for the benchmark): with `on`, each dispatch runs alone, waited for and timed, which
    /// takes the overlap of passes away; [`Gpu::take_profile`] returns the times.
    pub fn set_profiling(&self, on: bool) {
        *self.profile.lock().unwrap_or_else(|p| p.into_inner()) = on.then(Vec::new);
    }

    /// The passes run since profiling was set on (or last taken) and their times, in order.
    pub fn take_profile(&self) -> Profile {
        self.profile.lock().unwrap_or_else(|p| p.into_inner()).as_mut().map(std::mem::take).unwrap_or_default()
    }

    pub(crate) fn pipeline(&self, pass: Pass) -> &wgpu::ComputePipeline {
        let at = PASSES.iter().position(|(p, _)| *p == pass).expect("every pass has a pipeline");
        &self.pipelines[at]
    }

    /// The largest buffer a pass may bind, bytes: a frame takes 12 a pixel, the grid 16 a cell.
    pub fn max_binding(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }

    /// Bind at most `bytes` a buffer from now on, below the adapter's own limit ([`Gpu::max_binding`]): a frame or
    /// grid past it is refused with [`GpuError::TooLarge`] before anything is allocated (a cap on what one pass may
    /// take of a shared GPU's memory).
    pub fn limit_binding(&mut self, bytes: u64) {
        self.limits.max_buffer_size = self.limits.max_buffer_size.min(bytes);
        self.limits.max_storage_buffer_binding_size = self.limits.max_storage_buffer_binding_size.min(bytes);
    }

    /// A storage buffer of `bytes` for `what`, or [`GpuError::TooLarge`].
    pub(crate) fn storage(
        &self,
        what: &'static str,
        bytes: u64,
        usage: wgpu::BufferUsages,
    ) -> Result<wgpu::Buffer, GpuError> {
        let limit = self.max_binding();
        if bytes > limit {
            return Err(GpuError::TooLarge { what, bytes, limit });
        }
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(what),
            size: bytes.max(16).next_multiple_of(4),
            usage,
            mapped_at_creation: false,
        }))
    }

    /// A buffer the host reads back.
    pub(crate) fn staging(&self, what: &'static str, bytes: u64) -> Result<wgpu::Buffer, GpuError> {
        if bytes > self.limits.max_buffer_size {
            return Err(GpuError::TooLarge { what, bytes, limit: self.limits.max_buffer_size });
        }
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(what),
            size: bytes.max(16).next_multiple_of(4),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }))
    }

    /// Record one dispatch of `pass` over `invocations` threads with `buffers` at their bindings.
    pub(crate) fn dispatch(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pass: Pass,
        buffers: &[(u32, &wgpu::Buffer)],
        invocations: u32,
    ) {
        let pipeline = self.pipeline(pass);
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .map(|&(binding, b)| wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() })
            .collect();
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let groups = invocations.div_ceil(wgsl_constants::WORKGROUP).max(1);
        let max = self.limits.max_compute_workgroups_per_dimension.max(1);
        let x = groups.min(max);
        let profiling = self.profile.lock().unwrap_or_else(|p| p.into_inner()).is_some();
        if profiling {
            // What was recorded before runs first, untimed.
            let before = std::mem::replace(encoder, self.device.create_command_encoder(&Default::default()));
            let _ = self.submit_and_wait(before);
        }
        let start = Instant::now();
        {
            let mut c =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
            c.set_pipeline(pipeline);
            c.set_bind_group(0, &group, &[]);
            c.dispatch_workgroups(x, groups.div_ceil(x), 1);
        }
        if profiling {
            let this = std::mem::replace(encoder, self.device.create_command_encoder(&Default::default()));
            let _ = self.submit_and_wait(this);
            let name = PASSES.iter().find(|(p, _)| *p == pass).map_or("?", |(_, n)| n);
            if let Some(v) = self.profile.lock().unwrap_or_else(|p| p.into_inner()).as_mut() {
                v.push((name, start.elapsed()));
            }
        }
    }

    /// Submit `encoder` and wait for it to finish.
    pub(crate) fn submit_and_wait(&self, encoder: wgpu::CommandEncoder) -> Result<(), GpuError> {
        let index = self.queue.submit(Some(encoder.finish()));
        self.wait(Some(index))
    }

    /// Wait for submission `index` (or all of them), then report any error the driver gave meanwhile.
    pub(crate) fn wait(&self, index: Option<wgpu::SubmissionIndex>) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::Wait { submission_index: index, timeout: None })
            .map_err(|e| GpuError::Driver(e.to_string()))?;
        self.check()
    }

    /// The first error the driver reported since the device was opened, if any.
    pub(crate) fn check(&self) -> Result<(), GpuError> {
        match self.failure.lock().unwrap_or_else(|p| p.into_inner()).clone() {
            Some(e) => Err(GpuError::Driver(e)),
            None => Ok(()),
        }
    }

    /// Map `buffer` (copied to on the queue already), wait, and return its first `count` values of `T`.
    pub(crate) fn read<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, count: usize) -> Result<Vec<T>, GpuError> {
        let bytes = (count * std::mem::size_of::<T>()) as u64;
        let range = ..bytes.next_multiple_of(4).max(4);
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, range, move |r| {
            let _ = tx.send(r);
        });
        self.wait(None)?;
        rx.recv()
            .map_err(|_| GpuError::Driver("a read-back was dropped".into()))?
            .map_err(|e| GpuError::Driver(e.to_string()))?;
        let data = {
            let view = buffer.get_mapped_range(range).map_err(|e| GpuError::Driver(e.to_string()))?;
            bytemuck::pod_collect_to_vec(&view[..bytes as usize])
        };
        buffer.unmap();
        Ok(data)
    }
}
