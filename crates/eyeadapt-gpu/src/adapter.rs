//! The time-dependent operator on the GPU: [`eyeadapt_model::Adapter`] executed by the passes of
//! `shaders/temporal.wgsl`, its per-pixel state (both systems' light seen and courses, 64 bytes a pixel, as on the
//! CPU) kept in
//! device buffers across frames. Host memory stays that of the frame in and the frame out.

use crate::adaptation_passes::{AdaptationPasses, Params};
use crate::gpu::{Gpu, GpuError, Pass};
use crate::operator::{read_back, OutputBuffers, Picture, Readback};
use eyeadapt_model::adapter::{grey_field, PreAdaptation};
use eyeadapt_model::seen::Step;
use eyeadapt_model::temporal::{System, TimeCourse};
use eyeadapt_model::{Frame, ModelError, StaticOperator};
use wgpu::BufferUsages as U;

/// The state on the device: `(sigma_in, sigma_fin, start, energy)` of cones and of rods, and the light each has
/// seen (`eyeadapt_model::seen::Seen`: first stage, level, light held, energy), a `vec4<f32>` each per pixel; and
/// the time of the last frame.
struct State {
    width: usize,
    height: usize,
    cone: wgpu::Buffer,
    rod: wgpu::Buffer,
    seen_cone: wgpu::Buffer,
    seen_rod: wgpu::Buffer,
    last: f64,
}

impl State {
    fn new(gpu: &Gpu, width: usize, height: usize, last: f64) -> Result<Self, GpuError> {
        let bytes = 16 * (width * height) as u64;
        let buffer = |what| gpu.storage(what, bytes, U::STORAGE);
        Ok(Self {
            width,
            height,
            cone: buffer("the cones' adaptation state")?,
            rod: buffer("the rods' adaptation state")?,
            seen_cone: buffer("the light the cones have seen")?,
            seen_rod: buffer("the light the rods have seen")?,
            last,
        })
    }

    /// The state's bindings in the adapter's passes.
    fn bindings(&self) -> [(u32, &wgpu::Buffer); 4] {
        [(16, &self.cone), (17, &self.rod), (18, &self.seen_cone), (19, &self.seen_rod)]
    }
}

/// A time as the shaders take it: the nearest f32 and the rest of the f64.
fn split(t: f64) -> (f32, f32) {
    let head = t as f32;
    (head, (t - f64::from(head)) as f32)
}

/// A frame whose passes were submitted and whose output has not been read yet.
#[derive(Clone, Copy)]
struct InFlight {
    slot: usize,
    kind: Readback,
    width: usize,
    height: usize,
}

/// The time-dependent operator of Ledda et al. 2004, section 5.2, on the GPU: the API of
/// [`eyeadapt_model::Adapter`] (frames with their times in, display frames out), the same courses, the state on the
/// device.
///
/// [`GpuAdapter::process`] runs one frame and waits for it. [`GpuAdapter::submit`] overlaps frames: it returns the
/// frame submitted before, read while this one's passes run, so that the host's work between two calls (decoding
/// the next frame, encoding the last) runs while the device works; [`GpuAdapter::finish`] takes the last.
pub struct GpuAdapter {
    passes: AdaptationPasses,
    course: TimeCourse,
    state: Option<State>,
    /// A uniform pre-adaptation not yet laid out: the luminance of its grey field, cd/m², and when it began.
    pending: Option<(f32, f64)>,
    change: Option<f64>,
    /// Two output buffers of each kind, used in turn, so that a frame's output is written while the last is read.
    display: [Option<OutputBuffers>; 2],
    sdr8: [Option<OutputBuffers>; 2],
    next_slot: usize,
    in_flight: Option<InFlight>,
}

impl GpuAdapter {
    /// An adapter with no history: the first frame is seen fully adapted.
    pub fn new(gpu: Gpu, op: StaticOperator, course: TimeCourse) -> Result<Self, GpuError> {
        Ok(Self {
            passes: AdaptationPasses::new(gpu, op)?,
            course,
            state: None,
            pending: None,
            change: None,
            display: [None, None],
            sdr8: [None, None],
            next_slot: 0,
            in_flight: None,
        })
    }

    /// The GPU it runs on.
    pub fn gpu(&self) -> &Gpu {
        &self.passes.gpu
    }

    /// The frame's parameters at `t`, `dt` after the last frame, with a clean step at `change` if known.
    fn params(&self, w: usize, h: usize, t: f64, dt: f64, change: Option<f64>) -> Params {
        let (cone, rod) = (Step::new(dt, System::Cone), Step::new(dt, System::Rod));
        let (parts, part_h, part_decay, rest, rest_decay) = cone.parts();
        let (t32, t_rest) = split(t);
        Params {
            course: u32::from(self.course == TimeCourse::Fitted),
            t: t32,
            t_rest,
            clean: u32::from(change.is_some()),
            clean_back: change.map_or(0.0, |c| (t - c) as f32),
            dt: cone.dt() as f32,
            parts,
            part_h: part_h as f32,
            part_decay: part_decay as f32,
            rest: rest as f32,
            rest_decay: rest_decay as f32,
            energy_decay_cone: cone.energy_decay() as f32,
            energy_decay_rod: rod.energy_decay() as f32,
            ..self.passes.params(w, h)
        }
    }

    /// As [`eyeadapt_model::Adapter::pre_adapt`]: adapt to `before` for `duration` seconds ending at time `t0`,
    /// when the light changes.
    pub fn pre_adapt(&mut self, before: PreAdaptation<'_>, duration: f64, t0: f64) -> Result<(), GpuError> {
        if !(duration.is_finite() && duration >= 0.0) {
            let why = "must be >= 0 s";
            return Err(
                ModelError::InvalidParameter { name: "pre-adaptation time", value: duration as f32, why }.into()
            );
        }
        if !t0.is_finite() {
            let why = "must be finite";
            return Err(ModelError::InvalidParameter { name: "time of the change", value: t0 as f32, why }.into());
        }
        self.refuse_in_flight("pre_adapt")?;
        self.change = Some(t0);
        let since = t0 - duration;
        match before {
            PreAdaptation::Scene(scene) => {
                let (w, h) = (scene.width(), scene.height());
                let params =
                    Params { since: since as f32, duration: duration as f32, ..self.params(w, h, t0, 0.0, None) };
                self.passes.upload(scene, &params)?;
                let mut enc = self.passes.adaptation()?;
                self.state = None;
                let state = State::new(&self.passes.gpu, w, h, t0)?;
                let (params, _, ia_cone, ia_rod) = self.passes.buffers();
                let mut bindings = vec![(0, params), (12, ia_cone), (13, ia_rod)];
                bindings.extend(state.bindings());
                self.passes.gpu.dispatch(&mut enc, Pass::Settle, &bindings, (w * h) as u32);
                self.passes.gpu.submit_and_wait(enc)?;
                self.state = Some(state);
                self.pending = None;
            }
            PreAdaptation::Luminance(l) => {
                if !(l.is_finite() && l > 0.0) {
                    let why = "must be > 0 cd/m²";
                    return Err(ModelError::InvalidParameter { name: "pre-adaptation luminance", value: l, why }.into());
                }
                self.state = None;
                self.pending = Some((l, since));
            }
        }
        Ok(())
    }

    /// Submit `scene` seen at time `t` (s), updating the state, with its output to be read back as `kind`; returns
    /// the frame submitted before, if any (read once this frame's luminance pass has run, so after the last frame's
    /// passes, while this one's run).
    pub fn submit(&mut self, scene: &Frame, t: f64, kind: Readback) -> Result<Option<Picture>, GpuError> {
        let (w, h) = (scene.width(), scene.height());
        if let Some(s) = &self.state {
            if (s.width, s.height) != (w, h) {
                // Checked before anything is taken: a rejected frame leaves the state as it was.
                let why = format!("frame size changed from {}x{} to {w}x{h}", s.width, s.height);
                return Err(ModelError::InvalidFrame(why).into());
            }
        }
        if !t.is_finite() {
            return Err(
                ModelError::InvalidParameter { name: "frame time", value: t as f32, why: "must be finite" }.into()
            );
        }
        let change = self.change.map(|c| c.min(t));
        let last = match (&self.state, self.pending) {
            (Some(s), _) => s.last,
            (None, Some((_, since))) => since,
            (None, None) => t,
        };
        let mut params = self.params(w, h, t, t - last, change);
        match (&self.state, self.pending) {
            (Some(_), _) => {}
            (None, Some((l, since))) => {
                let [cone, rod] = grey_field(&self.passes.op, l, change.unwrap_or(t) - since);
                (params.init, params.init_cone, params.init_rod, params.since) =
                    (2, cone.sigma, rod.sigma, since as f32);
                (params.init_energy_cone, params.init_energy_rod) = (cone.energy as f32, rod.energy as f32);
            }
            (None, None) => (params.init, params.since) = (1, t as f32),
        }
        self.passes.upload(scene, &params)?;
        // Waits for this frame's luminance bounds, so for every pass of the frame before.
        let mut enc = self.passes.adaptation()?;
        let before = self.take_in_flight()?;
        if self.state.is_none() {
            self.state = Some(State::new(&self.passes.gpu, w, h, t)?);
        }
        let state = self.state.as_mut().expect("made above");
        state.last = state.last.max(t);
        let state = &*state;
        let gpu = &self.passes.gpu;
        let slot = self.next_slot;
        let (out, what, pass, binding) = match kind {
            Readback::Display => (&mut self.display[slot], "the display frame", Pass::AdaptDisplay, 14),
            Readback::Sdr8 => (&mut self.sdr8[slot], "the SDR frame", Pass::AdaptSdr8, 15),
        };
        let out = OutputBuffers::ensure(out, gpu, what, w * h, kind.bytes_per_pixel())?;
        let (params, scene_buffer, ia_cone, ia_rod) = self.passes.buffers();
        let mut bindings = vec![(0, params), (2, scene_buffer), (12, ia_cone), (13, ia_rod), (binding, out.buffer())];
        bindings.extend(state.bindings());
        gpu.dispatch(&mut enc, pass, &bindings, (w * h) as u32);
        out.copy(&mut enc, (w * h) as u64 * kind.bytes_per_pixel());
        gpu.queue.submit(Some(enc.finish()));
        gpu.check()?;
        self.in_flight = Some(InFlight { slot, kind, width: w, height: h });
        self.next_slot = 1 - slot;
        // The frame is taken: the change and the pending pre-adaptation are used up.
        self.change = None;
        self.pending = None;
        Ok(before)
    }

    /// The output of the last frame submitted, once its passes have run (`None` if none is in flight).
    pub fn finish(&mut self) -> Result<Option<Picture>, GpuError> {
        self.take_in_flight()
    }

    fn take_in_flight(&mut self) -> Result<Option<Picture>, GpuError> {
        let Some(f) = self.in_flight.take() else { return Ok(None) };
        let slots = match f.kind {
            Readback::Display => &self.display,
            Readback::Sdr8 => &self.sdr8,
        };
        let out = slots[f.slot].as_ref().expect("written by its frame");
        read_back(&self.passes.gpu, out, f.kind, f.width, f.height).map(Some)
    }

    fn refuse_in_flight(&self, what: &str) -> Result<(), GpuError> {
        match self.in_flight {
            Some(_) => {
                Err(GpuError::Unsupported(format!("{what} with a frame in flight: take it with finish() first")))
            }
            None => Ok(()),
        }
    }

    /// One frame, waited for: [`GpuAdapter::submit`] then [`GpuAdapter::finish`].
    fn process_as(&mut self, scene: &Frame, t: f64, kind: Readback) -> Result<Picture, GpuError> {
        self.refuse_in_flight("process")?;
        self.submit(scene, t, kind)?;
        Ok(self.finish()?.expect("the frame just submitted"))
    }

    /// The display frame (cd/m²) for `scene` (linear Rec. 709, cd/m²) seen at time `t` (s), updating the state, as
    /// [`eyeadapt_model::Adapter::process`].
    pub fn process(&mut self, scene: &Frame, t: f64) -> Result<Frame, GpuError> {
        match self.process_as(scene, t, Readback::Display)? {
            Picture::Display(f) => Ok(f),
            Picture::Sdr8(_) => unreachable!("a display read-back"),
        }
    }

    /// [`GpuAdapter::process`] to the 8-bit sRGB codes of the SDR display, RGB interleaved, encoded on the GPU.
    pub fn process_sdr8(&mut self, scene: &Frame, t: f64) -> Result<Vec<u8>, GpuError> {
        match self.process_as(scene, t, Readback::Sdr8)? {
            Picture::Sdr8(codes) => Ok(codes),
            Picture::Display(_) => unreachable!("an SDR read-back"),
        }
    }

    /// Bytes of adaptation state held on the device (one frame's worth, whatever the length of the sequence).
    pub fn state_bytes(&self) -> usize {
        self.state.as_ref().map_or(0, |s| 64 * s.width * s.height)
    }
}
