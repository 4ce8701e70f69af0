//! A frame's buffers on the device and the passes up to its adaptation maps, shared by [`crate::GpuOperator`] and
//! [`crate::GpuAdapter`]: the scene is uploaded, its luminance planes computed (Eq. 6, 7) with their bounds, and
//! each plane filtered (Eq. 8-10) as the model's [`BilateralGrid::plan`] lays it out.

use crate::gpu::{Gpu, GpuError, Pass};
use crate::uniforms::GridParams;
pub(crate) use crate::uniforms::Params;
use eyeadapt_model::display::Highlights;
use eyeadapt_model::filter::{BilateralGrid, BilateralKernel, GridPlan};
use eyeadapt_model::{Frame, StaticOperator};
use wgpu::BufferUsages as U;

/// Largest `sigma_g / I_s` the GPU grid takes: its fixed-point splat keeps `sum(w I)` relative to a cell's own
/// luminance, within `e^(sigma_g / 2)` of it, and wider range cells would leave it too few bits.
pub const MAX_SIGMA_G_RELATIVE: f32 = 15.0;

/// Why the GPU path cannot execute `op` exactly as the CPU does, if it cannot.
pub fn unsupported(op: &StaticOperator) -> Option<String> {
    if op.acuity {
        return Some("the GPU path does not do --acuity (use --device cpu)".into());
    }
    if op.glare.is_some() {
        return Some("the GPU path does not do --glare (use --device cpu)".into());
    }
    if op.sigma_g_relative > MAX_SIGMA_G_RELATIVE {
        return Some(format!("the GPU path takes --sigma-g up to {MAX_SIGMA_G_RELATIVE} (use --device cpu)"));
    }
    None
}

/// The buffers of one frame size.
struct FrameBuffers {
    width: usize,
    height: usize,
    params: wgpu::Buffer,
    scene: wgpu::Buffer,
    lum_y: wgpu::Buffer,
    lum_s: wgpu::Buffer,
    bounds: wgpu::Buffer,
    bounds_staging: wgpu::Buffer,
    ia_cone: wgpu::Buffer,
    ia_rod: wgpu::Buffer,
}

/// The grid's buffers, shared by the two planes (filtered one after the other), grown as needed.
struct GridBuffers {
    cells: u64,
    fixed: wgpu::Buffer,
    a: wgpu::Buffer,
    b: wgpu::Buffer,
}

/// A plane's own parameters and taps.
struct PlaneBuffers {
    params: wgpu::Buffer,
    taps: Option<(wgpu::Buffer, usize)>,
}

/// How each plane was filtered for the last frame: `None` for the exact filter, else the grid's cells.
pub type Filtered = [Option<u64>; 2];

pub(crate) struct AdaptationPasses {
    pub gpu: Gpu,
    pub op: StaticOperator,
    grid: BilateralGrid,
    frame: Option<FrameBuffers>,
    grid_buffers: Option<GridBuffers>,
    planes: [PlaneBuffers; 2],
    pub filtered: Filtered,
}

impl AdaptationPasses {
    pub fn new(gpu: Gpu, op: StaticOperator) -> Result<Self, GpuError> {
        op.validate()?;
        if let Some(why) = unsupported(&op) {
            return Err(GpuError::Unsupported(why));
        }
        let uniform = |what| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(what),
                size: std::mem::size_of::<GridParams>() as u64,
                usage: U::UNIFORM | U::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let planes = [
            PlaneBuffers { params: uniform("cone grid"), taps: None },
            PlaneBuffers { params: uniform("rod grid"), taps: None },
        ];
        Ok(Self { gpu, op, grid: BilateralGrid::DEFAULT, frame: None, grid_buffers: None, planes, filtered: [None; 2] })
    }

    /// The frame's parameters for a `w` × `h` frame (the time fields zero).
    pub fn params(&self, w: usize, h: usize) -> Params {
        let (op, d) = (&self.op, &self.op.display);
        let [rod_r, rod_g, rod_b] = op.rod_colour();
        Params {
            width: w as u32,
            height: h as u32,
            pixels: (w * h) as u32,
            cone_alpha: op.cone.alpha,
            cone_beta: op.cone.beta,
            rod_alpha: op.rod.alpha,
            rod_beta: op.rod.beta,
            sigma_disp: d.sigma(),
            per_peak: 1.0 / d.peak,
            knee: d.knee,
            clip: u32::from(d.highlights == Highlights::Clip),
            rod_r,
            rod_g,
            rod_b,
            fast_floor: op.fast_floor(),
            ..Params::default()
        }
    }

    fn frame_buffers(&mut self, w: usize, h: usize) -> Result<(), GpuError> {
        if self.frame.as_ref().is_none_or(|f| (f.width, f.height) != (w, h)) {
            self.frame = None; // the old frame's buffers go before the new ones are made
            let n = (w * h) as u64;
            let g = &self.gpu;
            let plane = |what| g.storage(what, 4 * n, U::STORAGE);
            self.frame = Some(FrameBuffers {
                width: w,
                height: h,
                params: g.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("frame parameters"),
                    size: std::mem::size_of::<Params>() as u64,
                    usage: U::UNIFORM | U::COPY_DST,
                    mapped_at_creation: false,
                }),
                scene: g.storage("the scene", 12 * n, U::STORAGE | U::COPY_DST)?,
                lum_y: plane("the photopic plane")?,
                lum_s: plane("the scotopic plane")?,
                bounds: g.storage("the planes' bounds", 16, U::STORAGE | U::COPY_DST | U::COPY_SRC)?,
                bounds_staging: g.staging("the planes' bounds", 16)?,
                ia_cone: plane("the cones' adaptation map")?,
                ia_rod: plane("the rods' adaptation map")?,
            });
        }
        Ok(())
    }

    fn grid_buffers(&mut self, cells: u64) -> Result<(), GpuError> {
        if self.grid_buffers.as_ref().is_none_or(|g| g.cells < cells) {
            self.grid_buffers = None;
            let g = &self.gpu;
            self.grid_buffers = Some(GridBuffers {
                cells,
                fixed: g.storage("the splatted grid", 16 * cells, U::STORAGE | U::COPY_DST)?,
                a: g.storage("the grid", 8 * cells, U::STORAGE)?,
                b: g.storage("the grid", 8 * cells, U::STORAGE)?,
            });
        }
        Ok(())
    }

    fn write_taps(&mut self, plane: usize, taps: &[f32]) {
        let slot = &mut self.planes[plane].taps;
        if slot.as_ref().is_none_or(|(_, n)| *n < taps.len()) {
            let buffer = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("taps"),
                size: (4 * taps.len().max(4)) as u64,
                usage: U::STORAGE | U::COPY_DST,
                mapped_at_creation: false,
            });
            *slot = Some((buffer, taps.len()));
        }
        let (buffer, _) = slot.as_ref().expect("made above");
        self.gpu.queue.write_buffer(buffer, 0, bytemuck::cast_slice(taps));
    }

    /// Upload `scene` with `params` (queued: the copy runs at the next submission).
    pub fn upload(&mut self, scene: &Frame, params: &Params) -> Result<(), GpuError> {
        let (w, h) = (scene.width(), scene.height());
        if w * h >= u32::MAX as usize / 3 {
            return Err(GpuError::TooLarge { what: "the scene", bytes: (12 * w * h) as u64, limit: u32::MAX as u64 });
        }
        self.frame_buffers(w, h)?;
        // The display stage's key is the scene's (docs/model.md §13), computed here, where the scene is.
        let key = self.op.picture_key(scene);
        let params = Params { key_paper: key.paper, key_gain: key.gain, key_white: key.white, ..*params };
        let f = self.frame.as_ref().expect("made above");
        let q = &self.gpu.queue;
        q.write_buffer(&f.params, 0, bytemuck::bytes_of(&params));
        q.write_buffer(&f.bounds, 0, bytemuck::cast_slice(&[f32::MAX.to_bits(), 0, f32::MAX.to_bits(), 0]));
        q.write_buffer(&f.scene, 0, bytemuck::cast_slice(scene.pixels()));
        Ok(())
    }

    /// Record the uploaded frame's adaptation maps (`ia_cone`, `ia_rod`): the luminance pass, whose bounds are read
    /// back for the grid's layout, then each plane's filter. Returns the encoder, on which the caller records what
    /// follows before submitting it.
    pub fn adaptation(&mut self) -> Result<wgpu::CommandEncoder, GpuError> {
        let f = self.frame.as_ref().expect("a frame was uploaded");
        let (w, h) = (f.width, f.height);
        let pixels = (w * h) as u32;
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        let bindings = [(0, &f.params), (2, &f.scene), (3, &f.lum_y), (4, &f.lum_s), (5, &f.bounds)];
        // Each invocation of the luminance pass takes LUMINANCE_RUN pixels (operator.wgsl).
        self.gpu.dispatch(&mut enc, Pass::Luminance, &bindings, pixels.div_ceil(crate::wgsl_constants::LUMINANCE_RUN));
        enc.copy_buffer_to_buffer(&f.bounds, 0, &f.bounds_staging, 0, 16);
        self.gpu.submit_and_wait(enc)?;
        let b: Vec<u32> = self.gpu.read(&f.bounds_staging, 4)?;
        let bounds = [(f32::from_bits(b[0]), f32::from_bits(b[1])), (f32::from_bits(b[2]), f32::from_bits(b[3]))];

        let kernel = self.op.kernel(w, h);
        let plans = bounds.map(|b| self.grid.plan(w, h, b, &kernel));
        let cells = plans.iter().map(grid_cells).max().unwrap_or(0);
        if cells > 0 {
            self.grid_buffers(cells)?;
        }
        for (k, plan) in plans.iter().enumerate() {
            let (params, taps) = grid_params(plan, &kernel, w, h);
            self.write_taps(k, &taps);
            self.gpu.queue.write_buffer(&self.planes[k].params, 0, bytemuck::bytes_of(&params));
            self.filtered[k] = matches!(plan, GridPlan::Grid(_)).then_some(grid_cells(plan));
        }
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        let f = self.frame.as_ref().expect("made above");
        for (k, plan) in plans.iter().enumerate() {
            let (input, output) = [(&f.lum_y, &f.ia_cone), (&f.lum_s, &f.ia_rod)][k];
            let (grid, taps) = (&self.planes[k].params, &self.planes[k].taps.as_ref().expect("written above").0);
            match plan {
                GridPlan::Exact => {
                    let bindings = [(0, &f.params), (1, grid), (6, input), (10, taps), (11, output)];
                    self.gpu.dispatch(&mut enc, Pass::Exact, &bindings, pixels);
                }
                GridPlan::Grid(_) => {
                    let c = self.grid_buffers.as_ref().expect("made above");
                    let n = grid_cells(plan);
                    enc.clear_buffer(&c.fixed, 0, Some(16 * n));
                    let gpu = &self.gpu;
                    // Each invocation of the splat takes SPLAT_RUN pixels (operator.wgsl).
                    let runs = pixels.div_ceil(crate::wgsl_constants::SPLAT_RUN);
                    let bindings = [(0, &f.params), (1, grid), (6, input), (7, &c.fixed)];
                    gpu.dispatch(&mut enc, Pass::Splat, &bindings, runs);
                    let n = n as u32;
                    gpu.dispatch(&mut enc, Pass::Resolve, &[(1, grid), (7, &c.fixed), (9, &c.a)], n);
                    gpu.dispatch(&mut enc, Pass::BlurX, &[(1, grid), (8, &c.a), (9, &c.b), (10, taps)], n);
                    gpu.dispatch(&mut enc, Pass::BlurY, &[(1, grid), (8, &c.b), (9, &c.a), (10, taps)], n);
                    gpu.dispatch(&mut enc, Pass::BlurZ, &[(1, grid), (8, &c.a), (9, &c.b), (10, taps)], n);
                    let bindings = [(0, &f.params), (1, grid), (6, input), (8, &c.b), (11, output)];
                    gpu.dispatch(&mut enc, Pass::Slice, &bindings, pixels);
                }
            }
        }
        Ok(enc)
    }

    /// Wait until everything queued has run.
    pub fn finish(&self) -> Result<(), GpuError> {
        self.gpu.submit_and_wait(self.gpu.device.create_command_encoder(&Default::default()))
    }

    /// The frame's parameters, scene and adaptation maps, for the caller's passes.
    pub fn buffers(&self) -> (&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer) {
        let f = self.frame.as_ref().expect("a frame was uploaded");
        (&f.params, &f.scene, &f.ia_cone, &f.ia_rod)
    }
}

fn grid_cells(plan: &GridPlan) -> u64 {
    match plan {
        GridPlan::Exact => 0,
        GridPlan::Grid(g) => (g.gw * g.gh * g.gz) as u64,
    }
}

/// A plane's uniform parameters and taps: the grid's spatial then range taps, or the exact filter's spatial
/// weights `f(d)` for `d = 0..=radius`.
fn grid_params(plan: &GridPlan, kernel: &BilateralKernel, w: usize, h: usize) -> (GridParams, Vec<f32>) {
    match plan {
        GridPlan::Exact => {
            // As the CPU's exact filter: no two pixels are more than max(w, h) - 1 apart.
            let r = kernel.spatial_radius().min(w.max(h));
            let taps = (0..=r).map(|d| kernel.spatial_weight((d * d) as f32)).collect();
            let params = GridParams {
                exact_radius: r as u32,
                sigma_g_relative: kernel.sigma_g_relative,
                gw: 2,
                gh: 2,
                gz: 2,
                ..GridParams::default()
            };
            (params, taps)
        }
        GridPlan::Grid(g) => {
            let mut taps = g.space_taps.clone();
            taps.extend(&g.range_taps);
            let params = GridParams {
                gw: g.gw as u32,
                gh: g.gh as u32,
                gz: g.gz as u32,
                cells: (g.gw * g.gh * g.gz) as u32,
                cell_px: g.cell_px,
                cell_z: g.cell_z,
                z_min: g.z_min,
                num_scale: crate::wgsl_constants::DEN_SCALE / g.cell_z.exp().max(1.0),
                space_radius: (g.space_taps.len() / 2) as u32,
                range_below: g.range_below as u32,
                range_above: g.range_above as u32,
                range_offset: g.space_taps.len() as u32,
                sigma_g_relative: kernel.sigma_g_relative,
                ..GridParams::default()
            };
            (params, taps)
        }
    }
}
